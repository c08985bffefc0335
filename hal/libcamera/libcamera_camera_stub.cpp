// make_libcamera_camera() for builds without libcamera: a camera that is never there.
#include "hal/libcamera/libcamera_camera.h"

namespace posegraph::hal {
namespace {

class NoLibcamera final : public Camera {
 public:
  CameraStatus start(const CameraConfig&) override { return CameraStatus::NoCamera; }
  void stop() override {}
  CameraStatus next_frame(Frame&, std::chrono::milliseconds) override {
    return CameraStatus::NoCamera;
  }
  void release(Frame& frame) override { frame.slot = -1; }
  std::string message() const override { return "posegraph was built without libcamera"; }
  const char* backend_name() const override { return "libcamera"; }
};

}  // namespace

std::unique_ptr<Camera> make_libcamera_camera() {
  return std::make_unique<NoLibcamera>();
}

bool libcamera_supported() {
  return false;
}

}  // namespace posegraph::hal
