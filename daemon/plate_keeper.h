#pragma once
// The daemon's clean plate (algo/vision/plate.h): reloaded from the state directory at start
// (refused, with a log line, when its size or version is wrong), learned when nobody has been
// in view for plate_frames frames (at start when none was loaded, and again on request), kept
// under the state directory. Something that stands still for absorb_still_s seconds while no
// posture matches it (furniture moved in after the plate was made, which the segmenter would
// otherwise keep offering as the person) is learned into a new plate, from frames in which it
// is still the only thing in view. Runs on the vision thread; learning allocates nothing per frame
// (the accumulator is made at construction); finishing a plate allocates and writes once.
#include <cstdint>
#include <memory>
#include <string>

#include "algo/vision/plate.h"
#include "algo/vision/segment.h"
#include "daemon/config.h"

namespace posegraph::daemon {

class PlateKeeper {
 public:
  PlateKeeper(const DaemonConfig& cfg, int width, int height);
  // Loads the stored plate (if any) into the segmenter, applies the ignore rectangles.
  void start(Segmenter& seg);
  // After each frame: learns from frames without a person while a plate is wanted. `matched`:
  // the tracker's last output was a confident match; `now_ns` on the daemon's clock.
  void on_frame(const FrameView& frame, const Silhouette& sil, bool matched, std::uint64_t now_ns,
                Segmenter& seg) noexcept;
  void request() noexcept;  // learn a new plate from the next frames without a person
  bool learning() const { return wanted_; }
  bool absorbing() const { return wanted_ && absorbing_; }
  const std::string& path() const { return path_; }

 private:
  const DaemonConfig& cfg_;
  int w_, h_;
  std::string path_;
  std::unique_ptr<PlateBuilder> builder_;
  CleanPlate plate_;
  bool wanted_ = false, finish_pending_ = false;
  // The still, unmatched foreground being watched: its box and area when it came to rest.
  struct Still {
    bool active = false;
    Rect box;
    int area = 0;
    std::uint64_t since_ns = 0;
  } still_;
  bool absorbing_ = false;  // the plate being learned takes the still object in
  bool watch_still(const Silhouette& sil, bool matched, std::uint64_t now_ns) noexcept;
  PlateState last_state_ = PlateState::None;
};

// Where the plate lives: segment.plate, else $STATE_DIRECTORY (systemd), else segment.state_dir.
std::string plate_file(const DaemonConfig& cfg);

}  // namespace posegraph::daemon
