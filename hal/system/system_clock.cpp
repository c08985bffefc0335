#include "hal/system/system_clock.h"

#include <chrono>
#include <cstdint>
#include <ctime>

namespace posegraph::hal {

std::uint64_t SystemClock::now_ns() const {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000u +
         static_cast<std::uint64_t>(ts.tv_nsec);
}

bool SystemClock::wait_until(std::unique_lock<std::mutex>& lock, std::condition_variable& cv,
                             std::uint64_t deadline_ns) const {
  // steady_clock is CLOCK_MONOTONIC (libstdc++ on Linux): the same epoch as now_ns().
  const std::chrono::steady_clock::time_point until{std::chrono::nanoseconds(
      deadline_ns > static_cast<std::uint64_t>(INT64_MAX) ? INT64_MAX : static_cast<std::int64_t>(deadline_ns))};
  return cv.wait_until(lock, until) == std::cv_status::no_timeout;
}

}  // namespace posegraph::hal
