// The segmenter on the harder studio scenes (offline/scene.h), bad frames and the clean plate.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <vector>

#include "algo/core/units.h"
#include "algo/mocap/motion_gen.h"
#include "algo/offline/clip_renderer.h"
#include "algo/offline/render.h"
#include "algo/offline/scene.h"
#include "algo/vision/plate.h"
#include "algo/vision/segment.h"
#include "test_body.h"

using namespace posegraph;

namespace {

class SceneTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const Skeleton s = test::cmu_person(false);
    const BodyModel model(s);
    SilhouetteRenderer(model, CameraModel{}).render(test::rest_points(s), mask, &parts);
    box = mask_bounds(mask);
    chair = Rect{box.x + box.width / 2 + box.height / 12, box.y + box.height / 2, box.height / 4, box.height / 2};
  }
  CleanPlate plate_of(const SceneOptions& so) {
    PlateBuilder pb(640, 480);
    Image8 empty(640, 480, 1, 0), bgr, t;
    for (unsigned k = 0; k < 3; ++k) {
      SceneOptions e = so;
      e.seed = 100 + k;
      compose_scene(empty, nullptr, e, bgr, t);
      EXPECT_TRUE(pb.add(bgr.view_bgr()));
    }
    auto p = pb.finish();
    EXPECT_TRUE(p.ok());
    return std::move(p).value();
  }
  // The rest pose with the arms down, composed under so into frame and truth.
  void compose_arms_down(const SceneOptions& so) {
    const Skeleton s = test::cmu_person(true);
    const BodyModel model(s);
    Image8 down, down_parts;
    SilhouetteRenderer(model, CameraModel{}).render(test::rest_points(s), down, &down_parts);
    compose_scene(down, &down_parts, so, frame, truth);
  }
  // IoU of the segmenter under o on frame (BGR), or on nv when given, against truth.
  double iou_of(const SegmentOptions& o, const Nv12Image* nv) {
    Segmenter seg(640, 480, o);
    Silhouette sil;
    EXPECT_TRUE(seg.segment(nv ? nv->view() : frame.view_bgr(), sil));
    return mask_iou(sil.mask, truth);
  }
  Image8 mask, parts, frame, truth;
  Rect box, chair;
};

std::string temp_path(const char* name) {
  return (std::filesystem::temp_directory_path() / (std::string("posegraph_") + name)).string();
}

}  // namespace

TEST_F(SceneTest, ShadowsFoldsAndMarkersStayBackground) {
  SceneOptions so;
  so.shadow = 0.6, so.wrinkles = 0.35, so.markers = true;
  compose_scene(mask, &parts, so, frame, truth);
  Segmenter seg(640, 480);
  Silhouette sil;
  ASSERT_TRUE(seg.segment(frame.view_bgr(), sil));
  EXPECT_EQ(sil.status, SegmentStatus::Person);
  EXPECT_GE(mask_iou(sil.mask, truth), 0.95);
  Nv12Image nv;
  bgr_to_nv12(frame, nv);
  ASSERT_TRUE(seg.segment(nv.view(), sil));
  EXPECT_GE(mask_iou(sil.mask, truth), 0.95);
}

TEST_F(SceneTest, LightClothingWithSpillStaysPerson) {
  SceneOptions so;
  so.light_clothes = true, so.spill = 0.15;
  compose_scene(mask, &parts, so, frame, truth);
  Segmenter seg(640, 480);
  Silhouette sil;
  ASSERT_TRUE(seg.segment(frame.view_bgr(), sil));
  const double fresh = mask_iou(sil.mask, truth);
  SegmentOptions lo;
  lo.legacy = true;
  Segmenter old(640, 480, lo);
  old.segment(frame.view_bgr(), sil);
  const double legacy = mask_iou(sil.mask, truth);
  EXPECT_GE(fresh, 0.9);
  EXPECT_GT(fresh, legacy + 0.1);
}

// Strong spill: the band along the silhouette's edge reflects 0.6 of its light off the screen,
// a dull green the lit screen itself never shows (it is outside the screen's own noise), so it
// stays person. With the switch off (screen_noise = 0) the band is cut.
TEST_F(SceneTest, StrongSpillBandOnGreyClothStaysPerson) {
  SceneOptions so;
  so.light_clothes = true, so.spill = 0.3;
  compose_scene(mask, &parts, so, frame, truth);
  Nv12Image nv;
  bgr_to_nv12(frame, nv);
  Segmenter seg(640, 480);
  Silhouette sil;
  ASSERT_TRUE(seg.segment(frame.view_bgr(), sil));
  EXPECT_GE(mask_iou(sil.mask, truth), 0.93);
  EXPECT_GT(seg.screen().noise, 0.0);
  ASSERT_TRUE(seg.segment(nv.view(), sil));
  EXPECT_GE(mask_iou(sil.mask, truth), 0.93);
  SegmentOptions off;
  off.screen_noise = 0;
  Segmenter fixed(640, 480, off);
  ASSERT_TRUE(fixed.segment(frame.view_bgr(), sil));
  EXPECT_LT(mask_iou(sil.mask, truth), 0.9);
}

// Motion blur: the mixed band along the edges is cut at half coverage (the truth), not kept
// whole as uncertain.
TEST_F(SceneTest, MotionBlurredEdgesAreCutNearHalfCoverage) {
  SceneOptions so;
  so.motion_blur = 12;
  compose_scene(mask, &parts, so, frame, truth);
  Segmenter seg(640, 480);
  Silhouette sil;
  ASSERT_TRUE(seg.segment(frame.view_bgr(), sil));
  EXPECT_GE(mask_iou(sil.mask, truth), 0.87);
}

// Motion blur with the arms down: the narrow gaps between the arms and the body and between the
// legs, blurred, hold no pure screen, and the blurred red shirt and purple trousers are a dull
// colour the key calls sure person. A pixel on the line between the screen and the person is
// their mixture, cut at half, sure person or not; with the rule off the gaps are kept whole
// (rule off: neither mix_person nor gap_mix, which cuts some of them by default, below).
TEST_F(SceneTest, BlurredGapsAreCutAsMixtures) {
  SceneOptions so;
  so.motion_blur = 12;
  compose_arms_down(so);
  Nv12Image nv;
  bgr_to_nv12(frame, nv);
  auto iou = [&](bool rule, bool nv12) {
    SegmentOptions o;
    o.mix_person = rule;
    o.gap_mix = rule;
    return iou_of(o, nv12 ? &nv : nullptr);
  };
  const double bgr = iou(true, false), yuv = iou(true, true), bgr_off = iou(false, false), yuv_off = iou(false, true);
  std::printf("blurred, arms down: BGR %.3f (rule off %.3f), NV12 %.3f (%.3f)\n", bgr, bgr_off, yuv, yuv_off);
  EXPECT_GE(bgr, 0.93);
  EXPECT_GE(yuv, 0.90);
  EXPECT_GT(bgr, bgr_off + 0.02);
  EXPECT_GE(yuv, yuv_off);
}

// The same blurred gaps with the default options (no mix_person): a gap's uncertain blocks,
// with no sure background within 8 blocks, take the screen's end farther away, and sure-person
// fringe pixels on a ramp towards the screen are cut when they lie on the mixture's line
// (SegmentOptions::gap_mix). With it off the gaps stay person.
TEST_F(SceneTest, BlurredGapsAreCutByDefault) {
  SceneOptions so;
  so.motion_blur = 12;
  compose_arms_down(so);
  Nv12Image nv;
  bgr_to_nv12(frame, nv);
  auto iou = [&](bool gap, bool nv12) {
    SegmentOptions o;
    o.gap_mix = gap;
    return iou_of(o, nv12 ? &nv : nullptr);
  };
  const double bgr = iou(true, false), yuv = iou(true, true), bgr_off = iou(false, false), yuv_off = iou(false, true);
  std::printf("blurred, arms down, default: BGR %.3f (gap_mix off %.3f), NV12 %.3f (%.3f)\n", bgr, bgr_off, yuv, yuv_off);
  EXPECT_GE(bgr, 0.93);  // 0.937
  EXPECT_GE(yuv, 0.925);  // 0.930
  EXPECT_GT(bgr, bgr_off + 0.015);  // 0.913 off
  EXPECT_GT(yuv, yuv_off + 0.01);   // 0.913 off
}

// A squat on a blue screen: purple trousers (uncertain by the key) below a red shirt are a colour
// on the line from the screen to the shirt, with screen within 16 blocks beside the hips and
// between the knees. Only a gap (less screen-like blocks on both sides) takes the far screen end:
// the waist is not one, so the legs are not cut off at the belt (a far search without that test
// kept the upper body alone, IoU 0.52).
TEST_F(SceneTest, SquatOnABlueScreenKeepsItsLegs) {
  const Skeleton skel = make_cmu_like_skeleton();
  GenOptions g;
  g.seed = 6;
  const Motion m = generate_motion(MotionKind::Squat, g);
  std::vector<Vec3> points(2 * skel.joints.size());
  pose_points(skel, m.frame(240), kCmuMetresPerUnit * 0.9, points);
  Image8 squat, squat_parts;
  SilhouetteRenderer(BodyModel(skel), CameraModel{}).render(points, squat, &squat_parts);
  SceneOptions so;
  so.screen_bgr[0] = 190, so.screen_bgr[1] = 90, so.screen_bgr[2] = 35;
  so.seed = 519;
  compose_scene(squat, &squat_parts, so, frame, truth);
  Nv12Image nv;
  bgr_to_nv12(frame, nv);
  for (const bool nv12 : {false, true}) {
    Segmenter seg(640, 480);
    Silhouette sil;
    ASSERT_TRUE(seg.segment(nv12 ? nv.view() : frame.view_bgr(), sil)) << nv12;
    std::printf("blue screen squat (%s): IoU %.3f\n", nv12 ? "NV12" : "BGR", mask_iou(sil.mask, truth));
    EXPECT_GE(mask_iou(sil.mask, truth), 0.93) << nv12;
  }
}

TEST_F(SceneTest, DarkAndBluishScreensAreEstimatedFromTheFrame) {
  for (int k = 0; k < 2; ++k) {
    SceneOptions so;
    if (k == 0) {
      so.screen_gain = 0.35;
    } else {
      so.screen_bgr[0] = 120, so.screen_bgr[1] = 150, so.screen_bgr[2] = 45;
    }
    compose_scene(mask, &parts, so, frame, truth);
    Segmenter seg(640, 480);
    Silhouette sil;
    ASSERT_TRUE(seg.segment(frame.view_bgr(), sil)) << k;
    EXPECT_TRUE(seg.screen().valid);
    EXPECT_GE(mask_iou(sil.mask, truth), 0.95) << k;
  }
}

// Purple trousers on a blue screen: a dull colour 45 degrees off the screen's hue at half its
// saturation, uncertain by the key over their whole area. Sensor noise tips some of their
// pixels past the midpoint of the key's limits, but nothing nearby changes colour (the blocks
// around are as flat as the screen's noise), so they are not a mixture with the screen and stay
// person: no pinholes through the legs.
TEST_F(SceneTest, FlatUncertainColourIsNotAMixtureWithTheScreen) {
  SceneOptions so;
  so.screen_bgr[0] = 190, so.screen_bgr[1] = 90, so.screen_bgr[2] = 35;
  compose_arms_down(so);
  Nv12Image nv;
  bgr_to_nv12(frame, nv);
  for (const bool nv12 : {false, true}) {
    SCOPED_TRACE(nv12);
    Segmenter seg(640, 480);
    Silhouette sil;
    ASSERT_TRUE(seg.segment(nv12 ? nv.view() : frame.view_bgr(), sil));
    int missed = 0, extra = 0;
    for (std::size_t i = 0; i < truth.data.size(); ++i)
      missed += truth.data[i] && !sil.mask.data[i], extra += !truth.data[i] && sil.mask.data[i];
    std::printf("blue screen, purple trousers (%s): IoU %.3f, missed %d, extra %d\n", nv12 ? "NV12" : "BGR",
                mask_iou(sil.mask, truth), missed, extra);
    EXPECT_GE(mask_iou(sil.mask, truth), 0.94);  // 0.891 BGR, 0.878 NV12 with every uncertain pixel leaning
    EXPECT_LE(missed, 600);                       // 1210, 1237 then
  }
}


// Uneven screen lighting: the lower half at a third of the light (which once made the key take
// the dark half for the screen and the lit half for a person), the left half dim with shadows,
// and a steep gradient. Chroma scales with the light; hue and saturation do not.
TEST_F(SceneTest, UnevenlyLitScreensKey) {
  for (int k = 0; k < 3; ++k) {
    SceneOptions so;
    if (k == 0) so.half_light = 1.0 / 3;
    if (k == 1) so.half_light = 0.45, so.half_left = true, so.shadow = 0.5;
    if (k == 2) so.gradient = 1.0;
    compose_scene(mask, &parts, so, frame, truth);
    Segmenter seg(640, 480);
    Silhouette sil;
    ASSERT_TRUE(seg.segment(frame.view_bgr(), sil)) << k;
    EXPECT_GE(mask_iou(sil.mask, truth), 0.95) << k;
    Nv12Image nv;
    bgr_to_nv12(frame, nv);
    ASSERT_TRUE(seg.segment(nv.view(), sil)) << k;
    EXPECT_GE(mask_iou(sil.mask, truth), 0.95) << k;
    // The same with a plate of the same lighting.
    const CleanPlate plate = plate_of(so);
    ASSERT_TRUE(seg.set_plate(&plate));
    ASSERT_TRUE(seg.segment(frame.view_bgr(), sil)) << k;
    EXPECT_EQ(seg.plate_state(), PlateState::InUse) << k;
    EXPECT_GE(mask_iou(sil.mask, truth), 0.95) << k;
  }
}
TEST_F(SceneTest, PlateRemovesTheChairTheKeyKeeps) {
  SceneOptions so;
  so.prop = chair;
  compose_scene(mask, &parts, so, frame, truth);
  Segmenter seg(640, 480);
  Silhouette sil;
  ASSERT_TRUE(seg.segment(frame.view_bgr(), sil));
  const double without = mask_iou(sil.mask, truth);
  EXPECT_LT(without, 0.95);  // the chair touches the leg: one component
  const CleanPlate plate = plate_of(so);
  ASSERT_TRUE(seg.set_plate(&plate));
  EXPECT_EQ(seg.plate_state(), PlateState::InUse);
  ASSERT_TRUE(seg.segment(frame.view_bgr(), sil));
  EXPECT_EQ(seg.plate_state(), PlateState::InUse);
  EXPECT_GE(mask_iou(sil.mask, truth), 0.97);
  // Under another white balance the plate still applies.
  so.wb_bgr[0] = 1.15, so.wb_bgr[2] = 0.85;
  compose_scene(mask, &parts, so, frame, truth);
  ASSERT_TRUE(seg.segment(frame.view_bgr(), sil));
  EXPECT_EQ(seg.plate_state(), PlateState::InUse);
  EXPECT_GE(mask_iou(sil.mask, truth), 0.95);
}

// A chair a few pixels clear of the leg, without a plate: the blocks' 3x3 majority joins what a
// block or two of screen separate, but the pixels between are screen, so the mask is the person
// alone (the gap decided per pixel, then the largest full-resolution piece). Not yet: two or
// three pixels, where the blocks on both sides of the gap are sure person and filled unseen.
TEST_F(SceneTest, ChairAFewPixelsAwayIsNotThePerson) {
  SceneOptions so;
  compose_scene(mask, &parts, so, frame, truth);
  const Image8 bare = frame;
  for (int gap = 4; gap <= 8; gap += 2) {
    SCOPED_TRACE(gap);
    // Shift the chair right until its nearest pixel is `gap` pixels (Chebyshev) from the person.
    Rect at = chair;
    int d = 0;
    for (int dx = 0; dx < 60 && d < gap; ++dx) {
      at.x = chair.x + dx;
      so.prop = at;
      compose_scene(mask, &parts, so, frame, truth);
      d = 1 << 20;
      for (int y = at.y; y < at.y + at.height; ++y)
        for (int x = at.x; x < at.x + at.width; ++x) {
          const std::size_t i = (static_cast<std::size_t>(y) * 640 + x) * 3;
          if (frame.data[i] == bare.data[i] && frame.data[i + 1] == bare.data[i + 1] && frame.data[i + 2] == bare.data[i + 2]) continue;
          for (int v = std::max(y - gap, 0); v <= std::min(y + gap, 479); ++v)
            for (int u = std::max(x - gap, 0); u <= std::min(x + gap, 639); ++u)
              if (truth.row(v)[u]) d = std::min(d, std::max(std::abs(u - x), std::abs(v - y)));
        }
    }
    ASSERT_EQ(d, gap);
    Segmenter seg(640, 480);
    Silhouette sil;
    ASSERT_TRUE(seg.segment(frame.view_bgr(), sil));
    int on_chair = 0;
    for (int y = at.y; y < at.y + at.height; ++y)
      for (int x = at.x; x < at.x + at.width; ++x) on_chair += sil.mask.row(y)[x] && !truth.row(y)[x];
    EXPECT_LE(on_chair, 10);
    EXPECT_GE(mask_iou(sil.mask, truth), 0.97);
    EXPECT_LE(sil.box.x + sil.box.width, mask_bounds(truth).x + mask_bounds(truth).width + 1);
  }
}

TEST_F(SceneTest, IgnoreRegionsAreNeverThePerson) {
  SceneOptions so;
  so.prop = chair;
  compose_scene(mask, &parts, so, frame, truth);
  Image8 ignore(640, 480, 1, 0);
  // The chair's back and the part of its seat clear of the person.
  for (int y = chair.y; y < chair.y + chair.height; ++y)
    for (int x = chair.x; x < chair.x + chair.width; ++x)
      if (!truth.row(y)[x] && x > chair.x + 6) ignore.row(y)[x] = 255;
  Segmenter seg(640, 480);
  ASSERT_TRUE(seg.set_ignore(ignore));
  EXPECT_FALSE(seg.set_ignore(Image8(320, 240, 1)));
  Silhouette sil;
  ASSERT_TRUE(seg.segment(frame.view_bgr(), sil));
  for (std::size_t i = 0; i < ignore.data.size(); ++i) {
    if (ignore.data[i]) {
      ASSERT_EQ(sil.mask.data[i], 0) << i;
    }
  }
  EXPECT_GE(mask_iou(sil.mask, truth), 0.95);
}

TEST_F(SceneTest, StalePlateIsReportedAndNotUsed) {
  // A plate of another scene altogether (the screen was relit blue, or the camera points
  // elsewhere): the key sees screen where the plate expects something else.
  SceneOptions blue;
  blue.screen_bgr[0] = 190, blue.screen_bgr[1] = 90, blue.screen_bgr[2] = 35;
  blue.prop = Rect{40, 200, 160, 260};
  const CleanPlate wrong = plate_of(blue);
  compose_scene(mask, &parts, SceneOptions{}, frame, truth);
  Segmenter seg(640, 480);
  ASSERT_TRUE(seg.set_plate(&wrong));
  Silhouette sil;
  ASSERT_TRUE(seg.segment(frame.view_bgr(), sil));
  EXPECT_EQ(seg.plate_state(), PlateState::Stale);
  EXPECT_GE(mask_iou(sil.mask, truth), 0.95);  // the key alone
  // The right plate again: in use.
  const CleanPlate right = plate_of(SceneOptions{});
  ASSERT_TRUE(seg.set_plate(&right));
  ASSERT_TRUE(seg.segment(frame.view_bgr(), sil));
  EXPECT_EQ(seg.plate_state(), PlateState::InUse);
}

TEST_F(SceneTest, BadFramesHaveAClearStatus) {
  Segmenter seg(640, 480);
  Silhouette sil;
  Image8 black(640, 480, 3, 3), white(640, 480, 3, 255);
  EXPECT_FALSE(seg.segment(black.view_bgr(), sil));
  EXPECT_EQ(sil.status, SegmentStatus::BadFrame);
  EXPECT_FALSE(seg.segment(white.view_bgr(), sil));
  EXPECT_EQ(sil.status, SegmentStatus::BadFrame);
  Image8 empty(640, 480, 1, 0);
  compose_scene(empty, nullptr, SceneOptions{}, frame, truth);
  EXPECT_FALSE(seg.segment(frame.view_bgr(), sil));
  EXPECT_EQ(sil.status, SegmentStatus::NoPerson);
  // Somebody right in front of the lens: only a thin strip of screen at the left edge.
  Image8 full(640, 480, 1, 255);
  for (int y = 0; y < 480; ++y)
    for (int x = 0; x < 60; ++x) full.row(y)[x] = 0;
  compose_scene(full, nullptr, SceneOptions{}, frame, truth);
  EXPECT_FALSE(seg.segment(frame.view_bgr(), sil));
  EXPECT_EQ(sil.status, SegmentStatus::BadFrame);
  EXPECT_TRUE(sil.box.empty());
  // A person touching all four borders (arms and legs out of the frame) without filling it.
  Image8 cross(640, 480, 1, 0);
  for (int y = 0; y < 480; ++y)
    for (int x = 0; x < 640; ++x)
      if (std::abs(x - 320) < 50 || std::abs(y - 240) < 40) cross.row(y)[x] = 255;
  compose_scene(cross, nullptr, SceneOptions{}, frame, truth);
  EXPECT_FALSE(seg.segment(frame.view_bgr(), sil));
  EXPECT_EQ(sil.status, SegmentStatus::BadFrame);
  EXPECT_EQ(sil.area, 0);
  EXPECT_FALSE(seg.segment(Image8(320, 240, 3).view_bgr(), sil));
  EXPECT_EQ(sil.status, SegmentStatus::WrongFrame);
  // A plate of another size is refused.
  PlateBuilder pb(320, 240);
  Image8 small(320, 240, 1, 0), sbgr;
  compose_scene(small, nullptr, SceneOptions{}, sbgr, truth);
  ASSERT_TRUE(pb.add(sbgr.view_bgr()));
  const CleanPlate p = pb.finish().value();
  EXPECT_FALSE(seg.set_plate(&p));
  EXPECT_EQ(seg.plate_state(), PlateState::Invalid);
}

TEST_F(SceneTest, PlateFileRoundTripAndChecks) {
  const CleanPlate plate = plate_of(SceneOptions{});
  const std::string path = temp_path("plate.pgplate");
  const Status saved = plate.save(path);
  ASSERT_TRUE(saved.ok()) << saved.error();
  auto back = CleanPlate::load(path, 640, 480);
  ASSERT_TRUE(back.ok()) << back.error();
  EXPECT_EQ(back->width(), 640);
  EXPECT_EQ(back->frames(), 3);
  EXPECT_EQ(std::vector<std::uint8_t>(back->y_mean(), back->y_mean() + 640 * 480),
            std::vector<std::uint8_t>(plate.y_mean(), plate.y_mean() + 640 * 480));
  EXPECT_EQ(back->screen().u, plate.screen().u);
  auto wrong_size = CleanPlate::load(path, 320, 240);
  ASSERT_FALSE(wrong_size.ok());
  EXPECT_NE(wrong_size.error().find(path), std::string::npos);
  EXPECT_NE(wrong_size.error().find("640x480"), std::string::npos);
  // Another version, a flipped byte, a truncated file.
  std::vector<char> bytes;
  {
    std::ifstream f(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  }
  auto write = [&](const std::vector<char>& b) {
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f.write(b.data(), static_cast<std::streamsize>(b.size()));
  };
  std::vector<char> v = bytes;
  v[8] = 2;
  write(v);
  auto r = CleanPlate::load(path);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("version 2"), std::string::npos);
  v = bytes;
  v[1000] ^= 1;
  write(v);
  r = CleanPlate::load(path);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("checksum"), std::string::npos);
  v.assign(bytes.begin(), bytes.begin() + 5000);
  write(v);
  EXPECT_FALSE(CleanPlate::load(path).ok());
  std::remove(path.c_str());
  EXPECT_FALSE(CleanPlate::load(path).ok());
}

// [segment] ignore as a picture: a frame-sized binary PGM; other sizes, formats and truncated
// files are refused naming the file; non-zero pixels become 255 and the segmenter takes it.
TEST_F(SceneTest, IgnoreMaskFromPgm) {
  const std::string path = temp_path("ignore.pgm");
  auto write = [&](const std::string& header, std::size_t bytes, std::uint8_t value) {
    std::ofstream f(path, std::ios::binary);
    f << header;
    const std::string px(bytes, static_cast<char>(value));
    f.write(px.data(), static_cast<std::streamsize>(px.size()));
  };
  write("P5\n# a comment\n640 480\n255\n", 640 * 480, 7);
  auto m = load_ignore_mask(path, 640, 480);
  ASSERT_TRUE(m.ok()) << m.error();
  EXPECT_EQ(m->data[0], 255);  // non-zero = ignore
  Segmenter seg(640, 480);
  EXPECT_TRUE(seg.set_ignore(*m));
  write("P5\n320 240\n255\n", 320 * 240, 0);
  auto small = load_ignore_mask(path, 640, 480);
  ASSERT_FALSE(small.ok());
  EXPECT_NE(small.error().find(path + ": ignore mask is 320x240, the camera is 640x480"), std::string::npos) << small.error();
  write("P2\n640 480\n255\n", 0, 0);
  auto ascii = load_ignore_mask(path, 640, 480);
  ASSERT_FALSE(ascii.ok());
  EXPECT_NE(ascii.error().find("not a binary PGM"), std::string::npos) << ascii.error();
  write("P5\n640 480\n255\n", 1000, 0);
  auto cut = load_ignore_mask(path, 640, 480);
  ASSERT_FALSE(cut.ok());
  EXPECT_NE(cut.error().find("truncated"), std::string::npos) << cut.error();
  EXPECT_FALSE(load_ignore_mask(path + ".none", 640, 480).ok());
  std::remove(path.c_str());
}

// A screen whose lower half is lit at a third makes two chroma clusters, and either may win
// the screen estimate in a frame: which one depends on what the person covers. The plate of
// that screen stays in use over a sequence with the person at many places (the plate and the
// live frame are compared at the same places of the screen, not by their winning clusters).
TEST_F(SceneTest, HalfLitScreenPlateIsNotStaleWhereverThePersonStands) {
  SceneOptions so;
  so.half_light = 1.0 / 3;
  const CleanPlate plate = plate_of(so);
  Segmenter seg(640, 480);
  ASSERT_TRUE(seg.set_plate(&plate));
  Silhouette sil;
  int frames = 0, stale = 0, lit = 0, dim = 0;
  for (int dy = -150; dy <= 150; dy += 50)
    for (int dx = -240; dx <= 240; dx += 80) {
      Image8 moved(640, 480, 1, 0), mparts(640, 480, 1, 0);
      for (int y = 0; y < 480; ++y)
        for (int x = 0; x < 640; ++x) {
          const int sx = x - dx, sy = y - dy;
          if (sx < 0 || sy < 0 || sx >= 640 || sy >= 480) continue;
          moved.row(y)[x] = mask.row(sy)[sx], mparts.row(y)[x] = parts.row(sy)[sx];
        }
      so.seed = static_cast<unsigned>(7 + frames);
      compose_scene(moved, &mparts, so, frame, truth);
      seg.segment(frame.view_bgr(), sil);
      ++frames;
      stale += seg.plate_state() == PlateState::Stale;
      (seg.screen().y > 60 ? lit : dim) += 1;  // the lit half's luma is about 104, the dim one's 43
      EXPECT_GE(mask_iou(sil.mask, truth), 0.95) << dx << " " << dy;
    }
  EXPECT_GT(lit, 0);  // both clusters won some frames: the sequence tests what it says
  EXPECT_GT(dim, 0);
  EXPECT_EQ(stale, 0) << "of " << frames;
  // The whole screen dimmed to a third after the plate was learned is another lighting: stale.
  so.screen_gain = 1.0 / 3;
  compose_scene(mask, &parts, so, frame, truth);
  seg.segment(frame.view_bgr(), sil);
  EXPECT_EQ(seg.plate_state(), PlateState::Stale);
}

// In this file, not test_segment.cpp, so that cross builds without OpenCV (aarch64) run it too.
TEST(SegmentForms, BgrBlockMeansEqualTheScalarForm) {
#if defined(__SSE2__) && defined(__x86_64__)
  __builtin_cpu_init();
  EXPECT_STREQ(bgr_block_means_form(), __builtin_cpu_supports("ssse3") ? "ssse3" : "scalar");
#elif defined(__aarch64__)
  EXPECT_STREQ(bgr_block_means_form(), "neon");
#else
  EXPECT_STREQ(bgr_block_means_form(), "scalar");
#endif
  // Random rows (and rows at the ends of the range), block spacings the segmenter uses (1, 2, 8)
  // and one it does not, BGR and RGB, any count, and readable lengths from none to past the last
  // block: the rows are exactly as long as `avail` or the scalar form's reads, whichever is more,
  // so a vector read beyond avail would read outside them.
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> byte(0, 255), count(0, 40), pick(0, 3), extra(0, 120);
  const int spacings[4] = {1, 2, 8, 3};
  long vector_blocks = 0;
  for (int t = 0; t < 20000; ++t) {
    const int k = spacings[pick(rng)], n = count(rng), mode = pick(rng);
    const bool rgb = t & 1;
    const std::size_t need = n ? static_cast<std::size_t>(6 * k * (n - 1) + 6) : 0;
    const std::size_t avail = mode == 0 ? need / 2 : need + static_cast<std::size_t>(extra(rng));
    const std::size_t len = std::max(need, avail);
    std::vector<std::uint8_t> r0(len), r1(len);
    for (std::size_t i = 0; i < len; ++i) {
      r0[i] = static_cast<std::uint8_t>(mode == 3 ? (t & 2 ? 255 : 0) : byte(rng));
      r1[i] = static_cast<std::uint8_t>(mode == 3 ? (t & 4 ? 255 : 0) : byte(rng));
    }
    std::vector<std::uint8_t> want(3 * n + 3, 7), got(3 * n + 3, 7);
    bgr_block_means_scalar(r0.data(), r1.data(), n, k, rgb, want.data(), want.data() + n, want.data() + 2 * n);
    bgr_block_means(r0.data(), r1.data(), avail, n, k, rgb, got.data(), got.data() + n, got.data() + 2 * n);
    ASSERT_EQ(got, want) << "case " << t << " k " << k << " n " << n << " avail " << avail;
    if (k <= 2 && avail >= static_cast<std::size_t>(48 * k)) vector_blocks += n;
  }
  EXPECT_GT(vector_blocks, 50000);  // the vector forms' reach
}
