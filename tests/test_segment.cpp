#include "algo/vision/segment.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <vector>

#include "algo/offline/render.h"
#include "algo/offline/scene.h"
#include "test_body.h"

using namespace posegraph;

namespace {

Skeleton person() { return test::cmu_person(false); }
using test::rest_points;

double iou(const Image8& a, const Image8& b) {
  long inter = 0, uni = 0;
  for (std::size_t i = 0; i < a.data.size(); ++i) {
    const bool x = a.data[i] != 0, y = b.data[i] != 0;
    inter += x && y;
    uni += x || y;
  }
  return uni ? static_cast<double>(inter) / static_cast<double>(uni) : 1.0;
}

Rect bbox(const Image8& m) {
  int x0 = m.width, y0 = m.height, x1 = -1, y1 = -1;
  for (int y = 0; y < m.height; ++y)
    for (int x = 0; x < m.width; ++x)
      if (m.row(y)[x])
        x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
  return x1 < 0 ? Rect{} : Rect{x0, y0, x1 - x0 + 1, y1 - y0 + 1};
}

int count(const Image8& m) {
  return static_cast<int>(
      std::count_if(m.data.begin(), m.data.end(), [](std::uint8_t v) { return v != 0; }));
}

// I420 planes of a BGR image, through OpenCV.
struct Yuv {
  int w = 0, h = 0;
  std::vector<std::uint8_t> y, u, v, uv;  // uv: NV12 interleaved
  FrameView i420() const {
    FrameView f;
    f.format = PixelFormat::YUV420;
    f.width = w, f.height = h;
    f.planes[0] = y.data(), f.planes[1] = u.data(), f.planes[2] = v.data();
    f.strides[0] = w, f.strides[1] = w / 2, f.strides[2] = w / 2;
    return f;
  }
  FrameView nv12() const {
    FrameView f;
    f.format = PixelFormat::NV12;
    f.width = w, f.height = h;
    f.planes[0] = y.data(), f.planes[1] = uv.data();
    f.strides[0] = w, f.strides[1] = w;
    return f;
  }
};

Yuv to_yuv(const Image8& bgr) {
  cv::Mat src(bgr.height, bgr.width, CV_8UC3, const_cast<std::uint8_t*>(bgr.data.data()));
  cv::Mat i420;
  cv::cvtColor(src, i420, cv::COLOR_BGR2YUV_I420);
  Yuv out;
  out.w = bgr.width, out.h = bgr.height;
  const std::size_t ys = static_cast<std::size_t>(out.w) * out.h, cs = ys / 4;
  const std::uint8_t* p = i420.ptr<std::uint8_t>();
  out.y.assign(p, p + ys);
  out.u.assign(p + ys, p + ys + cs);
  out.v.assign(p + ys + cs, p + ys + 2 * cs);
  out.uv.resize(2 * cs);
  for (std::size_t i = 0; i < cs; ++i) out.uv[2 * i] = out.u[i], out.uv[2 * i + 1] = out.v[i];
  return out;
}

class SegmentTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const Skeleton s = person();
    const BodyModel model(s);
    SilhouetteRenderer(model, CameraModel{}).render(rest_points(s), truth, &parts);
    opt.gradient = 0.5;
    opt.noise_sigma = 6;
    compose_green_screen(truth, &parts, opt, frame);
  }
  Image8 truth, parts, frame;
  GreenScreenOptions opt;
};

}  // namespace

TEST_F(SegmentTest, CleanRenderedFrame) {
  ASSERT_GT(count(truth), 5000);
  Segmenter seg(640, 480);
  Silhouette sil;
  ASSERT_TRUE(seg.segment(frame.view_bgr(), sil));
  EXPECT_GE(iou(sil.mask, truth), 0.97);
  EXPECT_EQ(sil.area, count(sil.mask));
  EXPECT_EQ(sil.box, bbox(sil.mask));
  const Rect tb = bbox(truth);
  EXPECT_NEAR(sil.box.x, tb.x, 2);
  EXPECT_NEAR(sil.box.y, tb.y, 2);
  EXPECT_NEAR(sil.box.width, tb.width, 3);
  EXPECT_NEAR(sil.box.height, tb.height, 3);
  for (std::uint8_t v : sil.mask.data) ASSERT_TRUE(v == 0 || v == 255);
  // The gap between the legs touches the box border: it is background, not a hole.
  const int knee_y = tb.y + tb.height * 80 / 100;
  EXPECT_EQ(truth.row(knee_y)[320], 0);
  EXPECT_EQ(sil.mask.row(knee_y)[320], 0);

  // Steady state: the output buffer is reused.
  const std::uint8_t* buf = sil.mask.data.data();
  ASSERT_TRUE(seg.segment(frame.view_bgr(), sil));
  EXPECT_EQ(buf, sil.mask.data.data());
}

TEST_F(SegmentTest, RgbOrderGivesTheSameMask) {
  Image8 rgb = frame;
  for (std::size_t i = 0; i < rgb.data.size(); i += 3) std::swap(rgb.data[i], rgb.data[i + 2]);
  FrameView v = rgb.view_bgr();
  v.format = PixelFormat::RGB24;
  Segmenter seg(640, 480);
  Silhouette a, b;
  ASSERT_TRUE(seg.segment(frame.view_bgr(), a));
  ASSERT_TRUE(seg.segment(v, b));
  EXPECT_EQ(a.mask.data, b.mask.data);
}

TEST_F(SegmentTest, SurvivesJpegRoundTrip) {
  cv::Mat src(frame.height, frame.width, CV_8UC3, frame.data.data());
  std::vector<std::uint8_t> jpg;
  ASSERT_TRUE(cv::imencode(".jpg", src, jpg, {cv::IMWRITE_JPEG_QUALITY, 75}));
  cv::Mat dec = cv::imdecode(jpg, cv::IMREAD_COLOR);
  ASSERT_EQ(dec.cols, 640);
  ASSERT_TRUE(dec.isContinuous());
  Image8 img(640, 480, 3);
  std::memcpy(img.data.data(), dec.data, img.data.size());
  Segmenter seg(640, 480);
  Silhouette sil;
  ASSERT_TRUE(seg.segment(img.view_bgr(), sil));
  EXPECT_GE(iou(sil.mask, truth), 0.97);
}

TEST_F(SegmentTest, YuvFormatsAgreeWithBgr) {
  const Yuv yuv = to_yuv(frame);
  // The NV12 planes decode to the same picture as the I420 ones.
  {
    cv::Mat nv(480 * 3 / 2, 640, CV_8UC1), i4(480 * 3 / 2, 640, CV_8UC1);
    std::memcpy(nv.data, yuv.y.data(), yuv.y.size());
    std::memcpy(nv.data + yuv.y.size(), yuv.uv.data(), yuv.uv.size());
    std::memcpy(i4.data, yuv.y.data(), yuv.y.size());
    std::memcpy(i4.data + yuv.y.size(), yuv.u.data(), yuv.u.size());
    std::memcpy(i4.data + yuv.y.size() + yuv.u.size(), yuv.v.data(), yuv.v.size());
    cv::Mat a, b;
    cv::cvtColor(nv, a, cv::COLOR_YUV2BGR_NV12);
    cv::cvtColor(i4, b, cv::COLOR_YUV2BGR_I420);
    ASSERT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
  }
  Segmenter seg(640, 480);
  Silhouette a, b;
  ASSERT_TRUE(seg.segment(yuv.i420(), a));
  ASSERT_TRUE(seg.segment(yuv.nv12(), b));
  EXPECT_GE(iou(a.mask, truth), 0.97);
  EXPECT_GE(iou(b.mask, truth), 0.97);
  EXPECT_EQ(a.mask.data, b.mask.data);
  EXPECT_EQ(a.box, b.box);
}

TEST_F(SegmentTest, KeepsLargestComponentOnly) {
  // Specks and a larger non-green blob elsewhere.
  auto paint = [&](int x0, int y0, int size) {
    for (int y = y0; y < y0 + size; ++y)
      for (int x = x0; x < x0 + size; ++x) {
        std::uint8_t* p = frame.row(y) + 3 * x;
        p[0] = 60, p[1] = 60, p[2] = 160;
      }
  };
  paint(20, 20, 2);
  paint(600, 40, 3);
  paint(50, 400, 4);
  paint(560, 420, 30);  // 900 px: above min_person_pixels, still not the largest
  Segmenter seg(640, 480);
  Silhouette sil;
  ASSERT_TRUE(seg.segment(frame.view_bgr(), sil));
  EXPECT_EQ(sil.mask.row(435)[575], 0);
  EXPECT_EQ(sil.mask.row(401)[51], 0);
  EXPECT_GE(iou(sil.mask, truth), 0.97);
  const Rect tb = bbox(truth);
  EXPECT_NEAR(sil.box.width, tb.width, 3);
  EXPECT_NEAR(sil.box.height, tb.height, 3);

  // Without denoising, isolated specks still never join the person.
  SegmentOptions o;
  o.denoise = false;
  Segmenter raw(640, 480, o);
  ASSERT_TRUE(raw.segment(frame.view_bgr(), sil));
  EXPECT_EQ(sil.mask.row(21)[21], 0);
  EXPECT_EQ(sil.mask.row(435)[575], 0);
  EXPECT_GE(iou(sil.mask, truth), 0.95);
}

TEST_F(SegmentTest, FillsSmallHolesOnly) {
  const Rect tb = bbox(truth);
  const int cy = tb.y + tb.height * 30 / 100;  // chest
  ASSERT_EQ(truth.row(cy)[320], 255);
  // A 6x6 green hole in the chest.
  for (int y = cy - 3; y < cy + 3; ++y)
    for (int x = 317; x < 323; ++x) {
      std::uint8_t* p = frame.row(y) + 3 * x;
      p[0] = 40, p[1] = 170, p[2] = 50;
    }
  Segmenter seg(640, 480);
  Silhouette sil;
  ASSERT_TRUE(seg.segment(frame.view_bgr(), sil));
  EXPECT_EQ(sil.mask.row(cy)[320], 255);
  EXPECT_EQ(sil.area, count(sil.mask));
  EXPECT_GE(iou(sil.mask, truth), 0.97);

  // Without hole filling the same hole stays open.
  SegmentOptions o;
  o.max_hole_pixels = 0;
  Segmenter keep(640, 480, o);
  ASSERT_TRUE(keep.segment(frame.view_bgr(), sil));
  EXPECT_EQ(sil.mask.row(cy)[320], 0);
}

TEST(Segment, HoleSizeLimitAndBoxBorder) {
  // A 100x100 square with a 10x10 hole (filled) and a 30x30 hole (900 px > 600, kept); and a
  // notch open to the box border (kept).
  Image8 img(200, 160, 3);
  for (int y = 0; y < 160; ++y)
    for (int x = 0; x < 200; ++x) {
      const bool person = x >= 50 && x < 150 && y >= 30 && y < 130;
      const bool small_hole = x >= 60 && x < 70 && y >= 40 && y < 50;
      const bool big_hole = x >= 100 && x < 130 && y >= 80 && y < 110;
      const bool notch = x >= 50 && x < 58 && y >= 70 && y < 80;
      const bool fg = person && !small_hole && !big_hole && !notch;
      std::uint8_t* p = img.row(y) + 3 * x;
      p[0] = fg ? 200 : 40, p[1] = fg ? 60 : 170, p[2] = fg ? 60 : 50;
    }
  Segmenter seg(200, 160);
  Silhouette sil;
  ASSERT_TRUE(seg.segment(img.view_bgr(), sil));
  EXPECT_EQ(sil.box, (Rect{50, 30, 100, 100}));
  EXPECT_EQ(sil.mask.row(45)[65], 255);  // small hole filled
  EXPECT_EQ(sil.mask.row(95)[115], 0);   // big hole kept
  EXPECT_EQ(sil.mask.row(75)[52], 0);    // notch touches the box border
  EXPECT_EQ(sil.area, 100 * 100 - 900 - 80);
  EXPECT_EQ(sil.area, count(sil.mask));
}

TEST(Segment, EightConnectedAndMinimumSize) {
  // Two squares touching at one corner are one component.
  Image8 img(100, 100, 3);
  for (int y = 0; y < 100; ++y)
    for (int x = 0; x < 100; ++x) {
      const bool fg =
          (x >= 10 && x < 40 && y >= 10 && y < 40) || (x >= 40 && x < 70 && y >= 40 && y < 70);
      std::uint8_t* p = img.row(y) + 3 * x;
      p[0] = fg ? 90 : 40, p[1] = fg ? 80 : 170, p[2] = fg ? 200 : 50;
    }
  SegmentOptions o;
  o.denoise = false;
  Segmenter seg(100, 100, o);
  Silhouette sil;
  ASSERT_TRUE(seg.segment(img.view_bgr(), sil));
  EXPECT_EQ(sil.area, 1800);
  EXPECT_EQ(sil.box, (Rect{10, 10, 60, 60}));
  o.min_person_pixels = 1801;
  Segmenter strict(100, 100, o);
  EXPECT_FALSE(strict.segment(img.view_bgr(), sil));
  EXPECT_TRUE(sil.box.empty());
  EXPECT_EQ(sil.area, 0);
}

TEST(Segment, EmptyGreenFrameHasNoPerson) {
  Image8 mask(640, 480, 1, 0), frame;
  GreenScreenOptions g;
  g.gradient = 0.5;
  g.noise_sigma = 6;
  compose_green_screen(mask, nullptr, g, frame);
  Segmenter seg(640, 480);
  Silhouette sil;
  EXPECT_FALSE(seg.segment(frame.view_bgr(), sil));
  EXPECT_TRUE(sil.box.empty());
  EXPECT_EQ(sil.area, 0);
  const Yuv yuv = to_yuv(frame);
  EXPECT_FALSE(seg.segment(yuv.i420(), sil));
  EXPECT_FALSE(seg.segment(yuv.nv12(), sil));
}

TEST_F(SegmentTest, RefusesWrongFrames) {
  Segmenter seg(320, 240);
  Silhouette sil;
  EXPECT_FALSE(seg.segment(frame.view_bgr(), sil));  // 640x480 frame
  EXPECT_TRUE(sil.box.empty());
  Segmenter ok(640, 480);
  FrameView v = frame.view_bgr();
  v.strides[0] = 640;  // too small for BGR24
  EXPECT_FALSE(ok.segment(v, sil));
  v = frame.view_bgr();
  v.planes[0] = nullptr;
  EXPECT_FALSE(ok.segment(v, sil));
  v = frame.view_bgr();
  v.format = PixelFormat::YUV420;  // missing chroma planes
  EXPECT_FALSE(ok.segment(v, sil));
  v.format = static_cast<PixelFormat>(42);
  v.planes[1] = v.planes[2] = v.planes[0];
  v.strides[1] = v.strides[2] = 640;
  EXPECT_FALSE(ok.segment(v, sil));
  // After a good frame, a failure leaves an empty mask and box.
  ASSERT_TRUE(ok.segment(frame.view_bgr(), sil));
  EXPECT_FALSE(ok.segment(Image8(640, 479, 3).view_bgr(), sil));
  EXPECT_EQ(count(sil.mask), 0);
}

TEST_F(SegmentTest, OddSizesAndStrides) {
  // A 639x479 crop read with the full frame's stride, as YUV with odd chroma extents too.
  FrameView v = frame.view_bgr();
  v.width = 639, v.height = 479;
  Segmenter seg(639, 479);
  Silhouette sil;
  ASSERT_TRUE(seg.segment(v, sil));
  EXPECT_EQ(sil.mask.width, 639);
  int diff = 0;
  for (int y = 0; y < 479; ++y)
    for (int x = 0; x < 639; ++x) diff += (sil.mask.row(y)[x] != 0) != (truth.row(y)[x] != 0);
  EXPECT_LT(diff, count(truth) * 3 / 100);
  const Yuv yuv = to_yuv(frame);
  FrameView y = yuv.i420();
  y.width = 639, y.height = 479;
  ASSERT_TRUE(seg.segment(y, sil));
  EXPECT_LT(std::abs(sil.area - count(truth)), count(truth) * 3 / 100);
}


// The region of interest (SegmentOptions::roi): a segmenter that classifies only around the
// previous person's box (with a sparse watch elsewhere) must give the same silhouette, box, area
// and status on every frame of a sequence as one that classifies every frame whole.
namespace {

// A one-channel image moved by (dx, dy); what leaves the frame is lost.
Image8 moved(const Image8& m, int dx, int dy) {
  Image8 out(m.width, m.height, 1, 0);
  for (int y = 0; y < m.height; ++y)
    for (int x = 0; x < m.width; ++x) {
      const int sx = x - dx, sy = y - dy;
      if (sx >= 0 && sy >= 0 && sx < m.width && sy < m.height) out.row(y)[x] = m.row(sy)[sx];
    }
  return out;
}

struct Placed {
  int dx, dy;
};

// A frame with the rendered person at each offset, and optionally a 24x24 red square (a small
// "person": the one tracked before somebody larger arrives).
Image8 scene_with(const Image8& truth, const Image8& parts, std::vector<Placed> at, unsigned seed, bool square,
                  Image8* mask = nullptr) {
  Image8 m(truth.width, truth.height, 1, 0), p(truth.width, truth.height, 1, 0);
  for (const Placed& a : at) {
    const Image8 tm = moved(truth, a.dx, a.dy), tp = moved(parts, a.dx, a.dy);
    for (std::size_t i = 0; i < m.data.size(); ++i)
      if (tm.data[i]) m.data[i] = tm.data[i], p.data[i] = tp.data[i];
  }
  GreenScreenOptions g;
  g.seed = seed, g.gradient = 0.5, g.noise_sigma = 6;
  Image8 frame;
  compose_green_screen(m, &p, g, frame);
  if (square)
    for (int y = 60; y < 84; ++y)
      for (int x = 60; x < 84; ++x) {
        std::uint8_t* q = frame.row(y) + 3 * x;
        q[0] = 40, q[1] = 40, q[2] = 170;
        m.row(y)[x] = 255;
      }
  if (mask) *mask = m;
  return frame;
}

// Each frame through a region-following segmenter and a whole-frame one (BGR, or NV12 through
// OpenCV); the silhouettes must be identical. Returns the region-following results.
std::vector<Silhouette> same_as_whole(const std::vector<Image8>& frames, bool nv12, int w = 640, int h = 480) {
  SegmentOptions whole_opt;
  whole_opt.roi = false;
  Segmenter roi(w, h), whole(w, h, whole_opt);
  std::vector<Silhouette> out;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    FrameView v = frames[i].view_bgr();
    const Yuv yuv = nv12 ? to_yuv(frames[i]) : Yuv{};
    if (nv12) v = yuv.nv12();
    v.width = w, v.height = h;
    Silhouette a, b;
    const bool fa = roi.segment(v, a), fb = whole.segment(v, b);
    EXPECT_EQ(fa, fb) << "frame " << i;
    EXPECT_EQ(a.status, b.status) << "frame " << i;
    EXPECT_EQ(a.box, b.box) << "frame " << i;
    EXPECT_EQ(a.area, b.area) << "frame " << i;
    EXPECT_TRUE(a.mask.data == b.mask.data) << "frame " << i;
    out.push_back(std::move(a));
  }
  return out;
}

}  // namespace

TEST_F(SegmentTest, RegionFollowsMovesJumpsAndLosses) {
  // Small steps, a step past the margin, a jump across the frame, a frame without anybody (the
  // track is lost) and the person back elsewhere.
  const std::vector<std::vector<Placed>> seq = {{{0, 0}}, {{8, 0}}, {{16, 4}}, {{76, 0}},
                                                {{-200, 0}}, {}, {{150, -10}}, {{150, -10}}};
  for (bool nv12 : {false, true}) {
    std::vector<Image8> frames, masks(seq.size());
    for (std::size_t i = 0; i < seq.size(); ++i)
      frames.push_back(scene_with(truth, parts, seq[i], static_cast<unsigned>(i + 1), false, &masks[i]));
    const std::vector<Silhouette> r = same_as_whole(frames, nv12);
    for (std::size_t i = 0; i < seq.size(); ++i) {
      EXPECT_EQ(r[i].status, seq[i].empty() ? SegmentStatus::NoPerson : SegmentStatus::Person) << i;
      if (!seq[i].empty()) {
        EXPECT_GE(iou(r[i].mask, masks[i]), 0.95) << "frame " << i << " nv12 " << nv12;
      }
    }
  }
}

TEST_F(SegmentTest, RegionSeesANewArrivalElsewhere) {
  // A small "person" is tracked; then a larger person arrives far from it, standing in the frame
  // or entering at its right border: the whole frame would choose the larger one (the tracked
  // box's bonus does not outweigh ten times the area), so must the region.
  const Rect tb = bbox(truth);
  const int right = 640 - tb.x - tb.width / 2 - 10;  // the person half outside the right border
  for (int dx : {170, right}) {
    const std::vector<Image8> frames = {scene_with(truth, parts, {}, 1, true),
                                        scene_with(truth, parts, {{dx, 0}}, 2, true)};
    Image8 m;
    scene_with(truth, parts, {{dx, 0}}, 2, false, &m);
    for (bool nv12 : {false, true}) {
      const std::vector<Silhouette> r = same_as_whole(frames, nv12);
      ASSERT_EQ(r[0].status, SegmentStatus::Person);
      EXPECT_LE(r[0].box.width, 30);
      EXPECT_GE(iou(r[1].mask, m), 0.95) << "dx " << dx << " nv12 " << nv12;
    }
  }
}

TEST_F(SegmentTest, RegionAtTheFrameBorderAndOddSizes) {
  // The person cut by the left, then the top border, moving along it; and the same at 639x479
  // (odd block and cell counts).
  const Rect tb = bbox(truth);
  const int left = -(tb.x + tb.width / 3), up = -(tb.y + 10);
  const std::vector<std::vector<Placed>> seq = {{{left, 0}}, {{left + 6, 0}}, {{left + 6, up}}, {{left + 30, up}}};
  std::vector<Image8> frames;
  for (std::size_t i = 0; i < seq.size(); ++i) frames.push_back(scene_with(truth, parts, seq[i], 7, false));
  for (bool nv12 : {false, true})
    for (const bool odd : {false, true}) {
      const std::vector<Silhouette> r = same_as_whole(frames, nv12, odd ? 639 : 640, odd ? 479 : 480);
      for (const Silhouette& s : r) {
        EXPECT_EQ(s.status, SegmentStatus::Person);
        EXPECT_EQ(s.box.x, 0);
      }
    }
}

TEST_F(SegmentTest, ReusedSilhouetteEqualsAFreshOne) {
  // segment() clears only the previous box of a reused Silhouette (its mask is zero outside it):
  // through moves, a jump, a frame without anybody and a failing frame the reused mask must
  // equal a fresh one; a caller that writes into the mask and widens the box to cover it too.
  const std::vector<std::vector<Placed>> seq = {{{0, 0}}, {{16, 4}}, {{-200, 0}}, {}, {{150, -10}}, {{150, -10}}};
  for (bool nv12 : {false, true}) {
    Segmenter a(640, 480), b(640, 480);
    Silhouette reused;
    for (std::size_t i = 0; i < seq.size(); ++i) {
      const Image8 frame_i = scene_with(truth, parts, seq[i], static_cast<unsigned>(i + 1), false);
      const Yuv yuv = nv12 ? to_yuv(frame_i) : Yuv{};
      const FrameView v = nv12 ? yuv.nv12() : frame_i.view_bgr();
      if (i == 4) {  // the caller marks pixels of its own and widens the box over them
        for (int x = 0; x < 640; ++x) reused.mask.row(7)[x] = 255;
        reused.box = Rect{0, 0, 640, 480};
      }
      Silhouette fresh;
      EXPECT_EQ(a.segment(v, reused), b.segment(v, fresh)) << i;
      EXPECT_EQ(reused.box, fresh.box) << i;
      EXPECT_TRUE(reused.mask.data == fresh.mask.data) << "frame " << i << " nv12 " << nv12;
    }
    // A frame of the wrong size: nothing found, the mask all zero.
    const Image8 small(320, 240, 3, 0);
    EXPECT_FALSE(a.segment(small.view_bgr(), reused));
    EXPECT_EQ(count(reused.mask), 0);
  }
}

TEST(Segment, KeyClassesAreVectorisedWhereTheyCanBe) {
  // Otherwise the comparison below compares the scalar form with itself.
#if defined(__SSE2__)
  EXPECT_STREQ(key_classes_form(), "sse2");
#else
  EXPECT_STREQ(key_classes_form(), "scalar");
#endif
}

TEST(Segment, KeyClassesEqualTheScalarForm) {
  // Every (Y, U, V) under key constants as estimate_screen() makes them (green, blue, dim and
  // bright screens, the default and extreme thresholds), and odd lengths for the tails.
  std::vector<std::uint8_t> y(1 << 16), u(1 << 16), v(1 << 16), a(1 << 16), b(1 << 16);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  long counts[3] = {};
  for (int set = 0; set < 6; ++set) {
    const double hue = set == 1 ? 2.0 : 3.9 + 0.3 * unit(rng);  // blue-ish or green-ish screen direction
    const double sat = set == 2 ? 0.13 : set == 3 ? 3.5 : 0.3 + unit(rng);
    const double bg = set == 4 ? 1.0 : 0.55, fg = set == 4 ? 0.9 : 0.30, tn = set == 5 ? 0.0 : 4 * (1 + 6 * unit(rng));
    const double t = std::tan((set == 5 ? 80.0 : 30.0) * 3.14159265358979 / 180);
    KeyConsts k{static_cast<std::int32_t>(std::lround(256 * std::cos(hue))),
                static_cast<std::int32_t>(std::lround(256 * std::sin(hue))),
                static_cast<std::int32_t>(std::lround(bg * sat * 256)),
                static_cast<std::int32_t>(std::lround(fg * sat * 256)),
                static_cast<std::int32_t>(std::lround(t * 256)),
                static_cast<std::int32_t>(std::lround(std::min(2 * t, 20.0) * 256)),
                static_cast<std::int32_t>(std::lround((3 + 20 * unit(rng)) * 256)),
                set == 3 ? 255 : 150 + static_cast<int>(100 * unit(rng)),
                set == 3 ? 300 : 200 + static_cast<int>(100 * unit(rng)),
                set == 5 ? 0 : static_cast<std::int32_t>(std::lround(sat * 256)),
                static_cast<std::int32_t>(std::lround(tn * 256))};
    for (int yy = 0; yy < 256; ++yy) {
      for (int i = 0; i < 1 << 16; ++i)
        y[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(yy), u[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(i >> 8),
        v[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(i);
      const int n = (1 << 16) - (yy % 17);  // tails of 0..16 samples
      key_classes(k, y.data(), u.data(), v.data(), n, a.data());
      key_classes_scalar(k, y.data(), u.data(), v.data(), n, b.data());
      for (int i = 0; i < n; ++i) {
        ASSERT_EQ(a[static_cast<std::size_t>(i)], b[static_cast<std::size_t>(i)])
            << "set " << set << " Y " << yy << " U " << (i >> 8) << " V " << (i & 255);
        ++counts[b[static_cast<std::size_t>(i)]];
      }
    }
  }
  for (long c : counts) EXPECT_GT(c, 100000);  // every class is compared
}

TEST(Segment, NearestOfNineEqualsTheScalarForm) {
#if defined(__SSE2__)
  EXPECT_STREQ(nearest_of_nine_form(), "sse2");
#elif defined(__aarch64__)
  EXPECT_STREQ(nearest_of_nine_form(), "neon");
#else
  EXPECT_STREQ(nearest_of_nine_form(), "scalar");
#endif
  // Random lumas near the pixel's (many ties: the first entry must win, as in the scalar
  // loop), over the whole range and at its ends, with pixel_class()'s distance terms (0..3)
  // and with larger ones.
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> any(0, 255), off(-4, 4), small(0, 3), spread(0, 255), pick(0, 3);
  long per_entry[9] = {};
  for (int t = 0; t < 2000000; ++t) {
    const int mode = pick(rng);
    const int yy = mode == 3 ? (t & 1 ? 255 : 0) : any(rng);
    std::int16_t y[9], near[9];
    for (int i = 0; i < 9; ++i) {
      y[i] = static_cast<std::int16_t>(mode == 0 ? any(rng) : std::clamp(yy + off(rng), 0, 255));
      near[i] = static_cast<std::int16_t>(mode == 2 ? spread(rng) : small(rng));
    }
    const int s = nearest_of_nine_scalar(y, near, yy);
    ASSERT_EQ(nearest_of_nine(y, near, yy), s) << "case " << t;
    ++per_entry[s];
  }
  for (long c : per_entry) EXPECT_GT(c, 10000);  // every entry is chosen often
}

TEST(Segment, ThinLimbsSurviveTheCoarseSample) {
  // A torso with 3-pixel fingers (vertical) and forearms (horizontal), one at every phase of the
  // 4-pixel cells whose one sample block decides a whole cell when it and its neighbours agree:
  // a limb between the samples must still be found (by the cells it mixes) and kept. Swallowed,
  // a limb keeps none of its pixels.
  Image8 mask(640, 480, 1, 0), frame;
  for (int y = 150; y < 400; ++y)
    for (int x = 250; x < 390; ++x) mask.row(y)[x] = 255;
  std::vector<Rect> limbs;
  for (int k = 0; k < 4; ++k) {
    limbs.push_back(Rect{264 + 31 * k, 90, 3, 60});       // x phases 0, 3, 2, 1
    limbs.push_back(Rect{390, 170 + 25 * k, 80, 3});      // y phases 2, 3, 0, 1
  }
  for (const Rect& r : limbs)
    for (int y = r.y; y < r.y + r.height; ++y)
      for (int x = r.x; x < r.x + r.width; ++x) mask.row(y)[x] = 255;
  GreenScreenOptions g;
  g.gradient = 0.5;
  g.noise_sigma = 6;
  compose_green_screen(mask, nullptr, g, frame);
  // NV12 with each block's chroma averaged, as ISPs make it (bgr_to_nv12; OpenCV's I420 takes the
  // top-left pixel's, which leaves a limb at an odd phase one block of chroma wide, and the 3x3
  // majority removes it).
  Nv12Image nv;
  bgr_to_nv12(frame, nv);
  for (int form = 0; form < 2; ++form) {
    Segmenter seg(640, 480);
    Silhouette sil;
    for (int pass = 0; pass < 2; ++pass) {  // the whole frame, then the region around the last person
      ASSERT_TRUE(seg.segment(form ? nv.view() : frame.view_bgr(), sil)) << form;
      for (const Rect& r : limbs) {
        int kept = 0;
        for (int y = r.y; y < r.y + r.height; ++y)
          for (int x = r.x; x < r.x + r.width; ++x) kept += sil.mask.row(y)[x] != 0;
        EXPECT_GE(kept * 10, r.width * r.height * 8)
            << (form ? "NV12" : "BGR") << " pass " << pass << " limb at " << r.x << ", " << r.y << ": " << kept;
      }
    }
  }
}
