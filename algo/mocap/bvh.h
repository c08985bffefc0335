#pragma once
// BVH motion capture: reader for any skeleton (names, hierarchy, channel orders, end sites),
// writer, and forward kinematics. Nothing here is specific to the CMU skeleton.
#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "algo/core/geometry.h"
#include "algo/core/result.h"

namespace posegraph {

enum class Channel : std::uint8_t { Xposition, Yposition, Zposition, Xrotation, Yrotation, Zrotation };

// "Xrotation" etc.; returns false for unknown names.
bool parse_channel(std::string_view name, Channel& out);
const char* channel_name(Channel c);
inline bool is_rotation(Channel c) { return c >= Channel::Xrotation; }
inline int channel_axis(Channel c) { return static_cast<int>(c) % 3; }

struct Joint {
  std::string name;
  int parent = -1;                 // index into Skeleton::joints; -1 for the root
  Vec3 offset;                     // BVH units, relative to the parent
  std::vector<Channel> channels;   // in file order
  int first_channel = 0;           // index of channels[0] within one frame's values
  bool has_end_site = false;
  Vec3 end_site;                   // offset of the End Site, relative to this joint
};

struct Skeleton {
  std::vector<Joint> joints;  // file order: every parent precedes its children
  int channel_count = 0;      // values per frame

  int find(std::string_view name) const;  // -1 if absent
  // Same joint names, parents and channel layouts (offsets may differ, e.g. another subject).
  bool same_structure(const Skeleton& o) const;
};

struct Motion {
  Skeleton skeleton;
  double frame_time = 1.0 / 120.0;  // seconds
  std::vector<double> values;       // frame-major: frame_count() x skeleton.channel_count
  int skipped_zero_frames = 0;      // all-zero frames dropped while reading
  std::string source;               // the file it was read from, for messages ("" if generated)

  int frame_count() const {
    return skeleton.channel_count ? static_cast<int>(values.size()) / skeleton.channel_count : 0;
  }
  std::span<const double> frame(int i) const {
    return {values.data() + static_cast<std::size_t>(i) * skeleton.channel_count,
            static_cast<std::size_t>(skeleton.channel_count)};
  }
};

struct BvhReadOptions {
  bool skip_zero_frames = true;  // frames whose every value is 0 carry no posture
};

// Errors read "FILE:LINE: message" (truncated file, wrong value count, non-number, missing
// MOTION/HIERARCHY, unknown channel, unbalanced braces, ...). Never throws or crashes.
Result<Motion> read_bvh(const std::string& path, const BvhReadOptions& opt = {});
Result<Motion> parse_bvh(std::string_view text, const std::string& name_for_errors,
                         const BvhReadOptions& opt = {});

// Writes HIERARCHY and MOTION; values with 6 decimals. Written atomically (temp + rename).
Status write_bvh(const std::string& path, const Motion& motion);
std::string format_bvh(const Motion& motion);

// Forward kinematics of one frame. Positions are in BVH units times `scale` (e.g. 0.056444 for
// CMU -> metres). `joints` gets one world position per joint; `ends` (optional, may be empty)
// gets, per joint, its End Site's world position (or the joint's own position if it has none);
// `rotations` (optional) gets each joint's world rotation.
// BVH convention: for CHANNELS "c1 c2 c3" the local rotation is R(c1) * R(c2) * R(c3);
// world = parent_world * translate(offset [+ position channels]) * local rotation.
void forward_kinematics(const Skeleton& skel, std::span<const double> frame, double scale,
                        std::span<Vec3> joints, std::span<Vec3> ends = {},
                        std::span<Mat3> rotations = {});

// R = R_a0(x0) R_a1(x1) R_a2(x2) (BVH order, three different axes) back to the three angles,
// degrees; of the two solutions, the one nearer `near` (wrapped differences).
std::array<double, 3> euler_of(const Mat3& r, const std::array<int, 3>& ax, const std::array<double, 3>& near);

}  // namespace posegraph
