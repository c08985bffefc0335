#pragma once
// Clock role: monotonic time. The daemon takes every timestamp and timeout from a Clock so that
// tests drive time exactly with MockClock.
#include <cstdint>

namespace posegraph::hal {

class Clock {
 public:
  virtual ~Clock() = default;
  virtual std::uint64_t now_ns() const = 0;  // monotonic, arbitrary epoch
  std::uint64_t now_ms() const { return now_ns() / 1'000'000; }
};

}  // namespace posegraph::hal
