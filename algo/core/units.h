#pragma once
// Units shared by the motion-capture, graph and evaluation code.

namespace posegraph {

// Metres per BVH unit of the CMU motion-capture database in the cgspeed BVH conversion (and
// of the motions posegraph generates itself, which use the same skeleton and units).
inline constexpr double kCmuMetresPerUnit = 0.056444;

}  // namespace posegraph
