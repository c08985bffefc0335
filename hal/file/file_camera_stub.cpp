// FileCamera for builds without OpenCV (cross builds, see toolchains/): a camera that is never
// there. start() and next_frame() report NoCamera, so a daemon configured with the file backend
// shows the NoCamera fault and says why instead of failing to start.
#include "hal/file/file_camera.h"

#include <utility>

namespace posegraph::hal {

namespace {
constexpr const char* kNoOpenCv =
    "posegraphd was built without OpenCV: the file camera is not available";
}  // namespace

struct FileCamera::Impl {
  FileCameraOptions opts;
};

FileCamera::FileCamera(FileCameraOptions opts)
    : lossless_(!opts.realtime), impl_(std::make_unique<Impl>(Impl{std::move(opts)})) {}

FileCamera::~FileCamera() = default;

CameraStatus FileCamera::start(const CameraConfig&) {
  return CameraStatus::NoCamera;
}

void FileCamera::stop() {}

CameraStatus FileCamera::next_frame(Frame&, std::chrono::milliseconds) {
  return CameraStatus::NoCamera;
}

void FileCamera::release(Frame& frame) {
  frame.slot = -1;
  frame.view = FrameView{};
}

std::string FileCamera::message() const {
  return kNoOpenCv;
}

double FileCamera::fps() const {
  return 0.0;
}

std::size_t FileCamera::frame_count() const {
  return 0;
}

}  // namespace posegraph::hal
