#pragma once
// A Camera for tests, driven by a script: queued frames (delivered in order, optionally
// looping) and injected faults. Thread-safe: the capture thread calls next_frame()/release()
// while a test thread scripts and inspects it.
//
// Time: a stall and next_frame()'s timeout are measured on the given clock and waited on it
// (Clock::wait_until): a stepped MockClock answers at once from its current time (Timeout
// while stalled or with nothing queued); a real or blocking clock waits, like a real camera.
#include <array>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <vector>

#include "algo/core/image.h"
#include "hal/camera.h"
#include "hal/clock.h"
#include "hal/detail/status_message.h"

namespace posegraph::hal {

class MockCamera final : public Camera {
 public:
  static constexpr int kSlots = 4;  // frames the caller may hold at once (like camera buffers)

  explicit MockCamera(const Clock& clock);
  ~MockCamera() override;

  // Camera.
  CameraStatus start(const CameraConfig& cfg) override;
  void stop() override;
  CameraStatus next_frame(Frame& frame, std::chrono::milliseconds timeout) override;
  void release(Frame& frame) override;
  std::string message() const override;
  const char* backend_name() const override { return "mock"; }

  // Script: frames. A frame whose size differs from the started CameraConfig is reported as
  // BadFrame (dropped), never handed out.
  void queue_frame(const Image8& bgr);  // BGR24; channels must be 3
  // Tightly packed planes in the format's usual layout: BGR24/RGB24 w*h*3; YUV420 Y (w*h),
  // U, V ((w+1)/2 * (h+1)/2 each); NV12 Y then interleaved UV. Wrong sizes are ignored.
  void queue_raw(PixelFormat format, int width, int height, std::vector<std::uint8_t> data);
  void clear_frames();
  void set_loop(bool loop);  // restart at the first queued frame after the last (default on)

  // Script: faults.
  void stall(std::chrono::milliseconds d);  // Timeout until clock time now + d
  void disconnect();                        // Disconnected until the next successful start()
  void fail_starts(int n);                  // the next n start() calls return NoCamera
  void garbage();     // the next frame is noise of the right size/format (a valid frame)
  void wrong_size();  // the next frame has another size: next_frame() returns BadFrame

  // Inspection.
  std::uint64_t frames_delivered() const;
  std::uint64_t bad_frames() const;
  int starts() const;  // successful start() calls
  int held() const;    // frames handed out and not yet released
  bool running() const;
  CameraConfig config() const;

 private:
  struct Data;  // one frame's pixels and layout
  enum class Inject : std::uint8_t { Garbage, WrongSize };

  std::shared_ptr<const Data> make_noise(PixelFormat format, int width, int height);

  const Clock& clock_;

  mutable std::mutex mu_;
  std::condition_variable cv_;
  CameraConfig cfg_;
  bool running_ = false;
  bool disconnected_ = false;
  bool loop_ = true;
  int fail_starts_ = 0;
  std::uint64_t stall_until_ns_ = 0;
  std::deque<std::shared_ptr<const Data>> frames_;
  std::size_t cursor_ = 0;
  std::deque<Inject> injects_;
  std::array<std::shared_ptr<const Data>, kSlots> held_{};
  std::uint32_t generation_ = 0;
  std::uint64_t sequence_ = 0;
  std::uint64_t delivered_ = 0;
  std::uint64_t bad_ = 0;
  int starts_ = 0;
  std::uint64_t noise_state_ = 0x9E3779B97F4A7C15ull;
  detail::StatusMessage message_;
};

}  // namespace posegraph::hal
