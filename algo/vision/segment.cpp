#include "algo/vision/segment.h"

#include <algorithm>
#include <cmath>
#include <cstring>

// Chroma key, then 3x3 majority vote, then run-based connected components (8-connected
// foreground, 4-connected background for the holes). Everything works on preallocated
// buffers; the only allocation segment() may do is sizing an empty output mask once.
//
// RGB frames: background iff d = G - max(R, B) >= min_green and d >= green_ratio * (G + 1),
// evaluated through a 256-entry table: max(R, B) <= green_max_[G].
//
// YUV frames (I420, NV12): the same test on RGB reconstructed with BT.601 limited-range
// coefficients (what OpenCV's BGR2YUV_I420 and most cameras' video modes use). G - R and G - B
// depend on chroma only:
//   d = min(-0.391u - 2.409v, -2.409u - 0.813v)        (u = U - 128, v = V - 128)
// decides the min_green part, and the ratio part, d >= ratio * (G + 1) with
// G = 1.164 (Y - 16) - 0.391u - 0.813v, becomes a luma ceiling: background iff Y <= y_max(U, V)
// (a 64 Ki-entry table built in the constructor). Chroma has half the resolution, so on edges
// a pixel uses the chroma sample around it whose co-sited pixel is nearest in luma: the
// full-resolution luma edge places the boundary (see key_rows()).

namespace posegraph {
namespace {

constexpr std::uint64_t kOnes = 0x0101010101010101ULL;

inline std::uint64_t load8(const std::uint8_t* p) {
  std::uint64_t v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void store8(std::uint8_t* p, std::uint64_t v) {
  std::memcpy(p, &v, sizeof v);
}

// BT.601 limited range: R = 1.164 (Y - 16) + 1.596 v, G = 1.164 (Y - 16) - 0.391 u - 0.813 v,
// B = 1.164 (Y - 16) + 2.018 u, with u = U - 128, v = V - 128.
struct ChromaKey {
  ChromaKey(double ratio, int min_green)
      : inv_ratio(ratio > 0 ? static_cast<float>(1.0 / ratio) : 0.0f),
        min_d(static_cast<float>(min_green)),
        no_ratio(!(ratio > 0)) {}
  // Largest luma at which chroma (u, v) is still background; -1 when it never is.
  float ceiling(float u, float v) const {
    const float d = std::min(-0.391f * u - 2.409f * v, -2.409f * u - 0.813f * v);  // G - max(R, B)
    if (d < min_d) return -1.0f;
    if (no_ratio) return 255.0f;
    // d >= ratio * (G + 1)  <=>  1.164 (Y - 16) <= d / ratio - 1 + 0.391 u + 0.813 v
    return (d * inv_ratio - 1.0f + 0.391f * u + 0.813f * v) * (1.0f / 1.164f) + 16.0f;
  }
  float inv_ratio, min_d;
  bool no_ratio;
};

inline std::int32_t find(std::int32_t* parent, std::int32_t i) {
  while (parent[i] != i) {
    parent[i] = parent[parent[i]];
    i = parent[i];
  }
  return i;
}
inline void unite(std::int32_t* parent, std::int32_t a, std::int32_t b) {
  a = find(parent, a);
  b = find(parent, b);
  if (a < b)
    parent[b] = a;
  else if (b < a)
    parent[a] = b;
}

}  // namespace

Segmenter::Segmenter(int width, int height, const SegmentOptions& opt)
    : w_(std::max(width, 0)), h_(std::max(height, 0)), opt_(opt) {
  if (w_ == 0 || h_ == 0) w_ = h_ = 0;
  stride_ = ((w_ + 2 + 7) / 8) * 8 + 8;
  const std::size_t cells = static_cast<std::size_t>(h_ + 2) * stride_;
  fg_.assign(cells, 0);
  tmp_.assign(cells, 0);
  const std::size_t max_runs = static_cast<std::size_t>(h_) * ((w_ + 1) / 2) + 1;
  const std::size_t max_gaps = max_runs + h_;
  runs_.resize(max_runs);
  gaps_.resize(max_gaps);
  parent_.resize(max_gaps);
  area_.resize(max_gaps);
  border_.resize(max_gaps);
  y_max_.resize(static_cast<std::size_t>((w_ + 1) / 2) * ((h_ + 1) / 2));
  uv_ceiling_.resize(65536);
  const ChromaKey ck(opt_.green_ratio, opt_.min_green);
  for (int u = 0; u < 256; ++u)
    for (int v = 0; v < 256; ++v) {
      const float lim = ck.ceiling(static_cast<float>(u - 128), static_cast<float>(v - 128));
      uv_ceiling_[(u << 8) | v] = static_cast<std::int16_t>(
          lim >= 255.0f ? 255 : (lim < 0.0f ? -1 : static_cast<int>(lim)));
    }
  for (int g = 0; g < 256; ++g) {
    const double need = std::ceil(std::max(opt_.green_ratio, 0.0) * (g + 1));
    const int t = std::max(opt_.min_green, static_cast<int>(std::min(need, 1024.0)));
    green_max_[g] = static_cast<std::int16_t>(std::max(g - t, -1));
  }
}

// Writes the 0/1 key (1 = person candidate) into rows 1..h, columns 1..w of `key` and
// replicates the border ring.
void Segmenter::key_rows(const FrameView& f, std::uint8_t* key) noexcept {
  const int w = w_, h = h_, s = stride_;
  const std::int16_t* gm = green_max_;
  if (f.format == PixelFormat::BGR24 || f.format == PixelFormat::RGB24) {
    const int ib = f.format == PixelFormat::BGR24 ? 0 : 2, ir = 2 - ib;
    for (int y = 0; y < h; ++y) {
      const std::uint8_t* p = f.planes[0] + static_cast<std::size_t>(y) * f.strides[0];
      std::uint8_t* o = key + static_cast<std::size_t>(y + 1) * s + 1;
      for (int x = 0; x < w; ++x, p += 3) {
        const int m = gm[p[1]];
        o[x] = static_cast<std::uint8_t>((p[ib] > m) | (p[ir] > m));
      }
    }
  } else {
    const bool nv12 = f.format == PixelFormat::NV12;
    const int cw = (w + 1) / 2, ch = (h + 1) / 2;
    const int step = nv12 ? 2 : 1;
    const std::int16_t* lut = uv_ceiling_.data();
    // Luma ceiling of every chroma sample.
    std::int16_t* ym = y_max_.data();
    for (int by = 0; by < ch; ++by) {
      const std::uint8_t* u = f.planes[1] + static_cast<std::size_t>(by) * f.strides[1];
      const std::uint8_t* v =
          nv12 ? u + 1 : f.planes[2] + static_cast<std::size_t>(by) * f.strides[2];
      std::int16_t* o = ym + static_cast<std::size_t>(by) * cw;
      for (int bx = 0; bx < cw; ++bx) o[bx] = lut[(u[bx * step] << 8) | v[bx * step]];
    }
    // Pixels. Chroma is taken as co-sited with the even pixels (OpenCV's BGR2YUV_I420 samples
    // the top-left pixel of each 2x2 block). A pixel whose luma is on the same side of the
    // ceilings of all (up to four) samples around it is decided at once; on edges it takes
    // the chroma of the neighbouring sample whose co-sited pixel is closest in luma, so the
    // full-resolution luma edge places the boundary instead of the half-resolution chroma.
    for (int by = 0; by < ch; ++by) {
      const int by1 = std::min(by + 1, ch - 1);
      const std::int16_t* m0 = ym + static_cast<std::size_t>(by) * cw;
      const std::int16_t* m1 = ym + static_cast<std::size_t>(by1) * cw;
      const int y0 = 2 * by, y1 = std::min(y0 + 1, h - 1);
      const std::uint8_t* l0 = f.planes[0] + static_cast<std::size_t>(y0) * f.strides[0];
      const std::uint8_t* l1 = f.planes[0] + static_cast<std::size_t>(y1) * f.strides[0];
      const std::uint8_t* l2 = f.planes[0] + static_cast<std::size_t>(2 * by1) * f.strides[0];
      std::uint8_t* o0 = key + static_cast<std::size_t>(y0 + 1) * s + 1;
      std::uint8_t* o1 = key + static_cast<std::size_t>(y1 + 1) * s + 1;
      for (int bx = 0; bx < cw; ++bx) {
        const int bx1 = std::min(bx + 1, cw - 1);
        const int x0 = 2 * bx, x1 = std::min(x0 + 1, w - 1), x2 = 2 * bx1;
        const int a = m0[bx], b = m0[bx1], c = m1[bx], d = m1[bx1];
        const int lo = std::min(std::min(a, b), std::min(c, d));
        const int hi = std::max(std::max(a, b), std::max(c, d));
        const int p00 = l0[x0], p10 = l0[x1], p01 = l1[x0], p11 = l1[x1];
        o0[x0] = static_cast<std::uint8_t>(p00 > a);
        if (p10 <= lo && p01 <= lo && p11 <= lo) {
          o0[x1] = o1[x0] = o1[x1] = 0;
          continue;
        }
        if (p10 > hi && p01 > hi && p11 > hi) {
          o0[x1] = o1[x0] = o1[x1] = 1;
          continue;
        }
        // Luma of the co-sited pixels of samples (bx1, by), (bx, by1), (bx1, by1).
        const int qb = l0[x2], qc = l2[x0], qd = l2[x2];
        auto nearest = [](int v, int ya, int ma, int yb, int mb) {
          return std::abs(v - ya) <= std::abs(v - yb) ? ma : mb;
        };
        o0[x1] = static_cast<std::uint8_t>(p10 > nearest(p10, p00, a, qb, b));
        o1[x0] = static_cast<std::uint8_t>(p01 > nearest(p01, p00, a, qc, c));
        const int m_ab = nearest(p11, p00, a, qb, b),
                  y_ab = std::abs(p11 - p00) <= std::abs(p11 - qb) ? p00 : qb;
        const int m_cd = nearest(p11, qc, c, qd, d),
                  y_cd = std::abs(p11 - qc) <= std::abs(p11 - qd) ? qc : qd;
        o1[x1] = static_cast<std::uint8_t>(p11 > nearest(p11, y_ab, m_ab, y_cd, m_cd));
      }
    }
  }
  for (int y = 1; y <= h; ++y) {
    std::uint8_t* r = key + static_cast<std::size_t>(y) * s;
    r[0] = r[1];
    r[w + 1] = r[w];
  }
  std::memcpy(key, key + s, s);
  std::memcpy(key + static_cast<std::size_t>(h + 1) * s, key + static_cast<std::size_t>(h) * s, s);
}

// 3x3 majority (>= 5 of 9) from tmp_ into fg_, eight pixels per step: per byte the sum of nine
// 0/1 values is at most 9, so adding 123 sets bit 7 exactly when the sum is >= 5.
void Segmenter::majority() noexcept {
  const int s = stride_;
  for (int y = 1; y <= h_; ++y) {
    const std::uint8_t* a = tmp_.data() + static_cast<std::size_t>(y - 1) * s;
    const std::uint8_t* b = a + s;
    const std::uint8_t* c = b + s;
    std::uint8_t* o = fg_.data() + static_cast<std::size_t>(y) * s + 1;
    for (int x = 0; x < w_; x += 8) {
      const std::uint64_t sum = load8(a + x) + load8(a + x + 1) + load8(a + x + 2) + load8(b + x) +
                                load8(b + x + 1) + load8(b + x + 2) + load8(c + x) +
                                load8(c + x + 1) + load8(c + x + 2);
      store8(o + x, ((sum + 0x7B7B7B7B7B7B7B7BULL) >> 7) & kOnes);
    }
  }
}

bool Segmenter::segment(const FrameView& f, Silhouette& out) noexcept {
  out.box = {};
  out.area = 0;
  const bool mask_ok = out.mask.width == w_ && out.mask.height == h_ && out.mask.channels == 1 &&
                       out.mask.data.size() == static_cast<std::size_t>(w_) * h_;
  if (mask_ok && w_ > 0) std::memset(out.mask.data.data(), 0, out.mask.data.size());

  // Frame checks.
  if (w_ == 0 || f.width != w_ || f.height != h_ || !f.planes[0]) return false;
  const int cw = (w_ + 1) / 2;
  switch (f.format) {
    case PixelFormat::BGR24:
    case PixelFormat::RGB24:
      if (f.strides[0] < 3 * w_) return false;
      break;
    case PixelFormat::YUV420:
      if (f.strides[0] < w_ || !f.planes[1] || !f.planes[2] || f.strides[1] < cw ||
          f.strides[2] < cw)
        return false;
      break;
    case PixelFormat::NV12:
      if (f.strides[0] < w_ || !f.planes[1] || f.strides[1] < 2 * cw) return false;
      break;
    default:
      return false;
  }
  if (!mask_ok) {
    try {
      out.mask = Image8(w_, h_, 1, 0);  // first use of this Silhouette only
    } catch (...) {
      return false;
    }
  }

  key_rows(f, opt_.denoise ? tmp_.data() : fg_.data());
  if (opt_.denoise) majority();

  // Foreground runs, united with overlapping (8-connected) runs of the previous row.
  const int w = w_, h = h_, s = stride_;
  Run* runs = runs_.data();
  std::int32_t* parent = parent_.data();
  std::int32_t nr = 0, prev_begin = 0, prev_end = 0;
  for (int y = 0; y < h; ++y) {
    const std::uint8_t* r = fg_.data() + static_cast<std::size_t>(y + 1) * s + 1;
    const std::int32_t cur_begin = nr;
    int x = 0;
    while (x < w) {
      while (x + 8 <= w && load8(r + x) == 0) x += 8;
      while (x < w && !r[x]) ++x;
      if (x >= w) break;
      const int x0 = x;
      while (x + 8 <= w && load8(r + x) == kOnes) x += 8;
      while (x < w && r[x]) ++x;
      runs[nr] = Run{x0, x - 1, y};
      parent[nr] = nr;
      ++nr;
    }
    std::int32_t i = prev_begin, j = cur_begin;
    while (i < prev_end && j < nr) {
      if (runs[i].x1 + 1 < runs[j].x0) {
        ++i;
      } else if (runs[j].x1 + 1 < runs[i].x0) {
        ++j;
      } else {
        unite(parent, i, j);
        if (runs[i].x1 < runs[j].x1)
          ++i;
        else
          ++j;
      }
    }
    prev_begin = cur_begin;
    prev_end = nr;
  }
  if (nr == 0) return false;

  // Largest component.
  std::int32_t* area = area_.data();
  std::fill(area, area + nr, 0);
  std::int32_t best = 0;
  for (std::int32_t i = 0; i < nr; ++i) {
    const std::int32_t root = find(parent, i);
    parent[i] = root;
    area[root] += runs[i].x1 - runs[i].x0 + 1;
    if (area[root] > area[best] || (area[root] == area[best] && root < best)) best = root;
  }
  const int kept_area = area[best];
  if (kept_area < opt_.min_person_pixels || kept_area <= 0) return false;

  // Keep its runs (compacted in place, still in row order) and its box.
  std::int32_t nk = 0;
  int bx0 = w, bx1 = -1, by0 = h, by1 = -1;
  for (std::int32_t i = 0; i < nr; ++i) {
    if (parent[i] != best) continue;
    const Run run = runs[i];
    bx0 = std::min(bx0, run.x0), bx1 = std::max(bx1, run.x1);
    by0 = std::min(by0, run.y), by1 = std::max(by1, run.y);
    runs[nk++] = run;
  }

  // Background gaps inside the box (every box row holds a kept run: the component is
  // connected), 4-connected between rows.
  Run* gaps = gaps_.data();
  std::uint8_t* border = border_.data();
  std::int32_t ng = 0;
  prev_begin = prev_end = 0;
  for (std::int32_t k = 0; k < nk;) {
    const int y = runs[k].y;
    const bool edge_row = y == by0 || y == by1;
    const std::int32_t cur_begin = ng;
    int start = bx0;
    for (; k < nk && runs[k].y == y; ++k) {
      if (runs[k].x0 > start) {
        gaps[ng] = Run{start, runs[k].x0 - 1, y};
        border[ng] = edge_row || start == bx0;
        parent[ng] = ng;
        ++ng;
      }
      start = runs[k].x1 + 1;
    }
    if (start <= bx1) {
      gaps[ng] = Run{start, bx1, y};
      border[ng] = 1;
      parent[ng] = ng;
      ++ng;
    }
    std::int32_t i = prev_begin, j = cur_begin;
    while (i < prev_end && j < ng) {
      if (gaps[i].x1 < gaps[j].x0) {
        ++i;
      } else if (gaps[j].x1 < gaps[i].x0) {
        ++j;
      } else {
        unite(parent, i, j);
        if (gaps[i].x1 < gaps[j].x1)
          ++i;
        else
          ++j;
      }
    }
    prev_begin = cur_begin;
    prev_end = ng;
  }
  std::fill(area, area + ng, 0);
  for (std::int32_t g = 0; g < ng; ++g) {
    const std::int32_t root = find(parent, g);
    parent[g] = root;
    area[root] += gaps[g].x1 - gaps[g].x0 + 1;
    border[root] = static_cast<std::uint8_t>(border[root] | border[g]);
  }

  // Output.
  std::uint8_t* m = out.mask.data.data();
  for (std::int32_t k = 0; k < nk; ++k)
    std::memset(m + static_cast<std::size_t>(runs[k].y) * w + runs[k].x0, 255,
                runs[k].x1 - runs[k].x0 + 1);
  int filled = 0;
  for (std::int32_t g = 0; g < ng; ++g) {
    const std::int32_t root = parent[g];
    if (border[root] || area[root] > opt_.max_hole_pixels) continue;
    const int len = gaps[g].x1 - gaps[g].x0 + 1;
    std::memset(m + static_cast<std::size_t>(gaps[g].y) * w + gaps[g].x0, 255, len);
    filled += len;
  }
  out.box = Rect{bx0, by0, bx1 - bx0 + 1, by1 - by0 + 1};
  out.area = kept_area + filled;
  return true;
}

Rect mask_bounds(const Image8& mask) {
  int x0 = mask.width, y0 = mask.height, x1 = -1, y1 = -1;
  for (int y = 0; y < mask.height; ++y) {
    const std::uint8_t* r = mask.row(y);
    for (int x = 0; x < mask.width; ++x)
      if (r[x]) x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
  }
  if (x1 < 0) return {};
  return {x0, y0, x1 - x0 + 1, y1 - y0 + 1};
}

}  // namespace posegraph
