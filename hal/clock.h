#pragma once
// Clock role: monotonic time, and waiting on it. The daemon and the backends take every
// timestamp, timeout and sleep from a Clock, so tests drive time exactly with MockClock
// (hal/mock/mock_clock.h, test-only) and nothing in production code sleeps on real time directly.
#include <condition_variable>
#include <cstdint>
#include <mutex>

namespace posegraph::hal {

class Clock {
 public:
  virtual ~Clock() = default;
  virtual std::uint64_t now_ns() const = 0;  // monotonic, arbitrary epoch
  std::uint64_t now_ms() const { return now_ns() / 1'000'000; }

  // Waits for an event with a timeout: like std::condition_variable::wait_until, `lock` (on
  // the mutex guarding the event) is released while waiting on `cv`, which the event's
  // producer notifies. Returns when notified (or spuriously: re-check the event), or false
  // when the wait timed out. A clock that does not move by itself (MockClock) may time out
  // early, with now_ns() still before the deadline: callers that see that give up (a camera
  // reports Timeout), or wait again where they must wait in clock time (a back-off).
  virtual bool wait_until(std::unique_lock<std::mutex>& lock, std::condition_variable& cv,
                          std::uint64_t deadline_ns) const = 0;

  // Sleeps until now_ns() >= deadline_ns. False when the clock gave up early (see above).
  bool sleep_until(std::uint64_t deadline_ns) const;
  bool sleep_for_ns(std::uint64_t ns) const { return sleep_until(now_ns() + ns); }
};

}  // namespace posegraph::hal
