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
  // A camera that has stopped giving usable frames (timed out, gone, only bad frames) makes
  // the last pose stale at once: the vision loop's own freshness test runs on the last frame
  // it processed, a few milliseconds behind the capture thread's, and FAULT must never be
  // published beside TRACKING. The end of a file replay is not such a failure: the frames
  // still queued before it are current.
  const bool camera_down = in.camera_error != ErrorCode::None && in.camera_error != ErrorCode::EndOfInput;
  const bool fresh = in.fresh && !camera_down;
  if (in.have_pose && !fresh) w.bits |= kStatusStale;
  if (in.plate_in_use) w.bits |= kStatusPlate;
  if (in.bad_frame) w.bits |= kStatusBadFrame;
  if (in.have_pose && fresh && !in.bad_frame) {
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
