#include "hal/clock.h"

namespace posegraph::hal {

bool Clock::sleep_until(std::uint64_t deadline_ns) const {
  std::mutex mu;
  std::condition_variable cv;  // never notified: only the deadline ends the sleep
  std::unique_lock lock(mu);
  while (now_ns() < deadline_ns)
    if (!wait_until(lock, cv, deadline_ns) && now_ns() < deadline_ns) return false;
  return true;
}

}  // namespace posegraph::hal
