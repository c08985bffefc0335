#pragma once
// Green-screen segmentation of one colour frame into the person's binary silhouette.
// All scratch memory is allocated in the constructor; segment() never allocates or throws.
#include <cstdint>
#include <vector>

#include "algo/core/image.h"

namespace posegraph {

struct SegmentOptions {
  // A pixel is background when its green dominance (G - max(R, B)) relative to its
  // brightness exceeds this; ratios make the key robust to lighting gradients.
  double green_ratio = 0.12;
  int min_green = 12;           // and G - max(R,B) is at least this many grey levels
  int min_person_pixels = 400;  // smaller components are noise; none left -> no person
  int max_hole_pixels = 600;    // background islands inside the person up to this are filled
  bool denoise = true;          // 3x3 majority filter before labelling (sensor noise, JPEG)
};

struct Silhouette {
  Image8 mask;   // frame-sized, 255 = person, 0 = background (only the kept component)
  Rect box;      // bounding box of the mask; empty when no person was found
  int area = 0;  // person pixels
};

class Segmenter {
 public:
  Segmenter(int width, int height, const SegmentOptions& opt = {});
  // Returns false (and an empty box) when no person is in the frame, or when the frame size
  // or format is not the one this segmenter was made for.
  bool segment(const FrameView& frame, Silhouette& out) noexcept;
  int width() const { return w_; }
  int height() const { return h_; }

 private:
  struct Run {
    std::int32_t x0, x1, y;  // inclusive span of one row
  };
  void key_rows(const FrameView& frame, std::uint8_t* key) noexcept;
  void majority() noexcept;

  int w_, h_;
  int stride_ = 0;  // padded row stride of fg_/tmp_ (one border pixel each side, SWAR slack)
  SegmentOptions opt_;
  std::int16_t green_max_[256] = {};      // background iff max(R, B) <= green_max_[G]
  std::vector<std::uint8_t> fg_, tmp_;    // 0/1 per pixel, (h + 2) x stride_, replicated border
  std::vector<Run> runs_, gaps_;          // foreground runs; background gaps inside the box
  std::vector<std::int32_t> parent_;      // union-find over runs, then over gaps
  std::vector<std::int32_t> area_;        // pixels per union-find root
  std::vector<std::uint8_t> border_;      // gap component touches the box border
  std::vector<std::int16_t> y_max_;       // YUV: luma ceiling per chroma sample, -1 = never key
  std::vector<std::int16_t> uv_ceiling_;  // YUV: luma ceiling by (U << 8 | V), 64 Ki entries
};

// Bounding box of the non-zero pixels of a mask (empty if none).
Rect mask_bounds(const Image8& mask);

}  // namespace posegraph
