#pragma once
// Path selection (METHOD.md §2): over a window of frames, the path through the graph (staying
// on a node allowed) whose mean similarity to the frames is highest, computed exactly by
// dynamic programming over the frames' candidate states.
#include <algorithm>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "algo/match/matcher.h"

namespace posegraph {

struct AdjacencyView {
  std::span<const std::uint32_t> offsets;  // node_count + 1
  std::span<const std::uint32_t> adj;
  int node_count() const { return static_cast<int>(offsets.size()) - 1; }
  std::span<const std::uint32_t> neighbours(int v) const {
    return adj.subspan(offsets[v], offsets[v + 1] - offsets[v]);
  }
  // b is a itself or one of its neighbours: the rule for one step of a path. Neighbour lists are
  // in ascending order (the graph file guarantees it), so this is a binary search.
  bool adjacent_or_same(std::uint32_t a, std::uint32_t b) const noexcept {
    if (a == b) return true;
    const auto l = neighbours(static_cast<int>(a));
    return std::binary_search(l.begin(), l.end(), b);
  }
};
AdjacencyView adjacency_of(const Graph& g);

// What a change of heading costs a path: a step between two nodes whose headings differ by more
// than 90 degrees (a jump to a heading or mirror twin, which casts the same silhouette) costs
// `cost`, so a path turns round only when its frames support it over several frames.
struct HeadingCost {
  std::span<const std::uint8_t> heading;  // per node, in 1/256 turns; empty: no cost
  Score cost = 0;
  bool active() const { return !heading.empty() && cost > 0; }
  // a and b differ by more than a quarter turn
  static bool flipped(std::uint8_t a, std::uint8_t b) {
    const int d = (a - b) & 255;
    return (d < 128 ? d : 256 - d) > 64;
  }
};

struct PathResult {
  std::int64_t total = 0;  // sum of scores along the path (mean = total / frames)
  int restarts = 0;        // frames where no state was reachable and the path restarted
  bool valid = false;
};

// Best path over `frames` (frame k's states: the nodes allowed at k with their scores; each
// node at most once per frame). The path starts in the closed neighbourhood of `start`
// (start < 0: anywhere); consecutive nodes are equal or adjacent. If some frame has no state
// reachable from the previous frame's states (or from start), the path restarts there at the
// frame's best-scoring reachable-from-nowhere state, and `restarts` counts it.
// Ties: staying beats moving, then the lower node id. path_out gets one node per frame.
// With `turn` active, each step (and the step from start into frame 0) between nodes of
// opposite heading subtracts turn.cost from the path's total.
// Never allocates: scratch is sized by the constructor for `max_frames` frames of up to
// `max_states` states and the graph's node count.
//
// A sliding window (the tracker's) sees the same pair of consecutive frames up to `max_frames`
// times. With `ids` (one per frame, unique to that frame's list of nodes: the nodes of a frame
// with a given id never change, its scores may) and `max_transitions` > 0, the steps allowed
// between two consecutive frames (which state of the earlier frame each state may come from)
// are worked out once per pair and kept, so each later call only streams them. The result is
// the same as without: same totals, same ties. `max_transitions` bounds the steps into one
// frame (node count + 2 x edges is always enough when each node is at most once per frame); a
// pair that needs more, or more than 4,096 into one state, is worked out directly each time, and
// so is every pair when `max_frames` is above 65,536.
class PathSelector {
 public:
  PathSelector(int node_count, int max_frames, int max_states, std::size_t max_transitions = 0);
  PathResult best_path(const AdjacencyView& g, int start, std::span<const std::span<const Scored>> frames,
                       std::span<std::uint32_t> path_out, const HeadingCost& turn = {},
                       std::span<const std::int64_t> ids = {}) noexcept;
  // After best_path: the total of the best path ending at each state of the last frame
  // (parallel to frames.back()); the tracker takes its next hypotheses from these.
  std::span<const std::int64_t> last_totals() const { return last_; }

 private:
  int n_, max_frames_, max_states_;
  std::vector<std::int64_t> f_;      // max_frames x max_states: best total ending at state
  std::vector<std::int32_t> back_;   // max_frames x max_states: predecessor state index or -1
  std::vector<std::int32_t> slot_;   // node -> state index in the previous frame, or -1
  std::span<const std::int64_t> last_;
  // Steps into frame `to` from frame `from`, per state of `to`: [first[i], first[i + 1]) in
  // step_, each 2 x the earlier frame's state index, + 1 when the step turns round.
  struct Steps {
    std::int64_t from = -1, to = -1;
    bool turns = false, valid = false;
  };
  bool make_steps(const AdjacencyView& g, std::span<const Scored> prev, std::span<const Scored> cur,
                  const HeadingCost& turn, bool turns, int entry) noexcept;
  std::size_t max_steps_ = 0;
  std::vector<Steps> steps_;                  // max_frames entries, by id modulo max_frames
  std::vector<std::uint32_t> first_;          // max_frames x (max_states + 1)
  std::unique_ptr<std::uint32_t[]> step_;     // max_frames x max_steps_ (touched as used)
  std::vector<std::int64_t> key_;             // 2 x max_states: the kept loop's keys per step entry
};

// Exhaustive search over every path, for tests on small graphs (exponential).
std::int64_t brute_force_best_total(const AdjacencyView& g, int start,
                                    std::span<const std::span<const Scored>> frames, const HeadingCost& turn = {});

}  // namespace posegraph
