#pragma once
// Hand-built test bodies for the renderer and segmentation tests: a CMU-named adult in metres,
// posed by its offsets alone (no BVH or forward kinematics involved).
#include <vector>

#include "algo/mocap/bvh.h"

namespace posegraph::test {

struct JointSpec {
  const char* name;
  const char* parent;
  Vec3 offset;
  bool end = false;
  Vec3 end_site{};
};

inline Skeleton make_skeleton(const std::vector<JointSpec>& spec) {
  Skeleton s;
  for (const JointSpec& j : spec) {
    Joint jt;
    jt.name = j.name;
    jt.offset = j.offset;
    jt.has_end_site = j.end;
    jt.end_site = j.end_site;
    if (j.parent) {
      for (std::size_t i = 0; i < s.joints.size(); ++i)
        if (s.joints[i].name == j.parent) jt.parent = static_cast<int>(i);
    }
    s.joints.push_back(jt);
  }
  return s;
}

// A CMU-named (31 joint) adult, ~1.75 m tall, standing at the origin facing +Z, in metres.
// arms_down: arms hang along the body instead of the T-pose.
inline Skeleton cmu_person(bool arms_down) {
  auto arm = [&](double sx, Vec3 t) {
    return arms_down ? Vec3{0, -t.x, t.z} : Vec3{sx * t.x, 0, t.z};
  };
  std::vector<JointSpec> s = {
      {"Hips", nullptr, {0, 1.05, 0}},
      {"LHipJoint", "Hips", {0, 0, 0}},
      {"LeftUpLeg", "LHipJoint", {0.10, -0.10, 0}},
      {"LeftLeg", "LeftUpLeg", {0, -0.44, 0}},
      {"LeftFoot", "LeftLeg", {0, -0.43, 0}},
      {"LeftToeBase", "LeftFoot", {0, -0.05, 0.12}, true, {0, 0, 0.06}},
      {"RHipJoint", "Hips", {0, 0, 0}},
      {"RightUpLeg", "RHipJoint", {-0.10, -0.10, 0}},
      {"RightLeg", "RightUpLeg", {0, -0.44, 0}},
      {"RightFoot", "RightLeg", {0, -0.43, 0}},
      {"RightToeBase", "RightFoot", {0, -0.05, 0.12}, true, {0, 0, 0.06}},
      {"LowerBack", "Hips", {0, 0, 0}},
      {"Spine", "LowerBack", {0, 0.14, 0}},
      {"Spine1", "Spine", {0, 0.14, 0}},
      {"Neck", "Spine1", {0, 0, 0}},
      {"Neck1", "Neck", {0, 0.10, 0}},
      {"Head", "Neck1", {0, 0.10, 0}, true, {0, 0.11, 0}},
      {"LeftShoulder", "Spine1", {0, 0, 0}},
      {"LeftArm", "LeftShoulder", {0.19, 0.05, 0}},
      {"LeftForeArm", "LeftArm", arm(1, {0.29, 0, 0})},
      {"LeftHand", "LeftForeArm", arm(1, {0.25, 0, 0})},
      {"LeftFingerBase", "LeftHand", {0, 0, 0}},
      {"LeftHandIndex1", "LeftFingerBase", arm(1, {0.05, 0, 0}), true, arm(1, {0.04, 0, 0})},
      {"LThumb", "LeftHand", {0, 0, 0}, true, arm(1, {0.04, 0, 0.04})},
      {"RightShoulder", "Spine1", {0, 0, 0}},
      {"RightArm", "RightShoulder", {-0.19, 0.05, 0}},
      {"RightForeArm", "RightArm", arm(-1, {0.29, 0, 0})},
      {"RightHand", "RightForeArm", arm(-1, {0.25, 0, 0})},
      {"RightFingerBase", "RightHand", {0, 0, 0}},
      {"RightHandIndex1", "RightFingerBase", arm(-1, {0.05, 0, 0}), true, arm(-1, {0.04, 0, 0})},
      {"RThumb", "RightHand", {0, 0, 0}, true, arm(-1, {0.04, 0, 0.04})},
  };
  return make_skeleton(s);
}

// Rest-pose world points (joints, then End Sites) without forward_kinematics.
inline std::vector<Vec3> rest_points(const Skeleton& s, Vec3 shift = {}) {
  const std::size_t n = s.joints.size();
  std::vector<Vec3> p(2 * n);
  for (std::size_t j = 0; j < n; ++j) {
    const Joint& jt = s.joints[j];
    p[j] = (jt.parent >= 0 ? p[jt.parent] : shift) + jt.offset;
  }
  for (std::size_t j = 0; j < n; ++j) p[n + j] = p[j] + s.joints[j].end_site;
  return p;
}

}  // namespace posegraph::test
