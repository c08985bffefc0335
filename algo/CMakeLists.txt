# posegraph_algo: the method, no hardware. Used unchanged by the CLI and the daemon.
add_library(posegraph_algo STATIC
  bvh.cpp
  motion_gen.cpp
  camera.cpp
  render.cpp
  segment.cpp
  encode.cpp
  posture.cpp
  graph_file.cpp
  matcher.cpp
  simd_x86.cpp
  simd_arm.cpp
  path.cpp
  tracker.cpp
  pipeline.cpp
  evaluate.cpp
)
target_include_directories(posegraph_algo PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(posegraph_algo
  PUBLIC Threads::Threads
  PRIVATE posegraph_flags PkgConfig::TOMLPP)
set_target_properties(posegraph_algo PROPERTIES POSITION_INDEPENDENT_CODE ON)
# The matcher's inner loops are written plainly for the vectoriser; give it -O3 in every build.
# simd_*.cpp hold its hand-vectorised kernels (SSE2/AVX2, NEON): each file compiles to nothing on
# other architectures, and needs no -m flags (AVX2, and NEON on armhf without -mfpu=neon, come
# from per-function target attributes and are chosen at run time; see dot_kernels.h).
set_source_files_properties(matcher.cpp simd_x86.cpp simd_arm.cpp PROPERTIES COMPILE_OPTIONS "-O3")
