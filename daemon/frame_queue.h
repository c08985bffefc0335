#pragma once
// Bounded hand-over from the capture thread to the vision thread. Frames are copied into
// buffers allocated once; when the queue is full the oldest waiting frame is dropped (and
// counted), so memory never grows and the vision loop always works on recent frames. A lossless
// mode (file replay as fast as possible) makes the producer wait instead.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <vector>

#include "hal/camera.h"
#include "hal/clock.h"

namespace posegraph::daemon {

struct QueuedFrame {
  FrameView view;  // points into data
  std::uint64_t timestamp_ns = 0;
  std::uint64_t sequence = 0;
  std::vector<std::uint8_t> data;
};

class FrameQueue {
 public:
  // Waits are on `clock` (nullptr: the system clock), which must outlive the queue.
  FrameQueue(int depth, int width, int height, const hal::Clock* clock = nullptr);

  // Capture side. Returns false (frame not queued) when the frame's size or format cannot be
  // held, or when `stop` was raised while waiting in lossless mode.
  bool push(const hal::Frame& f, bool lossless, const std::atomic<bool>& stop);
  // Vision side: the oldest frame, or nullptr after `timeout` on the clock or once kick()ed.
  // Hand it back with done().
  QueuedFrame* pop(std::chrono::milliseconds timeout);
  void done(QueuedFrame* f);
  void kick();  // the next (or a waiting) pop() returns at once, frame or not: news to publish
  void wake();  // wakes both sides (shutdown)

  std::uint64_t dropped() const { return dropped_.load(); }
  void reset_dropped() { dropped_ = 0; }
  int depth() const { return depth_; }

 private:
  enum class State : std::uint8_t { Free, Writing, Queued, Reading };
  int depth_;
  std::vector<QueuedFrame> slots_;
  std::vector<State> state_;
  std::vector<int> fifo_;  // ring of queued slot indices
  int head_ = 0, count_ = 0;
  bool kicked_ = false;
  const hal::Clock& clock_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::atomic<std::uint64_t> dropped_{0};
  std::size_t capacity_;
};

}  // namespace posegraph::daemon
