#pragma once
// The posture graph as it lives in a graph file: one contiguous little-endian buffer, loaded
// with a single read and used in place (structure-of-arrays, 64-byte aligned sections, so the
// matcher streams node images and statistics without any per-frame decoding).
//
// File layout (version 3, all integers little-endian, see docs/graph-format.md):
//   header (64 bytes): magic "PSGRAPH1", u32 version, u32 byte-order mark 0x01020304,
//     u64 file size, u32 section count, u32 reserved, u64 CRC-32 of bytes [64, size),
//     then 24 reserved bytes
//   section table: per section {u32 id, u32 reserved, u64 offset, u64 size}
//   sections: META, SKELETON, CAMERA, CHANNELS (N x C int16, each channel quantised over its
//     range), CHANNEL_RANGE (C x {f64 offset, f64 step}), IMAGES (N x stride uint8),
//     ADJ_OFFSETS ((N + 1) x uint32), ADJ (E x uint32: each edge once, at its lower end), PARTS
//     (N x parts stride bytes, 4-bit part labels on the colour-sample grid), TWINS (N x 2
//     uint32: heading twin, mirror twin).
// What can be computed from those is computed at load instead of stored: the joint positions
// (forward kinematics of the channels), the image statistics and coarse sums, and both ends
// of every edge. Version-2 files (float channels, stored positions, statistics, coarse sums and
// two-way edge lists) and version-1 files (version 2 without PARTS and TWINS: no part labels,
// every node its own twin) still load and are used in place.
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "algo/mocap/bvh.h"
#include "algo/vision/camera_model.h"
#include "algo/vision/colour.h"
#include "algo/vision/encode.h"
#include "algo/core/result.h"
#include "algo/core/units.h"
#include "algo/graph/node_stats.h"
#include "algo/graph/part_labels.h"

namespace posegraph {

inline constexpr std::uint32_t kGraphVersion = 3;
struct GraphMeta {
  double scale = kCmuMetresPerUnit;  // metres per BVH unit of the skeleton
  double fps = 30;          // rate the postures were sampled at
  double node_threshold = 0;
  double edge_threshold = 0;
  std::uint32_t tpose_node = 0;
  std::uint32_t source_frames = 0;  // postures before thinning
  std::uint32_t source_clips = 0;
};

class Graph {
 public:
  Graph() = default;
  // Views point into the graph's own storage: movable, not copyable.
  Graph(Graph&&) = default;
  Graph& operator=(Graph&&) = default;
  Graph(const Graph&) = delete;
  Graph& operator=(const Graph&) = delete;
  // Loads and validates (size, magic, version, byte order, checksum, section bounds, every
  // count and index). Errors name the file and what is wrong.
  static Result<Graph> load(const std::string& path);
  static Result<Graph> from_bytes(std::vector<std::uint8_t> bytes, const std::string& name);
  // Atomic: writes PATH.tmp, fsyncs, renames.
  Status save(const std::string& path) const;
  std::span<const std::uint8_t> bytes() const { return {buf_.data(), size_}; }

  int node_count() const { return n_; }
  int edge_count() const { return static_cast<int>(adj_.size() / 2); }
  const Skeleton& skeleton() const { return skel_; }
  const CameraModel& camera() const { return cam_; }
  const GraphMeta& meta() const { return meta_; }
  CanonicalSize canonical() const { return canon_; }
  int image_stride() const { return stride_; }    // bytes between node images (>= pixels)
  int coarse_count() const { return coarse_n_; }  // coarse blocks per image

  std::span<const float> channels(int node) const {
    return {channels_ + static_cast<std::size_t>(node) * skel_.channel_count,
            static_cast<std::size_t>(skel_.channel_count)};
  }
  // Hips-relative joint positions in metres (the posture vector), 3 per joint.
  std::span<const float> positions(int node) const {
    const std::size_t d = 3 * skel_.joints.size();
    return {positions_ + node * d, d};
  }
  const std::uint8_t* image(int node) const {
    return images_ + static_cast<std::size_t>(node) * stride_;
  }
  const NodeStats& stats(int node) const { return stats_[node]; }
  const std::uint16_t* coarse(int node) const {
    return coarse_ + static_cast<std::size_t>(node) * coarse_n_;
  }
  std::span<const std::uint32_t> neighbours(int node) const {
    return {adj_.data() + adj_off_[node], adj_off_[node + 1] - adj_off_[node]};
  }
  // Part labels (PartLabel, part_labels.h) on the colour-sample grid (every kColourStep-th
  // canonical pixel in both directions, vision/colour.h: the pixels the appearance model
  // reads), two a byte: sample k is the low nibble of byte k / 2 when k is even, the high
  // nibble when odd. Absent (all None) in version-1 files.
  bool has_parts() const { return parts_ != nullptr; }
  int part_samples() const { return colour_sample_count(canon_); }
  int parts_stride() const { return (part_samples() + 1) / 2; }
  const std::uint8_t* parts(int node) const {
    return parts_ ? parts_ + static_cast<std::size_t>(node) * parts_stride() : nullptr;
  }
  PartLabel part(int node, int sample) const {
    if (!parts_) return PartLabel::None;
    const std::uint8_t b = parts(node)[sample / 2];
    return static_cast<PartLabel>(sample & 1 ? b >> 4 : b & 15);
  }
  // The node nearest the same posture turned 180 degrees about the vertical, and the node
  // nearest its mirror image in depth (reflected through the vertical plane across the camera's
  // line of sight, left and right swapped: the posture that casts the same silhouette).
  std::uint32_t heading_twin(int node) const { return twins_ ? twins_[2 * node] : static_cast<std::uint32_t>(node); }
  std::uint32_t mirror_twin(int node) const { return twins_ ? twins_[2 * node + 1] : static_cast<std::uint32_t>(node); }
  std::span<const std::uint32_t> adjacency_offsets() const { return adj_off_; }
  std::span<const std::uint32_t> adjacency() const { return adj_; }
  std::size_t bytes_per_node() const;  // file bytes divided by nodes

 private:
  struct AlignedBuffer {
    std::vector<std::uint64_t> words;  // 8-byte aligned storage
    std::uint8_t* data() { return reinterpret_cast<std::uint8_t*>(words.data()); }
    const std::uint8_t* data() const { return reinterpret_cast<const std::uint8_t*>(words.data()); }
  };
  Status parse(const std::string& name);
  Status derive(const std::string& name, const std::uint8_t* channels, const std::uint8_t* ranges,
                const std::uint32_t* half_off, const std::uint32_t* half_adj);

  AlignedBuffer buf_;
  std::size_t size_ = 0;
  int n_ = 0, stride_ = 0, coarse_n_ = 0;
  Skeleton skel_;
  CameraModel cam_;
  GraphMeta meta_;
  CanonicalSize canon_;
  const float* channels_ = nullptr;
  const float* positions_ = nullptr;
  const std::uint8_t* images_ = nullptr;
  const NodeStats* stats_ = nullptr;
  const std::uint16_t* coarse_ = nullptr;
  const std::uint8_t* parts_ = nullptr;
  const std::uint32_t* twins_ = nullptr;
  std::span<const std::uint32_t> adj_off_, adj_;
  // Version 3: what the file does not store, computed by the loader (empty for versions 1-2,
  // which are used in place).
  struct Derived {
    std::vector<float> channels, positions;
    std::vector<NodeStats> stats;
    std::vector<std::uint16_t> coarse;
    std::vector<std::uint32_t> adj_off, adj;
  } derived_;
};

// Everything needed to write a graph file, in node order.
struct GraphContents {
  Skeleton skeleton;
  CameraModel camera;
  GraphMeta meta;
  CanonicalSize canonical;
  std::vector<float> channels;               // N x C (stored to within half a step of its range / 65533)
  std::vector<std::uint8_t> images;          // N x pixels (quantised distance images)
  std::vector<std::uint8_t> parts;           // N x colour samples PartLabel values, or empty
  std::vector<std::uint32_t> twins;          // N x 2 (heading, mirror), or empty (themselves)
  std::vector<std::vector<std::uint32_t>> adjacency;  // undirected: an edge at either end joins both
};

// Serialises (the current version, or version 2 for tests of old files: then with the joint
// positions, statistics and coarse sums computed here and stored). Fails on inconsistent sizes.
Result<Graph> make_graph(const GraphContents& c, std::uint32_t version = kGraphVersion);

// Rewrites the header's file size and checksum to match BYTES (no-op below the 64-byte
// header): lets tests and the fuzzer build files that get past the checksum check.
void seal_graph_bytes(std::span<std::uint8_t> bytes);

}  // namespace posegraph
