#pragma once
// Per-node statistics of a quantised distance image: stored in the graph file (STATS and
// COARSE sections) for every node, and computed the same way for the live input each frame.
#include <cstdint>

#include "algo/vision/encode.h"

namespace posegraph {

inline constexpr int kCoarseBlock = 4;  // coarse level: sums over 4x4 pixel blocks

// Per-node statistics of the quantised distance image b (n pixels), precomputed so that the
// per-frame matcher needs only the dot product with the input.
struct NodeStats {
  std::uint32_t sum;       // S_b = sum b
  std::uint32_t norm;      // floor(sqrt(n * S_bb - S_b^2))
  std::uint64_t sumsq;     // S_bb = sum b^2
  std::uint64_t residual;  // m * S_bb - sum_k B_k^2 (m = block pixels, B_k = block sums)
  std::uint64_t reserved;
};
static_assert(sizeof(NodeStats) == 32);

// Statistics of one quantised image (also used for the live input).
NodeStats image_stats(const std::uint8_t* img, CanonicalSize size, std::uint16_t* coarse_out);
std::uint64_t isqrt64(std::uint64_t v);

}  // namespace posegraph
