// The status word (daemon/status_word.h) on bad frames and the plate bit (issue 8): a bad
// frame is reported and never published as tracking, whatever the tracker said last.
#include <gtest/gtest.h>

#include "daemon/status_word.h"

using namespace posegraph;
using namespace posegraph::daemon;

namespace {
StatusInputs tracking_inputs() {
  StatusInputs in;
  in.streaming = true;
  in.have_pose = true;
  in.fresh = true;
  in.track = TrackStatus::Tracking;
  return in;
}
}  // namespace

TEST(StatusWord, TrackingWhenTheFrameIsGood) {
  const StatusWord w = status_word(tracking_inputs());
  EXPECT_NE(w.bits & kStatusTracking, 0);
  EXPECT_EQ(w.bits & kStatusBadFrame, 0);
}

TEST(StatusWord, BadFrameIsNeverTracking) {
  for (TrackStatus t : {TrackStatus::Tracking, TrackStatus::Lost, TrackStatus::Searching, TrackStatus::NoPerson}) {
    StatusInputs in = tracking_inputs();
    in.track = t;
    in.bad_frame = true;
    const StatusWord w = status_word(in);
    EXPECT_NE(w.bits & kStatusBadFrame, 0);
    EXPECT_EQ(w.bits & (kStatusTracking | kStatusLost | kStatusSearching | kStatusNoPerson), 0);
    EXPECT_NE(w.bits & kStatusReady, 0);  // the camera is fine: not a fault
    EXPECT_EQ(w.bits & kStatusFault, 0);
  }
}

TEST(StatusWord, PlateBitFollowsThePlate) {
  StatusInputs in = tracking_inputs();
  EXPECT_EQ(status_word(in).bits & kStatusPlate, 0);
  in.plate_in_use = true;
  EXPECT_NE(status_word(in).bits & kStatusPlate, 0);
}

// A camera fault makes the pose stale at once, whatever the vision loop's own freshness says
// (it lags the capture thread by a frame): FAULT is never published beside TRACKING.
TEST(StatusWord, CameraFaultIsNeverTracking) {
  for (ErrorCode e : {ErrorCode::NoCamera, ErrorCode::CameraTimeout, ErrorCode::CameraDisconnected,
                      ErrorCode::BadFrames, ErrorCode::CameraError}) {
    StatusInputs in = tracking_inputs();
    in.camera_error = e;
    const StatusWord w = status_word(in);
    EXPECT_NE(w.bits & kStatusFault, 0) << error_code_name(e);
    EXPECT_NE(w.bits & kStatusStale, 0) << error_code_name(e);
    EXPECT_EQ(w.bits & (kStatusTracking | kStatusLost | kStatusSearching | kStatusNoPerson), 0) << error_code_name(e);
  }
  // The end of a replay is reported but the frames queued before it were current.
  StatusInputs in = tracking_inputs();
  in.camera_error = ErrorCode::EndOfInput;
  EXPECT_NE(status_word(in).bits & kStatusTracking, 0);
  EXPECT_EQ(status_word(in).bits & kStatusStale, 0);
}
