#include "algo/vision/colour.h"

#include <algorithm>

namespace posegraph {
namespace {

void ycc_from_rgb(int r, int g, int b, std::uint8_t* o) {
  o[0] = static_cast<std::uint8_t>((77 * r + 150 * g + 29 * b) >> 8);
  o[1] = static_cast<std::uint8_t>(std::clamp(((-43 * r - 85 * g + 128 * b) >> 8) + 128, 0, 255));
  o[2] = static_cast<std::uint8_t>(std::clamp(((128 * r - 107 * g - 21 * b) >> 8) + 128, 0, 255));
}

}  // namespace

bool sample_colours(const FrameView& f, const Image8& mask, const Rect& box, CanonicalSize size,
                    std::span<std::uint8_t> out) noexcept {
  const int gw = size.width / kColourStep, gh = size.height / kColourStep;
  if (out.size() < static_cast<std::size_t>(4 * gw * gh) || box.empty() || box.x < 0 || box.y < 0 ||
      box.x + box.width > mask.width || box.y + box.height > mask.height || f.width != mask.width ||
      f.height != mask.height || !f.planes[0])
    return false;
  if ((f.format == PixelFormat::YUV420 && (!f.planes[1] || !f.planes[2])) ||
      (f.format == PixelFormat::NV12 && !f.planes[1]))
    return false;
  std::uint8_t* o = out.data();
  for (int j = 0; j < gh; ++j) {
    const int y = box.y + canonical_source(j * kColourStep, box.height, size.height);
    const std::uint8_t* m = mask.row(y);
    for (int i = 0; i < gw; ++i, o += 4) {
      const int x = box.x + canonical_source(i * kColourStep, box.width, size.width);
      o[3] = m[x] ? 1 : 0;
      switch (f.format) {
        case PixelFormat::BGR24: {
          const std::uint8_t* p = f.planes[0] + static_cast<std::size_t>(y) * f.strides[0] + 3 * x;
          ycc_from_rgb(p[2], p[1], p[0], o);
          break;
        }
        case PixelFormat::RGB24: {
          const std::uint8_t* p = f.planes[0] + static_cast<std::size_t>(y) * f.strides[0] + 3 * x;
          ycc_from_rgb(p[0], p[1], p[2], o);
          break;
        }
        case PixelFormat::YUV420:
          o[0] = f.planes[0][static_cast<std::size_t>(y) * f.strides[0] + x];
          o[1] = f.planes[1][static_cast<std::size_t>(y / 2) * f.strides[1] + x / 2];
          o[2] = f.planes[2][static_cast<std::size_t>(y / 2) * f.strides[2] + x / 2];
          break;
        case PixelFormat::NV12: {
          o[0] = f.planes[0][static_cast<std::size_t>(y) * f.strides[0] + x];
          const std::uint8_t* uv = f.planes[1] + static_cast<std::size_t>(y / 2) * f.strides[1] + (x / 2) * 2;
          o[1] = uv[0], o[2] = uv[1];
          break;
        }
      }
    }
  }
  return true;
}

}  // namespace posegraph
