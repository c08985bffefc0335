#include "daemon/backends.h"

#include "hal/file/file_camera.h"
#include "hal/gpiod/gpiod_gpio.h"
#include "hal/libcamera/libcamera_camera.h"

namespace posegraph::daemon {

std::unique_ptr<hal::Camera> make_camera(const DaemonConfig& cfg, const hal::Clock& clock) {
  if (cfg.camera_backend == "file") {
    hal::FileCameraOptions fo;
    fo.path = cfg.file_path;
    fo.loop = cfg.file_loop;
    fo.realtime = cfg.file_realtime;  // false: lossless() replay, as fast as processing allows
    fo.fps = cfg.fps;
    fo.clock = &clock;
    return std::make_unique<hal::FileCamera>(fo);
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
