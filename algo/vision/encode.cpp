#include "algo/vision/encode.h"

#include <algorithm>
#include <cmath>
#include <type_traits>

#if defined(__SSE2__)
#include <emmintrin.h>
#elif defined(__aarch64__)
#include <arm_neon.h>
#endif

namespace posegraph {
namespace {

constexpr int kFar = 65535;  // distance of pixels with no silhouette in reach (saturated)

bool box_inside(const Image8& mask, const Rect& box) {
  return !box.empty() && box.x >= 0 && box.y >= 0 && box.width <= mask.width - box.x &&
         box.height <= mask.height - box.y && mask.channels == 1 &&
         mask.data.size() >= static_cast<std::size_t>(mask.width) * mask.height;
}

}  // namespace

namespace {

// Two-pass chamfer transform with the 3x3 unit mask (Rosenfeld & Pfaltz), exact for the
// chessboard metric: the forward pass takes min(left, up-left, up, up-right) + 1, the backward
// pass min(self, right + 1, down-left + 1, down + 1, down-right + 1). The row above/below is
// read through a sliding window held in registers; silhouette pixels are skipped.
void chessboard_scalar(const Image8& mask, const Rect& box, std::uint16_t* d) {
  const int w = box.width, h = box.height;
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

// The scalar ends of the vector forms' rows (pixels from w & ~7 to w - 1), shared by the SSE2
// and the NEON form; "no silhouette in reach" is kFarV (the SSE2 form's kFar16, NEON's kFar).
template <int kFarV>
struct RowEnds {
  // min(r[x - 1], r[x], r[x + 1]) + 1 for one pixel, kFarV beyond the row's ends.
  static int min3_plus1(const std::uint16_t* r, int x, int w) {
    return std::min(std::min(x > 0 ? static_cast<int>(r[x - 1]) : kFarV, static_cast<int>(r[x])),
                    x + 1 < w ? static_cast<int>(r[x + 1]) : kFarV) + 1;
  }
  // The forward scan of row r from x0 on (up: the row above, unused on the first row).
  static void forward(const std::uint8_t* m, const std::uint16_t* up, std::uint16_t* r, int x0, int w, bool first,
                      int prev) {
    for (int x = x0; x < w; ++x) {
      const int t = first ? kFarV : min3_plus1(up, x, w);
      prev = m[x] ? 0 : std::min(std::min(t, prev + 1), kFarV);
      r[x] = static_cast<std::uint16_t>(prev);
    }
  }
  // The backward scan of row r from w - 1 down to x0 (dn: the row below, unused on the last
  // row); returns pixel x0's distance, the carry into the vector part.
  static int backward(const std::uint16_t* dn, std::uint16_t* r, int x0, int w, bool last) {
    int next = kFarV;
    for (int x = w - 1; x >= x0; --x) {
      const int t = last ? r[x] : std::min(static_cast<int>(r[x]), min3_plus1(dn, x, w));
      next = std::min(t, next + 1);
      r[x] = static_cast<std::uint16_t>(next);
    }
    return next;
  }
};

#if defined(__SSE2__)
// The same transform eight pixels at a time. Within a row, the horizontal step
// r[x] = min(T[x], r[x - 1] + 1) is the running minimum of T[x - k] + k: three shifted minimums
// inside a vector, then the carry from the vector before. Computed in int16 with "no
// silhouette in reach" as kFar16, so the caller keeps every true distance below it.
constexpr std::int16_t kFar16 = 0x7ff0;

inline __m128i load8(const std::uint16_t* p) { return _mm_loadu_si128(reinterpret_cast<const __m128i*>(p)); }
inline void store8(std::uint16_t* p, __m128i v) { _mm_storeu_si128(reinterpret_cast<__m128i*>(p), v); }
inline __m128i far_lanes(int from, int to) {  // kFar16 in lanes [from, to), 0 elsewhere
  alignas(16) std::int16_t t[8] = {};
  for (int i = from; i < to; ++i) t[i] = kFar16;
  return _mm_load_si128(reinterpret_cast<const __m128i*>(t));
}

// The constants of the scans: kFar16 in the lanes a shift by 1, 2, 4 lanes empties, from the
// left (forward) and from the right (backward), and the distances to the carried pixel.
struct ScanConstants {
  __m128i far = _mm_set1_epi16(kFar16), one = _mm_set1_epi16(1), two = _mm_set1_epi16(2),
          four = _mm_set1_epi16(4);
  __m128i from_left[3] = {far_lanes(0, 1), far_lanes(0, 2), far_lanes(0, 4)};
  __m128i from_right[3] = {far_lanes(7, 8), far_lanes(6, 8), far_lanes(4, 8)};
  __m128i left_steps = _mm_setr_epi16(1, 2, 3, 4, 5, 6, 7, 8), right_steps = _mm_setr_epi16(8, 7, 6, 5, 4, 3, 2, 1);
};

// min(left, mid, right) + 1 of row r at x..x+7, with kFar16 beyond the row's ends.
inline __m128i min3_plus1(const std::uint16_t* r, int x, int w, const ScanConstants& k) {
  const __m128i mid = load8(r + x);
  const __m128i left = x > 0 ? load8(r + x - 1) : _mm_or_si128(_mm_slli_si128(mid, 2), k.from_left[0]);
  const __m128i right = x + 8 < w ? load8(r + x + 1) : _mm_or_si128(_mm_srli_si128(mid, 2), k.from_right[0]);
  return _mm_add_epi16(_mm_min_epi16(_mm_min_epi16(left, mid), right), k.one);
}

// The running minimum of v[x -/+ j] + j within the vector and from `carry` (the pixel just
// before it in the scan's direction), capped at kFar16.
template <bool kRightwards>
inline __m128i running_min(__m128i v, int carry, const ScanConstants& k) {
  const __m128i* fill = kRightwards ? k.from_left : k.from_right;
  auto shift = [](__m128i a, auto lanes) {
    return kRightwards ? _mm_slli_si128(a, 2 * decltype(lanes)::value) : _mm_srli_si128(a, 2 * decltype(lanes)::value);
  };
  v = _mm_min_epi16(v, _mm_add_epi16(_mm_or_si128(shift(v, std::integral_constant<int, 1>{}), fill[0]), k.one));
  v = _mm_min_epi16(v, _mm_add_epi16(_mm_or_si128(shift(v, std::integral_constant<int, 2>{}), fill[1]), k.two));
  v = _mm_min_epi16(v, _mm_add_epi16(_mm_or_si128(shift(v, std::integral_constant<int, 4>{}), fill[2]), k.four));
  const __m128i steps = kRightwards ? k.left_steps : k.right_steps;
  v = _mm_min_epi16(v, _mm_add_epi16(_mm_set1_epi16(static_cast<std::int16_t>(carry)), steps));
  return _mm_min_epi16(v, k.far);
}

void chessboard_sse2(const Image8& mask, const Rect& box, std::uint16_t* d) {
  const int w = box.width, h = box.height, w8 = w & ~7;
  const ScanConstants k;
  const __m128i zero = _mm_setzero_si128();
  // Forward: T = 0 on the silhouette, else min(up-left, up, up-right) + 1; then the scan.
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* m = mask.row(box.y + y) + box.x;
    std::uint16_t* r = d + static_cast<std::size_t>(y) * w;
    const std::uint16_t* up = r - w;
    int prev = kFar16;
    for (int x = 0; x < w8; x += 8) {
      const __m128i t = y > 0 ? min3_plus1(up, x, w, k) : k.far;
      const __m128i bg = _mm_cmpeq_epi8(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(m + x)), zero);
      const __m128i v = running_min<true>(_mm_and_si128(t, _mm_unpacklo_epi8(bg, bg)), prev, k);
      store8(r + x, v);
      prev = _mm_extract_epi16(v, 7);
    }
    RowEnds<kFar16>::forward(m, up, r, w8, w, y == 0, prev);
  }
  // Backward: min(self, min(down-left, down, down-right) + 1), then the scan from the right.
  for (int y = h - 1; y >= 0; --y) {
    std::uint16_t* r = d + static_cast<std::size_t>(y) * w;
    const std::uint16_t* dn = r + w;
    const bool last = y + 1 == h;
    int next = RowEnds<kFar16>::backward(dn, r, w8, w, last);
    for (int x = w8 - 8; x >= 0; x -= 8) {
      const __m128i cur = load8(r + x);
      const __m128i v = running_min<false>(last ? cur : _mm_min_epi16(cur, min3_plus1(dn, x, w, k)), next, k);
      store8(r + x, v);
      next = _mm_extract_epi16(v, 0);
    }
  }
  // With any silhouette pixel in the box every pixel is within w + h of it; without one,
  // every pixel is kFar16, which the contract spells 65535.
  if (d[0] >= kFar16) std::fill(d, d + static_cast<std::size_t>(w) * h, static_cast<std::uint16_t>(kFar));
}
#elif defined(__aarch64__)
// The same scans as chessboard_sse2, eight pixels at a time with NEON. Unsigned 16-bit lanes
// with saturating adds: "no silhouette in reach" is kFar itself (65535 + 1 stays 65535, as the
// scalar transform caps it), so this is exact for any box and needs no final fill.
inline uint16x8_t far8() { return vdupq_n_u16(kFar); }

// min(left, mid, right) + 1 of row r at x..x+7, with kFar beyond the row's ends.
inline uint16x8_t min3_plus1_8(const std::uint16_t* r, int x, int w) {
  const uint16x8_t mid = vld1q_u16(r + x);
  const uint16x8_t left = x > 0 ? vld1q_u16(r + x - 1) : vextq_u16(far8(), mid, 7);
  const uint16x8_t right = x + 8 < w ? vld1q_u16(r + x + 1) : vextq_u16(mid, far8(), 1);
  return vqaddq_u16(vminq_u16(vminq_u16(left, mid), right), vdupq_n_u16(1));
}

// The running minimum of v[x -/+ j] + j within the vector and from `carry` (the pixel just
// before it in the scan's direction).
template <bool kRightwards>
inline uint16x8_t running_min(uint16x8_t v, int carry) {
  const uint16x8_t f = far8();
  if constexpr (kRightwards) {
    v = vminq_u16(v, vqaddq_u16(vextq_u16(f, v, 7), vdupq_n_u16(1)));
    v = vminq_u16(v, vqaddq_u16(vextq_u16(f, v, 6), vdupq_n_u16(2)));
    v = vminq_u16(v, vqaddq_u16(vextq_u16(f, v, 4), vdupq_n_u16(4)));
    static constexpr std::uint16_t steps[8] = {1, 2, 3, 4, 5, 6, 7, 8};
    return vminq_u16(v, vqaddq_u16(vdupq_n_u16(static_cast<std::uint16_t>(carry)), vld1q_u16(steps)));
  } else {
    v = vminq_u16(v, vqaddq_u16(vextq_u16(v, f, 1), vdupq_n_u16(1)));
    v = vminq_u16(v, vqaddq_u16(vextq_u16(v, f, 2), vdupq_n_u16(2)));
    v = vminq_u16(v, vqaddq_u16(vextq_u16(v, f, 4), vdupq_n_u16(4)));
    static constexpr std::uint16_t steps[8] = {8, 7, 6, 5, 4, 3, 2, 1};
    return vminq_u16(v, vqaddq_u16(vdupq_n_u16(static_cast<std::uint16_t>(carry)), vld1q_u16(steps)));
  }
}

void chessboard_neon(const Image8& mask, const Rect& box, std::uint16_t* d) {
  const int w = box.width, h = box.height, w8 = w & ~7;
  // Forward: T = 0 on the silhouette, else min(up-left, up, up-right) + 1; then the scan.
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* m = mask.row(box.y + y) + box.x;
    std::uint16_t* r = d + static_cast<std::size_t>(y) * w;
    const std::uint16_t* up = r - w;
    int prev = kFar;
    for (int x = 0; x < w8; x += 8) {
      const uint16x8_t t = y > 0 ? min3_plus1_8(up, x, w) : far8();
      // 0xffff where the mask is background (sign-extended 0xff).
      const uint16x8_t bg = vreinterpretq_u16_s16(vmovl_s8(vreinterpret_s8_u8(vceqz_u8(vld1_u8(m + x)))));
      const uint16x8_t v = running_min<true>(vandq_u16(t, bg), prev);
      vst1q_u16(r + x, v);
      prev = vgetq_lane_u16(v, 7);
    }
    RowEnds<kFar>::forward(m, up, r, w8, w, y == 0, prev);
  }
  // Backward: min(self, min(down-left, down, down-right) + 1), then the scan from the right.
  for (int y = h - 1; y >= 0; --y) {
    std::uint16_t* r = d + static_cast<std::size_t>(y) * w;
    const std::uint16_t* dn = r + w;
    const bool last = y + 1 == h;
    int next = RowEnds<kFar>::backward(dn, r, w8, w, last);
    for (int x = w8 - 8; x >= 0; x -= 8) {
      const uint16x8_t cur = vld1q_u16(r + x);
      const uint16x8_t v = running_min<false>(last ? cur : vminq_u16(cur, min3_plus1_8(dn, x, w)), next);
      vst1q_u16(r + x, v);
      next = vgetq_lane_u16(v, 0);
    }
  }
}
#endif

}  // namespace

const char* chessboard_form() noexcept {
#if defined(__SSE2__)
  return "sse2";
#elif defined(__aarch64__)
  return "neon";
#else
  return "scalar";
#endif
}

void chessboard_distance(const Image8& mask, const Rect& box, std::span<std::uint16_t> out) {
  if (!box_inside(mask, box)) return;
  const int w = box.width, h = box.height;
  if (out.size() < static_cast<std::size_t>(w) * h) return;
#if defined(__SSE2__)
  // Distances stay below max(w, h), far below the vector path's kFar16.
  if (w < 0x7000 && h < 0x7000) return chessboard_sse2(mask, box, out.data());
#elif defined(__aarch64__)
  return chessboard_neon(mask, box, out.data());
#endif
  chessboard_scalar(mask, box, out.data());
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
