// The capture thread: camera -> FrameQueue, with restart back-off after a camera fault and the
// stall timeout measured on the clock.
#include <algorithm>
#include <string>

#include "daemon/daemon.h"
#include "hal/log/log.h"

namespace posegraph::daemon {
namespace {

constexpr std::uint64_t kMs = 1'000'000ull;

ErrorCode error_of(hal::CameraStatus s) {
  switch (s) {
    case hal::CameraStatus::Ok: return ErrorCode::None;
    case hal::CameraStatus::Timeout: return ErrorCode::CameraTimeout;
    case hal::CameraStatus::NoCamera: return ErrorCode::NoCamera;
    case hal::CameraStatus::Disconnected: return ErrorCode::CameraDisconnected;
    case hal::CameraStatus::BadFrame: return ErrorCode::BadFrames;
    case hal::CameraStatus::EndOfStream: return ErrorCode::EndOfInput;
    case hal::CameraStatus::Error: return ErrorCode::CameraError;
  }
  return ErrorCode::CameraError;
}

}  // namespace

void Daemon::set_camera_error(ErrorCode e, const std::string& why) {
  const ErrorCode old = camera_error_.exchange(e);
  if (old == e) return;
  queue_.kick();  // the vision loop publishes the change at once, frame or not
  if (e == ErrorCode::None)
    log(LogLevel::Info, "camera", "recovered: frames are arriving");
  else
    log(LogLevel::Error, "camera", "%s: %s", error_code_name(e), why.c_str());
}

bool Daemon::sleep_interruptible(int ms) {
  const hal::Clock& clock = parts_.clock;
  const std::uint64_t deadline = clock.now_ns() + static_cast<std::uint64_t>(ms) * kMs;
  std::unique_lock lock(stop_mu_);
  // In clock time: a clock that gives up early (a MockClock the test has not advanced) is
  // waited on again.
  while (!stop_ && clock.now_ns() < deadline) clock.wait_until(lock, stop_cv_, deadline);
  return !stop_;
}

void Daemon::pause_briefly() {
  std::unique_lock lock(stop_mu_);
  if (!stop_) parts_.clock.wait_until(lock, stop_cv_, parts_.clock.now_ns() + 2 * kMs);
}

hal::CameraConfig camera_config(const DaemonConfig& c) {
  hal::CameraConfig cc;
  cc.id = c.camera_id;
  cc.width = c.width, cc.height = c.height, cc.fps = c.fps;
  return cc;
}

void Daemon::capture_loop() {
  const hal::CameraConfig cc = camera_config(cfg_);
  int backoff = cfg_.retry_initial_ms;
  while (!stop_) {
    const hal::CameraStatus st = parts_.camera.start(cc);
    if (st != hal::CameraStatus::Ok) {
      set_camera_error(error_of(st), parts_.camera.message());
      log(LogLevel::Warn, "camera", "start failed (%s); retrying in %d ms", hal::camera_status_name(st), backoff);
      if (!sleep_interruptible(backoff)) break;
      backoff = std::min(backoff * 2, cfg_.retry_max_ms);
      continue;
    }
    log(LogLevel::Info, "camera", "streaming %dx%d from %s", cc.width, cc.height, parts_.camera.backend_name());
    const bool restart = stream_frames(backoff);
    parts_.camera.stop();
    streaming_ = false;
    if (restart && !stop_) {
      log(LogLevel::Warn, "camera", "restarting in %d ms", backoff);
      sleep_interruptible(backoff);
      backoff = std::min(backoff * 2, cfg_.retry_max_ms);
    }
  }
}

// Frames from a started camera until stop() or a fault that needs a restart (returns true).
bool Daemon::stream_frames(int& backoff) {
  const hal::Clock& clock = parts_.clock;
  const bool lossless = parts_.camera.lossless();
  const std::uint64_t timeout_ns = static_cast<std::uint64_t>(cfg_.timeout_ms) * kMs;
  std::uint64_t last_good = clock.now_ns();
  while (!stop_) {
    hal::Frame f;
    // Short waits so that a stop request is seen within ~100 ms; the stall timeout is
    // measured here against the clock, not by the camera.
    const std::uint64_t asked = clock.now_ns();
    const hal::CameraStatus r = parts_.camera.next_frame(f, std::chrono::milliseconds(100));
    const std::uint64_t now = clock.now_ns();
    // A backend that answers Timeout at once (a broken driver) must not turn this loop into a
    // busy spin.
    if (r == hal::CameraStatus::Timeout && now - asked < 1 * kMs) pause_briefly();
    switch (r) {
      case hal::CameraStatus::Ok:
        ++captured_;
        queue_.push(f, lossless, stop_);
        parts_.camera.release(f);
        last_good = now;
        streaming_ = true;
        backoff = cfg_.retry_initial_ms;
        set_camera_error(ErrorCode::None, "");
        break;
      case hal::CameraStatus::Timeout:
        if (now - last_good > timeout_ns)
          set_camera_error(ErrorCode::CameraTimeout, "no frame for " + std::to_string((now - last_good) / kMs) + " ms");
        break;
      case hal::CameraStatus::BadFrame:
        if (now - last_good > timeout_ns)
          set_camera_error(ErrorCode::BadFrames, "only unusable frames for " + std::to_string(cfg_.timeout_ms) + " ms");
        break;
      case hal::CameraStatus::EndOfStream:
        set_camera_error(ErrorCode::EndOfInput, parts_.camera.message());
        streaming_ = false;
        while (sleep_interruptible(100)) {
        }
        break;
      default:
        set_camera_error(error_of(r), parts_.camera.message());
        streaming_ = false;
        return true;
    }
  }
  return false;
}

}  // namespace posegraph::daemon
