#pragma once
// What each joint of a skeleton is, from its name: one table for every module that needs body
// roles (the renderer's body model, MPJPE's major joints, the daemon's default register joints).
// CMU/cgspeed names and common aliases ("LeftThigh", "l_knee", "mixamorig:LeftArm", "Bip01 L
// Calf") are recognised; case, separators, namespaces and trailing digits are ignored.
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "algo/core/geometry.h"
#include "algo/mocap/bvh.h"

namespace posegraph {

enum class JointRole : std::uint8_t {
  Unknown,
  EndMarker,  // "HeadTop_End", "LeftToe_End", "...Nub": a named end point, no bone of its own
  Hips,
  Spine,
  Neck,
  Head,
  HipJoint,  // CMU "LHipJoint": hips -> thigh root
  UpLeg,
  Leg,
  Foot,
  Toe,
  Collar,
  UpperArm,
  ForeArm,
  Hand,
  Finger,
  Thumb,
};

enum class JointSide : std::uint8_t { None, Left, Right };

struct JointLabel {
  JointRole role = JointRole::Unknown;
  JointSide side = JointSide::None;
};

// The label of one joint name, without looking at the hierarchy.
JointLabel classify_joint(std::string_view name);
// Labels for every joint of `skel`, with the hierarchy used to settle ambiguous names (a
// "shoulder" whose child is the elbow is the upper arm; a "hip" above another thigh joint is
// a hip offset bone), roll/twist helpers labelled as their parent, and an unnamed root as hips.
std::vector<JointLabel> label_joints(const Skeleton& skel);
// The first joint with this role and side, or -1.
int first_joint(std::span<const JointLabel> labels, JointRole role, JointSide side);

// Each joint's left/right counterpart by name ("LeftArm" <-> "RightArm", "LHipJoint" <->
// "RHipJoint", "l_knee" <-> "r_knee"); a joint without one (the spine) is its own.
std::vector<int> mirror_joints(const Skeleton& skel);

// The major joints MPJPE is measured over, in this order: hips (thighs) L/R, knees L/R, ankles
// L/R, spine, neck, head, shoulders (upper arms) L/R, elbows L/R, wrists L/R; -1 where the
// skeleton lacks one.
std::vector<int> major_joints(const Skeleton& skel);

// Heading of a posture given as the major joints (major_joints order, hips-relative): the angle
// about the vertical of its left-right axis (hips and shoulders), radians.
double posture_heading(const Vec3* major);
// The same for a posture vector (3 floats a joint, every joint of `skel`, hips-relative), in
// 1/256 turns (0 where the skeleton lacks hips or shoulders).
std::uint8_t posture_heading_256(const Skeleton& skel, std::span<const int> major, std::span<const float> posture);

}  // namespace posegraph
