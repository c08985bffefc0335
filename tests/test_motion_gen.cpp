// Procedural motions on the CMU-like skeleton: structure, sign conventions (checked with
// forward kinematics), plausibility, determinism and continuity.
#include "algo/mocap/motion_gen.h"
#include "algo/core/units.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "tests/mocap_dir.h"

namespace posegraph {
namespace {

constexpr double kScale = kCmuMetresPerUnit;

const std::vector<std::string> kCmuNames = {
    "Hips",         "LHipJoint",      "LeftUpLeg",      "LeftLeg",         "LeftFoot",
    "LeftToeBase",  "RHipJoint",      "RightUpLeg",     "RightLeg",        "RightFoot",
    "RightToeBase", "LowerBack",      "Spine",          "Spine1",          "Neck",
    "Neck1",        "Head",           "LeftShoulder",   "LeftArm",         "LeftForeArm",
    "LeftHand",     "LeftFingerBase", "LeftHandIndex1", "LThumb",          "RightShoulder",
    "RightArm",     "RightForeArm",   "RightHand",      "RightFingerBase", "RightHandIndex1",
    "RThumb"};

// World positions of one frame, in metres.
struct Fk {
  const Skeleton* skel = nullptr;
  std::vector<Vec3> p, e;
  std::vector<Mat3> r;

  Fk(const Skeleton& s, std::span<const double> frame)
      : skel(&s), p(s.joints.size()), e(s.joints.size()), r(s.joints.size()) {
    forward_kinematics(s, frame, kScale, p, e, r);
  }
  std::size_t idx(const char* name) const {
    const int i = skel->find(name);
    EXPECT_GE(i, 0) << name;
    return static_cast<std::size_t>(std::max(i, 0));
  }
  Vec3 at(const char* name) const { return p[idx(name)]; }
  Vec3 end(const char* name) const { return e[idx(name)]; }
  Mat3 rot(const char* name) const { return r[idx(name)]; }
  double toes_y() const {
    return std::min(
        {at("LeftToeBase").y, end("LeftToeBase").y, at("RightToeBase").y, end("RightToeBase").y});
  }
};

std::size_t channel(const Skeleton& s, const char* joint, Channel c) {
  const Joint& j = s.joints[static_cast<std::size_t>(s.find(joint))];
  for (std::size_t k = 0; k < j.channels.size(); ++k)
    if (j.channels[k] == c) return static_cast<std::size_t>(j.first_channel) + k;
  ADD_FAILURE() << joint << " has no channel " << channel_name(c);
  return 0;
}

std::vector<MotionKind> moving_kinds() {
  std::vector<MotionKind> k;
  for (const MotionKind m : all_motion_kinds())
    if (m != MotionKind::TPose) k.push_back(m);
  return k;
}

using test::mocap_dir;

Result<Motion> read_cmu_02_01() {
  const std::string path = mocap_dir() + "/02_01.bvh";
  if (!std::filesystem::exists(path)) return Error{path};
  return read_bvh(path);
}

#define REQUIRE_CMU(var)                                                 \
  auto var = read_cmu_02_01();                                           \
  if (!var.ok() && !std::filesystem::exists(mocap_dir() + "/02_01.bvh")) \
    GTEST_SKIP() << "CMU motion capture not found at " << mocap_dir()    \
                 << "; set POSEGRAPH_MOCAP_DIR";                         \
  ASSERT_TRUE(var.ok()) << var.error()

double angle_deg(const Vec3& a, const Vec3& b) {
  const double c = dot(a, b) / (norm(a) * norm(b));
  return rad2deg(std::acos(std::clamp(c, -1.0, 1.0)));
}

// --- skeleton -------------------------------------------------------------------------------

TEST(MotionGenSkeleton, CmuJointNamesHierarchyAndChannels) {
  const Skeleton s = make_cmu_like_skeleton();
  ASSERT_EQ(s.joints.size(), 31u);
  EXPECT_EQ(s.channel_count, 96);
  for (std::size_t i = 0; i < s.joints.size(); ++i) EXPECT_EQ(s.joints[i].name, kCmuNames[i]);
  const auto parent = [&](const char* j) {
    const int p = s.joints[static_cast<std::size_t>(s.find(j))].parent;
    return p < 0 ? std::string("-") : s.joints[static_cast<std::size_t>(p)].name;
  };
  EXPECT_EQ(parent("Hips"), "-");
  EXPECT_EQ(parent("LHipJoint"), "Hips");
  EXPECT_EQ(parent("LowerBack"), "Hips");
  EXPECT_EQ(parent("Neck"), "Spine1");
  EXPECT_EQ(parent("LeftShoulder"), "Spine1");
  EXPECT_EQ(parent("RightShoulder"), "Spine1");
  EXPECT_EQ(parent("LThumb"), "LeftHand");
  EXPECT_EQ(parent("LeftHandIndex1"), "LeftFingerBase");
  EXPECT_EQ(parent("RightToeBase"), "RightFoot");
  using C = Channel;
  EXPECT_EQ(s.joints[0].channels, (std::vector<C>{C::Xposition, C::Yposition, C::Zposition,
                                                  C::Zrotation, C::Yrotation, C::Xrotation}));
  int first = 6;
  for (std::size_t i = 1; i < s.joints.size(); ++i) {
    EXPECT_EQ(s.joints[i].channels, (std::vector<C>{C::Zrotation, C::Yrotation, C::Xrotation}));
    EXPECT_EQ(s.joints[i].first_channel, first);
    first += 3;
  }
  const std::set<std::string> ends = {"LeftToeBase", "RightToeBase",    "Head",  "LeftHandIndex1",
                                      "LThumb",      "RightHandIndex1", "RThumb"};
  for (const Joint& j : s.joints) EXPECT_EQ(j.has_end_site, ends.count(j.name) == 1) << j.name;
}

TEST(MotionGenSkeleton, SameStructureAndBoneDirectionsAsCmuFile) {
  REQUIRE_CMU(cmu);
  const Skeleton s = make_cmu_like_skeleton();
  const Skeleton& c = cmu->skeleton;
  EXPECT_TRUE(s.same_structure(c));
  EXPECT_TRUE(c.same_structure(s));
  // Bones point the same way and have similar lengths, so CMU channel values mean the same
  // posture on this skeleton.
  for (std::size_t i = 0; i < s.joints.size(); ++i) {
    const Vec3 a = s.joints[i].offset, b = c.joints[i].offset;
    EXPECT_EQ(norm(a) == 0, norm(b) == 0) << s.joints[i].name;
    if (norm(a) > 0 && norm(b) > 0) {
      EXPECT_LT(angle_deg(a, b), 10.0) << s.joints[i].name;
      EXPECT_NEAR(norm(a) / norm(b), 1.0, 0.2) << s.joints[i].name;
    }
    EXPECT_EQ(s.joints[i].has_end_site, c.joints[i].has_end_site) << s.joints[i].name;
    if (s.joints[i].has_end_site) {
      EXPECT_LT(angle_deg(s.joints[i].end_site, c.joints[i].end_site), 10.0) << s.joints[i].name;
    }
  }
}

TEST(MotionGenSkeleton, ZeroRotationsIsTheCmuTPose) {
  const Skeleton s = make_cmu_like_skeleton();
  const std::vector<double> zero(96, 0.0);
  const Fk k(s, zero);
  // Arms along +-X, horizontal.
  EXPECT_NEAR(k.at("LeftHand").y, k.at("LeftArm").y, 1e-12);
  EXPECT_NEAR(k.at("RightHand").y, k.at("RightArm").y, 1e-12);
  EXPECT_GT(k.at("LeftHand").x - k.at("LeftArm").x, 0.4);
  EXPECT_LT(k.at("RightHand").x - k.at("RightArm").x, -0.4);
  // Legs down, splayed outwards by 20 degrees as in the CMU skeleton.
  const Vec3 thigh = k.at("LeftLeg") - k.at("LeftUpLeg");
  EXPECT_LT(thigh.y, -0.3);
  EXPECT_NEAR(angle_deg(thigh, {0, -1, 0}), 20.0, 1e-9);
  EXPECT_GT(thigh.x, 0);
  EXPECT_LT(k.at("LeftFoot").y, k.at("LeftLeg").y);
  // Toes forward (+Z), head up.
  EXPECT_GT(k.end("LeftToeBase").z - k.at("LeftFoot").z, 0.1);
  EXPECT_GT(k.end("RightToeBase").z - k.at("RightFoot").z, 0.1);
  EXPECT_GT(k.end("Head").y, k.at("Neck1").y + 0.1);
  // Mirror symmetric.
  for (std::size_t i = 0; i < s.joints.size(); ++i) {
    const std::string& n = s.joints[i].name;
    std::string m = n;
    if (n.rfind("Left", 0) == 0) m = "Right" + n.substr(4);
    if (n.rfind("L", 0) == 0 && n != "LowerBack" && n.rfind("Left", 0) != 0) m = "R" + n.substr(1);
    if (m == n) continue;
    const Vec3 a = k.p[i], b = k.p[static_cast<std::size_t>(s.find(m))];
    EXPECT_NEAR(a.x, -b.x, 1e-12) << n;
    EXPECT_NEAR(a.y, b.y, 1e-12) << n;
    EXPECT_NEAR(a.z, b.z, 1e-12) << n;
  }
}

TEST(MotionGenSkeleton, AdultProportionsWhenStanding) {
  const Motion m = generate_motion(MotionKind::WalkInPlace);  // any clip: take the skeleton
  std::vector<double> stand(96, 0.0);
  stand[channel(m.skeleton, "LeftUpLeg", Channel::Zrotation)] = -20;
  stand[channel(m.skeleton, "RightUpLeg", Channel::Zrotation)] = 20;
  const Fk k(m.skeleton, stand);
  EXPECT_NEAR(k.at("LeftUpLeg").x, k.at("LeftFoot").x, 1e-12);  // straight legs
  const double floor = k.toes_y();
  EXPECT_NEAR(k.at("Hips").y - floor, 0.96, 0.05);   // 17.1 units
  EXPECT_NEAR(k.end("Head").y - floor, 1.46, 0.08);  // like CMU subject 02's head End Site
  EXPECT_NEAR(k.end("LeftHandIndex1").x - k.end("RightHandIndex1").x, 1.46, 0.1);  // arm span
}

// --- sign conventions -----------------------------------------------------------------------

TEST(MotionGenSigns, ArmAndLegRotations) {
  const Skeleton s = make_cmu_like_skeleton();
  auto pose = [&](std::initializer_list<std::pair<std::pair<const char*, Channel>, double>> v) {
    std::vector<double> f(96, 0.0);
    for (const auto& [jc, deg] : v) f[channel(s, jc.first, jc.second)] = deg;
    return Fk(s, f);
  };
  using C = Channel;
  {  // LeftArm Z -80 / RightArm Z +80: arms down by the sides.
    const Fk k = pose({{{"LeftArm", C::Zrotation}, -80}, {{"RightArm", C::Zrotation}, 80}});
    EXPECT_LT(k.at("LeftHand").y, k.at("LeftArm").y - 0.4);
    EXPECT_LT(k.at("RightHand").y, k.at("RightArm").y - 0.4);
    EXPECT_GT(k.at("LeftHand").x, k.at("LeftArm").x);  // still on its own side
    EXPECT_LT(k.at("RightHand").x, k.at("RightArm").x);
  }
  {  // LeftArm Y -90 / RightArm Y +90: arms forward.
    const Fk k = pose({{{"LeftArm", C::Yrotation}, -90}, {{"RightArm", C::Yrotation}, 90}});
    EXPECT_GT(k.at("LeftHand").z, k.at("LeftArm").z + 0.4);
    EXPECT_GT(k.at("RightHand").z, k.at("RightArm").z + 0.4);
  }
  {  // Hip flexion is negative X: the foot goes forward; knee flexion positive X: back.
    const Fk k = pose({{{"LeftUpLeg", C::Zrotation}, -20}, {{"LeftUpLeg", C::Xrotation}, -30}});
    EXPECT_GT(k.at("LeftFoot").z, k.at("LeftUpLeg").z + 0.2);
    const Fk b = pose({{{"LeftUpLeg", C::Zrotation}, -20}, {{"LeftLeg", C::Xrotation}, 40}});
    EXPECT_LT(b.at("LeftFoot").z, b.at("LeftLeg").z - 0.2);
  }
  {  // Spine X > 0 leans forward.
    const Fk k = pose({{{"LowerBack", C::Xrotation}, 30}});
    EXPECT_GT(k.end("Head").z, k.at("Hips").z + 0.2);
  }
}

// --- generated clips ------------------------------------------------------------------------

TEST(MotionGen, NamesAndKinds) {
  const auto kinds = all_motion_kinds();
  ASSERT_EQ(kinds.size(), 7u);
  EXPECT_EQ(kinds.front(), MotionKind::TPose);
  std::set<std::string> names;
  for (const MotionKind k : kinds) {
    const std::string n = motion_kind_name(k);
    EXPECT_FALSE(n.empty());
    for (const char c : n) EXPECT_TRUE((c >= 'a' && c <= 'z') || c == '_') << n;
    names.insert(n);
  }
  EXPECT_EQ(names.size(), kinds.size());
  EXPECT_STREQ(motion_kind_name(MotionKind::WalkInPlace), "walk_in_place");
  EXPECT_STREQ(motion_kind_name(MotionKind::ArmRaise), "arm_raise");
  EXPECT_STREQ(motion_kind_name(MotionKind::TPose), "tpose");
}

TEST(MotionGen, FrameCountAndRate) {
  const Motion d = generate_motion(MotionKind::Wave);
  EXPECT_EQ(d.frame_count(), 480);  // 4 s at 120 fps
  EXPECT_DOUBLE_EQ(d.frame_time, 1.0 / 120.0);
  GenOptions o;
  o.fps = 60;
  o.seconds = 2;
  const Motion m = generate_motion(MotionKind::Wave, o);
  EXPECT_EQ(m.frame_count(), 120);
  EXPECT_DOUBLE_EQ(m.frame_time, 1.0 / 60.0);
  EXPECT_TRUE(m.skeleton.same_structure(make_cmu_like_skeleton()));
  o.seconds = 0;
  EXPECT_EQ(generate_motion(MotionKind::Wave, o).frame_count(), 1);
}

TEST(MotionGen, FrameZeroIsTheTPose) {
  for (const MotionKind kind : all_motion_kinds()) {
    const Motion m = generate_motion(kind);
    const auto f = m.frame(0);
    for (std::size_t c = 3; c < f.size(); ++c)
      ASSERT_EQ(f[c], 0.0) << motion_kind_name(kind) << " channel " << c;
    EXPECT_EQ(f[0], 0.0);
    EXPECT_EQ(f[2], 0.0);
    EXPECT_NEAR(Fk(m.skeleton, f).toes_y(), 0.0, 1e-9) << motion_kind_name(kind);
  }
  GenOptions o;
  o.tpose_first = false;
  const Motion m = generate_motion(MotionKind::ArmRaise, o);
  EXPECT_NE(m.frame(0)[channel(m.skeleton, "LeftArm", Channel::Zrotation)], 0.0);
  // The held T-pose stays a T-pose.
  const Motion t = generate_motion(MotionKind::TPose);
  for (int i = 0; i < t.frame_count(); ++i)
    for (std::size_t c = 3; c < 96; ++c) ASSERT_EQ(t.frame(i)[c], 0.0);
}

TEST(MotionGen, DeterministicPerSeed) {
  for (const MotionKind kind : moving_kinds()) {
    GenOptions a;
    a.seed = 7;
    GenOptions b = a;
    b.seed = 8;
    const Motion x = generate_motion(kind, a), y = generate_motion(kind, a),
                 z = generate_motion(kind, b);
    EXPECT_EQ(x.values, y.values) << motion_kind_name(kind);
    ASSERT_EQ(x.values.size(), z.values.size());
    double diff = 0;
    for (std::size_t i = 0; i < x.values.size(); ++i)
      diff = std::max(diff, std::abs(x.values[i] - z.values[i]));
    EXPECT_GT(diff, 1.0) << motion_kind_name(kind);  // degrees
  }
}

// Largest frame-to-frame move of any joint or End Site, in metres.
double max_step(const Motion& m) {
  double worst = 0;
  std::vector<Vec3> pp, pe;
  for (int i = 0; i < m.frame_count(); ++i) {
    const Fk k(m.skeleton, m.frame(i));
    if (i > 0)
      for (std::size_t j = 0; j < k.p.size(); ++j)
        worst = std::max({worst, norm(k.p[j] - pp[j]), norm(k.e[j] - pe[j])});
    pp = k.p;
    pe = k.e;
  }
  return worst;
}

TEST(MotionGen, ContinuousAt120Fps) {
  // 5 cm per frame at 120 fps is 6 m/s: faster than any of these motions should be.
  for (const MotionKind kind : all_motion_kinds()) {
    for (const unsigned seed : {1u, 2u, 3u, 99u}) {
      GenOptions o;
      o.seed = seed;
      EXPECT_LT(max_step(generate_motion(kind, o)), 0.05)
          << motion_kind_name(kind) << " seed " << seed;
    }
  }
}

TEST(MotionGen, FeetStayOnTheFloor) {
  for (const MotionKind kind : all_motion_kinds()) {
    const Motion m = generate_motion(kind);
    double lowest = 1e9, highest_low = -1e9;
    for (int i = 0; i < m.frame_count(); ++i) {
      const Fk k(m.skeleton, m.frame(i));
      const double toes = k.toes_y();
      lowest = std::min(lowest, toes);
      highest_low = std::max(highest_low, toes);
      EXPECT_GT(k.at("LeftFoot").y, 0.0);
      EXPECT_GT(k.at("RightFoot").y, 0.0);
      // Standing height: root between a deep squat and straight legs.
      EXPECT_GT(m.frame(i)[1], 8.0) << motion_kind_name(kind) << " frame " << i;
      EXPECT_LT(m.frame(i)[1], 17.2) << motion_kind_name(kind) << " frame " << i;
      EXPECT_LT(std::abs(m.frame(i)[0]), 2.0);  // root X/Z near 0 (units)
      EXPECT_LT(std::abs(m.frame(i)[2]), 4.0);
    }
    EXPECT_GT(lowest, -1e-9) << motion_kind_name(kind);      // never below the floor
    EXPECT_LT(highest_low, 0.05) << motion_kind_name(kind);  // never floating
  }
}

TEST(MotionGen, StandingHipHeightLikeCmu) {
  const Motion m = generate_motion(MotionKind::Wave);
  EXPECT_NEAR(m.frame(m.frame_count() - 1)[1], 17.1, 0.05);  // legs straight: 17.1 units
  EXPECT_NEAR(m.frame(0)[1], 16.2, 0.1);                     // T-pose, legs splayed
}

TEST(MotionGen, ArmRaiseGoesFromDownToOverhead) {
  for (const unsigned seed : {1u, 2u, 3u}) {
    GenOptions o;
    o.seed = seed;
    const Motion m = generate_motion(MotionKind::ArmRaise, o);
    bool down = false, overhead = false;
    for (int i = 0; i < m.frame_count(); ++i) {
      const Fk k(m.skeleton, m.frame(i));
      const double head = k.end("Head").y;
      down = down || (k.at("LeftHand").y < k.at("LeftArm").y - 0.4 &&
                      k.at("RightHand").y < k.at("RightArm").y - 0.4);
      overhead = overhead || (k.at("LeftHand").y > head + 0.2 && k.at("RightHand").y > head + 0.2);
    }
    EXPECT_TRUE(down) << seed;
    EXPECT_TRUE(overhead) << seed;
  }
}

TEST(MotionGen, WaveRaisesTheRightHandAndWaves) {
  const Motion m = generate_motion(MotionKind::Wave);
  double lo = 1e9, hi = -1e9;
  int reversals = 0;
  double prev_x = 0, prev_dx = 0;
  for (int i = static_cast<int>(1.2 / m.frame_time); i < m.frame_count(); ++i) {
    const Fk k(m.skeleton, m.frame(i));
    EXPECT_GT(k.at("RightHand").y, k.at("RightArm").y + 0.15) << i;
    EXPECT_LT(k.at("LeftHand").y, k.at("LeftArm").y - 0.3) << i;
    const double x = k.at("RightHand").x;
    lo = std::min(lo, x);
    hi = std::max(hi, x);
    const double dx = x - prev_x;
    if (prev_dx != 0 && dx * prev_dx < 0) ++reversals;
    if (dx != 0) prev_dx = dx;
    prev_x = x;
  }
  EXPECT_GT(hi - lo, 0.08);  // the hand moves side to side
  EXPECT_GE(reversals, 4);   // several times
}

TEST(MotionGen, ReachForwardAndSidewaysWithEitherArm) {
  GenOptions o;
  o.seconds = 10;
  const Motion m = generate_motion(MotionKind::Reach, o);
  double fwd_l = -1e9, fwd_r = -1e9, side_l = -1e9, side_r = -1e9;
  for (int i = 0; i < m.frame_count(); ++i) {
    const Fk k(m.skeleton, m.frame(i));
    const Vec3 l = k.at("LeftHand") - k.at("LeftArm"), r = k.at("RightHand") - k.at("RightArm");
    fwd_l = std::max(fwd_l, l.z);
    fwd_r = std::max(fwd_r, r.z);
    if (l.z < 0.25) side_l = std::max(side_l, l.x);
    if (r.z < 0.25) side_r = std::max(side_r, -r.x);
  }
  EXPECT_GT(fwd_l, 0.4);
  EXPECT_GT(fwd_r, 0.4);
  EXPECT_GT(side_l, 0.35);
  EXPECT_GT(side_r, 0.35);
}

TEST(MotionGen, SquatLowersTheHipsWithFeetOnTheFloor) {
  const double stand_hips = 17.1 * kScale, ankle_h = 0.6 * kScale;
  for (const unsigned seed : {1u, 2u, 3u}) {
    GenOptions o;
    o.seed = seed;
    const Motion m = generate_motion(MotionKind::Squat, o);
    double low = 1e9;
    for (int i = static_cast<int>(0.6 / m.frame_time); i < m.frame_count(); ++i) {
      const Fk k(m.skeleton, m.frame(i));
      low = std::min(low, k.at("Hips").y);
      for (const char* foot : {"LeftFoot", "RightFoot"}) {
        EXPECT_NEAR(k.at(foot).y, ankle_h, 0.005) << foot << " frame " << i;  // flat, planted
        EXPECT_NEAR(k.at(foot).z, 0.6 * kScale, 0.02) << foot << " frame " << i;
      }
      EXPECT_NEAR(k.toes_y(), 0.0, 0.005) << i;
      EXPECT_GT(k.at("LeftHand").z, k.at("LeftArm").z + 0.3) << i;  // arms forward
      EXPECT_GT(k.at("RightHand").z, k.at("RightArm").z + 0.3) << i;
      EXPECT_GT(k.at("Hips").z, k.at("LeftFoot").z - 0.45) << i;  // hips back, not behind heels
    }
    EXPECT_LT(low, stand_hips - 0.25) << seed;  // the hips go down
  }
}

TEST(MotionGen, WalkInPlaceSwingsLegsForwardAndKneesBendBackwards) {
  for (const unsigned seed : {1u, 2u, 3u}) {
    GenOptions o;
    o.seed = seed;
    const Motion m = generate_motion(MotionKind::WalkInPlace, o);
    const Skeleton& s = m.skeleton;
    const std::size_t hip_x[2] = {channel(s, "LeftUpLeg", Channel::Xrotation),
                                  channel(s, "RightUpLeg", Channel::Xrotation)};
    const std::size_t knee_x[2] = {channel(s, "LeftLeg", Channel::Xrotation),
                                   channel(s, "RightLeg", Channel::Xrotation)};
    const char* up[2] = {"LeftUpLeg", "RightUpLeg"};
    const char* knee[2] = {"LeftLeg", "RightLeg"};
    const char* ankle[2] = {"LeftFoot", "RightFoot"};
    const char* hand[2] = {"LeftHand", "RightHand"};
    int most_flexed[2] = {-1, -1};
    double max_bend = 0, lift[2] = {0, 0};
    for (int i = static_cast<int>(0.6 / m.frame_time); i < m.frame_count(); ++i) {
      const Fk k(s, m.frame(i));
      for (int side = 0; side < 2; ++side) {
        // The shank bends backwards relative to the thigh, about the hip's X axis.
        const Vec3 thigh = k.at(knee[side]) - k.at(up[side]);
        const Vec3 shank = k.at(ankle[side]) - k.at(knee[side]);
        const Vec3 axis = k.rot(up[side]) * Vec3{1, 0, 0};
        EXPECT_GT(dot(cross(thigh, shank), axis), -1e-12) << "hyper-extended, frame " << i;
        EXPECT_GE(m.frame(i)[knee_x[side]], 0.0);
        max_bend = std::max(max_bend, angle_deg(thigh, shank));
        lift[side] = std::max(lift[side], k.at(ankle[side]).y - 0.6 * kScale);
        if (most_flexed[side] < 0 ||
            m.frame(i)[hip_x[side]] < m.frame(most_flexed[side])[hip_x[side]])
          most_flexed[side] = i;
      }
    }
    EXPECT_GT(max_bend, 30.0) << seed;  // the knee bends in the swing
    for (int side = 0; side < 2; ++side) {
      const int other = 1 - side;
      EXPECT_GT(lift[side], 0.03) << seed;  // each foot leaves the floor
      const Fk k(s, m.frame(most_flexed[side]));
      // The swinging foot goes forward (+Z); the opposite arm swings forward.
      EXPECT_GT(k.at(ankle[side]).z, k.at(ankle[other]).z + 0.1) << seed << " side " << side;
      EXPECT_GT(k.at(ankle[side]).z, k.at("Hips").z) << seed << " side " << side;
      EXPECT_GT(k.at(hand[other]).z, k.at(hand[side]).z + 0.05) << seed << " side " << side;
    }
  }
}

TEST(MotionGen, TurnSweepsAboutTheVerticalWhileStepping) {
  for (const unsigned seed : {1u, 2u, 3u}) {
    GenOptions o;
    o.seed = seed;
    const Motion m = generate_motion(MotionKind::Turn, o);
    const std::size_t yaw = channel(m.skeleton, "Hips", Channel::Yrotation);
    double lo = 1e9, hi = -1e9, lift_l = 0, lift_r = 0, facing_lo = 1e9, facing_hi = -1e9;
    for (int i = 0; i < m.frame_count(); ++i) {
      lo = std::min(lo, m.frame(i)[yaw]);
      hi = std::max(hi, m.frame(i)[yaw]);
      const Fk k(m.skeleton, m.frame(i));
      lift_l = std::max(lift_l, k.at("LeftFoot").y - 0.6 * kScale);
      lift_r = std::max(lift_r, k.at("RightFoot").y - 0.6 * kScale);
      const Vec3 fwd = k.rot("Hips") * Vec3{0, 0, 1};
      const double facing = rad2deg(std::atan2(fwd.x, fwd.z));
      facing_lo = std::min(facing_lo, facing);
      facing_hi = std::max(facing_hi, facing);
      EXPECT_LT(std::hypot(k.at("Hips").x, k.at("Hips").z), 0.1);  // turning on the spot
    }
    EXPECT_GT(hi - lo, 120.0) << seed;
    EXPECT_GT(facing_hi - facing_lo, 120.0) << seed;
    EXPECT_GT(lift_l, 0.005) << seed;  // small steps
    EXPECT_GT(lift_r, 0.005) << seed;
  }
}

TEST(MotionGen, DemoChainsEveryKindFromTheTPose) {
  const Motion d = generate_demo_motion();
  EXPECT_TRUE(d.skeleton.same_structure(make_cmu_like_skeleton()));
  // Six 4 s segments at 120 fps overlapping by 0.5 s.
  EXPECT_EQ(d.frame_count(), 6 * 480 - 5 * 60);
  for (std::size_t c = 3; c < 96; ++c) ASSERT_EQ(d.frame(0)[c], 0.0);
  EXPECT_LT(max_step(d), 0.05);
  const std::size_t yaw = channel(d.skeleton, "Hips", Channel::Yrotation);
  double lo_hips = 1e9, yaw_lo = 1e9, yaw_hi = -1e9, toes_lo = 1e9, toes_hi = -1e9;
  for (int i = 0; i < d.frame_count(); ++i) {
    const Fk k(d.skeleton, d.frame(i));
    lo_hips = std::min(lo_hips, k.at("Hips").y);
    yaw_lo = std::min(yaw_lo, d.frame(i)[yaw]);
    yaw_hi = std::max(yaw_hi, d.frame(i)[yaw]);
    toes_lo = std::min(toes_lo, k.toes_y());
    toes_hi = std::max(toes_hi, k.toes_y());
  }
  EXPECT_LT(lo_hips, 17.1 * kScale - 0.25);  // the squat is in there
  EXPECT_GT(yaw_hi - yaw_lo, 120.0);         // and the turn
  EXPECT_GT(toes_lo, -1e-9);                 // feet on the floor through the blends
  EXPECT_LT(toes_hi, 0.05);
  GenOptions o;
  o.seed = 5;
  EXPECT_EQ(generate_demo_motion(o).values, generate_demo_motion(o).values);
  EXPECT_NE(generate_demo_motion(o).values, d.values);
}

TEST(MotionGen, RoundTripsThroughBvhText) {
  const Motion m = generate_motion(MotionKind::Reach);
  auto r = parse_bvh(format_bvh(m), "generated.bvh");
  ASSERT_TRUE(r.ok()) << r.error();
  ASSERT_TRUE(r->skeleton.same_structure(m.skeleton));
  for (std::size_t j = 0; j < m.skeleton.joints.size(); ++j) {
    EXPECT_LT(norm(r->skeleton.joints[j].offset - m.skeleton.joints[j].offset), 1e-6);
    EXPECT_LT(norm(r->skeleton.joints[j].end_site - m.skeleton.joints[j].end_site), 1e-6);
  }
  ASSERT_EQ(r->values.size(), m.values.size());
  for (std::size_t i = 0; i < m.values.size(); ++i) ASSERT_NEAR(r->values[i], m.values[i], 1e-6);
  EXPECT_EQ(r->skipped_zero_frames, 0);
}

}  // namespace
}  // namespace posegraph
