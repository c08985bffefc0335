#pragma once
// Procedural motions on a CMU-like 31-joint skeleton, so that a fresh clone (with no motion
// capture data) has clips for the demo and the self-contained tests. Deterministic.
#include <string>
#include <vector>

#include "algo/mocap/bvh.h"

namespace posegraph {

// A skeleton with the CMU / cgspeed joint names, hierarchy and channel layout (ZYX rotations,
// 6 channels at the root), adult proportions, in the same units (scale 0.056444 -> metres).
Skeleton make_cmu_like_skeleton();

enum class MotionKind {
  TPose,        // held T-pose
  ArmRaise,     // both arms from down to overhead and back
  Wave,         // right arm up, forearm waving
  Reach,        // reaching forward/sideways with either arm
  Squat,        // knees and hips bend, arms forward
  WalkInPlace,  // alternating leg swings with counter-swinging arms
  Turn,         // standing, slowly turning about the vertical axis while stepping
};
const char* motion_kind_name(MotionKind k);
std::vector<MotionKind> all_motion_kinds();

struct GenOptions {
  double fps = 120.0;
  double seconds = 4.0;
  unsigned seed = 1;          // variation in amplitude/phase/speed, deterministic per seed
  bool tpose_first = true;    // frame 0 is a T-pose, as in the CMU clips
};

// One clip of the given kind. Frame 0 is the T-pose when tpose_first.
Motion generate_motion(MotionKind kind, const GenOptions& opt = {});

// A longer clip that chains every kind with smooth blends in between (used by the demo).
Motion generate_demo_motion(const GenOptions& opt = {});

}  // namespace posegraph

namespace posegraph {

// The self-contained training set: every kind, performed with seeds 1..seeds, `seconds` long.
// The demo, the tests and the benchmarks build their graphs from it when no CMU data is there.
std::vector<Motion> generate_training_set(unsigned seeds, double seconds);

}  // namespace posegraph
