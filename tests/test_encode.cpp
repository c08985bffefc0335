#include "algo/vision/encode.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

using namespace posegraph;

namespace {

std::vector<std::uint16_t> brute_force(const Image8& m, const Rect& b) {
  std::vector<std::uint16_t> out(static_cast<std::size_t>(b.width) * b.height, 65535);
  for (int y = 0; y < b.height; ++y)
    for (int x = 0; x < b.width; ++x) {
      int best = 65535;
      for (int v = 0; v < b.height; ++v)
        for (int u = 0; u < b.width; ++u)
          if (m.row(b.y + v)[b.x + u])
            best = std::min(best, std::max(std::abs(u - x), std::abs(v - y)));
      out[static_cast<std::size_t>(y) * b.width + x] = static_cast<std::uint16_t>(best);
    }
  return out;
}

}  // namespace

TEST(ChessboardDistance, VectorisedWhereItCanBe) {
  // Otherwise the brute-force comparisons below test only the scalar transform (the NEON form
  // runs under qemu-user in the aarch64 cross build's tests).
#if defined(__SSE2__)
  EXPECT_STREQ(chessboard_form(), "sse2");
#elif defined(__aarch64__)
  EXPECT_STREQ(chessboard_form(), "neon");
#else
  EXPECT_STREQ(chessboard_form(), "scalar");
#endif
}

TEST(ChessboardDistance, SinglePixelRings) {
  Image8 m(7, 7, 1, 0);
  m.row(3)[3] = 255;
  m.row(0)[0] = 255;  // outside the box: ignored
  const Rect box{1, 1, 5, 5};
  std::vector<std::uint16_t> d(25, 999);
  chessboard_distance(m, box, d);
  const std::uint16_t expect[25] = {2, 2, 2, 2, 2,  //
                                    2, 1, 1, 1, 2,  //
                                    2, 1, 0, 1, 2,  //
                                    2, 1, 1, 1, 2,  //
                                    2, 2, 2, 2, 2};
  for (int i = 0; i < 25; ++i) EXPECT_EQ(d[i], expect[i]) << i;
}

TEST(ChessboardDistance, CornerPixelAndEmptyBox) {
  Image8 m(4, 3, 1, 0);
  m.row(2)[3] = 1;  // any non-zero value is silhouette
  std::vector<std::uint16_t> d(12);
  chessboard_distance(m, Rect{0, 0, 4, 3}, d);
  const std::uint16_t expect[12] = {3, 2, 2, 2, 3, 2, 1, 1, 3, 2, 1, 0};
  for (int i = 0; i < 12; ++i) EXPECT_EQ(d[i], expect[i]) << i;
  // No silhouette in the box: everything saturates.
  chessboard_distance(m, Rect{0, 0, 2, 2}, d);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(d[i], 65535);
}

TEST(ChessboardDistance, MatchesBruteForceOnRandomMasks) {
  std::mt19937 rng(42);
  for (int trial = 0; trial < 60; ++trial) {
    const int w = 1 + static_cast<int>(rng() % 30), h = 1 + static_cast<int>(rng() % 30);
    const double density = trial % 3 == 0 ? 0.01 : (trial % 3 == 1 ? 0.1 : 0.5);
    Image8 m(w + 4, h + 4, 1, 0);
    std::bernoulli_distribution on(density);
    for (auto& v : m.data) v = on(rng) ? 255 : 0;
    const Rect box{2, 2, w, h};
    std::vector<std::uint16_t> d(static_cast<std::size_t>(w) * h);
    chessboard_distance(m, box, d);
    EXPECT_EQ(d, brute_force(m, box)) << "trial " << trial << " " << w << "x" << h;
  }
}

// Boxes wide enough for the eight-pixel vector path (its row ends, tails and carries), with
// sparse and dense silhouettes, some touching the box's edges only.
TEST(ChessboardDistance, MatchesBruteForceOnWiderMasks) {
  std::mt19937 rng(9);
  for (int trial = 0; trial < 24; ++trial) {
    const int w = 7 + static_cast<int>(rng() % 60), h = 1 + static_cast<int>(rng() % 40);
    const double density = trial % 4 == 0 ? 0.002 : (trial % 4 == 1 ? 0.02 : (trial % 4 == 2 ? 0.3 : 0.8));
    Image8 m(w + 9, h + 3, 1, 0);
    std::bernoulli_distribution on(density);
    for (auto& v : m.data) v = on(rng) ? 255 : 0;
    const Rect box{trial % 5, 1, w, h};
    std::vector<std::uint16_t> d(static_cast<std::size_t>(w) * h);
    chessboard_distance(m, box, d);
    EXPECT_EQ(d, brute_force(m, box)) << "trial " << trial << " " << w << "x" << h;
  }
  // One pixel in a corner of a wide box: distances up to the far corner.
  Image8 m(130, 50, 1, 0);
  m.row(49)[129] = 255;
  std::vector<std::uint16_t> d(130 * 50);
  chessboard_distance(m, Rect{0, 0, 130, 50}, d);
  EXPECT_EQ(d, brute_force(m, Rect{0, 0, 130, 50}));
  EXPECT_EQ(d[0], 129);
  // No silhouette in a wide box: everything saturates.
  Image8 e(40, 20, 1, 0);
  chessboard_distance(e, Rect{0, 0, 40, 20}, d);
  for (int i = 0; i < 800; ++i) ASSERT_EQ(d[i], 65535) << i;
}

TEST(ResizeBilinear, ConstantStaysConstant) {
  std::vector<std::uint16_t> src(37 * 23, 417);
  std::vector<float> dst(32 * 48, -1.0f);
  resize_bilinear(src, 37, 23, dst, 32, 48);
  for (float v : dst) EXPECT_FLOAT_EQ(v, 417.0f);
  std::vector<float> small(5 * 3);
  resize_bilinear(src, 37, 23, small, 5, 3);
  for (float v : small) EXPECT_FLOAT_EQ(v, 417.0f);
}

TEST(ResizeBilinear, RampStaysLinearWithAlignedCentres) {
  // src(x, y) = 3x + 5y on 20 x 10.
  const int w = 20, h = 10;
  std::vector<std::uint16_t> src(w * h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) src[y * w + x] = static_cast<std::uint16_t>(3 * x + 5 * y);
  for (auto [dw, dh] : {std::pair{32, 48}, std::pair{7, 4}, std::pair{20, 10}}) {
    std::vector<float> dst(dw * dh);
    resize_bilinear(src, w, h, dst, dw, dh);
    for (int y = 0; y < dh; ++y)
      for (int x = 0; x < dw; ++x) {
        const double sx = std::clamp((x + 0.5) * w / dw - 0.5, 0.0, w - 1.0);
        const double sy = std::clamp((y + 0.5) * h / dh - 0.5, 0.0, h - 1.0);
        EXPECT_NEAR(dst[y * dw + x], 3 * sx + 5 * sy, 1e-3)
            << dw << "x" << dh << " " << x << "," << y;
      }
  }
  // Halving: each output is the mean of two neighbours.
  std::vector<std::uint16_t> row = {0, 2, 4, 6, 8, 10, 12, 14};
  std::vector<float> half(4);
  resize_bilinear(row, 8, 1, half, 4, 1);
  EXPECT_FLOAT_EQ(half[0], 1.0f);
  EXPECT_FLOAT_EQ(half[1], 5.0f);
  EXPECT_FLOAT_EQ(half[3], 13.0f);
}

namespace {

Image8 blob_mask(int w, int h, Rect r) {
  Image8 m(w, h, 1, 0);
  for (int y = r.y; y < r.y + r.height; ++y)
    for (int x = r.x; x < r.x + r.width; ++x) {
      // An ellipse inside r plus a stick: not a plain rectangle.
      const double u = (x + 0.5 - r.x - r.width / 2.0) / (r.width / 2.0);
      const double v = (y + 0.5 - r.y - r.height / 2.0) / (r.height / 2.0);
      if (u * u + v * v <= 1.0 || (std::abs(u) < 0.1)) m.row(y)[x] = 255;
    }
  return m;
}

}  // namespace

TEST(SilhouetteEncoder, QuantisedMatchesFloat) {
  const CanonicalSize cs{32, 48};
  SilhouetteEncoder enc(cs, 640, 480);
  const Rect box{200, 100, 90, 250};
  const Image8 m = blob_mask(640, 480, box);
  std::vector<float> f(cs.pixels());
  std::vector<std::uint8_t> q(cs.pixels());
  ASSERT_TRUE(enc.encode(m, box, f, q));
  const float mx = *std::max_element(f.begin(), f.end());
  EXPECT_GT(mx, 5.0f);
  EXPECT_EQ(*std::max_element(q.begin(), q.end()), 255);
  for (int i = 0; i < cs.pixels(); ++i) {
    EXPECT_GE(f[i], 0.0f);
    EXPECT_EQ(q[i], static_cast<int>(std::lround(f[i] * 255.0 / mx))) << i;
  }
  // The centre of the ellipse is silhouette (0); a box corner is far from it.
  EXPECT_EQ(f[24 * 32 + 16], 0.0f);
  EXPECT_GT(f[0], 3.0f);
  // It equals distance-then-resize done by hand.
  std::vector<std::uint16_t> d(static_cast<std::size_t>(box.width) * box.height);
  chessboard_distance(m, box, d);
  std::vector<float> ref(cs.pixels());
  resize_bilinear(d, box.width, box.height, ref, cs.width, cs.height);
  EXPECT_EQ(ref, f);
}

TEST(SilhouetteEncoder, FullSilhouetteGivesZeros) {
  Image8 m(50, 50, 1, 255);
  SilhouetteEncoder enc({8, 12}, 50, 50);
  std::vector<float> f(96, 7.0f);
  std::vector<std::uint8_t> q(96, 7);
  ASSERT_TRUE(enc.encode(m, Rect{10, 10, 20, 30}, f, q));
  for (float v : f) EXPECT_EQ(v, 0.0f);
  for (std::uint8_t v : q) EXPECT_EQ(v, 0);
}

TEST(SilhouetteEncoder, RejectsBadBoxesAndBuffers) {
  Image8 m(64, 48, 1, 0);
  m.row(10)[10] = 255;
  SilhouetteEncoder enc({8, 12}, 40, 40);
  std::vector<float> f(96);
  std::vector<std::uint8_t> q(96);
  EXPECT_TRUE(enc.encode(m, Rect{0, 0, 20, 20}, f, q));
  EXPECT_FALSE(enc.encode(m, Rect{}, f, q));
  EXPECT_FALSE(enc.encode(m, Rect{5, 5, 0, 10}, f, q));
  EXPECT_FALSE(enc.encode(m, Rect{-1, 0, 10, 10}, f, q));
  EXPECT_FALSE(enc.encode(m, Rect{60, 0, 10, 10}, f, q));  // past the right edge
  EXPECT_FALSE(enc.encode(m, Rect{0, 40, 10, 10}, f, q));  // past the bottom
  EXPECT_FALSE(enc.encode(m, Rect{0, 0, 41, 10}, f, q));   // wider than max_width
  EXPECT_FALSE(enc.encode(m, Rect{0, 0, 10, 10}, std::span<float>(f).first(95), q));
  EXPECT_FALSE(enc.encode(m, Rect{0, 0, 10, 10}, f, std::span<std::uint8_t>(q).first(10)));
  Image8 rgb(64, 48, 3, 0);
  EXPECT_FALSE(enc.encode(rgb, Rect{0, 0, 10, 10}, f, q));
  EXPECT_EQ(enc.size(), (CanonicalSize{8, 12}));
}

