#include "algo/offline/render.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <set>
#include <string>
#include <vector>

#include "test_body.h"

using namespace posegraph;
using posegraph::test::cmu_person;
using posegraph::test::make_skeleton;
using posegraph::test::rest_points;

namespace {


Rect bbox(const Image8& m, int* area = nullptr) {
  int x0 = m.width, y0 = m.height, x1 = -1, y1 = -1, a = 0;
  for (int y = 0; y < m.height; ++y)
    for (int x = 0; x < m.width; ++x)
      if (m.row(y)[x]) {
        x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
        ++a;
      }
  if (area) *area = a;
  if (x1 < 0) return {};
  return {x0, y0, x1 - x0 + 1, y1 - y0 + 1};
}

int capsule_part_from(const BodyModel& m, const Skeleton& s, const char* joint) {
  const int J = m.joint_count();
  for (const Capsule& c : m.capsules()) {
    if (c.from < J && s.joints[c.from].name == joint) return c.part;
  }
  return -1;
}

}  // namespace

TEST(BodyModel, CmuNamesGetBodyParts) {
  const Skeleton s = cmu_person(false);
  const BodyModel m(s);
  EXPECT_EQ(m.joint_count(), 31);
  std::set<int> parts;
  double thigh_r = 0, head_r = 0;
  for (const Capsule& c : m.capsules()) {
    parts.insert(c.part);
    ASSERT_GE(c.from, 0);
    ASSERT_LT(c.from, 62);
    ASSERT_LT(c.to, 62);
    EXPECT_GT(c.r0, 0);
    EXPECT_GT(c.r1, 0);
    if (c.from < 31 && s.joints[c.from].name == "LeftUpLeg") thigh_r = c.r0;
    if (c.from < 31 && s.joints[c.from].name == "Head") head_r = std::max(c.r0, c.r1);
    // Zero-length bones are skipped.
    const std::vector<Vec3> p = rest_points(s);
    if (c.from != c.to) {
      EXPECT_GT(norm(p[c.from] - p[c.to]), 1e-6);
    }
  }
  EXPECT_NEAR(thigh_r, 0.085, 0.02);
  EXPECT_NEAR(head_r, 0.10, 0.02);
  // head, neck, torso, pelvis, 2x (upper arm, forearm, hand, thigh, shin, foot)
  EXPECT_GE(parts.size(), 16u);
  // Hand capsule reaches the index finger's End Site.
  int index1 = -1;
  for (int j = 0; j < 31; ++j)
    if (s.joints[j].name == "LeftHandIndex1") index1 = j;
  bool hand_ok = false;
  for (const Capsule& c : m.capsules())
    if (c.from < 31 && s.joints[c.from].name == "LeftHand" && c.to == 31 + index1) hand_ok = true;
  EXPECT_TRUE(hand_ok);
}

TEST(BodyModel, AliasesAndUnknownJoints) {
  const Skeleton s = make_skeleton({
      {"pelvis", nullptr, {0, 1.0, 0}},
      {"l_hip", "pelvis", {0.1, -0.05, 0}},
      {"l_knee", "l_hip", {0, -0.45, 0}},
      {"l_ankle", "l_knee", {0, -0.42, 0}, true, {0, -0.05, 0.15}},
      {"LeftThigh", "pelvis", {-0.1, -0.05, 0}},
      {"LeftShin", "LeftThigh", {0, -0.45, 0}},
      {"Tail", "pelvis", {0, 0, -0.3}},
      {"Tail2", "Tail", {0, 0, -0.3}},
  });
  const BodyModel m(s);
  double knee_r = 0, thigh_r = 0, tail_r = 0;
  for (const Capsule& c : m.capsules()) {
    const std::string& n = s.joints[c.from].name;
    if (n == "l_hip" && c.to == 2) knee_r = c.r0;
    if (n == "LeftThigh" && c.to == 5) thigh_r = c.r0;
    if (n == "Tail" && c.to == 7) tail_r = c.r0;
  }
  EXPECT_NEAR(knee_r, 0.085, 1e-9);   // l_hip -> l_knee is a thigh
  EXPECT_NEAR(thigh_r, 0.085, 1e-9);  // LeftThigh -> LeftShin too
  EXPECT_NEAR(tail_r, 0.03, 1e-9);    // unknown joints: thin capsule per bone
}

class RenderTest : public ::testing::Test {
 protected:
  CameraModel cam;  // 640x480, fov 45, at (0, 1, 4) looking at (0, 0.9, 0)
};

TEST_F(RenderTest, StandingPersonIsCentredWithPlausibleHeight) {
  const Skeleton s = cmu_person(true);
  const BodyModel m(s);
  const SilhouetteRenderer r(m, cam);
  Image8 mask;
  r.render(rest_points(s), mask);
  ASSERT_EQ(mask.width, 640);
  ASSERT_EQ(mask.height, 480);
  int area = 0;
  const Rect b = bbox(mask, &area);
  ASSERT_FALSE(b.empty());
  const double cx = b.x + 0.5 * b.width;
  EXPECT_NEAR(cx, 320.0, 3.0);
  EXPECT_GT(b.height, 2 * b.width);
  // 1.75 m at 4 m with fov 45 deg over 480 px: 1.75 / (2 * 4 * tan 22.5) * 480 ~ 253 px.
  EXPECT_GT(b.height, 235);
  EXPECT_LT(b.height, 275);
  // Only 0 and 255.
  for (std::uint8_t v : mask.data) ASSERT_TRUE(v == 0 || v == 255);
  // Shoulders broader than the head: width of the silhouette row at shoulder height vs head.
  auto row_width = [&](int y) {
    int n = 0;
    for (int x = 0; x < mask.width; ++x) n += mask.row(y)[x] ? 1 : 0;
    return n;
  };
  const int head_row = b.y + b.height / 20;         // near the top of the head
  const int chest_row = b.y + b.height * 22 / 100;  // around the shoulders/chest
  EXPECT_GT(row_width(chest_row), 2 * row_width(head_row));
  // The legs are apart: a gap in the middle at knee height.
  const int knee_row = b.y + b.height * 75 / 100;
  EXPECT_EQ(mask.row(knee_row)[320], 0);
  EXPECT_EQ(mask.row(knee_row)[320 + 15], 255);
  EXPECT_EQ(mask.row(knee_row)[320 - 15], 255);
}

TEST_F(RenderTest, TPoseIsWiderThanArmsDown) {
  const Skeleton t = cmu_person(false), d = cmu_person(true);
  const BodyModel mt(t), md(d);
  Image8 a, b;
  SilhouetteRenderer(mt, cam).render(rest_points(t), a);
  SilhouetteRenderer(md, cam).render(rest_points(d), b);
  const Rect ra = bbox(a), rb = bbox(b);
  EXPECT_GT(ra.width, 2 * rb.width);
  // Arm span ~ height for an adult.
  EXPECT_NEAR(static_cast<double>(ra.width) / ra.height, 1.0, 0.15);
  EXPECT_NEAR(ra.x + 0.5 * ra.width, 320.0, 3.0);
  EXPECT_NEAR(ra.height, rb.height, 4);
}

TEST_F(RenderTest, PartIdsMatchMask) {
  const Skeleton s = cmu_person(false);
  const BodyModel m(s);
  const SilhouetteRenderer r(m, cam);
  Image8 mask, parts;
  r.render(rest_points(s), mask, &parts);
  ASSERT_EQ(parts.width, mask.width);
  ASSERT_EQ(parts.height, mask.height);
  std::set<int> seen;
  for (std::size_t i = 0; i < mask.data.size(); ++i) {
    ASSERT_EQ(mask.data[i] != 0, parts.data[i] != 0) << i;
    if (parts.data[i]) seen.insert(parts.data[i]);
  }
  EXPECT_GE(seen.size(), 14u);
  const Rect b = bbox(mask);
  // The topmost person pixel belongs to the head, the bottom one to a foot.
  const int head = capsule_part_from(m, s, "Head");
  const int foot = capsule_part_from(m, s, "LeftFoot");
  const int thigh = capsule_part_from(m, s, "LeftUpLeg");
  ASSERT_GE(head, 0);
  ASSERT_GE(foot, 0);
  int top_part = 0, bottom_part = 0;
  for (int x = 0; x < mask.width; ++x) {
    if (parts.row(b.y)[x]) top_part = parts.row(b.y)[x];
    if (parts.row(b.y + b.height - 1)[x]) bottom_part = parts.row(b.y + b.height - 1)[x];
  }
  EXPECT_EQ(top_part, head + 1);
  EXPECT_TRUE(bottom_part == foot + 1 || bottom_part == capsule_part_from(m, s, "RightFoot") + 1)
      << bottom_part;
  // Left thigh (the person's left, image right) at mid-thigh height.
  const int y = b.y + b.height * 60 / 100;
  EXPECT_EQ(parts.row(y)[320 + 15], thigh + 1);
  // Render into the same buffers again: cleared, not accumulated.
  std::vector<Vec3> moved = rest_points(s, Vec3{1.0, 0, 0});
  r.render(moved, mask, &parts);
  EXPECT_EQ(mask.row(b.y + b.height / 2)[320], 0);
}

// Seen from behind, the head hides the neck where they overlap (round the joint between them:
// the head is the broader): no skin (Face-labelled) pixel at or above the head joint's row, even
// when the head leans forward, away from the camera, so that the neck's centre is the nearer.
// The renderer painted capsules by centre depth alone and put the neck over the back of the
// head: a skin patch inside the hair where a face would be, which made nodes facing away
// explain a face seen from the front (held-out 08_07, heading4 note).
// Renders the synthetic CMU-named person with the head bowed `lean` metres forward (+Z), facing
// the camera or turned round, and counts the Face and Hair labels at or above the head joint's
// image row.
struct HeadLabels {
  int face = 0, hair = 0;
};
HeadLabels head_labels(const CameraModel& cam, double lean, bool away) {
  const Skeleton s = cmu_person(true);
  const BodyModel m(s);
  const SilhouetteRenderer r(m, cam);
  const Projector proj(cam);
  const int J = m.joint_count();
  int head = -1;
  for (int j = 0; j < J; ++j)
    if (s.joints[j].name == "Head") head = j;
  EXPECT_GE(head, 0);
  HeadLabels out;
  if (head < 0) return out;
  std::vector<Vec3> p = rest_points(s);
  p[static_cast<std::size_t>(J + head)].z += lean;
  if (away)
    for (Vec3& v : p) v = Vec3{-v.x, v.y, -v.z};
  Image8 mask, parts;
  r.render(p, mask, &parts);
  double hx = 0, hy = 0, hd = 0;
  EXPECT_TRUE(proj.project(p[static_cast<std::size_t>(head)], hx, hy, hd));
  for (int y = 0; y <= static_cast<int>(hy); ++y)
    for (int x = 0; x < parts.width; ++x) {
      const PartLabel l = part_label_of(parts.row(y)[x]);
      out.face += l == PartLabel::Face ? 1 : 0;
      out.hair += l == PartLabel::Hair ? 1 : 0;
    }
  return out;
}

TEST_F(RenderTest, NeckDoesNotShowThroughTheBackOfTheHead) {
  // Facing away with the head leaning forward: no skin (the neck is labelled Face) above the
  // head joint, and the back of the head is hair.
  for (const double lean : {0.0, 0.03, 0.06}) {
    const HeadLabels h = head_labels(cam, lean, true);
    EXPECT_GT(h.hair, 100) << "lean " << lean;
    EXPECT_EQ(h.face, 0) << "lean " << lean;
  }
}

// The face decal shows where the head's front faces the camera, whichever way the head tilts:
// seen from the front with the head bowed, the face is there (above the head joint's row);
// seen from behind with the head bowed, it is not. The decal was ordered by its own centre,
// which sits below the head's centre along the head: a bowed head put it behind the head
// capsule from the front (no face on a person facing the camera, tuning 06_14 facing away) and
// in front of it from behind (a face on the back of the head, held-out 02_05; heading5 note).
TEST_F(RenderTest, FaceShowsOnlyWhereTheHeadFacesTheCamera) {
  for (const bool away : {false, true})
    for (const double lean : {0.0, 0.04, 0.08, 0.12}) {
      const int face = head_labels(cam, lean, away).face;
      if (away)
        EXPECT_EQ(face, 0) << "from behind, lean " << lean;
      else
        EXPECT_GT(face, 50) << "from the front, lean " << lean;
    }
}

TEST_F(RenderTest, PointsBehindCameraAreClipped) {
  const Skeleton s = make_skeleton({{"A", nullptr, {0, 1, 0}}, {"B", "A", {0, 0, 8}}});
  const BodyModel m(s);
  ASSERT_EQ(m.capsules().size(), 1u);
  Image8 mask;
  SilhouetteRenderer(m, cam).render(rest_points(s), mask);  // B is behind the camera
  int area = 0;
  const Rect b = bbox(mask, &area);
  EXPECT_GT(area, 100);
  EXPECT_FALSE(b.empty());
  // Too few points: nothing drawn, no crash.
  std::vector<Vec3> few(1);
  SilhouetteRenderer(m, cam).render(few, mask);
  EXPECT_TRUE(bbox(mask).empty());
}

TEST(GreenScreen, ComposesBackdropAndPerson) {
  Image8 mask(64, 48, 1, 0), parts(64, 48, 1, 0);
  for (int y = 10; y < 40; ++y)
    for (int x = 20; x < 40; ++x) mask.row(y)[x] = 255, parts.row(y)[x] = y < 20 ? 1 : 3;
  GreenScreenOptions opt;
  opt.gradient = 0.5;
  opt.noise_sigma = 0;
  Image8 out;
  compose_green_screen(mask, &parts, opt, out);
  ASSERT_EQ(out.channels, 3);
  ASSERT_EQ(out.width, 64);
  ASSERT_EQ(out.height, 48);
  const std::uint8_t* tl = out.row(0);
  const std::uint8_t* br = out.row(47) + 63 * 3;
  EXPECT_GT(tl[1], tl[0] + 60);  // green dominates
  EXPECT_GT(tl[1], tl[2] + 60);
  EXPECT_LT(br[1], tl[1] * 0.75);  // lighting falls off
  for (int y = 10; y < 40; ++y)
    for (int x = 20; x < 40; ++x) {
      const std::uint8_t* p = out.row(y) + 3 * x;
      EXPECT_LT(p[1], std::max(p[0], p[2])) << x << "," << y;  // not greenish
    }
  // Different parts get different colours.
  EXPECT_NE(out.row(15)[3 * 30 + 2], out.row(30)[3 * 30 + 2]);

  // Noise: deterministic per seed, different across seeds, roughly the requested sigma.
  opt.noise_sigma = 6;
  Image8 n1, n2, n3;
  compose_green_screen(mask, &parts, opt, n1);
  compose_green_screen(mask, &parts, opt, n2);
  opt.seed = 7;
  compose_green_screen(mask, &parts, opt, n3);
  EXPECT_EQ(n1.data, n2.data);
  EXPECT_NE(n1.data, n3.data);
  double s2 = 0;
  for (std::size_t i = 0; i < out.data.size(); ++i) {
    const double d = double(n1.data[i]) - out.data[i];
    s2 += d * d;
  }
  EXPECT_NEAR(std::sqrt(s2 / static_cast<double>(out.data.size())), 6.0, 1.0);
  // The output buffer is reused when its size matches.
  const std::uint8_t* before = n1.data.data();
  compose_green_screen(mask, nullptr, opt, n1);
  EXPECT_EQ(before, n1.data.data());
}
