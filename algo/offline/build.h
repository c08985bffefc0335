#pragma once
// The offline graph builder: motion capture clips -> posture vectors -> thinning -> edges ->
// one rendered, encoded silhouette per node -> a graph file.
#include <cstddef>
#include <functional>
#include <span>
#include <vector>

#include "algo/core/result.h"
#include "algo/core/units.h"
#include "algo/graph/graph.h"
#include "algo/mocap/bvh.h"
#include "algo/vision/camera_model.h"
#include "algo/vision/encode.h"

namespace posegraph {

struct BuildOptions {
  double scale = kCmuMetresPerUnit;
  double fps = 30;              // postures are sampled at this rate (<= 0: every frame)
  // Defaults: about 4,700 nodes from the CMU clips with a bounded degree (issue 9: against the
  // paper's 0.55 m with every edge within 1.2 m, ~1,450 nodes, the held-out path error fell from
  // 214 to 147 mm without colour; with the colour defaults it is 128 mm; a frame costs about
  // 17 % more than on the 1,456-node graph; docs/method-notes.md, issue 9 note).
  double node_threshold = 0.25;  // metres, over the whole posture vector
  double edge_threshold = 1.2;
  int max_degree = 16;  // > 0: the k nearest within the edge threshold plus temporal edges; 0: all
  // Yaw augmentation: N > 1 adds every node also turned about the vertical by k * 360 / N
  // degrees (k = 1 .. N-1; 2: facing the other way), so a graph built from clips that mostly
  // face one way holds the same postures facing every way, and heading twins are exact (with N
  // even). The source postures are thinned first, the copies added after: N times the nodes.
  int yaw_copies = 1;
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
Result<Graph> build_graph(std::span<const Motion> clips, const CameraModel& cam, const BuildOptions& opt,
                          const Progress& progress = {}, BuildReport* report = nullptr,
                          std::vector<float>* float_images = nullptr);

}  // namespace posegraph
