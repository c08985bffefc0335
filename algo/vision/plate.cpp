#include "algo/vision/plate.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>

namespace posegraph {
namespace {

constexpr char kMagic[8] = {'P', 'G', 'P', 'L', 'A', 'T', 'E', '1'};

std::uint32_t fnv1a(const std::uint8_t* p, std::size_t n) {
  std::uint32_t h = 2166136261u;
  for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 16777619u;
  return h;
}

void put32(std::vector<std::uint8_t>& b, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) b.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
std::uint32_t get32(const std::uint8_t* p) {
  return p[0] | (p[1] << 8) | (p[2] << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}

}  // namespace

void CleanPlate::derive_blocks() {
  const int cw = (w_ + 1) / 2, ch = (h_ + 1) / 2;
  by_.assign(static_cast<std::size_t>(cw) * ch, 0);
  for (int by = 0; by < ch; ++by)
    for (int bx = 0; bx < cw; ++bx) {
      const int x0 = 2 * bx, y0 = 2 * by, x1 = std::min(x0 + 1, w_ - 1), y1 = std::min(y0 + 1, h_ - 1);
      auto at = [&](int x, int y) { return ym_[static_cast<std::size_t>(y) * w_ + x]; };
      by_[static_cast<std::size_t>(by) * cw + bx] =
          static_cast<std::uint8_t>((at(x0, y0) + at(x1, y0) + at(x0, y1) + at(x1, y1) + 2) >> 2);
    }
}

Status CleanPlate::save(const std::string& path) const {
  if (empty()) return Error{path + ": no plate to write"};
  std::vector<std::uint8_t> b(kMagic, kMagic + 8);
  put32(b, kVersion);
  put32(b, static_cast<std::uint32_t>(w_));
  put32(b, static_cast<std::uint32_t>(h_));
  put32(b, static_cast<std::uint32_t>(frames_));
  put32(b, static_cast<std::uint32_t>(screen_.u));
  put32(b, static_cast<std::uint32_t>(screen_.v));
  put32(b, static_cast<std::uint32_t>(screen_.y));
  float sat = static_cast<float>(screen_.saturation);
  std::uint32_t sbits;
  std::memcpy(&sbits, &sat, 4);
  put32(b, sbits);
  put32(b, screen_.valid ? 1u : 0u);
  for (const auto* plane : {&ym_, &ys_, &um_, &vm_, &cs_}) b.insert(b.end(), plane->begin(), plane->end());
  put32(b, fnv1a(b.data(), b.size()));
  // Write beside, then rename: never a half-written plate under the real name.
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) return Error{tmp + ": cannot open for writing"};
    f.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
    if (!f.flush()) return Error{tmp + ": write failed"};
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    return Error{path + ": cannot rename " + tmp + " to it"};
  }
  return {};
}

Result<CleanPlate> CleanPlate::load(const std::string& path, int expect_w, int expect_h) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return Error{path + ": cannot open"};
  const std::vector<std::uint8_t> b((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  constexpr std::size_t kHeader = 8 + 4 * 9;
  if (b.size() < kHeader + 4 || std::memcmp(b.data(), kMagic, 8) != 0)
    return Error{path + ": not a clean plate file (bad magic or too short)"};
  const std::uint32_t version = get32(b.data() + 8);
  if (version != kVersion)
    return Error{path + ": plate version " + std::to_string(version) + ", this build reads version " +
                 std::to_string(kVersion)};
  const std::uint32_t w = get32(b.data() + 12), h = get32(b.data() + 16);
  if (w == 0 || h == 0 || w > 16384 || h > 16384) return Error{path + ": bad plate size"};
  if (expect_w > 0 && (static_cast<int>(w) != expect_w || static_cast<int>(h) != expect_h))
    return Error{path + ": plate is " + std::to_string(w) + "x" + std::to_string(h) + ", the camera is " +
                 std::to_string(expect_w) + "x" + std::to_string(expect_h)};
  const std::size_t px = static_cast<std::size_t>(w) * h, bl = static_cast<std::size_t>((w + 1) / 2) * ((h + 1) / 2);
  if (b.size() != kHeader + 2 * px + 3 * bl + 4)
    return Error{path + ": plate size " + std::to_string(b.size()) + " bytes, expected " +
                 std::to_string(kHeader + 2 * px + 3 * bl + 4)};
  if (fnv1a(b.data(), b.size() - 4) != get32(b.data() + b.size() - 4)) return Error{path + ": checksum mismatch"};
  CleanPlate p;
  p.w_ = static_cast<int>(w), p.h_ = static_cast<int>(h);
  p.frames_ = static_cast<int>(get32(b.data() + 20));
  p.screen_.u = static_cast<int>(get32(b.data() + 24));
  p.screen_.v = static_cast<int>(get32(b.data() + 28));
  p.screen_.y = static_cast<int>(get32(b.data() + 32));
  const std::uint32_t sbits = get32(b.data() + 36);
  float sat;
  std::memcpy(&sat, &sbits, 4);
  p.screen_.saturation = sat;
  p.screen_.valid = get32(b.data() + 40) != 0;
  const std::uint8_t* q = b.data() + kHeader;
  auto take = [&](std::vector<std::uint8_t>& v, std::size_t n) {
    v.assign(q, q + n);
    q += n;
  };
  take(p.ym_, px);
  take(p.ys_, px);
  take(p.um_, bl);
  take(p.vm_, bl);
  take(p.cs_, bl);
  p.derive_blocks();
  return p;
}

PlateBuilder::PlateBuilder(int width, int height)
    : w_(std::max(width, 0)),
      h_(std::max(height, 0)),
      cw_((w_ + 1) / 2),
      ch_((h_ + 1) / 2),
      ysum_(static_cast<std::size_t>(w_) * h_),
      ysq_(ysum_.size()),
      usum_(static_cast<std::size_t>(cw_) * ch_),
      vsum_(usum_.size()),
      csq_(usum_.size()),
      seg_(w_, h_) {
  sil_.mask = Image8(w_, h_, 1);
}

bool PlateBuilder::add(const FrameView& f) noexcept {
  if (w_ == 0 || f.width != w_ || f.height != h_ || !f.planes[0]) return false;
  const bool rgb = f.format == PixelFormat::BGR24 || f.format == PixelFormat::RGB24;
  if (!rgb && f.format != PixelFormat::YUV420 && f.format != PixelFormat::NV12) return false;
  if (rgb ? f.strides[0] < 3 * w_ : (!f.planes[1] || (f.format == PixelFormat::YUV420 && !f.planes[2])))
    return false;
  seg_.segment(f, sil_);  // for the screen model only
  last_screen_ = seg_.screen();
  const int ib = f.format == PixelFormat::BGR24 ? 0 : 2;
  for (int by = 0; by < ch_; ++by)
    for (int bx = 0; bx < cw_; ++bx) {
      int su = 0, sv = 0, n = 0;
      for (int y = 2 * by; y < std::min(2 * by + 2, h_); ++y)
        for (int x = 2 * bx; x < std::min(2 * bx + 2, w_); ++x) {
          int yy, uu, vv;
          if (rgb) {
            const std::uint8_t* p = f.planes[0] + static_cast<std::size_t>(y) * f.strides[0] + 3 * x;
            bgr_to_ycbcr(p[ib], p[1], p[2 - ib], yy, uu, vv);
          } else {
            yy = f.planes[0][static_cast<std::size_t>(y) * f.strides[0] + x];
            const std::uint8_t* c = f.planes[1] + static_cast<std::size_t>(by) * f.strides[1];
            if (f.format == PixelFormat::NV12)
              uu = c[2 * bx], vv = c[2 * bx + 1];
            else
              uu = c[bx], vv = f.planes[2][static_cast<std::size_t>(by) * f.strides[2] + bx];
          }
          const std::size_t i = static_cast<std::size_t>(y) * w_ + x;
          ysum_[i] += static_cast<std::uint32_t>(yy);
          ysq_[i] += static_cast<std::uint32_t>(yy * yy);
          su += uu, sv += vv, ++n;
        }
      const std::size_t b = static_cast<std::size_t>(by) * cw_ + bx;
      const int mu = (su + n / 2) / n, mv = (sv + n / 2) / n;
      usum_[b] += static_cast<std::uint32_t>(mu);
      vsum_[b] += static_cast<std::uint32_t>(mv);
      csq_[b] += static_cast<std::uint32_t>(mu * mu + mv * mv);
    }
  ++n_;
  return true;
}

Result<CleanPlate> PlateBuilder::finish() const {
  if (n_ == 0) return Error{"clean plate: no frames of the empty scene"};
  CleanPlate p;
  p.w_ = w_, p.h_ = h_, p.frames_ = n_;
  p.screen_ = last_screen_;
  p.ym_.resize(ysum_.size());
  p.ys_.resize(ysum_.size());
  const double n = n_;
  for (std::size_t i = 0; i < ysum_.size(); ++i) {
    const double m = ysum_[i] / n, var = std::max(0.0, ysq_[i] / n - m * m);
    p.ym_[i] = static_cast<std::uint8_t>(std::lround(m));
    p.ys_[i] = static_cast<std::uint8_t>(std::min(255L, std::lround(std::sqrt(var))));
  }
  p.um_.resize(usum_.size());
  p.vm_.resize(usum_.size());
  p.cs_.resize(usum_.size());
  for (std::size_t i = 0; i < usum_.size(); ++i) {
    const double mu = usum_[i] / n, mv = vsum_[i] / n;
    const double var = std::max(0.0, csq_[i] / n - mu * mu - mv * mv);
    p.um_[i] = static_cast<std::uint8_t>(std::lround(mu));
    p.vm_[i] = static_cast<std::uint8_t>(std::lround(mv));
    p.cs_[i] = static_cast<std::uint8_t>(std::min(255L, std::lround(std::sqrt(var))));
  }
  p.derive_blocks();
  return p;
}

Result<Image8> load_ignore_mask(const std::string& path, int width, int height) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{path + ": cannot open the ignore mask"};
  // Header: "P5", width, height, maxval, whitespace-separated ('#' comments), one byte of
  // whitespace, then the pixels.
  std::string magic;
  in >> magic;
  if (magic != "P5") return Error{path + ": not a binary PGM (P5) image"};
  long v[3] = {0, 0, 0};
  for (long& x : v) {
    in >> std::ws;
    while (in.peek() == '#') {
      std::string comment;
      std::getline(in, comment);
      in >> std::ws;
    }
    if (!(in >> x)) return Error{path + ": PGM header is truncated or not a number"};
  }
  if (v[2] < 1 || v[2] > 255) return Error{path + ": PGM maxval " + std::to_string(v[2]) + " (8-bit masks only)"};
  if (v[0] != width || v[1] != height)
    return Error{path + ": ignore mask is " + std::to_string(v[0]) + "x" + std::to_string(v[1]) + ", the camera is " +
                 std::to_string(width) + "x" + std::to_string(height)};
  in.get();  // the single whitespace byte after maxval
  Image8 m(width, height, 1, 0);
  in.read(reinterpret_cast<char*>(m.data.data()), static_cast<std::streamsize>(m.data.size()));
  if (in.gcount() != static_cast<std::streamsize>(m.data.size()))
    return Error{path + ": PGM pixel data is truncated"};
  for (auto& p : m.data) p = p ? 255 : 0;
  return m;
}

}  // namespace posegraph
