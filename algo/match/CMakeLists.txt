# posegraph_match: the fixed-point NCC matcher with its coarse-to-fine cascade and the
# hand-vectorised dot-product kernels chosen at run time.
posegraph_add_library(posegraph_match
  matcher.cpp
  simd_x86.cpp
  simd_arm.cpp
  DEPS posegraph_graph)
# The matcher's inner loops are written plainly for the vectoriser; give it -O3 in every build.
# simd_*.cpp hold its hand-vectorised kernels (SSE2/AVX2, NEON): each file compiles to nothing on
# other architectures, and needs no -m flags (AVX2, and NEON on armhf without -mfpu=neon, come
# from per-function target attributes and are chosen at run time; see dot_kernels.h).
set_source_files_properties(matcher.cpp simd_x86.cpp simd_arm.cpp PROPERTIES COMPILE_OPTIONS "-O3")
