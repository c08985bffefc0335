#pragma once
// GPIO status policy (docs/daemon.md):
//   READY     asserted while the camera streams and the graph is loaded, no fault
//   TRACKING  asserted while a person is tracked with confidence
//   FAULT     asserted while a fault is active (see the Modbus error code)
//   HEARTBEAT toggles every 500 ms (1 Hz square wave) only while frames are being processed
// Start-up: every line inactive. Shutdown (safe state): READY, TRACKING and HEARTBEAT
// inactive, FAULT active, so a stopped daemon never reads as healthy.
#include <array>
#include <cstdint>

#include "hal/clock.h"
#include "hal/gpio.h"

namespace posegraph::daemon {

class StatusLines {
 public:
  StatusLines(hal::Gpio& gpio, const hal::Clock& clock) : gpio_(gpio), clock_(clock) {}
  // Drives every line to its initial (inactive) level.
  void begin();
  // status: PoseSnapshot status bits; processing: a frame was processed within the last
  // heartbeat half-period (the heartbeat stops when the vision loop does).
  void update(std::uint16_t status, bool processing);
  void safe_state();
  bool level(hal::StatusLine l) const { return level_[static_cast<int>(l)]; }

 private:
  void set(hal::StatusLine l, bool v);
  hal::Gpio& gpio_;
  const hal::Clock& clock_;
  std::array<bool, hal::kStatusLineCount> level_{};
  std::array<bool, hal::kStatusLineCount> known_{};
  std::uint64_t last_toggle_ns_ = 0;
};

}  // namespace posegraph::daemon
