#pragma once
// The vision loop's published state: one PoseSnapshot, replaced whole after every frame. The
// Modbus server answers each request from one copy of it, so a reply is never torn.
#include <array>
#include <atomic>
#include <cstdint>
#include <mutex>

namespace posegraph::daemon {

// Status word bits (Modbus register "status", GPIO lines mirror some of them).
enum StatusBit : std::uint16_t {
  kStatusOnline = 1u << 0,     // the daemon is running
  kStatusReady = 1u << 1,      // camera streaming and graph loaded
  kStatusTracking = 1u << 2,   // a person is tracked with confidence
  kStatusLost = 1u << 3,       // confidence below the threshold
  kStatusFault = 1u << 4,      // see the error code
  kStatusSearching = 1u << 5,  // global re-search in progress
  kStatusNoPerson = 1u << 6,   // nobody in the frame
  kStatusOutputEnabled = 1u << 7,  // pose output enabled (control register)
  kStatusStale = 1u << 8,      // the pose is older than the stall timeout
  kStatusPlate = 1u << 9,      // a clean plate is in use by the segmentation
  kStatusBadFrame = 1u << 10,  // the last frame was unusable (black, saturated, no screen, person filling it)
};

enum class ErrorCode : std::uint16_t {
  None = 0,
  NoCamera = 1,          // no camera found / the configured id is absent
  CameraTimeout = 2,     // no frame within camera.timeout_ms
  CameraDisconnected = 3,
  BadFrames = 4,         // frames arrive but are unusable (wrong size/format/corrupt)
  CameraError = 5,       // other camera failure
  GpioError = 6,
  EndOfInput = 7,        // file replay finished (no loop)
};
const char* error_code_name(ErrorCode e);

inline constexpr int kMaxJoints = 32;

struct PoseSnapshot {
  std::uint16_t status = 0;
  ErrorCode error = ErrorCode::None;
  std::uint32_t sequence = 0;      // frames processed since start (wraps)
  std::uint32_t timestamp_ms = 0;  // monotonic capture time of the frame, ms (wraps)
  std::uint32_t node = 0;
  std::uint16_t confidence = 0;    // 0..10000 (correlation x 10000, clamped at 0)
  std::uint32_t latency_us = 0;    // frame capture to publication
  std::uint32_t dropped = 0;       // frames dropped by the capture queue since start/reset
  std::uint16_t joint_count = 0;   // joints in `angles` (configured list)
  std::array<float, kMaxJoints * 3> angles_deg{};  // per joint 3 angles, skeleton channel order
};

// Single writer (the vision loop), many readers (the Modbus server). The lock is held only for
// a copy of ~400 bytes, so readers never stall the writer noticeably.
class SnapshotStore {
 public:
  void publish(const PoseSnapshot& s) {
    std::lock_guard lock(mu_);
    snap_ = s;
  }
  PoseSnapshot read() const {
    std::lock_guard lock(mu_);
    return snap_;
  }

 private:
  mutable std::mutex mu_;
  PoseSnapshot snap_;
};

// Requests from the control block (Modbus writes) or the REACQUIRE input, taken by the vision
// loop at its next frame.
struct ControlRequests {
  std::atomic<bool> reacquire{false};
  std::atomic<bool> reset_counters{false};
  std::atomic<bool> output_enabled{true};
  std::atomic<bool> learn_plate{false};  // learn a new clean plate (register 1003)
};

}  // namespace posegraph::daemon
