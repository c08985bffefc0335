# posegraph_mocap: BVH reading/writing and forward kinematics, joint roles, posture vectors and
# thinning, and the generator of CMU-like motions.
posegraph_add_library(posegraph_mocap
  bvh.cpp
  joints.cpp
  posture.cpp
  motion_gen.cpp
  DEPS posegraph_core Threads::Threads)
