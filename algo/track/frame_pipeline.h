#pragma once
// The per-frame path from a decoded colour frame to a pose: segmentation, distance image and
// canonical encoding, then the tracker. What the CLI's `track` and the daemon run; it needs
// only vision/ and track/ (no renderer, no graph builder).
#include <cstdint>
#include <span>
#include <vector>

#include "algo/core/image.h"
#include "algo/graph/graph.h"
#include "algo/track/tracker.h"
#include "algo/vision/encode.h"
#include "algo/vision/segment.h"

namespace posegraph {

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
  // Why there is no silhouette (bad frame, nobody there); a bad frame never reaches the
  // tracker as a person.
  SegmentStatus segment_status() const { return sil_.status; }
  Segmenter& segmenter() { return seg_; }
  std::span<const float> canonical_float() const { return f_; }
  std::span<const std::uint8_t> canonical_q() const { return q_; }
  std::span<const std::uint8_t> colours() const { return colours_; }
  Tracker& tracker() { return tracker_; }

 private:
  Segmenter seg_;
  SilhouetteEncoder enc_;
  Tracker tracker_;
  Silhouette sil_;
  std::vector<float> f_;
  std::vector<std::uint8_t> q_;
  std::vector<std::uint8_t> colours_;
  bool person_ = false;
};

}  // namespace posegraph
