// Joint roles: one name table for the renderer, MPJPE and the daemon's default joints.
#include "algo/mocap/joints.h"

#include <gtest/gtest.h>

#include "algo/mocap/motion_gen.h"

namespace posegraph {
namespace {

TEST(Joints, MajorJointsOfTheCmuSkeletonAreTheNamedOnes) {
  const Skeleton s = make_cmu_like_skeleton();
  const char* names[] = {"LeftUpLeg", "RightUpLeg", "LeftLeg",      "RightLeg",      "LeftFoot",
                         "RightFoot", "Spine1",     "Neck",         "Head",          "LeftArm",
                         "RightArm",  "LeftForeArm", "RightForeArm", "LeftHand",      "RightHand"};
  const std::vector<int> m = major_joints(s);
  ASSERT_EQ(m.size(), std::size(names));
  for (std::size_t k = 0; k < m.size(); ++k) {
    EXPECT_GE(s.find(names[k]), 0) << names[k];
    EXPECT_EQ(m[k], s.find(names[k])) << names[k];
  }
}

TEST(Joints, AliasesAndSidesAreRecognised) {
  EXPECT_EQ(classify_joint("mixamorig:LeftArm").role, JointRole::UpperArm);
  EXPECT_EQ(classify_joint("mixamorig:LeftArm").side, JointSide::Left);
  EXPECT_EQ(classify_joint("r_knee").role, JointRole::Leg);
  EXPECT_EQ(classify_joint("r_knee").side, JointSide::Right);
  EXPECT_EQ(classify_joint("LHipJoint").role, JointRole::HipJoint);
  EXPECT_EQ(classify_joint("HeadTop_End").role, JointRole::EndMarker);
  EXPECT_EQ(classify_joint("Spine1").role, JointRole::Spine);
  EXPECT_EQ(classify_joint("LeftHandIndex1").role, JointRole::Finger);
}

}  // namespace
}  // namespace posegraph
