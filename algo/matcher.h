#pragma once
// Normalised correlation of distance images: a floating-point reference and the fixed-point
// production matcher (integer dot products over quantised images, per-node statistics taken
// from the graph file), with a coarse-to-fine cascade that skips candidates that cannot win.
#include <cstdint>
#include <span>
#include <vector>

#include "graph.h"

namespace posegraph {

// Scores are Q15 fixed point: 32768 = correlation 1.0.
using Score = std::int32_t;
inline constexpr Score kScoreOne = 1 << 15;
inline double score_to_double(Score s) { return s / static_cast<double>(kScoreOne); }

struct Scored {
  std::uint32_t node;
  Score score;
};

// Zero-mean normalised cross-correlation in double precision (the reference).
double ncc_reference(std::span<const float> a, std::span<const float> b);

struct CascadeCounters {
  std::uint64_t candidates = 0;  // candidates offered
  std::uint64_t coarse_rejected = 0;  // dropped by the coarse bound without a full dot product
  std::uint64_t full = 0;        // full dot products computed
  std::uint64_t survivors = 0;   // within the margin of the frame's best
};

class Matcher {
 public:
  explicit Matcher(const Graph& g);

  // Sets the frame's quantised canonical distance image (canonical().pixels() bytes). Computes
  // its statistics and coarse level once. Never allocates.
  void set_input(std::span<const std::uint8_t> q) noexcept;

  // Exact fixed-point correlation with one node.
  Score score(int node) const noexcept;

  // Scores `candidates` (processed in the order given) and writes to `out` those whose score
  // is at least best - margin, where best is the highest candidate score: the result does not
  // depend on the order. A candidate is skipped without its full dot product when an upper
  // bound from the coarse level (block sums plus the Cauchy-Schwarz bound on the residuals,
  // exact, see matcher.cpp) already lies below (best so far) - margin. Returns the number
  // written; `out` must hold candidates.size() entries.
  int score_candidates(std::span<const std::uint32_t> candidates, Score margin,
                       std::span<Scored> out, CascadeCounters* counters = nullptr) noexcept;

  const Graph& graph() const { return g_; }

 private:
  Score finish(std::uint64_t sab, const NodeStats& b) const noexcept;
  double upper_bound(int node) const noexcept;

  const Graph& g_;
  int n_;
  std::vector<std::uint8_t> q_;
  std::vector<std::uint16_t> coarse_;
  NodeStats in_{};
};

// Dot product of two byte images (the hot loop; kept simple so compilers vectorise it).
std::uint32_t dot_u8(const std::uint8_t* a, const std::uint8_t* b, int n) noexcept;

}  // namespace posegraph
