// Posture vectors, thinning (METHOD.md §1, checked against hand-computed examples) and edges.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "algo/mocap/joints.h"
#include "algo/mocap/motion_gen.h"
#include "algo/mocap/posture.h"

using namespace posegraph;

namespace {
PostureSet points_1d(std::initializer_list<float> xs) {
  PostureSet s;
  s.dims = 2;
  for (float x : xs) s.vectors.insert(s.vectors.end(), {x, 0.0f});
  return s;
}
}  // namespace

TEST(Thinning, DeletesWithinThresholdAndMovesToClosestRemaining) {
  // Values 0, 1, 2.5, 3, 7, 7.4 with threshold 1 from key 0:
  //   key 0   deletes 1 (distance exactly 1: "at or below"); closest left: 2.5
  //   key 2.5 deletes 3;                                      closest left: 7
  //   key 7   deletes 7.4; pool empty.
  const PostureSet s = points_1d({0, 1, 2.5f, 3, 7, 7.4f});
  EXPECT_EQ(thin_postures(s, 1.0, 0), (std::vector<int>{0, 2, 4}));
}

TEST(Thinning, NextKeyIsTheClosestNotTheNextInOrder) {
  // A=0, B=5, C=2, D=2.6, threshold 0.5: nothing is deleted; the order follows proximity:
  // A -> C (2 away) -> D (0.6 from C) -> B.
  const PostureSet s = points_1d({0, 5, 2, 2.6f});
  EXPECT_EQ(thin_postures(s, 0.5, 0), (std::vector<int>{0, 2, 3, 1}));
  // Starting elsewhere changes the result: key B first -> D -> C -> A.
  EXPECT_EQ(thin_postures(s, 0.5, 1), (std::vector<int>{1, 3, 2, 0}));
}

TEST(Thinning, EveryPostureIsWithinThresholdOfSomeNode) {
  PostureSet s;
  s.dims = 3;
  unsigned x = 12345;
  for (int i = 0; i < 500; ++i)
    for (int d = 0; d < 3; ++d) {
      x = x * 1103515245u + 12345u;
      s.vectors.push_back(static_cast<float>((x >> 8) % 1000) / 100.0f);
    }
  const double t = 1.5;
  const auto nodes = thin_postures(s, t, 0);
  ASSERT_FALSE(nodes.empty());
  EXPECT_LT(nodes.size(), 500u);
  for (int i = 0; i < s.size(); ++i) {
    double best = 1e9;
    for (int n : nodes) best = std::min<double>(best, posture_distance(s.vec(i), s.vec(n)));
    // A deleted posture was within t of the key that deleted it.
    EXPECT_LE(best, t + 1e-6) << "posture " << i;
  }
  // Nodes are pairwise further apart than t (each was left in the pool by every earlier key).
  for (std::size_t a = 0; a < nodes.size(); ++a)
    for (std::size_t b = a + 1; b < nodes.size(); ++b) EXPECT_GT(posture_distance(s.vec(nodes[a]), s.vec(nodes[b])), t);
}

TEST(Edges, ConnectPairsWithinThreshold) {
  const PostureSet s = points_1d({0, 5, 2, 2.6f});
  const std::vector<int> nodes{0, 2, 3, 1};
  const auto adj = threshold_edges(s, nodes, 0.7);
  ASSERT_EQ(adj.size(), 4u);
  EXPECT_TRUE(adj[0].empty());
  EXPECT_EQ(adj[1], (std::vector<std::uint32_t>{2}));  // C - D
  EXPECT_EQ(adj[2], (std::vector<std::uint32_t>{1}));
  EXPECT_TRUE(adj[3].empty());
  const auto all = threshold_edges(s, nodes, 10.0);
  for (const auto& a : all) EXPECT_EQ(a.size(), 3u);
}

TEST(PostureVector, HipsRelativeAndKeepsOrientation) {
  Skeleton sk;
  Joint root;
  root.name = "Hips";
  root.channels = {Channel::Xposition, Channel::Yposition, Channel::Zposition, Channel::Yrotation};
  root.first_channel = 0;
  Joint child;
  child.name = "Nose";
  child.parent = 0;
  child.offset = {0, 0, 1};
  child.first_channel = 4;
  sk.joints = {root, child};
  sk.channel_count = 4;
  std::vector<Vec3> scratch(2);
  std::vector<float> v(6);
  const std::vector<double> facing{10, 20, 30, 0};
  posture_vector(sk, facing, 2.0, scratch, v);
  EXPECT_FLOAT_EQ(v[0], 0);  // translation removed
  EXPECT_FLOAT_EQ(v[1], 0);
  EXPECT_FLOAT_EQ(v[2], 0);
  EXPECT_NEAR(v[5], 2.0f, 1e-6);                                                 // scaled offset
  const std::vector<double> turned{10, 20, 30, 90};
  posture_vector(sk, turned, 2.0, scratch, v);
  EXPECT_NEAR(v[3], 2.0f, 1e-6);  // facing +X now: orientation is part of the posture
  EXPECT_NEAR(v[5], 0.0f, 1e-6);
}

namespace {
float sq(std::span<const float> a, const float* b) {
  float s = 0;
  for (std::size_t i = 0; i < a.size(); ++i) s += (a[i] - b[i]) * (a[i] - b[i]);
  return s;
}
// The linear scan the index replaces: the nearest node (ties to the lower node).
std::uint32_t nearest_by_scan(const PostureSet& s, std::span<const int> nodes, std::span<const float> q) {
  float best = std::numeric_limits<float>::infinity();
  std::uint32_t arg = 0;
  for (std::size_t k = 0; k < nodes.size(); ++k)
    if (const float d = sq(q, s.vec(nodes[k]).data()); d < best) best = d, arg = static_cast<std::uint32_t>(k);
  return arg;
}
}  // namespace

TEST(PostureIndex, NearestAndWithinAreTheLinearScans) {
  // Real postures (generated motions, so no data is needed): the index's answers are the
  // linear scan's for every node, for turned and mirrored queries (the twins), for every
  // posture against the nodes (the temporal edges) and for radius queries (the edges).
  std::vector<Motion> clips = generate_training_set(3, 4);
  PostureSet set;
  for (std::size_t i = 0; i < clips.size(); ++i) ASSERT_TRUE(add_clip(set, clips[i], static_cast<int>(i), 30).ok());
  const std::vector<int> nodes = thin_postures(set, 0.12, find_tpose(set));
  ASSERT_GT(nodes.size(), 100u);
  const PostureIndex index(set, nodes);
  std::vector<float> q(static_cast<std::size_t>(set.dims));
  int far = 0;
  for (int p = 0; p < set.size(); ++p) {
    EXPECT_EQ(static_cast<std::uint32_t>(index.nearest(set.vec(p).data())), nearest_by_scan(set, nodes, set.vec(p))) << p;
    for (std::size_t k = 0; k < q.size(); ++k) q[k] = k % 3 == 1 ? set.vec(p)[k] : -set.vec(p)[k];  // turned round
    const std::uint32_t t = nearest_by_scan(set, nodes, q);
    EXPECT_EQ(static_cast<std::uint32_t>(index.nearest(q.data())), t) << p;
    far += sq(q, set.vec(nodes[t]).data()) > 0.25f;
  }
  EXPECT_GT(far, 0);  // some turned queries are far from every node: the scan must go wide
  // Ties go to the lower node: a node listed twice.
  std::vector<int> twice = nodes;
  twice.push_back(nodes[5]);
  const PostureIndex dup(set, twice);
  EXPECT_EQ(dup.nearest(set.vec(nodes[5]).data()), 5);
  std::vector<std::uint32_t> got;
  for (float t : {0.05f, 0.3f, 1.0f})
    for (std::size_t i = 0; i < nodes.size(); i += 7) {
      index.within(set.vec(nodes[i]).data(), t * t, got);
      std::vector<std::uint32_t> want;
      for (std::size_t k = 0; k < nodes.size(); ++k)
        if (sq(set.vec(nodes[i]), set.vec(nodes[k]).data()) <= t * t) want.push_back(static_cast<std::uint32_t>(k));
      EXPECT_EQ(got, want) << i << " " << t;
    }
  // And the builder's functions through it: twins and edges as a scan would give them.
  const auto twins = posture_twins(set, nodes, Vec3{0, -1, -4});
  const Vec3 v = normalized(Vec3{0, 0, -4});
  const std::vector<int> partner = mirror_joints(set.skeleton);
  std::vector<float> turned(q.size()), mirrored(q.size());
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    const auto p = set.vec(nodes[i]);
    for (std::size_t j = 0; j < q.size() / 3; ++j) {
      turned[3 * j] = -p[3 * j], turned[3 * j + 1] = p[3 * j + 1], turned[3 * j + 2] = -p[3 * j + 2];
      const Vec3 a{p[3 * j], p[3 * j + 1], p[3 * j + 2]};
      const Vec3 r = a - v * (2 * dot(a, v));
      const std::size_t k = static_cast<std::size_t>(partner[j]);
      mirrored[3 * k] = static_cast<float>(r.x), mirrored[3 * k + 1] = static_cast<float>(r.y), mirrored[3 * k + 2] = static_cast<float>(r.z);
    }
    EXPECT_EQ(twins[2 * i], nearest_by_scan(set, nodes, turned)) << i;
    EXPECT_EQ(twins[2 * i + 1], nearest_by_scan(set, nodes, mirrored)) << i;
  }
  const auto adj = threshold_edges(set, nodes, 0.4);
  for (std::size_t i = 0; i < nodes.size(); ++i) {
    std::vector<std::uint32_t> want;
    for (std::size_t k = 0; k < nodes.size(); ++k)
      if (k != i && sq(set.vec(nodes[i]), set.vec(nodes[k]).data()) <= 0.4f * 0.4f) want.push_back(static_cast<std::uint32_t>(k));
    EXPECT_EQ(adj[i], want) << i;
  }
}

// Yaw augmentation (BuildOptions::yaw_copies): copy k of every posture is the posture turned by
// k * 360 / copies degrees about the vertical, and its channels cast exactly that posture.
TEST(YawCopies, TurnedChannelsCastTheTurnedPosture) {
  PostureSet set;
  GenOptions go;
  go.seconds = 2;
  ASSERT_TRUE(add_clip(set, generate_motion(MotionKind::WalkInPlace, go), 0, 30));
  ASSERT_TRUE(add_clip(set, generate_motion(MotionKind::Turn, go), 1, 30));
  const int n = set.size();
  ASSERT_TRUE(add_turned_copies(set, 4, 2));
  ASSERT_EQ(set.size(), 4 * n);
  std::vector<Vec3> scratch(set.skeleton.joints.size());
  std::vector<float> cast(static_cast<std::size_t>(set.dims));
  double worst = 0;
  for (int k = 1; k < 4; ++k) {
    const double c = k == 2 ? -1 : 0, s = k == 1 ? 1 : k == 3 ? -1 : 0;  // 90, 180, 270 degrees
    for (int p = 0; p < n; ++p) {
      const int q = k * n + p;
      EXPECT_EQ(set.clip[static_cast<std::size_t>(q)], set.clip[static_cast<std::size_t>(p)] + 2 * k);
      EXPECT_EQ(set.frame[static_cast<std::size_t>(q)], set.frame[static_cast<std::size_t>(p)]);
      const auto v = set.vec(p), t = set.vec(q);
      for (int j = 0; j < set.dims; j += 3) {  // turned exactly (quarter turns)
        EXPECT_EQ(t[static_cast<std::size_t>(j)], static_cast<float>(c * v[static_cast<std::size_t>(j)] + s * v[static_cast<std::size_t>(j + 2)]));
        EXPECT_EQ(t[static_cast<std::size_t>(j + 1)], v[static_cast<std::size_t>(j + 1)]);
        EXPECT_EQ(t[static_cast<std::size_t>(j + 2)], static_cast<float>(-s * v[static_cast<std::size_t>(j)] + c * v[static_cast<std::size_t>(j + 2)]));
      }
      posture_vector(set.skeleton, set.chan(q), set.scale, scratch, cast);
      for (int j = 0; j < set.dims; ++j)
        worst = std::max(worst, static_cast<double>(std::fabs(cast[static_cast<std::size_t>(j)] - t[static_cast<std::size_t>(j)])));
    }
  }
  EXPECT_LT(worst, 1e-4);  // metres
  // A turn of the whole body leaves the distances between postures as they were.
  EXPECT_NEAR(posture_distance(set.vec(n + 3), set.vec(n + 20)), posture_distance(set.vec(3), set.vec(20)), 1e-5);
  // One copy is no copy.
  const int before = set.size();
  ASSERT_TRUE(add_turned_copies(set, 1, 2));
  EXPECT_EQ(set.size(), before);
}
