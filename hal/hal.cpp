#include "hal/camera.h"
#include "hal/gpio.h"

namespace posegraph::hal {

const char* camera_status_name(CameraStatus s) {
  switch (s) {
    case CameraStatus::Ok:
      return "ok";
    case CameraStatus::Timeout:
      return "timeout";
    case CameraStatus::NoCamera:
      return "no_camera";
    case CameraStatus::Disconnected:
      return "disconnected";
    case CameraStatus::BadFrame:
      return "bad_frame";
    case CameraStatus::EndOfStream:
      return "end_of_stream";
    case CameraStatus::Error:
      return "error";
  }
  return "unknown";
}

const char* status_line_name(StatusLine l) {
  switch (l) {
    case StatusLine::Ready:
      return "ready";
    case StatusLine::Tracking:
      return "tracking";
    case StatusLine::Fault:
      return "fault";
    case StatusLine::Heartbeat:
      return "heartbeat";
  }
  return "unknown";
}

}  // namespace posegraph::hal
