// The file camera module's entry point (see file_camera.h): everything else in the module is
// hidden, so loading it adds one symbol to the daemon's namespace.
#include <cstddef>
#include <new>

#include "hal/file/file_camera.h"

using posegraph::hal::Camera;
using posegraph::hal::FileCamera;
using posegraph::hal::FileCameraOptions;

extern "C" [[gnu::visibility("default")]] Camera* posegraph_file_camera_create(const FileCameraOptions* opts, int abi,
                                                                               std::size_t options_size) noexcept;

extern "C" Camera* posegraph_file_camera_create(const FileCameraOptions* opts, int abi,
                                                std::size_t options_size) noexcept {
  if (opts == nullptr || abi != posegraph::hal::kFileCameraModuleAbi || options_size != sizeof(FileCameraOptions))
    return nullptr;
  try {
    return new FileCamera(*opts);
  } catch (...) {  // out of memory: the daemon reports the backend as unavailable
    return nullptr;
  }
}
