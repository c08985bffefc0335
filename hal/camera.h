#pragma once
// Camera role: start/stop and frames with a monotonic timestamp and pixel format. Errors are
// values (never exceptions); a backend that loses its device reports it and can be started
// again. No backend type appears in this header.
#include <chrono>
#include <cstdint>
#include <string>

#include "algo/core/image.h"

namespace posegraph::hal {

struct CameraConfig {
  std::string id;         // backend-specific: libcamera camera id ("" = first), file path, ...
  int width = 640;
  int height = 480;
  double fps = 30.0;
  PixelFormat format = PixelFormat::YUV420;  // preferred; the frame says what it really is
};

enum class CameraStatus : std::uint8_t {
  Ok,
  Timeout,       // no frame within the wait; the camera may still recover
  NoCamera,      // no device (or the id is not there)
  Disconnected,  // the device went away while streaming: stop() and start() again
  BadFrame,      // a frame arrived but is unusable (wrong size, corrupt); it was dropped
  EndOfStream,   // file replay without loop reached its end
  Error,         // anything else; message() says what
};
const char* camera_status_name(CameraStatus s);

struct Frame {
  FrameView view;               // valid until release()
  std::uint64_t timestamp_ns = 0;  // monotonic capture time
  std::uint64_t sequence = 0;      // backend's frame counter
  int slot = -1;                   // backend's buffer handle, for release()
};

// What start() negotiated with the device, for the start-up log and --check-config.
struct StreamInfo {
  PixelFormat format = PixelFormat::YUV420;
  int width = 0, height = 0;
  int stride = 0;    // bytes per row of the first plane
  double fps = 0.0;  // the frame rate the device was asked for (0: it has no such control)
  std::string text;  // one line, e.g. "NV12 640x480 stride 640, 30 fps (asked YUV420; ...)"; "" = none
};

class Camera {
 public:
  virtual ~Camera() = default;
  virtual CameraStatus start(const CameraConfig& cfg) = 0;
  virtual void stop() = 0;
  // Blocks up to `timeout` for the next frame. On Ok the caller owns `frame` until release().
  virtual CameraStatus next_frame(Frame& frame, std::chrono::milliseconds timeout) = 0;
  virtual void release(Frame& frame) = 0;
  // A readable description of the last error (device, reason), for logs and STATUS=.
  virtual std::string message() const = 0;
  virtual const char* backend_name() const = 0;
  // Valid after start() returned Ok; backends that negotiate nothing return an empty text.
  virtual StreamInfo stream_info() const { return {}; }
  // A camera whose frames wait for their consumer (a recording replayed as fast as it is
  // processed): the daemon then hands every frame over, making the camera wait, instead of
  // dropping the oldest. Live cameras cannot wait: false.
  virtual bool lossless() const { return false; }
};

}  // namespace posegraph::hal
