#include "hal/system/system_clock.h"

#include <ctime>

namespace posegraph::hal {

std::uint64_t SystemClock::now_ns() const {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000u +
         static_cast<std::uint64_t>(ts.tv_nsec);
}

}  // namespace posegraph::hal
