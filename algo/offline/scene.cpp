#include "algo/offline/scene.h"

#include "algo/offline/render.h"
#include "algo/vision/segment.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

// Physically plain, not photoreal: every effect is the simplest model that reproduces what
// breaks a naive key. The light on a pixel is (1 - shadow) x gradient x vignette; the cloth's
// folds scale that light (darker, same chroma); the person's colour is albedo x (white light +
// spill x screen colour), spill strongest near the silhouette's edge (light bouncing off the
// screen just behind); the camera adds white-balance gains and noise last.

namespace posegraph {
namespace {

struct Bgr {
  double b, g, r;
};

// Albedo per renderer part id (the order of the Part enum in render.cpp: head, neck, torso,
// pelvis, upper arm L, forearm L, hand L, upper arm R, forearm R, hand R, thigh L, shin L,
// foot L, thigh R, shin R, foot R, other).
Bgr albedo(int part, const SceneOptions& o) {
  const bool light = o.light_clothes;
  auto pick = [](const double* c, Bgr d) { return c[0] < 0 ? d : Bgr{c[0], c[1], c[2]}; };
  const Bgr skin = pick(o.skin_bgr, {125, 155, 225}), shirt = pick(o.shirt_bgr, light ? Bgr{222, 224, 220} : Bgr{70, 55, 175}),
            sleeve = pick(o.shirt_bgr, light ? Bgr{215, 217, 214} : Bgr{60, 50, 160}),
            trousers = pick(o.trousers_bgr, light ? Bgr{150, 152, 150} : Bgr{150, 50, 90}), shoes{50, 30, 100},
            other{120, 110, 125};
  switch (part) {
    case 0: case 1: case 6: case 9: return skin;
    case 2: return shirt;
    case 4: case 5: case 7: case 8: return sleeve;
    case 3: case 10: case 11: case 13: case 14: return trousers;
    case 12: case 15: return shoes;
    default: return other;
  }
}

// Chessboard distance to the nearest background pixel, capped (two-pass chamfer).
void edge_distance(const Image8& m, int cap, std::vector<std::uint8_t>& d) {
  const int w = m.width, h = m.height;
  d.assign(static_cast<std::size_t>(w) * h, 0);
  auto at = [&](int x, int y) -> std::uint8_t& { return d[static_cast<std::size_t>(y) * w + x]; };
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (!m.row(y)[x]) continue;
      int v = cap;
      if (x > 0) v = std::min(v, at(x - 1, y) + 1);
      if (y > 0) {
        v = std::min(v, at(x, y - 1) + 1);
        if (x > 0) v = std::min(v, at(x - 1, y - 1) + 1);
        if (x + 1 < w) v = std::min(v, at(x + 1, y - 1) + 1);
      } else {
        v = 1;
      }
      if (x == 0) v = 1;
      at(x, y) = static_cast<std::uint8_t>(v);
    }
  for (int y = h - 1; y >= 0; --y)
    for (int x = w - 1; x >= 0; --x) {
      if (!at(x, y)) continue;
      int v = at(x, y);
      if (x + 1 < w) v = std::min(v, at(x + 1, y) + 1);
      if (y + 1 < h) {
        v = std::min(v, at(x, y + 1) + 1);
        if (x + 1 < w) v = std::min(v, at(x + 1, y + 1) + 1);
        if (x > 0) v = std::min(v, at(x - 1, y + 1) + 1);
      } else {
        v = 1;
      }
      at(x, y) = static_cast<std::uint8_t>(v);
    }
}

Rect bounds(const Image8& m) {
  int x0 = m.width, y0 = m.height, x1 = -1, y1 = -1;
  for (int y = 0; y < m.height; ++y)
    for (int x = 0; x < m.width; ++x)
      if (m.row(y)[x]) x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
  return x1 < 0 ? Rect{} : Rect{x0, y0, x1 - x0 + 1, y1 - y0 + 1};
}

// Red chair in box r: seat, back on the far side, four legs (0 = not chair).
bool chair_at(const Rect& r, int x, int y) {
  if (r.empty() || x < r.x || y < r.y || x >= r.x + r.width || y >= r.y + r.height) return false;
  const int u = x - r.x, v = y - r.y;
  const int seat0 = r.height * 45 / 100, seat1 = seat0 + std::max(4, r.height / 12);
  const int leg = std::max(3, r.width / 12);
  if (v >= seat0 && v < seat1) return true;                    // seat
  if (u >= r.width - leg - 2 && v < seat0) return true;        // back
  if (v >= seat1 && (u < leg || u >= r.width - leg)) return true;  // legs
  return false;
}

}  // namespace

void compose_scene(const Image8& mask, const Image8* parts, const SceneOptions& opt,
                   Image8& bgr, Image8& truth) {
  const int w = mask.width, h = mask.height;
  bgr = Image8(w, h, 3);
  truth = Image8(w, h, 1);
  if (w <= 0 || h <= 0) return;
  const bool use_parts = parts && parts->width == w && parts->height == h;
  const Rect box = bounds(mask);
  std::vector<std::uint8_t> dist;
  edge_distance(mask, 8, dist);

  // Shadow factor per pixel: a soft copy of the silhouette cast down-right onto the cloth, and
  // an ellipse on the floor around the feet.
  std::vector<float> shade(static_cast<std::size_t>(w) * h, 1.0f);
  if (opt.shadow > 0 && !box.empty()) {
    const int dx = std::max(8, box.width / 6), dy = std::max(4, box.height / 40);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const int sx = x - dx, sy = y - dy;
        float s = 0;
        if (sx >= 0 && sy >= 0 && sx < w && sy < h && mask.row(sy)[sx]) s = 0.8f;
        const double fx = (x + 0.5 - (box.x + 0.5 * box.width)) / (0.9 * box.width + 20);
        const double fy = (y + 0.5 - (box.y + box.height - 2)) / std::max(8.0, box.height * 0.05);
        const double e = fx * fx + fy * fy;
        if (e < 1) s = std::max(s, static_cast<float>(1.0 - 0.6 * e));
        shade[static_cast<std::size_t>(y) * w + x] = 1.0f - static_cast<float>(opt.shadow) * s;
      }
  }

  SensorNoise noise(opt.seed, opt.noise_sigma);
  const double g = std::clamp(opt.gradient, 0.0, 1.0);
  const double cx = 0.5 * w, cy = 0.5 * h;
  const Bgr screen{opt.screen_bgr[0] * opt.screen_gain, opt.screen_bgr[1] * opt.screen_gain,
                   opt.screen_bgr[2] * opt.screen_gain};
  const double smax = std::max({opt.screen_bgr[0], opt.screen_bgr[1], opt.screen_bgr[2], 1.0});
  const Bgr tint{opt.screen_bgr[0] / smax, opt.screen_bgr[1] / smax, opt.screen_bgr[2] / smax};

  // Motion blur: the person at `taps` positions across the blur length, averaged.
  const int taps = opt.motion_blur > 1 ? std::min(opt.motion_blur, 15) : 1;
  std::vector<float> acc(static_cast<std::size_t>(w) * h * 3, 0.0f), cover(static_cast<std::size_t>(w) * h, 0.0f);
  for (int t = 0; t < taps; ++t) {
    const int shift = taps > 1 ? (t * opt.motion_blur) / (taps - 1) - opt.motion_blur / 2 : 0;
    for (int y = 0; y < h; ++y) {
      const double fy = (y + 0.5) / h, vy = (y + 0.5 - cy) / cy;
      for (int x = 0; x < w; ++x) {
        const int mx = x - shift;
        const bool person = mx >= 0 && mx < w && mask.row(y)[mx];
        const double fx = (x + 0.5) / w, vx = (x + 0.5 - cx) / cx;
        double light = (1.0 - 0.7 * g * 0.5 * (fx + fy)) * (1.0 - 0.3 * g * 0.5 * (vx * vx + vy * vy));
        Bgr c;
        if (person) {
          const std::size_t i = static_cast<std::size_t>(y) * w + mx;
          const int part = use_parts && (*parts).row(y)[mx] ? (*parts).row(y)[mx] - 1 : 2;
          const Bgr a = albedo(part, opt);
          const double s = std::min(0.6, opt.spill * (dist[i] <= 4 ? 2.0 : 1.0));
          c = {a.b * ((1 - s) + s * tint.b), a.g * ((1 - s) + s * tint.g), a.r * ((1 - s) + s * tint.r)};
          cover[static_cast<std::size_t>(y) * w + x] += 1.0f;
        } else if (chair_at(opt.prop, x, y)) {
          c = {35, 40, 170};
        } else {
          c = screen;
          light *= shade[static_cast<std::size_t>(y) * w + x];
          if (opt.half_light != 1.0) {  // the screen's own lights, not the person's
            const double d = opt.half_left ? 0.5 * w - (x + 0.5) : (y + 0.5) - 0.5 * h;
            light *= 1.0 + (opt.half_light - 1.0) * std::clamp(0.5 + d / 32.0, 0.0, 1.0);
          }
          if (opt.wrinkles > 0) {
            // Vertical folds of varying width, sharpened towards their creases.
            const double ph = 0.05 * x + 0.9 * std::sin(0.013 * y + 0.002 * x * x / w);
            const double fold = std::pow(0.5 + 0.5 * std::sin(ph), 3.0);
            light *= 1.0 - opt.wrinkles * fold;
          }
          if (opt.markers) {
            const int gx = (x + 40) % 80, gy = (y + 30) % 80;
            const bool cross = (std::abs(gx - 40) <= 1 && std::abs(gy - 40) <= 6) ||
                               (std::abs(gy - 40) <= 1 && std::abs(gx - 40) <= 6);
            if (cross) c = ((x / 80 + y / 80) % 2) ? Bgr{screen.b * 1.6 + 30, screen.g * 1.15 + 20, screen.r * 1.6 + 30}
                                                   : Bgr{screen.b * 0.6, screen.g * 0.7, screen.r * 0.6};
          }
        }
        float* o = &acc[(static_cast<std::size_t>(y) * w + x) * 3];
        o[0] += static_cast<float>(c.b * light), o[1] += static_cast<float>(c.g * light), o[2] += static_cast<float>(c.r * light);
      }
    }
  }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * w + x;
      truth.row(y)[x] = cover[i] * 2 > static_cast<float>(taps) ? 255 : 0;
      for (int k = 0; k < 3; ++k) {
        const double v = acc[3 * i + k] / static_cast<double>(taps) * opt.wb_bgr[k] + noise();
        bgr.row(y)[3 * x + k] = static_cast<std::uint8_t>(std::clamp(std::lround(v), 0L, 255L));
      }
    }
}

FrameView Nv12Image::view() const {
  FrameView f;
  f.format = PixelFormat::NV12;
  f.width = width, f.height = height;
  f.planes[0] = y.data(), f.planes[1] = uv.data();
  f.strides[0] = width, f.strides[1] = 2 * ((width + 1) / 2);
  return f;
}

void bgr_to_nv12(const Image8& bgr, Nv12Image& out) {
  const int w = bgr.width, h = bgr.height, cw = (w + 1) / 2, ch = (h + 1) / 2;
  out.width = w, out.height = h;
  out.y.assign(static_cast<std::size_t>(w) * h, 0);
  out.uv.assign(static_cast<std::size_t>(2 * cw) * ch, 128);
  for (int by = 0; by < ch; ++by)
    for (int bx = 0; bx < cw; ++bx) {
      int su = 0, sv = 0, n = 0;
      for (int y = 2 * by; y < std::min(2 * by + 2, h); ++y)
        for (int x = 2 * bx; x < std::min(2 * bx + 2, w); ++x) {
          const std::uint8_t* p = bgr.row(y) + 3 * x;
          int yy, uu, vv;
          bgr_to_ycbcr(p[0], p[1], p[2], yy, uu, vv);
          out.y[static_cast<std::size_t>(y) * w + x] = static_cast<std::uint8_t>(yy);
          su += uu, sv += vv, ++n;
        }
      out.uv[static_cast<std::size_t>(by) * 2 * cw + 2 * bx] = static_cast<std::uint8_t>((su + n / 2) / n);
      out.uv[static_cast<std::size_t>(by) * 2 * cw + 2 * bx + 1] = static_cast<std::uint8_t>((sv + n / 2) / n);
    }
}

}  // namespace posegraph
