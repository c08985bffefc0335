#include "algo/vision/setup_check.h"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>

namespace posegraph {

void SetupFindings::add(Level level, const char* fmt, ...) noexcept {
  if (count >= kMaxLines) return;
  Line& l = lines[static_cast<std::size_t>(count++)];
  l.level = level;
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(l.text, sizeof l.text, fmt, ap);
  va_end(ap);
}

int SetupFindings::count_of(Level level) const noexcept {
  int n = 0;
  for (int i = 0; i < count; ++i) n += lines[static_cast<std::size_t>(i)].level == level;
  return n;
}

const char* SetupFindings::first(Level level) const noexcept {
  for (int i = 0; i < count; ++i)
    if (lines[static_cast<std::size_t>(i)].level == level) return lines[static_cast<std::size_t>(i)].text;
  return nullptr;
}

void pixel_ycbcr(const FrameView& f, int x, int y, int& yy, int& u, int& v) noexcept {
  if (f.format == PixelFormat::BGR24 || f.format == PixelFormat::RGB24) {
    const std::uint8_t* p = f.planes[0] + static_cast<std::size_t>(y) * f.strides[0] + 3 * x;
    const int ib = f.format == PixelFormat::BGR24 ? 0 : 2;
    bgr_to_ycbcr(p[ib], p[1], p[2 - ib], yy, u, v);
    return;
  }
  yy = f.planes[0][static_cast<std::size_t>(y) * f.strides[0] + x];
  const std::uint8_t* c = f.planes[1] + static_cast<std::size_t>(y >> 1) * f.strides[1];
  if (f.format == PixelFormat::NV12) {
    u = c[2 * (x >> 1)], v = c[2 * (x >> 1) + 1];
  } else {
    u = c[x >> 1], v = f.planes[2][static_cast<std::size_t>(y >> 1) * f.strides[2] + (x >> 1)];
  }
}

double screen_likeness(const ScreenModel& s, int y, int u, int v) noexcept {
  const double su = s.u - 128.0, sv = s.v - 128.0, len = std::hypot(su, sv);
  if (len < 1 || s.saturation <= 0) return 0;
  const double along = ((u - 128.0) * su + (v - 128.0) * sv) / len;
  return along / std::max(y - 16, 8) / s.saturation;
}

namespace {
constexpr double kScreenLike = 0.6;    // a pixel this screen-like is visible screen
constexpr double kShadowLuma = 0.6;    // ... and a shadow when darker than this share of the screen's luma
constexpr double kSurePerson = 0.30;   // the key's sure-person limit (segment.cpp)
}  // namespace

EmptySceneCheck::EmptySceneCheck(int width, int height) : w_(width), h_(height), unkeyed_(width, height, 1, 0) {}

void EmptySceneCheck::reset() noexcept {
  std::fill(unkeyed_.data.begin(), unkeyed_.data.end(), std::uint8_t{0});
  screen_ = {};
  frames_ = bad_ = 0;
  unkeyed_px_ = shadow_px_ = screen_px_ = 0;
}

void EmptySceneCheck::add(const FrameView& f, const Segmenter& seg, const Silhouette& sil) noexcept {
  if (f.width != w_ || f.height != h_ || sil.status == SegmentStatus::WrongFrame) return;
  ++frames_;
  if (sil.status == SegmentStatus::BadFrame) {
    ++bad_;
    return;
  }
  if (!screen_.valid && seg.screen().valid) {
    // The first frame with a screen sets the model and is the one the shadows are measured on.
    screen_ = seg.screen();
    for (int y = 0; y < h_; ++y)
      for (int x = 0; x < w_; ++x) {
        int yy, u, v;
        pixel_ycbcr(f, x, y, yy, u, v);
        if (screen_likeness(screen_, yy, u, v) < kScreenLike) continue;
        ++screen_px_;
        shadow_px_ += yy - 16 < kShadowLuma * (screen_.y - 16);
      }
  }
  if (sil.status == SegmentStatus::Person && sil.mask.width == w_ && sil.mask.height == h_) {
    const Rect& b = sil.box;
    for (int y = b.y; y < b.y + b.height; ++y) {
      const std::uint8_t* m = sil.mask.row(y);
      std::uint8_t* u = unkeyed_.row(y);
      for (int x = b.x; x < b.x + b.width; ++x)
        if (m[x] && !u[x]) u[x] = 255, ++unkeyed_px_;
    }
  }
}

double EmptySceneCheck::unkeyed_share() const noexcept {
  return static_cast<double>(unkeyed_px_) / (static_cast<double>(w_) * h_);
}

double EmptySceneCheck::shadow_share() const noexcept {
  return screen_px_ ? static_cast<double>(shadow_px_) / static_cast<double>(screen_px_) : 0.0;
}

void EmptySceneCheck::report(SetupFindings& out) const noexcept {
  using L = SetupFindings::Level;
  if (!screen_.valid) {
    out.add(L::Unusable,
            "no keying screen found in the empty scene (%d of %d frames unusable: black, saturated or no green/blue "
            "screen)",
            bad_, frames_);
    return;
  }
  out.add(L::Info, "screen: Y %d, chroma (%d, %d)", screen_.y, screen_.u, screen_.v);
  out.add(L::Info, "shadow area: %.1f%% of the visible screen is much darker than the screen", 100 * shadow_share());
  out.add(L::Info, "unkeyed in the empty scene: %.1f%% of the frame", 100 * unkeyed_share());
  if (shadow_share() > 0.15)
    out.add(L::Warning, "shadows on %.1f%% of the screen: light the screen more evenly", 100 * shadow_share());
  if (unkeyed_share() > 0.02)
    out.add(L::Warning,
            "%.1f%% of the empty scene does not key (objects, lights, unlit cloth): the plate learns them; "
            "[segment] ignore for what moves",
            100 * unkeyed_share());
}

void check_person(const FrameView& f, const Silhouette& person, const ScreenModel& screen,
                  const PersonCheckOptions& opt, SetupFindings& out) noexcept {
  using L = SetupFindings::Level;
  if (person.status != SegmentStatus::Person || person.box.empty()) {
    out.add(L::Unusable, "no person found in the T-stance frames");
    return;
  }
  const Rect& b = person.box;
  // Key margin and spill: how screen-like the person's pixels are, as a histogram (no sort,
  // no allocation) over [-2, 3) in steps of 1/200.
  constexpr int kBins = 1000;
  constexpr double kLo = -2.0, kStep = 0.005;
  std::array<int, kBins> hist{};
  long n = 0, spill = 0;
  for (int y = b.y; y < b.y + b.height; ++y) {
    const std::uint8_t* m = person.mask.row(y);
    for (int x = b.x; x < b.x + b.width; ++x) {
      if (!m[x]) continue;
      int yy, u, v;
      pixel_ycbcr(f, x, y, yy, u, v);
      const double like = screen.valid ? screen_likeness(screen, yy, u, v) : 0.0;
      const int bin = std::clamp(static_cast<int>(std::floor((like - kLo) / kStep)), 0, kBins - 1);
      ++hist[static_cast<std::size_t>(bin)];
      ++n;
      spill += like >= kSurePerson;
    }
  }
  double p95 = 0;
  for (long seen = 0, want = n * 95 / 100 + 1, i = 0; i < kBins; ++i) {
    seen += hist[static_cast<std::size_t>(i)];
    if (seen >= want) {
      p95 = kLo + (static_cast<double>(i) + 1) * kStep;
      break;
    }
  }
  const double spill_share = n ? static_cast<double>(spill) / static_cast<double>(n) : 0.0;
  out.add(L::Info, "key margin: the person's most screen-like 5%% reach %.2f of the screen's saturation (margin %.2f)",
          p95, 1 - p95);
  out.add(L::Info, "spill: %.1f%% of the person's pixels are screen-hued beyond the sure-person limit",
          100 * spill_share);
  if (opt.key_iou >= 0) out.add(L::Info, "key alone against key with plate: silhouette IoU %.3f", opt.key_iou);
  if (1 - p95 < 0.3) out.add(L::Warning, "small key margin (%.2f): clothing close to the screen's colour", 1 - p95);
  if (spill_share > 0.05)
    out.add(L::Warning, "green spill on %.1f%% of the person: more distance to the screen or less fill light on it",
            100 * spill_share);
  if (opt.key_iou >= 0 && opt.key_iou < 0.85)
    out.add(L::Warning, "without the plate the silhouette differs a lot (IoU %.3f): keep the plate valid", opt.key_iou);
  // Fits with margin.
  const int left = b.x, top = b.y, right = f.width - (b.x + b.width), bottom = f.height - (b.y + b.height);
  const int least = std::min({left, top, right, bottom});
  out.add(L::Info, "person box %dx%d px, nearest border %d px", b.width, b.height, least);
  if (least < opt.margin) {
    const char* side = least == left ? "left" : least == right ? "right" : least == top ? "top" : "bottom";
    out.add(L::Unusable, "the person comes within %d px of the %s border (need %d): move the camera back or zoom out",
            least, side, opt.margin);
  }
  // Apparent size and foot line against the camera file.
  const Rect& e = opt.expected;
  if (!e.empty()) {
    const double ratio = static_cast<double>(b.height) / e.height;
    const int foot = b.y + b.height, efoot = e.y + e.height;
    out.add(L::Info, "apparent height %.2f x the camera file's standard body; foot line y %d (expected %d)", ratio, foot,
            efoot);
    if (ratio < 0.7 || ratio > 1.4)
      out.add(L::Unusable,
              "apparent size %.2f x what the camera file predicts: the camera file does not match the camera's "
              "placement",
              ratio);
    else if (ratio < 0.85 || ratio > 1.18)
      out.add(L::Warning, "apparent size %.2f x what the camera file predicts: check the camera's distance and focal length",
              ratio);
    if (std::abs(foot - efoot) > 0.1 * e.height)
      out.add(L::Warning, "foot line %d px from the camera file's (y %d): check the camera's height and tilt",
              foot - efoot, efoot);
  }
}

}  // namespace posegraph
