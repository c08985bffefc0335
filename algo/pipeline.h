#pragma once
// The per-frame path from a decoded colour frame to a pose, and the offline graph builder,
// assembled from the algo/ pieces. FramePipeline is what the CLI's `track` and the daemon run.
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "bvh.h"
#include "camera.h"
#include "encode.h"
#include "graph.h"
#include "render.h"
#include "segment.h"
#include "tracker.h"

namespace posegraph {

// Bounding box of the non-zero pixels of a mask (empty if none).
Rect mask_bounds(const Image8& mask);

// World points (joints then End Sites, metres) of one BVH frame for rendering: the body stands
// at the origin (the root's horizontal translation is removed; height and rotation are kept).
void pose_points(const Skeleton& skel, std::span<const double> frame, double scale, std::span<Vec3> points);

// Renders frames of a clip as the installation's camera would see them: the body standing at
// the origin (pose_points), its silhouette, and a green-screen colour frame around it. Used to
// make test clips, demos and accuracy evaluations. Buffers are reused between frames.
class ClipRenderer {
 public:
  ClipRenderer(const Skeleton& skel, const Camera& cam, double scale);
  // The BGR frame for one BVH frame; `seed` varies the sensor noise per frame.
  const Image8& render(std::span<const double> frame, unsigned seed, const GreenScreenOptions& screen = {});
  const Image8& mask() const { return mask_; }  // the true silhouette of the last frame

 private:
  const Skeleton& skel_;
  double scale_;
  BodyModel model_;
  SilhouetteRenderer renderer_;
  Image8 mask_, parts_, bgr_;
  std::vector<Vec3> points_;
};

struct BuildOptions {
  double scale = 0.056444;
  double fps = 30;              // postures are sampled at this rate (<= 0: every frame)
  double node_threshold = 0.55;  // metres, over the whole posture vector (~1,400 nodes from CMU)
  double edge_threshold = 1.2;
  CanonicalSize canonical{32, 48};
  int threads = 0;  // 0: hardware concurrency
};

struct BuildReport {
  int clips = 0, frames = 0, nodes = 0, edges = 0;
  double mean_degree = 0, seconds = 0;
  std::size_t bytes = 0;
};

using Progress = std::function<void(const char* stage, int done, int total)>;

// Posture vectors -> thinning -> edges -> one rendered, encoded silhouette per node -> graph.
// `float_images` (optional) receives the nodes' unquantised canonical images (N x pixels).
Result<Graph> build_graph(std::span<const Motion> clips, const Camera& cam, const BuildOptions& opt,
                          const Progress& progress = {}, BuildReport* report = nullptr,
                          std::vector<float>* float_images = nullptr);

struct PipelineOptions {
  SegmentOptions segment;
  TrackerOptions tracker;
};

class FramePipeline {
 public:
  FramePipeline(const Graph& g, const PipelineOptions& opt);
  // Frames must have the graph camera's size. Returns true when an output was committed.
  bool process(const FrameView& frame, TrackOutput& out) noexcept;
  bool flush(TrackOutput& out) noexcept { return tracker_.flush(out); }

  // The last frame's intermediate results (for previews and tests).
  const Silhouette& silhouette() const { return sil_; }
  bool person() const { return person_; }
  std::span<const float> canonical_float() const { return f_; }
  std::span<const std::uint8_t> canonical_q() const { return q_; }
  Tracker& tracker() { return tracker_; }

 private:
  Segmenter seg_;
  SilhouetteEncoder enc_;
  Tracker tracker_;
  Silhouette sil_;
  std::vector<float> f_;
  std::vector<std::uint8_t> q_;
  bool person_ = false;
};

}  // namespace posegraph
