#pragma once
// A clock that moves only when told to. Thread-safe: a test thread sets or advances it while
// the daemon's threads read it. Backends given a MockClock never sleep on it: they compare
// against its time and return at once (see FileCamera, MockCamera).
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

 private:
  std::atomic<std::uint64_t> ns_;
};

}  // namespace posegraph::hal
