#include "daemon/status_word.h"

namespace posegraph::daemon {

StatusWord status_word(const StatusInputs& in) {
  StatusWord w;
  w.error = in.camera_error != ErrorCode::None ? in.camera_error
            : in.gpio_fault                    ? ErrorCode::GpioError
                                               : ErrorCode::None;
  if (in.streaming && in.camera_error == ErrorCode::None) w.bits |= kStatusReady;
  if (w.error != ErrorCode::None) w.bits |= kStatusFault;
  if (in.output_enabled) w.bits |= kStatusOutputEnabled;
  if (in.have_pose && !in.fresh) w.bits |= kStatusStale;
  if (in.have_pose && in.fresh) {
    switch (in.track) {
      case TrackStatus::Tracking: w.bits |= kStatusTracking; break;
      case TrackStatus::Lost: w.bits |= kStatusLost; break;
      case TrackStatus::Searching: w.bits |= kStatusSearching; break;
      case TrackStatus::NoPerson: w.bits |= kStatusNoPerson; break;
    }
  }
  return w;
}

}  // namespace posegraph::daemon
