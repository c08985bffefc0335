#pragma once
// The real monotonic clock (CLOCK_MONOTONIC, the epoch V4L2/libcamera timestamps use).
#include "hal/clock.h"

namespace posegraph::hal {

class SystemClock final : public Clock {
 public:
  std::uint64_t now_ns() const override;
};

}  // namespace posegraph::hal
