#include "algo/vision/encode.h"

#include <algorithm>
#include <cmath>

namespace posegraph {
namespace {

constexpr int kFar = 65535;  // distance of pixels with no silhouette in reach (saturated)

bool box_inside(const Image8& mask, const Rect& box) {
  return !box.empty() && box.x >= 0 && box.y >= 0 && box.width <= mask.width - box.x &&
         box.height <= mask.height - box.y && mask.channels == 1 &&
         mask.data.size() >= static_cast<std::size_t>(mask.width) * mask.height;
}

}  // namespace

// Two-pass chamfer transform with the 3x3 unit mask (Rosenfeld & Pfaltz), exact for the
// chessboard metric: the forward pass takes min(left, up-left, up, up-right) + 1, the backward
// pass min(self, right + 1, down-left + 1, down + 1, down-right + 1). The row above/below is
// read through a sliding window held in registers; silhouette pixels are skipped.
void chessboard_distance(const Image8& mask, const Rect& box, std::span<std::uint16_t> out) {
  if (!box_inside(mask, box)) return;
  const int w = box.width, h = box.height;
  if (out.size() < static_cast<std::size_t>(w) * h) return;
  std::uint16_t* d = out.data();
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* m = mask.row(box.y + y) + box.x;
    std::uint16_t* r = d + static_cast<std::size_t>(y) * w;
    if (y == 0) {
      int prev = kFar;
      for (int x = 0; x < w; ++x) {
        prev = m[x] ? 0 : std::min(prev + 1, kFar);
        r[x] = static_cast<std::uint16_t>(prev);
      }
      continue;
    }
    const std::uint16_t* up = r - w;
    int prev = kFar;
    int ul = kFar, uc = up[0];
    for (int x = 0; x < w; ++x) {
      const int ur = x + 1 < w ? up[x + 1] : kFar;
      if (m[x]) {
        prev = 0;
      } else {
        const int t = std::min(std::min(ul, uc), ur);
        prev = std::min(std::min(t, prev) + 1, kFar);
      }
      r[x] = static_cast<std::uint16_t>(prev);
      ul = uc, uc = ur;
    }
  }
  for (int y = h - 1; y >= 0; --y) {
    std::uint16_t* r = d + static_cast<std::size_t>(y) * w;
    int next = kFar;
    if (y + 1 == h) {
      for (int x = w - 1; x >= 0; --x) {
        next = std::min(static_cast<int>(r[x]), next + 1);
        r[x] = static_cast<std::uint16_t>(next);
      }
      continue;
    }
    const std::uint16_t* dn = r + w;
    int dr = kFar, dc = dn[w - 1];
    for (int x = w - 1; x >= 0; --x) {
      const int dl = x > 0 ? dn[x - 1] : kFar;
      const int cur = r[x];
      if (cur == 0) {
        next = 0;
      } else {
        const int t = std::min(std::min(dl, dc), dr);
        next = std::min(cur, std::min(t, next) + 1);
        r[x] = static_cast<std::uint16_t>(next);
      }
      dr = dc, dc = dl;
    }
  }
}

void resize_bilinear(std::span<const std::uint16_t> src, int w, int h, std::span<float> dst, int dw,
                     int dh) {
  if (w <= 0 || h <= 0 || dw <= 0 || dh <= 0) return;
  if (src.size() < static_cast<std::size_t>(w) * h ||
      dst.size() < static_cast<std::size_t>(dw) * dh)
    return;
  const double sx_scale = static_cast<double>(w) / dw, sy_scale = static_cast<double>(h) / dh;
  for (int y = 0; y < dh; ++y) {
    const double sy = std::clamp((y + 0.5) * sy_scale - 0.5, 0.0, static_cast<double>(h - 1));
    const int y0 = static_cast<int>(sy), y1 = std::min(y0 + 1, h - 1);
    const double fy = sy - y0;
    const std::uint16_t* r0 = src.data() + static_cast<std::size_t>(y0) * w;
    const std::uint16_t* r1 = src.data() + static_cast<std::size_t>(y1) * w;
    float* o = dst.data() + static_cast<std::size_t>(y) * dw;
    for (int x = 0; x < dw; ++x) {
      const double sx = std::clamp((x + 0.5) * sx_scale - 0.5, 0.0, static_cast<double>(w - 1));
      const int x0 = static_cast<int>(sx), x1 = std::min(x0 + 1, w - 1);
      const double fx = sx - x0;
      const double top = r0[x0] + fx * (r0[x1] - r0[x0]);
      const double bot = r1[x0] + fx * (r1[x1] - r1[x0]);
      o[x] = static_cast<float>(top + fy * (bot - top));
    }
  }
}

SilhouetteEncoder::SilhouetteEncoder(CanonicalSize size, int max_width, int max_height)
    : size_(size), max_w_(std::max(max_width, 0)), max_h_(std::max(max_height, 0)) {
  dist_.resize(static_cast<std::size_t>(max_w_) * max_h_);
}

bool SilhouetteEncoder::encode(const Image8& mask, const Rect& box, std::span<float> out_float,
                               std::span<std::uint8_t> out_q) noexcept {
  if (size_.width <= 0 || size_.height <= 0) return false;
  if (!box_inside(mask, box) || box.width > max_w_ || box.height > max_h_) return false;
  const std::size_t n = static_cast<std::size_t>(size_.pixels());
  if (out_float.size() < n || out_q.size() < n) return false;
  const std::size_t cells = static_cast<std::size_t>(box.width) * box.height;
  const std::span<std::uint16_t> dist(dist_.data(), cells);
  chessboard_distance(mask, box, dist);
  resize_bilinear(dist, box.width, box.height, out_float, size_.width, size_.height);
  float mx = 0;
  for (std::size_t i = 0; i < n; ++i) mx = std::max(mx, out_float[i]);
  if (!(mx > 0)) {
    std::fill(out_q.begin(), out_q.begin() + static_cast<std::ptrdiff_t>(n), std::uint8_t{0});
    return true;
  }
  const float gain = 255.0f / mx;
  for (std::size_t i = 0; i < n; ++i) {
    const float q = std::min(out_float[i] * gain + 0.5f, 255.0f);
    out_q[i] = static_cast<std::uint8_t>(q);
  }
  return true;
}

}  // namespace posegraph
