// Procedural motions on a CMU-like skeleton (see motion_gen.h).
//
// Conventions (CMU / cgspeed, checked numerically in tests/test_motion_gen.cpp): Y up, the
// body faces +Z, the left side is +X. Every non-root joint has channels "Zrotation Yrotation
// Xrotation", so a joint's local rotation is Rz * Ry * Rx. With all rotations zero the arms
// point along +-X and the legs point down but splayed outwards by 20 degrees, exactly like the
// CMU skeleton; standing straight therefore means LeftUpLeg Z = -20 and RightUpLeg Z = +20 (the
// CMU T-pose frames carry +-21 there). Signs, for the left side (the right side is the mirror
// image: Z and Y angles negated, X unchanged):
//   LeftArm Z < 0 lowers the arm, Z > 0 raises it; Y < 0 swings it forward.
//   LeftForeArm Y < 0 bends the elbow forward when the arm hangs down.
//   LeftUpLeg X < 0 flexes the hip (thigh forward), LeftLeg X > 0 flexes the knee (shank back),
//   LeftFoot X < 0 lifts the toes.  Spine X > 0 leans the trunk forward.
// Root height comes from the feet: every frame, the root is lifted so that the lowest point of
// either foot (heel, toe joint, toe tip) touches y = 0, and moved horizontally so that the mean
// of the ankles stays where it is when standing (plus a small sway).
#include "algo/mocap/motion_gen.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>

namespace posegraph {

namespace {

enum J : int {
  kHips,
  kLHipJoint,
  kLeftUpLeg,
  kLeftLeg,
  kLeftFoot,
  kLeftToeBase,
  kRHipJoint,
  kRightUpLeg,
  kRightLeg,
  kRightFoot,
  kRightToeBase,
  kLowerBack,
  kSpine,
  kSpine1,
  kNeck,
  kNeck1,
  kHead,
  kLeftShoulder,
  kLeftArm,
  kLeftForeArm,
  kLeftHand,
  kLeftFingerBase,
  kLeftHandIndex1,
  kLThumb,
  kRightShoulder,
  kRightArm,
  kRightForeArm,
  kRightHand,
  kRightFingerBase,
  kRightHandIndex1,
  kRThumb,
  kJointCount
};
constexpr int kChannelCount = 6 + 3 * (kJointCount - 1);  // 96, as in the CMU files

constexpr double kLegSplay = 20.0;  // degrees the zero-rotation legs point outwards
constexpr double kBlendIn = 0.6;    // seconds from the T-pose frame into the motion
constexpr double kCrossFade = 0.5;  // seconds of blending between demo segments

enum Axis : int { kX = 0, kY = 1, kZ = 2 };

// Index of joint j's rotation about `axis` within a frame: the root has 3 position channels
// then Z Y X, every other joint Z Y X.
constexpr std::size_t rot_index(int j, int axis) {
  const int base = j == 0 ? 3 : 6 + 3 * (j - 1);
  return static_cast<std::size_t>(base + (2 - axis));
}

using Pose = std::array<double, kChannelCount>;

enum class Side { kLeft, kRight };

constexpr int side_joint(Side s, int left_joint) {
  if (s == Side::kLeft) return left_joint;
  return left_joint <= kLeftToeBase ? left_joint + (kRHipJoint - kLHipJoint)
                                    : left_joint + (kRightShoulder - kLeftShoulder);
}

void set_rot(Pose& p, int j, double z, double y, double x) {
  p[rot_index(j, kZ)] = z;
  p[rot_index(j, kY)] = y;
  p[rot_index(j, kX)] = x;
}

// Sets a limb joint given the LEFT side's angles; for the right side the mirror image.
void set_limb(Pose& p, Side s, int left_joint, double z, double y, double x) {
  const double m = s == Side::kLeft ? 1.0 : -1.0;
  set_rot(p, side_joint(s, left_joint), m * z, m * y, x);
}

double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3.0 - 2.0 * x);
}
double sq(double x) {
  return x * x;
}
double lerp(double a, double b, double w) {
  return a + (b - a) * w;
}
double wave(double t, double period, double phase = 0.0) {
  return std::sin(2.0 * kPi * t / period + phase);
}
// 0 at t = 0, 1 at half the period, 0 again at the period.
double bump(double t, double period) {
  return 0.5 - 0.5 * std::cos(2.0 * kPi * t / period);
}

Pose lerp(const Pose& a, const Pose& b, double w) {
  Pose r;
  for (std::size_t i = 0; i < r.size(); ++i) r[i] = lerp(a[i], b[i], w);
  return r;
}

// Deterministic on every platform (std:: distributions are not).
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : s_(seed) {}
  double uniform(double lo, double hi) {
    const double u = static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0);
    return lo + (hi - lo) * u;
  }
  int below(int n) { return static_cast<int>(next() % static_cast<std::uint64_t>(n)); }

 private:
  std::uint64_t next() {  // splitmix64
    std::uint64_t z = (s_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  std::uint64_t s_;
};

// Legs straight down, everything else zero.
void stand(Pose& p) {
  set_limb(p, Side::kLeft, kLeftUpLeg, -kLegSplay, 0, 0);
  set_limb(p, Side::kRight, kLeftUpLeg, -kLegSplay, 0, 0);
}

// One leg of a gait cycle at phase `ph` (radians; the leg swings forward while cos(ph) > 0):
// hip flexion `hip`, knee flexion `knee` in the swing (never negative: the knee never
// hyper-extends). The foot stays flat while it carries weight and hangs `ankle` degrees
// toes-down in the swing.
void gait_leg(Pose& p, Side s, double ph, double hip, double knee, double ankle) {
  const double swing = sq(std::max(0.0, std::cos(ph + 0.5)));
  const double hip_x = -hip * std::sin(ph), knee_x = 3.0 + knee * swing;
  set_limb(p, s, kLeftUpLeg, -kLegSplay, 0, hip_x);
  set_limb(p, s, kLeftLeg, 0, 0, knee_x);
  set_limb(p, s, kLeftFoot, 0, 0, -(hip_x + knee_x) + ankle * swing);
}

// Arm hanging at the side (`down` degrees below horizontal), swung forward by `fwd` degrees,
// elbow bent forward by `elbow` degrees.
void hang_arm(Pose& p, Side s, double down, double fwd, double elbow) {
  set_limb(p, s, kLeftArm, -down, -fwd, 0);
  set_limb(p, s, kLeftForeArm, 0, -elbow, 0);
}

using PoseFn = std::function<void(double t, Pose& p)>;

// Draws the clip's variation from `rng` and returns the pose as a function of time. Angles are
// degrees; root sway (BVH units) goes into the root's X/Z position channels.
PoseFn make_pose_fn(MotionKind kind, Rng& rng) {
  switch (kind) {
    case MotionKind::TPose:
      return [](double, Pose&) {};

    case MotionKind::ArmRaise: {
      const double period = rng.uniform(2.2, 3.2), up = rng.uniform(78, 88),
                   down = rng.uniform(70, 80), fwd = rng.uniform(4, 14), elbow = rng.uniform(4, 12),
                   lag = rng.uniform(0.0, 0.15), arch = rng.uniform(2, 6);
      return [=](double t, Pose& p) {
        stand(p);
        for (const Side s : {Side::kLeft, Side::kRight}) {
          const double e = bump(t - (s == Side::kRight ? lag : 0.0), period);
          set_limb(p, s, kLeftArm, lerp(-down, up, e), -fwd, 0);
          set_limb(p, s, kLeftForeArm, 0, -elbow, 0);
        }
        set_rot(p, kSpine, 0, 0, -arch * bump(t, period));
        set_rot(p, kHead, 0, 0, -2.0 * arch * bump(t, period));
      };
    }

    case MotionKind::Wave: {
      const double raise = rng.uniform(0.6, 1.0), elev = rng.uniform(20, 40),
                   fwd = rng.uniform(5, 20), fore = rng.uniform(60, 75), amp = rng.uniform(15, 25),
                   freq = rng.uniform(1.2, 2.0), phase = rng.uniform(0, 2 * kPi),
                   down = rng.uniform(70, 80), elbow = rng.uniform(5, 15), tilt = rng.uniform(2, 6);
      return [=](double t, Pose& p) {
        stand(p);
        hang_arm(p, Side::kLeft, down, 0, elbow);
        const double e = smoothstep(t / raise);  // the right arm comes up, then waves
        const double w = amp * e * std::sin(2.0 * kPi * freq * t + phase);
        set_limb(p, Side::kRight, kLeftArm, lerp(-down, elev, e), -fwd * e, 0);
        set_limb(p, Side::kRight, kLeftForeArm, fore * e + w, -elbow * (1.0 - e), 0);
        set_limb(p, Side::kRight, kLeftHand, 0.4 * w, 0, 0);
        set_rot(p, kHead, tilt * e, 0, 0);  // head tilts towards the waving arm
      };
    }

    case MotionKind::Reach: {
      const double period = rng.uniform(1.7, 2.3), down = rng.uniform(70, 80),
                   elbow = rng.uniform(5, 15);
      struct Target {
        double z, y, lean_x, lean_z, twist;
      };
      // Left-side targets: forward (slightly up and out) and sideways (up, slightly forward).
      const Target fwd{rng.uniform(10, 35), -rng.uniform(70, 85), rng.uniform(8, 15), 0,
                       rng.uniform(6, 14)};
      const Target side{rng.uniform(15, 40), -rng.uniform(0, 20), 0, rng.uniform(4, 10), 0};
      const int start = rng.below(4);
      return [=](double t, Pose& p) {
        stand(p);
        const double cyc = t / period;
        const int slot = (start + static_cast<int>(std::floor(cyc))) % 4;
        const double e = sq(std::sin(kPi * (cyc - std::floor(cyc))));
        const Side s = slot % 2 == 0 ? Side::kLeft : Side::kRight;
        const Side other = s == Side::kLeft ? Side::kRight : Side::kLeft;
        const Target& g = slot < 2 ? fwd : side;
        hang_arm(p, other, down, 0, elbow);
        set_limb(p, s, kLeftArm, lerp(-down, g.z, e), g.y * e, 0);
        set_limb(p, s, kLeftForeArm, 0, -elbow * (1.0 - e), 0);
        const double m = s == Side::kLeft ? 1.0 : -1.0;  // lean/twist towards the arm
        set_rot(p, kSpine, -m * g.lean_z * e, -m * g.twist * e, g.lean_x * e);
        set_rot(p, kSpine1, 0, -m * 0.5 * g.twist * e, 0.5 * g.lean_x * e);
      };
    }

    case MotionKind::Squat: {
      const double period = rng.uniform(2.4, 3.4), hip = rng.uniform(75, 100),
                   knee = hip + rng.uniform(25, 40), lean = rng.uniform(20, 35),
                   arm_z = rng.uniform(-5, 8), arm_y = rng.uniform(78, 88);
      return [=](double t, Pose& p) {
        const double d = bump(t, period);
        for (const Side s : {Side::kLeft, Side::kRight}) {
          // Foot flat: the hip, knee and ankle X rotations sum to zero.
          set_limb(p, s, kLeftUpLeg, -kLegSplay, 0, -hip * d);
          set_limb(p, s, kLeftLeg, 0, 0, knee * d);
          set_limb(p, s, kLeftFoot, 0, 0, (hip - knee) * d);
          set_limb(p, s, kLeftArm, arm_z, -arm_y, 0);  // arms forward for balance
        }
        set_rot(p, kLowerBack, 0, 0, 0.6 * lean * d);
        set_rot(p, kSpine, 0, 0, 0.4 * lean * d);
        set_rot(p, kHead, 0, 0, -0.5 * lean * d);  // keep looking ahead
      };
    }

    case MotionKind::WalkInPlace: {
      const double cycle = rng.uniform(1.0, 1.25), hip = rng.uniform(18, 28),
                   knee = rng.uniform(45, 60), ankle = rng.uniform(5, 12),
                   arm = rng.uniform(12, 22), down = rng.uniform(72, 80),
                   elbow = rng.uniform(10, 20), pelvis = rng.uniform(2, 5),
                   sway = rng.uniform(0.2, 0.4);
      return [=](double t, Pose& p) {
        const double ph = 2.0 * kPi * t / cycle;
        gait_leg(p, Side::kLeft, ph, hip, knee, ankle);
        gait_leg(p, Side::kRight, ph + kPi, hip, knee, ankle);
        // Each arm swings against the leg on its side.
        const double a = arm * std::sin(ph);
        hang_arm(p, Side::kLeft, down, -a, elbow + 0.3 * std::max(0.0, -a));
        hang_arm(p, Side::kRight, down, a, elbow + 0.3 * std::max(0.0, a));
        set_rot(p, kHips, 0, -pelvis * std::sin(ph), 0);  // swing-side hip goes forward
        set_rot(p, kLowerBack, 0, pelvis * std::sin(ph), 0);
        p[0] = -sway * std::cos(ph);  // weight over the stance leg
      };
    }

    case MotionKind::Turn: {
      const double amp = rng.uniform(70, 110), sweep = rng.uniform(3.5, 5.0),
                   cycle = rng.uniform(0.8, 1.0), hip = rng.uniform(6, 10),
                   knee = rng.uniform(18, 28), arm = rng.uniform(4, 8), down = rng.uniform(72, 80),
                   elbow = rng.uniform(8, 16), dir = rng.uniform(0, 1) < 0.5 ? -1.0 : 1.0;
      return [=](double t, Pose& p) {
        const double ph = 2.0 * kPi * t / cycle;
        gait_leg(p, Side::kLeft, ph, hip, knee, 4);
        gait_leg(p, Side::kRight, ph + kPi, hip, knee, 4);
        const double a = arm * std::sin(ph);
        hang_arm(p, Side::kLeft, down, -a, elbow);
        hang_arm(p, Side::kRight, down, a, elbow);
        const double yaw = dir * amp * wave(t, sweep);
        set_rot(p, kHips, 0, yaw, 0);
        set_rot(p, kNeck1, 0, 0.08 * dir * amp * wave(t, sweep, 0.6), 0);  // head leads
      };
    }
  }
  return [](double, Pose&) {};
}

// Puts the feet on the floor: root height from the lowest foot point, and (optionally) the
// root's horizontal position from the ankles.
class Planter {
 public:
  explicit Planter(const Skeleton& skel)
      : skel_(skel), pos_(skel.joints.size()), ends_(skel.joints.size()), rot_(skel.joints.size()) {
    for (const Side s : {Side::kLeft, Side::kRight}) {
      const Vec3 toe = skel.joints[static_cast<std::size_t>(side_joint(s, kLeftToeBase))].offset;
      heel_[s == Side::kLeft ? 0 : 1] = Vec3{toe.x, toe.y, -0.25};
    }
    Pose p{};
    stand(p);
    ankle_ref_ = mean_ankle(p);
  }

  // Root X/Z of `p` hold a sway that is added to the planted position when `horizontal`;
  // otherwise they are kept as they are.
  void plant(Pose& p, bool horizontal) {
    const double sx = p[0], sz = p[2];
    p[0] = p[1] = p[2] = 0;
    forward_kinematics(skel_, p, 1.0, pos_, ends_, rot_);
    double low = 1e300;
    for (const Side s : {Side::kLeft, Side::kRight}) {
      const auto foot = static_cast<std::size_t>(side_joint(s, kLeftFoot));
      const auto toe = static_cast<std::size_t>(side_joint(s, kLeftToeBase));
      const Vec3 heel = pos_[foot] + rot_[foot] * heel_[s == Side::kLeft ? 0 : 1];
      low = std::min({low, heel.y, pos_[toe].y, ends_[toe].y});
    }
    p[1] = -low;
    if (horizontal) {
      const Vec3 a = mean_ankle_from_fk();
      p[0] = sx + ankle_ref_.x - a.x;
      p[2] = sz + ankle_ref_.z - a.z;
    } else {
      p[0] = sx;
      p[2] = sz;
    }
  }

 private:
  Vec3 mean_ankle(const Pose& p) {
    forward_kinematics(skel_, p, 1.0, pos_, ends_, rot_);
    return mean_ankle_from_fk();
  }
  Vec3 mean_ankle_from_fk() const {
    return (pos_[static_cast<std::size_t>(kLeftFoot)] +
            pos_[static_cast<std::size_t>(kRightFoot)]) *
           0.5;
  }

  const Skeleton& skel_;
  std::vector<Vec3> pos_, ends_;
  std::vector<Mat3> rot_;
  std::array<Vec3, 2> heel_{};
  Vec3 ankle_ref_;
};

// A leg segment of `len` units pointing down, splayed outwards (towards `sx` = +1 left, -1
// right) by kLegSplay degrees like the CMU legs.
Vec3 splayed(double sx, const Vec3& straight) {
  const Mat3 r = axis_rotation(2, sx * kLegSplay);
  return r * straight;
}

int frame_count_for(const GenOptions& opt, double fps) {
  const double s = std::isfinite(opt.seconds) ? std::clamp(opt.seconds, 0.0, 24.0 * 3600.0) : 0.0;
  return std::max(1, static_cast<int>(std::lround(s * fps)));
}

double fps_of(const GenOptions& opt) {
  return std::isfinite(opt.fps) && opt.fps >= 1.0 && opt.fps <= 10000.0 ? opt.fps : 120.0;
}

}  // namespace

Skeleton make_cmu_like_skeleton() {
  using C = Channel;
  const std::vector<Channel> zyx = {C::Zrotation, C::Yrotation, C::Xrotation};
  Skeleton s;
  auto add = [&](const char* name, int parent, Vec3 offset) {
    Joint j;
    j.name = name;
    j.parent = parent;
    j.offset = offset;
    j.channels = parent < 0 ? std::vector<Channel>{C::Xposition, C::Yposition, C::Zposition,
                                                   C::Zrotation, C::Yrotation, C::Xrotation}
                            : zyx;
    j.first_channel = s.channel_count;
    s.channel_count += static_cast<int>(j.channels.size());
    s.joints.push_back(std::move(j));
    return static_cast<int>(s.joints.size()) - 1;
  };
  auto end_site = [&](int j, Vec3 offset) {
    s.joints[static_cast<std::size_t>(j)].has_end_site = true;
    s.joints[static_cast<std::size_t>(j)].end_site = offset;
  };

  // Adult proportions in CMU units (x 0.056444 = metres): hip height 17.1 (0.97 m) when the
  // legs are straightened, head top 25.85 (1.46 m), arm span 25.9.
  const int hips = add("Hips", -1, {0, 0, 0});
  for (const double sx : {1.0, -1.0}) {
    const bool left = sx > 0;
    const int hj = add(left ? "LHipJoint" : "RHipJoint", hips, {0, 0, 0});
    const int up = add(left ? "LeftUpLeg" : "RightUpLeg", hj, {sx * 1.6, -1.8, 0.6});
    const int knee = add(left ? "LeftLeg" : "RightLeg", up, splayed(sx, {0, -7.5, 0}));
    const int ankle = add(left ? "LeftFoot" : "RightFoot", knee, splayed(sx, {0, -7.2, 0}));
    const int toe = add(left ? "LeftToeBase" : "RightToeBase", ankle, splayed(sx, {0, -0.6, 2.2}));
    end_site(toe, {0, 0, 1.1});
  }
  const int lower_back = add("LowerBack", hips, {0, 0, 0});
  const int spine = add("Spine", lower_back, {0, 2.0, -0.1});
  const int spine1 = add("Spine1", spine, {0, 2.05, -0.05});
  const int neck = add("Neck", spine1, {0, 0, 0});
  const int neck1 = add("Neck1", neck, {0, 1.55, 0.15});
  const int head = add("Head", neck1, {0, 1.55, -0.1});
  end_site(head, {0, 1.6, -0.05});
  for (const double sx : {1.0, -1.0}) {
    const bool left = sx > 0;
    const int sh = add(left ? "LeftShoulder" : "RightShoulder", spine1, {0, 0, 0});
    const int arm = add(left ? "LeftArm" : "RightArm", sh, {sx * 3.5, 0.85, -0.2});
    const int fore = add(left ? "LeftForeArm" : "RightForeArm", arm, {sx * 4.9, 0, 0});
    const int hand = add(left ? "LeftHand" : "RightHand", fore, {sx * 3.35, 0, 0});
    const int fb = add(left ? "LeftFingerBase" : "RightFingerBase", hand, {0, 0, 0});
    const int index = add(left ? "LeftHandIndex1" : "RightHandIndex1", fb, {sx * 0.7, 0, 0});
    end_site(index, {sx * 0.55, 0, 0});
    const int thumb = add(left ? "LThumb" : "RThumb", hand, {0, 0, 0});
    end_site(thumb, {sx * 0.55, 0, 0.55});
  }
  return s;
}

const char* motion_kind_name(MotionKind k) {
  switch (k) {
    case MotionKind::TPose:
      return "tpose";
    case MotionKind::ArmRaise:
      return "arm_raise";
    case MotionKind::Wave:
      return "wave";
    case MotionKind::Reach:
      return "reach";
    case MotionKind::Squat:
      return "squat";
    case MotionKind::WalkInPlace:
      return "walk_in_place";
    case MotionKind::Turn:
      return "turn";
  }
  return "unknown";
}

std::vector<MotionKind> all_motion_kinds() {
  return {MotionKind::TPose, MotionKind::ArmRaise,    MotionKind::Wave, MotionKind::Reach,
          MotionKind::Squat, MotionKind::WalkInPlace, MotionKind::Turn};
}

Motion generate_motion(MotionKind kind, const GenOptions& opt) {
  Motion m;
  m.skeleton = make_cmu_like_skeleton();
  const double fps = fps_of(opt);
  m.frame_time = 1.0 / fps;
  const int n = frame_count_for(opt, fps);

  Rng rng(static_cast<std::uint64_t>(opt.seed) * 0x2545F4914F6CDD1Dull +
          static_cast<std::uint64_t>(kind) * 0x9E3779B97F4A7C15ull + 1);
  const PoseFn pose_at = make_pose_fn(kind, rng);
  Planter planter(m.skeleton);
  const Pose tpose{};

  m.values.resize(static_cast<std::size_t>(n) * kChannelCount);
  for (int i = 0; i < n; ++i) {
    const double t = i / fps;
    Pose p{};
    pose_at(t, p);
    if (opt.tpose_first) p = lerp(tpose, p, smoothstep(t / kBlendIn));
    planter.plant(p, true);
    std::copy(p.begin(), p.end(),
              m.values.begin() + static_cast<std::ptrdiff_t>(i) * kChannelCount);
  }
  return m;
}

Motion generate_demo_motion(const GenOptions& opt) {
  Motion out;
  bool first = true;
  unsigned k = 0;
  for (const MotionKind kind : all_motion_kinds()) {
    if (kind == MotionKind::TPose) continue;  // the first segment starts from the T-pose anyway
    GenOptions o = opt;
    o.seed = opt.seed + 101u * k++;
    o.tpose_first = first && opt.tpose_first;
    Motion clip = generate_motion(kind, o);
    if (first) {
      out = std::move(clip);
      first = false;
      continue;
    }
    const double fps = 1.0 / clip.frame_time;
    const int have = out.frame_count(), add = clip.frame_count();
    const int nx = std::min({static_cast<int>(std::lround(kCrossFade * fps)), have / 2, add / 2});
    Planter planter(out.skeleton);
    for (int j = 0; j < nx; ++j) {
      const double w = smoothstep((j + 1.0) / (nx + 1.0));
      double* a = out.values.data() + static_cast<std::size_t>(have - nx + j) * kChannelCount;
      const double* b = clip.values.data() + static_cast<std::size_t>(j) * kChannelCount;
      Pose p;
      for (std::size_t c = 0; c < p.size(); ++c) p[c] = lerp(a[c], b[c], w);
      planter.plant(p, false);
      std::copy(p.begin(), p.end(), a);
    }
    out.values.insert(out.values.end(),
                      clip.values.begin() + static_cast<std::ptrdiff_t>(nx) * kChannelCount,
                      clip.values.end());
  }
  return out;
}

}  // namespace posegraph

namespace posegraph {

std::vector<Motion> generate_training_set(unsigned seeds, double seconds) {
  std::vector<Motion> out;
  for (unsigned seed = 1; seed <= seeds; ++seed)
    for (MotionKind k : all_motion_kinds()) {
      GenOptions go;
      go.seed = seed;
      go.seconds = seconds;
      out.push_back(generate_motion(k, go));
    }
  return out;
}

}  // namespace posegraph
