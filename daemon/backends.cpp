#include "daemon/backends.h"

#include "hal/file/file_camera.h"
#include "hal/gpiod/gpiod_gpio.h"
#include "hal/libcamera/libcamera_camera.h"

#if defined(POSEGRAPH_FILE_CAMERA_MODULE)
#include <dlfcn.h>
#include <limits.h>
#include <unistd.h>

#include <mutex>
#include <string>
#include <utility>
#endif

namespace posegraph::daemon {

#if defined(POSEGRAPH_FILE_CAMERA_MODULE)
namespace {

// What make_camera() returns when the file camera module cannot be loaded: a camera that is
// not there and says why (the daemon shows the NoCamera fault, --check-config prints it).
class UnavailableCamera final : public hal::Camera {
 public:
  UnavailableCamera(std::string why, bool lossless) : why_(std::move(why)), lossless_(lossless) {}
  hal::CameraStatus start(const hal::CameraConfig&) override { return hal::CameraStatus::NoCamera; }
  void stop() override {}
  hal::CameraStatus next_frame(hal::Frame&, std::chrono::milliseconds) override {
    return hal::CameraStatus::NoCamera;
  }
  void release(hal::Frame& frame) override {
    frame.slot = -1;
    frame.view = FrameView{};
  }
  std::string message() const override { return why_; }
  const char* backend_name() const override { return "file"; }
  bool lossless() const override { return lossless_; }

 private:
  std::string why_;
  bool lossless_;
};

// POSEGRAPH_FILE_CAMERA_MODULE is the module's path relative to posegraphd's folder (from
// sbindir to libdir/posegraph, and the same layout in the build tree): the package can be
// installed under any prefix.
std::string file_camera_module_path() {
  char exe[PATH_MAX];
  const ssize_t n = ::readlink("/proc/self/exe", exe, sizeof exe - 1);
  std::string dir = n > 0 ? std::string(exe, static_cast<std::size_t>(n)) : std::string();
  const std::size_t slash = dir.rfind('/');
  dir = slash == std::string::npos ? std::string(".") : dir.substr(0, slash);
  return dir + "/" + POSEGRAPH_FILE_CAMERA_MODULE;
}

std::unique_ptr<hal::Camera> load_file_camera(const hal::FileCameraOptions& fo) {
  static std::mutex mu;
  static hal::FileCameraCreate create = nullptr;  // loaded once and never unloaded (OpenCV)
  std::lock_guard lock(mu);
  const std::string path = file_camera_module_path();
  if (create == nullptr) {
    void* module = ::dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (module == nullptr) {
      const char* why = ::dlerror();
      return std::make_unique<UnavailableCamera>(
          std::string("file camera: cannot load its module: ") + (why ? why : path.c_str()), !fo.realtime);
    }
    create = reinterpret_cast<hal::FileCameraCreate>(::dlsym(module, hal::kFileCameraModuleEntry));
    if (create == nullptr) {
      ::dlclose(module);
      return std::make_unique<UnavailableCamera>(
          "file camera: " + path + ": no " + hal::kFileCameraModuleEntry + " in the module", !fo.realtime);
    }
  }
  hal::Camera* camera = create(&fo, hal::kFileCameraModuleAbi, sizeof fo);
  if (camera == nullptr)
    return std::make_unique<UnavailableCamera>(
        "file camera: " + path + ": the module is from another build of posegraphd (or out of memory)",
        !fo.realtime);
  return std::unique_ptr<hal::Camera>(camera);
}

}  // namespace
#endif

std::unique_ptr<hal::Camera> make_camera(const DaemonConfig& cfg, const hal::Clock& clock) {
  if (cfg.camera_backend == "file") {
    hal::FileCameraOptions fo;
    fo.path = cfg.file_path;
    fo.loop = cfg.file_loop;
    fo.realtime = cfg.file_realtime;  // false: lossless() replay, as fast as processing allows
    fo.fps = cfg.fps;
    fo.clock = &clock;
#if defined(POSEGRAPH_FILE_CAMERA_MODULE)
    return load_file_camera(fo);  // OpenCV is mapped only now, for this backend
#else
    return std::make_unique<hal::FileCamera>(fo);  // built without OpenCV: the stub
#endif
  }
  return hal::make_libcamera_camera();  // started with camera.id
}

std::unique_ptr<hal::Gpio> make_gpio(const DaemonConfig& cfg) {
  if (cfg.gpio_backend != "gpiod") return nullptr;
  hal::GpiodConfig gc;
  gc.chip = cfg.gpio_chip;
  gc.offsets = cfg.line_offsets;
  gc.active_low = cfg.line_active_low;
  gc.input_offset = cfg.reacquire_offset;
  gc.input_active_low = cfg.reacquire_active_low;
  return hal::make_gpiod_gpio(gc);
}

}  // namespace posegraph::daemon
