#pragma once
// The real monotonic clock (CLOCK_MONOTONIC, the epoch V4L2/libcamera timestamps use, and
// std::chrono::steady_clock's on Linux, which the waits use).
#include "hal/clock.h"

namespace posegraph::hal {

class SystemClock final : public Clock {
 public:
  std::uint64_t now_ns() const override;
  bool wait_until(std::unique_lock<std::mutex>& lock, std::condition_variable& cv,
                  std::uint64_t deadline_ns) const override;
};

}  // namespace posegraph::hal
