#pragma once
// Normalised correlation of distance images: a floating-point reference and the fixed-point
// production matcher (integer dot products over quantised images, per-node statistics taken
// from the graph file), with a coarse-to-fine cascade that skips candidates that cannot win.
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "algo/graph/graph.h"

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

// The integer dot products behind the matcher, one implementation per instruction set. Every
// kernel returns exactly the scalar reference's result (integer sums, no floating point), so the
// choice changes speed only, never a score.
struct MatcherKernel {
  const char* name;  // "scalar", "sse2", "avx2", "neon", "neon_dotprod"
  // sum a[i] * b[i] over n bytes, in uint32 (exact for n < 66,000; wraps like uint32 beyond).
  std::uint32_t (*dot_u8)(const std::uint8_t* a, const std::uint8_t* b, int n) noexcept;
  // sum a[i] * b[i] over n uint16 (the coarse level), each product in uint32, summed in uint64.
  std::uint64_t (*dot_u16)(const std::uint16_t* a, const std::uint16_t* b, int n) noexcept;
  // The same sum where every a[i] and b[i] is at most kCoarseMax (what 4x4 block sums of bytes
  // can be): exact there, and then cheaper (16-bit multiply-adds); beyond it, any result.
  std::uint64_t (*dot_coarse)(const std::uint16_t* a, const std::uint16_t* b, int n) noexcept;
};

// The largest coarse sum (16 x 255): below 2^15, so int16 multiply-adds of such sums are exact.
inline constexpr int kCoarseMax = kCoarseBlock * kCoarseBlock * 255;

// The kernels this binary has and this CPU runs, reference first ("scalar" is always there)
// and the fastest last.
std::vector<std::string_view> available_matcher_kernels();
// The kernel of that name, or null if it is unknown or this CPU cannot run it.
const MatcherKernel* find_matcher_kernel(std::string_view name) noexcept;
// The process-wide kernel new Matchers use. Chosen once, on first use: the one named by
// $POSEGRAPH_MATCHER_KERNEL (scalar|sse2|avx2|neon|neon_dotprod) if available, else (also for
// an unknown or unsupported name, silently) the fastest available.
const MatcherKernel& matcher_kernel() noexcept;
const char* matcher_kernel_name() noexcept;
// Makes `name` the process-wide kernel for Matchers constructed from now on; false (and no
// change) if it is unknown or unsupported here. Thread-safe.
bool set_matcher_kernel(std::string_view name) noexcept;

class Matcher {
 public:
  // Uses matcher_kernel() as it is at construction; or the given kernel, which must outlive the
  // Matcher (those find_matcher_kernel returns are static).
  explicit Matcher(const Graph& g);
  Matcher(const Graph& g, const MatcherKernel& kernel);

  // Sets the frame's quantised canonical distance image (canonical().pixels() bytes). Computes
  // its statistics and coarse level once. Never allocates.
  void set_input(std::span<const std::uint8_t> q) noexcept;

  // Exact fixed-point correlation with one node.
  Score score(int node) const noexcept;

  // Scores `candidates` (processed in the order given) and writes to `out` those whose score
  // is at least best - margin, where best is the highest candidate score: the result does not
  // depend on the order. A candidate is skipped without its full dot product when an upper
  // bound from the coarse level (block sums plus the Cauchy-Schwarz bound on the residuals,
  // exact, see matcher.cpp) already lies below (best so far) - margin; the candidate with the
  // highest bound is scored first. Returns the number written; `out` must hold
  // candidates.size() entries.
  int score_candidates(std::span<const std::uint32_t> candidates, Score margin,
                       std::span<Scored> out, CascadeCounters* counters = nullptr) noexcept;

  const Graph& graph() const { return g_; }
  const MatcherKernel& kernel() const { return *k_; }
  // Every node's coarse sums are at most kCoarseMax (checked at construction; a graph file's
  // stored sums could be anything), so the bound uses the kernel's dot_coarse, else dot_u16.
  bool coarse_in_range() const noexcept { return coarse_in_range_; }

 private:
  Score finish(std::uint64_t sab, const NodeStats& b) const noexcept;
  double upper_bound(int node) const noexcept;

  const Graph& g_;
  const MatcherKernel* k_;
  bool coarse_in_range_;
  std::uint64_t (*dot_coarse_)(const std::uint16_t*, const std::uint16_t*, int) noexcept;
  int n_;
  std::vector<std::uint8_t> q_;
  std::vector<std::uint16_t> coarse_;
  std::vector<double> bound_;  // score_candidates: each candidate's upper bound
  NodeStats in_{};
};

// Dot product of two byte images with the process-wide kernel (the hot loop).
std::uint32_t dot_u8(const std::uint8_t* a, const std::uint8_t* b, int n) noexcept;
// The portable references every kernel must reproduce bit for bit.
std::uint32_t dot_u8_scalar(const std::uint8_t* a, const std::uint8_t* b, int n) noexcept;
std::uint64_t dot_u16_scalar(const std::uint16_t* a, const std::uint16_t* b, int n) noexcept;

}  // namespace posegraph
