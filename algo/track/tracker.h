#pragma once
// Online tracker: per frame, score a trimmed candidate set, then choose the path over a fixed
// look-ahead window by dynamic programming and commit its first node. With lag L the output
// for frame t is known when frame t + L arrives (latency L frames); L = 0 is greedy.
// All memory is allocated by the constructor; push() and flush() never allocate or throw.
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "algo/graph/graph.h"
#include "algo/match/matcher.h"
#include "algo/track/appearance.h"
#include "algo/track/path.h"

namespace posegraph {

enum class TrackMode : std::uint8_t {
  Trimmed,  // graph neighbourhood of the current hypotheses + coarse-to-fine cascade
  Full,     // every node scored every frame, same path selection (the reference for Trimmed)
  Global,   // per-frame best node over the whole graph, no graph, no window (baseline)
};

enum class TrackStatus : std::uint8_t {
  Tracking,   // confident match
  Lost,       // confidence below the threshold (re-search follows after lost_frames)
  Searching,  // committed during a global re-search
  NoPerson,   // no silhouette in the frame: the last pose is held
};
const char* track_status_name(TrackStatus s);

struct TrackerOptions {
  TrackMode mode = TrackMode::Trimmed;
  int lag = 12;                      // look-ahead frames L (window = L + 1 frames)
  int hypotheses = 24;               // best end states kept as the next frame's seeds
  int hops = 2;                      // candidate neighbourhood radius around the hypotheses
  Score margin = kScoreOne / 5;      // candidates further than this below the best are dropped
  Score lost_score = kScoreOne * 85 / 100;  // confidence below this counts as lost
  int lost_frames = 8;               // ... for this many frames triggers a global re-search
  int start_node = -1;               // -1: the graph's T-pose node
  bool twins = true;                 // candidates include the hypotheses' heading/mirror twins
  // What the path pays for turning round in one step (a jump between nodes whose headings
  // differ by more than 90 degrees, e.g. to a twin): the frames must support the turn by
  // this much more in total, over up to lag + 1 frames (path.h, HeadingCost).
  Score turn_cost = kScoreOne / 4;
  // Start-up: which way the person faces is not assumed. While the appearance model is not
  // ready, the path may start at either heading (both are among the candidates: the twins), and
  // turning costs nothing at the start; the first commit with the model ready decides the
  // heading from the colours of the whole window (face and hands share skin colour, hair
  // differs). Has effect only with the appearance cue on.
  bool open_heading = true;
  AppearanceOptions appearance;      // the live colour model (weight 0: silhouette only)
  // The output pose: a score-weighted blend of the joint angles of up to this many best-scoring
  // candidates of the committed frame that face the committed node's way (TrackOutput::blend,
  // blend_channels); 1: the committed node alone. The silhouette and colour cost often cannot
  // tell the nodes near the truth apart: on the tuning split the oracle node scored below the
  // committed one on 95 % of the frames the path was 40 mm or more off it, and the mean of the
  // best few lands nearer the truth than any one of them (issue 9 note, posture6). At most
  // kMaxBlend.
  int blend = 8;
  // Only candidates scoring within this (Q15) of the best one count, each weighing its score
  // minus (best - blend_window): where the cue is sharp, the best node alone. Tuning split
  // (recorded / away / turn, blend_mm; path 76.4 / 85.1 / 80.2): 0.01: 75.1 / 84.3 / 81.2,
  // 0.02: 71.8 / 81.0 / 78.3, 0.05: 65.4 / 76.9 / 72.8, 0.1: 63.3 / 75.6 / 71.1, 0.2: 64.6 / 76.3 /
  // 73.4. 0.05 because 0.1 makes the generated test clips (a sharp cue) worse than the committed
  // nodes (walk 23.4 -> 28.7 mm), 0.05 does not (24.5, squat 22.6 -> 20.3).
  Score blend_window = kScoreOne / 20;
  // More neutral when uncertain: where no node explains the frame well, the window widens with
  // the misfit, to blend_widen * (1 - the best candidate's score) when that is more (Q15;
  // kScoreOne / 2: a best score of 0.9 keeps 0.05, 0.8 gives 0.1). The graph's own silhouettes
  // (the generated test clips, best scores 0.93-0.98) keep blend_window; another person's body
  // on the CMU clips (best 0.80-0.88, and the 8 best often all within 0.05) blends more evenly.
  // The number of candidates found within the window was tried as the measure instead and is
  // no use: the generated clips, whose cue is sharp, have 3-4 of 8 within 0.05 and got worse at
  // any widening. Tuning split (blend_mm recorded / away / turn, temporal 3; 0: 69.2 / 71.9 /
  // 73.4): 0.5: 68.2 / 70.9 / 72.2, 0.6: 68.0 / 70.6 / 72.0 (a fixed window of 0.1: 68.0 / 70.2 /
  // 71.8). Generated clips (BlendedOutputIsNearer..., TemporalBlendIsNearer..., sums of walk
  // and squat) 0: 43.10 / 33.20 mm, 0.5: 43.10 / 33.21, 0.6: 43.12 / 33.25, 0.8: 43.2 / 33.7,
  // 1: 43.3 / 34.6. 0: off.
  Score blend_widen = kScoreOne / 2;
  // The temporal output blend: the published pose of frame t is also blended over the frames
  // t - k .. t + k, k = min(temporal, lag) (the look-ahead window holds t + 1 .. t + lag, so it
  // costs no latency; at lag 0 there is no future and the temporal blend is off, as a blend of
  // past frames alone would lag behind the motion). Frame t + d weighs (k + 1 - |d|) / (k + 1)
  // (a triangular kernel), shared among its nodes: past frames their candidate blend as
  // committed, later frames the candidates facing the tentative path's node's way
  // (temporal_candidates) or that node alone. A frame counts only while the path is continuous
  // from t to it (each step the same or an adjacent node: no restart, no re-search jump) and
  // its node faces the committed node's way (no blending across a turn). At most kMaxTemporal;
  // 0: the committed frame only. The committed node jitters more than the truth moves (held-out
  // 25.4 mm a frame against 19.2, posture6), and neighbouring frames' candidates sample the same
  // ambiguity afresh. Tuning split (blend_mm recorded / away / turn; k 0: 72.7 / 75.6 / 77.4):
  // k 2: 70.0 / 72.8 / 74.4, 3: 69.2 / 71.9 / 73.4, 5: 68.1 / 70.7 / 72.2, 6: 67.8 / 70.3 /
  // 71.8; path nodes alone (k 3) 73.3 / 75.7 / 75.8. 3 because wider ones make the generated
  // test walk (fast, a sharp cue) worse than the per-frame blend (24.4 mm; k 3: 23.8, k 4: 24.3,
  // k 6: 26.5).
  int temporal = 3;
  bool temporal_candidates = true;  // other frames contribute their candidate blend, else their node
};

inline constexpr int kMaxBlend = 8;
inline constexpr int kMaxTemporal = 6;
// Nodes of an output blend: the committed frame's candidates and, with the temporal blend, the
// surrounding frames' (equal nodes merged; the heaviest kept).
inline constexpr int kMaxOutputBlend = 32;

struct TrackOutput {
  std::int64_t frame = -1;  // input frame index this output is for
  std::uint32_t node = 0;
  Score score = 0;          // silhouette correlation of the node with that frame (the confidence)
  TrackStatus status = TrackStatus::Tracking;
  bool jumped = false;      // the path restarted (no reachable state), i.e. a discontinuity
  // The pose to output (TrackerOptions::blend): these nodes' joint angles weighted by these
  // weights, best-scoring first (blend_channels); one node, `node`, when blending is off or the
  // frame had no person.
  int blend_count = 0;
  std::array<std::uint32_t, kMaxOutputBlend> blend_node{};
  std::array<Score, kMaxOutputBlend> blend_weight{};
};

// The blended joint angles of `o` (TrackOutput::blend_*) into `out` (the graph skeleton's
// channel_count values): positions the weighted mean; a joint's three rotations about three
// axes the weighted mean of its rotation matrices turned back into angles in the joint's channel
// order (of the two solutions, the one nearer the first node's angles), so that two spellings
// of one rotation blend to it; other rotation channels the first node's angle plus the weighted
// mean of the differences wrapped to (-180, 180]. Without blend nodes, o.node's channels. Never
// allocates (the daemon still publishes o.node's angles).
void blend_channels(const Graph& g, const TrackOutput& o, std::span<float> out) noexcept;

struct TrackerCounters {
  CascadeCounters cascade;
  std::uint64_t frames = 0, researches = 0, restarts = 0;
};

class Tracker {
 public:
  Tracker(const Graph& g, const TrackerOptions& opt);

  // One frame. `q` is the frame's quantised canonical distance image, or empty when no person
  // was found; `colours` its colour samples (vision/colour.h), or empty (no appearance cue).
  // Returns true and fills `out` when a frame (the one `lag` frames back) is committed.
  bool push(std::span<const std::uint8_t> q, TrackOutput& out,
            std::span<const std::uint8_t> colours = {}) noexcept;
  // At the end of a clip: commits the frames still in the window, one per call.
  bool flush(TrackOutput& out) noexcept;
  // Forget everything and start again from `node` (-1: T-pose); or search the whole graph.
  void reset(int node = -1) noexcept;
  void request_research() noexcept { research_left_ = lag_ + 1, free_start_ = true; }

  const TrackerCounters& counters() const { return counters_; }
  const TrackerOptions& options() const { return opt_; }
  int lag() const { return lag_; }
  int node_count() const { return n_; }
  const AppearanceModel& appearance() const { return app_; }

 private:
  struct Slot {
    std::vector<Scored> states;
    std::vector<Score> ncc;              // the states' silhouette scores (before appearance)
    std::vector<std::uint8_t> colours;   // the frame's colour samples, for learning at commit
    bool has_colours = false;
    bool penalised = false;              // appearance applied to the states' scores
    int count = 0;
    std::int64_t frame = 0;
    bool person = false;
    bool searching = false;
  };
  Slot& slot(int i) { return ring_[static_cast<std::size_t>((head_ + i) % (lag_ + 1))]; }
  void candidates_for_new_frame(bool all) noexcept;
  bool commit(TrackOutput& out) noexcept;
  void keep_best_seeds(int k) noexcept;
  // One frame's candidate blend (choose_blend), weights summing to about kScoreOne.
  struct FrameBlend {
    int count = 0;
    std::array<std::uint32_t, kMaxBlend> node{};
    std::array<Score, kMaxBlend> weight{};
  };
  // A committed frame, for the temporal blend of the frames after it.
  struct Past {
    std::int64_t frame = -1;
    std::uint32_t node = 0;
    bool continues = false;  // its node is the previous committed node's or adjacent to it
    FrameBlend blend;
  };
  void choose_blend(const Slot& s, std::uint32_t ref, FrameBlend& fb) const noexcept;
  void temporal_blend(const FrameBlend& now, int future, TrackOutput& out) noexcept;

  const Graph& g_;
  TrackerOptions opt_;
  AdjacencyView adj_;
  int n_, lag_;
  Matcher matcher_;
  PathSelector selector_;
  std::vector<std::uint8_t> heading_;  // per node, 1/256 turns (HeadingCost); before app_, which reads it
  AppearanceModel app_;
  std::vector<Slot> ring_;
  int head_ = 0, filled_ = 0;
  std::int64_t next_frame_ = 0;
  int committed_ = 0;
  int low_run_ = 0, research_left_ = 0, no_person_run_ = 0;
  bool free_start_ = false;
  bool heading_open_ = false;  // start-up: the heading is not decided yet (open_heading)
  std::vector<std::uint32_t> cand_, seeds_, frontier_, next_frontier_;
  std::vector<std::uint32_t> mark_;
  std::vector<std::uint64_t> cand_bits_;  // this frame's candidates, one bit per node
  std::uint32_t stamp_ = 0;
  int cand_count_ = 0, seed_count_ = 0;
  std::vector<std::span<const Scored>> views_;
  std::vector<std::int64_t> view_ids_;  // the window's frame numbers (PathSelector's ids)
  std::vector<std::uint32_t> path_;
  std::vector<std::pair<std::int64_t, std::uint32_t>> ends_;
  std::array<Past, kMaxTemporal> past_{};  // the last committed frames, by frame modulo kMaxTemporal
  TrackerCounters counters_;
};

}  // namespace posegraph
