#pragma once
// Posture vectors, the paper's thinning procedure and the threshold edges (METHOD.md §1).
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "algo/core/geometry.h"
#include "algo/mocap/bvh.h"
#include "algo/core/units.h"

namespace posegraph {

// Posture vectors of many frames, all computed on one reference skeleton so that postures of
// different subjects compare by pose, not by bone length. A posture vector is the 3-D position
// of every joint in metres relative to the root (hips) joint; the root's rotation is kept, so
// the vector says which way the body faces (a fixed camera sees that), only the root's
// translation is removed.
struct PostureSet {
  Skeleton skeleton;             // the reference skeleton (the first clip's)
  std::string skeleton_source;   // where it came from, for messages
  double scale = kCmuMetresPerUnit;       // metres per BVH unit
  int dims = 0;                  // 3 * joints
  std::vector<float> vectors;    // size() x dims
  std::vector<double> channels;  // size() x skeleton.channel_count: the frame's BVH values
  std::vector<std::int32_t> clip, frame;  // where each posture came from

  int size() const { return dims ? static_cast<int>(vectors.size()) / dims : 0; }
  std::span<const float> vec(int i) const {
    return {vectors.data() + static_cast<std::size_t>(i) * dims, static_cast<std::size_t>(dims)};
  }
  std::span<const double> chan(int i) const {
    const auto c = static_cast<std::size_t>(skeleton.channel_count);
    return {channels.data() + i * c, c};
  }
};

// Hips-relative joint positions (metres) of one frame on `skel`: out has 3 * joints floats.
// `scratch` must hold skel.joints.size() entries.
void posture_vector(const Skeleton& skel, std::span<const double> frame, double scale,
                    std::span<Vec3> scratch, std::span<float> out);

// Adds the clip's frames, subsampled from the clip's rate to `fps` (<= 0: every frame).
// The clip must have the reference skeleton's structure; the first clip added sets it.
Status add_clip(PostureSet& set, const Motion& clip, int clip_index, double fps);

// The frame turned by `deg` degrees about the vertical (world Y) through the origin: the root's
// rotation pre-multiplied by the yaw and its horizontal position channels turned, so every
// hips-relative joint position turns with it. False (frame unchanged) when the root's rotation
// is not three channels about three different axes.
bool turn_frame(const Skeleton& skel, std::span<double> frame, double deg);

// Yaw augmentation (BuildOptions::yaw_copies): appends `copies - 1` copies of the set's
// postures, copy k turned by k * 360 / copies degrees about the vertical (posture vectors
// turned exactly where the angle is a multiple of 90 degrees; channels by turn_frame). Copy k
// of posture p is posture k * n + p (n the size before), its clip index clip + k * clip_count,
// so consecutive postures of one turned clip stay consecutive. copies <= 1: nothing.
Status add_turned_copies(PostureSet& set, int copies, int clip_count);

float posture_distance(std::span<const float> a, std::span<const float> b);

// Thinning exactly as METHOD.md §1: the first key is `first_key`; every posture within
// `threshold` (dissimilarity <= threshold) of the key is deleted; the key becomes a node; the
// remaining posture closest to the key becomes the next key; until the pool is empty.
// Returns the chosen posture indices in node order.
std::vector<int> thin_postures(const PostureSet& set, double threshold, int first_key,
                               const std::function<void(int done, int total)>& progress = {});

// Undirected edges between nodes whose postures are within `threshold`; returned as sorted
// adjacency lists (no self loops).
std::vector<std::vector<std::uint32_t>> threshold_edges(const PostureSet& set,
                                                        std::span<const int> nodes,
                                                        double threshold);

// Heading and mirror twins of every node (in node order, two per node): the node whose posture
// is nearest the node's posture turned 180 degrees about the vertical, and the node nearest its
// reflection through the vertical plane along `view_dir` (the camera's line of sight) with left
// and right joints swapped. That reflection casts the same silhouette (a body facing the camera
// and one facing away; which leg is nearer the camera from the side), which is why the tracker
// keeps both twins among its candidates. A node may be its own twin.
std::vector<std::uint32_t> posture_twins(const PostureSet& set, std::span<const int> nodes, Vec3 view_dir);

// Bounds the degree of threshold edges (adjacency as threshold_edges returns it): each node
// keeps its `k` nearest neighbours (an edge stays when either end keeps it, so a degree may
// exceed k where many nodes pick the same one), then adds temporal edges: between the nodes
// nearest two consecutive postures of the same source clip, as motion graphs do.
void bound_degree(const PostureSet& set, std::span<const int> nodes, int k,
                  std::vector<std::vector<std::uint32_t>>& adj);

// Exact nearest-posture queries over a fixed set of posture vectors, faster than a linear scan:
// the vectors are sorted by their projection on the set's principal axis, and a query scans
// outwards from its own projection until the projection gap alone exceeds the best distance
// found (a projection on a unit vector never exceeds the distance). Distances are the same
// float sums as posture_distance squared, and ties go to the lower index, so every answer is
// the linear scan's (the stopping test keeps a margin for rounding).
class PostureIndex {
 public:
  // Indexes rows[k] (a posture index into `set`) as item k.
  PostureIndex(const PostureSet& set, std::span<const int> rows);
  // The item nearest q (dims floats), ties to the lower item; -1 when empty.
  int nearest(const float* q) const;
  // Every item within squared distance t2 of q (<= t2), in ascending order, into out.
  void within(const float* q, float t2, std::vector<std::uint32_t>& out) const;

 private:
  int dims_ = 0;
  std::vector<float> vec_;           // items' vectors in sorted order, dims_ each
  std::vector<double> proj_;         // items' projections, ascending
  std::vector<std::uint32_t> item_;  // sorted position -> item
  std::vector<double> mean_, axis_;
  double project(const float* q) const;
};

// The posture closest to the skeleton's zero-rotation pose (the T-pose in CMU data).
int find_tpose(const PostureSet& set);

}  // namespace posegraph
