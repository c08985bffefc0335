// libFuzzer: green-screen segmentation on random frames of every pixel format and small sizes.
// The first bytes choose format, size and options; the rest fill the planes (cycled). Checks
// that the mask, box and area agree.
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <tuple>
#include <vector>

#include "algo/vision/segment.h"

using namespace posegraph;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 5) return 0;
  const auto format = static_cast<PixelFormat>(data[0] % 4);
  const int w = 16 + 6 * (data[1] % 8), h = 16 + 6 * (data[2] % 8);  // even: chroma planes
  SegmentOptions opt;
  opt.denoise = data[3] & 1;
  opt.min_person_pixels = (data[3] >> 1) % 4 * 50;
  opt.max_hole_pixels = data[4] % 4 * 100;
  data += 5, size -= 5;
  const bool yuv = format == PixelFormat::YUV420 || format == PixelFormat::NV12;
  const std::size_t bytes = yuv ? static_cast<std::size_t>(w) * h * 3 / 2 : static_cast<std::size_t>(w) * h * 3;
  std::vector<std::uint8_t> buf(bytes, 0);
  for (std::size_t i = 0; size && i < bytes; ++i) buf[i] = data[i % size];
  FrameView f;
  f.format = format, f.width = w, f.height = h;
  f.planes[0] = buf.data();
  if (!yuv) {
    f.strides[0] = 3 * w;
  } else {
    f.strides[0] = w;
    f.planes[1] = buf.data() + static_cast<std::size_t>(w) * h;
    f.strides[1] = format == PixelFormat::NV12 ? w : w / 2;
    f.planes[2] = f.planes[1] + static_cast<std::size_t>(w / 2) * (h / 2);
    f.strides[2] = w / 2;
  }
  // Segmenters are cached: making one fills a 64 Ki-entry chroma table, which would dominate.
  static std::map<std::tuple<int, int, bool, int, int>, std::unique_ptr<Segmenter>> cache;
  auto segmenter = [&](int sw) -> Segmenter& {
    auto& p = cache[{sw, h, opt.denoise, opt.min_person_pixels, opt.max_hole_pixels}];
    if (!p) p = std::make_unique<Segmenter>(sw, h, opt);
    return *p;
  };
  Silhouette s;
  const bool found = segmenter(w).segment(f, s);
  int count = 0;
  for (int y = 0; y < s.mask.height; ++y)
    for (int x = 0; x < s.mask.width; ++x) {
      const std::uint8_t v = s.mask.data[static_cast<std::size_t>(y) * s.mask.width + x];
      if (v != 0 && v != 255) __builtin_trap();
      if (v) {
        ++count;
        if (x < s.box.x || y < s.box.y || x >= s.box.x + s.box.width || y >= s.box.y + s.box.height) __builtin_trap();
      }
    }
  if (found && count != s.area) __builtin_trap();
  // A frame of another size is refused, not read out of bounds.
  if (segmenter(w + 2).segment(f, s)) __builtin_trap();
  return 0;
}
