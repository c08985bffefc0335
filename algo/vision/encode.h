#pragma once
// Silhouette -> distance image -> fixed canonical size.
//
// Distance image: each background pixel of the bounding box gets its chessboard (8-neighbour)
// distance to the silhouette, which is what repeated 8-neighbour dilation yields (one ring per
// step); silhouette pixels are 0. Computed exactly by a two-pass transform.
//
// Normalisation: the box is resampled to the graph's canonical width x height with bilinear
// interpolation. The paper instead resizes every database image to the input's box for every
// candidate. Both map the same box-relative continuous image onto a common grid, so the
// correlation is the same up to resampling error; and normalised correlation is invariant to
// an affine change of intensity (a*d + b, a > 0), so distance values measured in input pixels
// or in canonical pixels, and any per-image quantisation gain, give the same score. Hence the
// database images are normalised once, offline, and per frame only the input is.
#include <cstdint>
#include <span>
#include <vector>

#include "algo/core/image.h"

namespace posegraph {

struct CanonicalSize {
  int width = 32;
  int height = 48;
  int pixels() const { return width * height; }
  bool operator==(const CanonicalSize&) const = default;
};

class SilhouetteEncoder {
 public:
  // max_width/max_height bound the boxes it will see (the frame size); scratch is allocated here.
  SilhouetteEncoder(CanonicalSize size, int max_width, int max_height);

  // mask: 255 = person, row stride = mask.stride(); box must be inside the mask and non-empty.
  // out_float: size.pixels() values, the canonical distance image (row-major).
  // out_q: size.pixels() values, the same quantised to 0..255 with the per-image gain
  //        255 / max (see above why the gain does not change the score).
  // Returns false if the box is empty or out of bounds. Never allocates or throws.
  bool encode(const Image8& mask, const Rect& box, std::span<float> out_float,
              std::span<std::uint8_t> out_q) noexcept;

  CanonicalSize size() const { return size_; }

 private:
  CanonicalSize size_;
  int max_w_, max_h_;
  std::vector<std::uint16_t> dist_;
};

// Exact chessboard distance to the nearest non-zero pixel of `mask` inside `box` (pixels
// outside the box are ignored). out has box.width*box.height entries, row-major; silhouette
// pixels get 0. Exposed for tests; encode() uses it.
void chessboard_distance(const Image8& mask, const Rect& box, std::span<std::uint16_t> out);
// Which form chessboard_distance() takes in this build: "sse2" (x86 with SSE2, boxes below
// 28,672 pixels a side), "neon" (aarch64) or "scalar".
const char* chessboard_form() noexcept;

// The source index nearest canonical index i when `box_len` source pixels map onto `canon_len`
// canonical ones, pixel centres aligned as resize_bilinear aligns them. Used to sample part
// labels (offline) and frame colours (live) on the canonical grid.
inline int canonical_source(int i, int box_len, int canon_len) {
  return (2 * i + 1) * box_len / (2 * canon_len);
}

// Bilinear resampling of a w x h float/uint16 grid onto dw x dh, aligning pixel centres.
void resize_bilinear(std::span<const std::uint16_t> src, int w, int h, std::span<float> dst,
                     int dw, int dh);

}  // namespace posegraph
