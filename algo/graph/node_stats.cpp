#include "algo/graph/node_stats.h"

#include <cmath>

namespace posegraph {

std::uint64_t isqrt64(std::uint64_t v) {
  auto r = static_cast<std::uint64_t>(std::sqrt(static_cast<double>(v)));
  // Correct the floating estimate so the result is exactly floor(sqrt(v)) on every platform.
  while (r > 0 && r * r > v) --r;
  while ((r + 1) * (r + 1) <= v) ++r;
  return r;
}

NodeStats image_stats(const std::uint8_t* img, CanonicalSize size, std::uint16_t* coarse_out) {
  NodeStats s{};
  const int n = size.pixels();
  std::uint64_t sum = 0, sq = 0;
  for (int i = 0; i < n; ++i) sum += img[i], sq += static_cast<std::uint64_t>(img[i]) * img[i];
  s.sum = static_cast<std::uint32_t>(sum);
  s.sumsq = sq;
  const std::uint64_t var = static_cast<std::uint64_t>(n) * sq - sum * sum;
  s.norm = static_cast<std::uint32_t>(isqrt64(var));
  const int bw = size.width / kCoarseBlock, bh = size.height / kCoarseBlock;
  std::uint64_t blocks_sq = 0;
  for (int by = 0; by < bh; ++by)
    for (int bx = 0; bx < bw; ++bx) {
      std::uint32_t b = 0;
      for (int y = 0; y < kCoarseBlock; ++y)
        for (int x = 0; x < kCoarseBlock; ++x)
          b += img[(by * kCoarseBlock + y) * size.width + bx * kCoarseBlock + x];
      coarse_out[by * bw + bx] = static_cast<std::uint16_t>(b);
      blocks_sq += static_cast<std::uint64_t>(b) * b;
    }
  s.residual = static_cast<std::uint64_t>(kCoarseBlock * kCoarseBlock) * sq - blocks_sq;
  return s;
}

}  // namespace posegraph
