#pragma once
// A clock that moves only when told to (test-only: posegraph_hal_mock). Thread-safe: a test
// thread sets or advances it while the daemon's threads read it.
//
// Waiting on it (Clock::wait_until, sleep_until) returns when the waited-on event is notified,
// when the test advances the clock to the deadline, or after at most 1 ms of real time — then
// as a timeout with the clock still before the deadline, so the caller gives up (a backend
// answers Timeout at once) or, if it must wait in clock time (the daemon's back-off), waits
// again. A single-threaded test gets its answers at once; a thread waiting on the clock neither
// spins nor sleeps past what the test does.
#include <atomic>
#include <chrono>

#include "hal/clock.h"

namespace posegraph::hal {

class MockClock final : public Clock {
 public:
  explicit MockClock(std::uint64_t start_ns = 0) : ns_(start_ns) {}
  std::uint64_t now_ns() const override { return ns_.load(std::memory_order_acquire); }
  void set_ns(std::uint64_t ns) { ns_.store(ns, std::memory_order_release); }
  void advance(std::chrono::nanoseconds d) {
    ns_.fetch_add(static_cast<std::uint64_t>(d.count()), std::memory_order_acq_rel);
  }

  bool wait_until(std::unique_lock<std::mutex>& lock, std::condition_variable& cv,
                  std::uint64_t deadline_ns) const override {
    if (now_ns() >= deadline_ns) return false;
    return cv.wait_for(lock, std::chrono::milliseconds(1)) == std::cv_status::no_timeout;
  }

 private:
  std::atomic<std::uint64_t> ns_;
};

}  // namespace posegraph::hal
