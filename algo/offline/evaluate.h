#pragma once
// Accuracy on motion capture with known truth: render a clip through the camera, track it, and
// compare joint positions (MPJPE) against the clip itself.
#include <cstdint>
#include <string>
#include <vector>

#include "algo/mocap/joints.h"
#include "algo/offline/build.h"
#include "algo/offline/clip_renderer.h"
#include "algo/track/frame_pipeline.h"

namespace posegraph {

struct EvalOptions {
  double fps = 30;  // the clip is rendered at this rate
  GreenScreenOptions screen;
  SegmentOptions segment;
  TrackerOptions tracker;  // the path-selection tracker evaluated (mode and lag)
  bool compare_full = true;  // also run TrackMode::Full to count trimmed-vs-full differences
  const CameraModel* camera = nullptr;  // render through this camera (default: the graph's)
  BodyBuild build;          // the rendered person's build (the graph's is the default)
  double heading_deg = 0;   // the clip turned about the vertical by this much (180: facing away)
  double turn_deg = 0;      // ... and turning by this much more over one second mid-clip
  bool trace = false;       // fill ClipEval::trace, one row per frame
};

// The clip's yaw offset at frame i of n (EvalOptions::heading_deg and turn_deg), degrees.
double eval_yaw(const EvalOptions& opt, std::size_t i, std::size_t n);

// One frame of the tracker's output against the truth (EvalOptions::trace): where the path
// loses to the best single node, and whether by a flip, a left/right swap or the posture.
struct EvalFrame {
  std::uint32_t node = 0;       // the node the path committed
  float truth_heading = 0;      // degrees (mocap/joints.h posture_heading)
  float path_heading = 0;
  bool heading_wrong = false;   // off by more than 90 degrees
  float path_mm = 0, single_mm = 0, oracle_mm = 0;
  // The committed node's left/right swap (the heading twin of its mirror twin: same heading,
  // arms and legs swapped): its error, the path's had it confused left and right.
  float swap_mm = 0;
  float blend_mm = 0;           // the tracker's blended output (TrackerOptions::blend)
};

struct ClipEval {
  std::string name;
  int frames = 0;
  int no_person = 0;           // frames the segmentation found no one in
  double path_mm = 0;          // the tracker of EvalOptions::tracker: its committed nodes
  double blend_mm = 0;         // ... its output pose, the blend of TrackerOptions::blend
  double greedy_mm = 0;        // same, lag 0
  double global_mm = 0;        // per-frame global search (no graph)
  double oracle_mm = 0;        // nearest node to the truth per frame: the floor on this graph
  double single_mm = 0;        // best single node held for the whole clip
  double full_mm = 0;          // TrackMode::Full with the same lag (if compare_full)
  int trimmed_differs = 0;     // frames where Trimmed and Full committed different nodes
  int heading_wrong = 0;       // path frames whose heading is off by more than 90 degrees
  int greedy_heading_wrong = 0;
  double seconds = 0;
  std::vector<EvalFrame> trace;  // EvalOptions::trace
};

// The clip must have the graph skeleton's structure (its own bone lengths are used for truth
// and for applying the tracked rotations).
Result<ClipEval> evaluate_clip(const Graph& g, const Motion& clip, const std::string& name,
                               const EvalOptions& opt);

}  // namespace posegraph
