#pragma once
// The status word and error code the vision loop publishes (Modbus registers 0 and 1, and the
// GPIO lines through StatusLines), computed from what the daemon knows, as one pure function.
// A new status bit (snapshot.h) is set here, from a new StatusInputs field.
#include <cstdint>

#include "algo/track/tracker.h"
#include "daemon/snapshot.h"

namespace posegraph::daemon {

struct StatusInputs {
  bool streaming = false;                    // the camera is streaming
  ErrorCode camera_error = ErrorCode::None;  // the capture thread's fault, if any
  bool gpio_fault = false;                   // the GPIO could not be opened
  bool output_enabled = true;                // control register 1002
  bool have_pose = false;                    // a pose was ever published
  bool fresh = false;                        // a frame was processed within the stall timeout
  TrackStatus track = TrackStatus::NoPerson;  // the tracker's status at the last pose
};

struct StatusWord {
  std::uint16_t bits = kStatusOnline;
  ErrorCode error = ErrorCode::None;  // a camera fault first, else a GPIO fault
};

StatusWord status_word(const StatusInputs& in);

}  // namespace posegraph::daemon
