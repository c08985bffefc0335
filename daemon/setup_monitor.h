#pragma once
// posegraphd's installation check (issue 8): the checks `posegraph check-setup` makes
// (algo/vision/setup_check.h), run on the daemon's own frames, reported in its log and in the
// STATUS line. Two parts, each once per start (and the scene again when a new plate is asked
// for):
//  - the scene: the first kSceneFrames frames in which nobody is in view (or that are
//    unusable): is there a keying screen, how much of it is in shadow;
//  - the person: the first frame after the tracker has held the T-stance confidently for
//    kPersonFrames outputs: key margin and spill on the person, the margin to the borders,
//    and the apparent size and foot line against the graph's camera.
// Runs on the vision thread. Everything is allocated at construction (the expected box is
// rendered then); on_frame() allocates nothing.
#include <cstdint>

#include "algo/graph/graph.h"
#include "algo/track/frame_pipeline.h"
#include "algo/vision/setup_check.h"

namespace posegraph::daemon {

class SetupMonitor {
 public:
  static constexpr int kSceneFrames = 10;
  static constexpr int kPersonFrames = 5;

  explicit SetupMonitor(const Graph& graph, int margin_px = 16);
  // After each frame: `out` is the tracker's output for it (nullptr when none came out).
  void on_frame(const FrameView& frame, FramePipeline& p, const TrackOutput* out) noexcept;
  void restart_scene() noexcept;  // the scene changed (a new plate was asked for)

  // For STATUS: "checking (...)", "ok", "2 warnings (see the log)", "UNUSABLE (see the log)".
  const char* summary() noexcept;

 private:
  bool in_tstance(std::uint32_t node) const noexcept;
  static void log_findings(const SetupFindings& fd, const char* part) noexcept;

  const Graph& graph_;
  int margin_;
  Rect expected_;
  EmptySceneCheck scene_;
  SetupFindings scene_fd_, person_fd_;
  bool scene_done_ = false, person_done_ = false;
  int tstance_run_ = 0;
  char summary_[48] = {};
};

}  // namespace posegraph::daemon
