// End to end on generated motions (runs anywhere): build a graph, render clips the graph has
// not seen, track them, and check the accuracy against the truth and the baselines.
#include <algorithm>
#include <cmath>
#include <gtest/gtest.h>

#include "algo/offline/evaluate.h"
#include "algo/mocap/motion_gen.h"
#include "algo/offline/build.h"

using namespace posegraph;

namespace {

const Graph& generated_graph() {
  static const Graph g = [] {
    const std::vector<Motion> train = generate_training_set(3, 5);
    BuildOptions bo;
    bo.node_threshold = 0.25;
    bo.edge_threshold = 0.6;
    auto r = build_graph(train, CameraModel{}, bo);
    EXPECT_TRUE(r.ok()) << r.error();
    return std::move(r).value();
  }();
  return g;
}

}  // namespace

TEST(TrackerGenerated, GraphHasTPoseAtNodeZeroAndIsConnectedEnough) {
  const Graph& g = generated_graph();
  EXPECT_GT(g.node_count(), 50);
  EXPECT_EQ(g.meta().tpose_node, 0u);
  for (float c : g.channels(0).subspan(3)) EXPECT_NEAR(c, 0.0f, 1e-3);  // rotations of the T-pose
  EXPECT_GT(2.0 * g.edge_count() / g.node_count(), 3.0);
}

TEST(TrackerGenerated, OneOutputPerFrameInOrderForEveryLag) {
  const Graph& g = generated_graph();
  const int frames = 40;
  std::vector<std::uint8_t> q(static_cast<std::size_t>(g.canonical().pixels()));
  for (int lag : {0, 1, 5, 12}) {
    TrackerOptions to;
    to.lag = lag;
    Tracker t(g, to);
    std::vector<std::int64_t> seen;
    TrackOutput o;
    for (int i = 0; i < frames; ++i) {
      std::copy_n(g.image(i % g.node_count()), q.size(), q.begin());
      const bool person = i % 9 != 4;  // some frames without anyone
      if (t.push(person ? std::span<const std::uint8_t>(q) : std::span<const std::uint8_t>(), o)) {
        seen.push_back(o.frame);
        if (!person && o.frame == i) {
          EXPECT_EQ(o.status, TrackStatus::NoPerson);
        }
      }
      // Latency is exactly the lag.
      EXPECT_EQ(static_cast<int>(seen.size()), std::max(0, i + 1 - lag));
    }
    while (t.flush(o)) seen.push_back(o.frame);
    ASSERT_EQ(static_cast<int>(seen.size()), frames) << "lag " << lag;
    for (int i = 0; i < frames; ++i) EXPECT_EQ(seen[i], i);
  }
}

TEST(TrackerGenerated, FeedingNodeImagesFollowsTheGraph) {
  // Frames that are exactly the silhouettes of a walk along graph edges are tracked exactly.
  const Graph& g = generated_graph();
  std::vector<std::uint32_t> walk{0};
  for (int i = 0; i < 60; ++i) {
    const auto nb = g.neighbours(static_cast<int>(walk.back()));
    walk.push_back(nb.empty() ? walk.back() : nb[static_cast<std::size_t>(i * 7) % nb.size()]);
  }
  TrackerOptions to;
  to.lag = 6;
  // The walk may jump to a node's heading twin in one frame (twins are adjacent); by default a
  // path pays for turning round (TrackerOptions::turn_cost), so this exact-following check
  // runs without that cost (PathSelection.ATurnNeedsSupportOverSeveralFrames covers it).
  to.turn_cost = 0;
  Tracker t(g, to);
  std::vector<std::uint32_t> got;
  TrackOutput o;
  for (std::uint32_t v : walk)
    if (t.push({g.image(static_cast<int>(v)), static_cast<std::size_t>(g.canonical().pixels())}, o)) got.push_back(o.node);
  while (t.flush(o)) got.push_back(o.node);
  ASSERT_EQ(got.size(), walk.size());
  int same = 0;
  for (std::size_t i = 0; i < walk.size(); ++i) same += got[i] == walk[i];
  EXPECT_GE(same, static_cast<int>(walk.size()) - 2);
}

TEST(TrackerGenerated, AccuracyOnUnseenPerformances) {
  const Graph& g = generated_graph();
  EvalOptions eo;
  double path = 0, global = 0, oracle = 0, single = 0;
  int frames = 0, differs = 0;
  for (MotionKind k : all_motion_kinds()) {
    if (k == MotionKind::TPose) continue;
    GenOptions go;
    go.seed = 77;  // not among the training seeds
    go.seconds = 4;
    auto r = evaluate_clip(g, generate_motion(k, go), motion_kind_name(k), eo);
    ASSERT_TRUE(r.ok()) << r.error();
    std::printf("  %-14s path %6.1f  greedy %6.1f  global %6.1f  oracle %6.1f  single %6.1f mm  trimmed!=full %d/%d\n",
                r->name.c_str(), r->path_mm, r->greedy_mm, r->global_mm, r->oracle_mm, r->single_mm,
                r->trimmed_differs, r->frames);
    EXPECT_EQ(r->no_person, 0);
    path += r->path_mm * r->frames, global += r->global_mm * r->frames;
    oracle += r->oracle_mm * r->frames, single += r->single_mm * r->frames;
    frames += r->frames, differs += r->trimmed_differs;
  }
  path /= frames, global /= frames, oracle /= frames, single /= frames;
  std::printf("  overall        path %6.1f  global %6.1f  oracle %6.1f  single %6.1f mm  trimmed!=full %.1f%%\n", path,
              global, oracle, single, 100.0 * differs / frames);
  // A matcher that ignored the image (a fixed or random node) cannot beat the best single
  // node; the tracker must do far better, and stay close to the graph's floor.
  EXPECT_LT(path, 0.5 * single);
  EXPECT_LT(path, 2.0 * oracle);
  EXPECT_LE(path, global * 1.05);
}

// The per-frame trace (posegraph eval --trace) adds up to the clip's figures, and each frame's
// errors are consistent: no node is closer to the truth than the oracle's.
TEST(TrackerGenerated, EvalTraceAgreesWithTheClipFigures) {
  const Graph& g = generated_graph();
  EvalOptions eo;
  eo.trace = true;
  eo.compare_full = false;
  eo.heading_deg = 180;  // facing away, so that the heading columns are exercised
  GenOptions go;
  go.seed = 78;  // not among the training seeds
  go.seconds = 3;
  auto r = evaluate_clip(g, generate_motion(MotionKind::WalkInPlace, go), "walk", eo);
  ASSERT_TRUE(r.ok()) << r.error();
  ASSERT_EQ(r->trace.size(), static_cast<std::size_t>(r->frames));
  double path = 0, single = 0, oracle = 0;
  int wrong = 0;
  for (const EvalFrame& e : r->trace) {
    ASSERT_LT(e.node, static_cast<std::uint32_t>(g.node_count()));
    EXPECT_GE(e.path_mm, e.oracle_mm - 0.01f);
    EXPECT_GE(e.single_mm, e.oracle_mm - 0.01f);
    EXPECT_GE(e.swap_mm, e.oracle_mm - 0.01f);
    const float d = std::fabs(std::remainder(e.path_heading - e.truth_heading, 360.0f));
    EXPECT_EQ(e.heading_wrong, d > 90.0f) << d;
    path += e.path_mm, single += e.single_mm, oracle += e.oracle_mm, wrong += e.heading_wrong;
  }
  EXPECT_NEAR(path / r->frames, r->path_mm, 0.05);
  EXPECT_NEAR(single / r->frames, r->single_mm, 0.05);
  EXPECT_NEAR(oracle / r->frames, r->oracle_mm, 0.05);
  EXPECT_EQ(wrong, r->heading_wrong);
  // Without the option, no trace.
  eo.trace = false;
  auto q = evaluate_clip(g, generate_motion(MotionKind::WalkInPlace, go), "walk", eo);
  ASSERT_TRUE(q.ok()) << q.error();
  EXPECT_TRUE(q->trace.empty());
  EXPECT_EQ(q->path_mm, r->path_mm);
}

// The output pose (TrackerOptions::blend): the best-scoring candidates of the committed frame
// that face the committed node's way, best first, weights positive and not increasing; one node
// (the committed one) with blend 1.
TEST(TrackerGenerated, OutputBlendsTheBestCandidatesFacingTheCommittedWay) {
  const Graph& g = generated_graph();
  const std::size_t px = static_cast<std::size_t>(g.canonical().pixels());
  std::vector<std::uint8_t> heading(static_cast<std::size_t>(g.node_count()));
  const std::vector<int> major = major_joints(g.skeleton());
  for (int v = 0; v < g.node_count(); ++v)
    heading[static_cast<std::size_t>(v)] = posture_heading_256(g.skeleton(), major, g.positions(v));
  for (int blend : {1, 8}) {
    TrackerOptions to;
    to.blend = blend;
    to.temporal = 0;  // the committed frame's candidates only (the temporal blend: tests below)
    Tracker t(g, to);
    TrackOutput o;
    int outputs = 0, blended = 0;
    auto check = [&] {
      ++outputs;
      ASSERT_GE(o.blend_count, 1);
      ASSERT_LE(o.blend_count, blend);
      if (blend == 1) {
        EXPECT_EQ(o.blend_node[0], o.node);
        return;
      }
      blended += o.blend_count > 1;
      for (int j = 0; j < o.blend_count; ++j) {
        EXPECT_GT(o.blend_weight[static_cast<std::size_t>(j)], 0);
        if (j > 0) {
          EXPECT_LE(o.blend_weight[static_cast<std::size_t>(j)], o.blend_weight[static_cast<std::size_t>(j - 1)]);
        }
        EXPECT_FALSE(HeadingCost::flipped(heading[o.blend_node[static_cast<std::size_t>(j)]], heading[o.node]));
      }
    };
    for (int i = 0; i < 40; ++i)
      if (t.push({g.image((7 * i) % g.node_count()), px}, o)) check();
    while (t.flush(o)) check();
    EXPECT_EQ(outputs, 40);
    if (blend > 1) {
      EXPECT_GT(blended, 20);
    }
  }
}

// More neutral when uncertain (TrackerOptions::blend_widen): where the best candidate matches the
// frame well (the graph's own node images) the window stays blend_window and the blend is the same
// as without widening; where no node matches well (the same images with one pixel in six
// flipped) the window widens and the frames blend more candidates; the path is the same.
TEST(TrackerGenerated, BlendWindowWidensOnlyWhereNoNodeMatchesWell) {
  const Graph& g = generated_graph();
  const std::size_t px = static_cast<std::size_t>(g.canonical().pixels());
  auto run = [&](Score widen, bool noisy) {
    TrackerOptions to;
    to.temporal = 0;  // the committed frame's candidates only
    to.blend_widen = widen;
    Tracker t(g, to);
    TrackOutput o;
    std::vector<TrackOutput> outs;
    std::vector<std::uint8_t> img(px);
    for (int i = 0; i < 40; ++i) {
      const std::uint8_t* src = g.image((7 * i) % g.node_count());
      const std::uint8_t on = *std::max_element(src, src + px);
      for (std::size_t p = 0; p < px; ++p) img[p] = noisy && (p * 2654435761u >> 7) % 6 == 0 ? (src[p] ? 0 : on) : src[p];
      if (t.push({img.data(), px}, o)) outs.push_back(o);
    }
    while (t.flush(o)) outs.push_back(o);
    return outs;
  };
  const Score widen = TrackerOptions{}.blend_widen;
  ASSERT_GT(widen, 0);
  const auto sharp0 = run(0, false), sharp1 = run(widen, false), noisy0 = run(0, true), noisy1 = run(widen, true);
  ASSERT_EQ(sharp0.size(), 40u);
  ASSERT_EQ(sharp1.size(), 40u);
  ASSERT_EQ(noisy0.size(), 40u);
  ASSERT_EQ(noisy1.size(), 40u);
  int more = 0;
  for (std::size_t i = 0; i < 40; ++i) {
    ASSERT_EQ(sharp1[i].blend_count, sharp0[i].blend_count) << i;
    for (int j = 0; j < sharp0[i].blend_count; ++j) {
      EXPECT_EQ(sharp1[i].blend_node[static_cast<std::size_t>(j)], sharp0[i].blend_node[static_cast<std::size_t>(j)]);
      EXPECT_EQ(sharp1[i].blend_weight[static_cast<std::size_t>(j)], sharp0[i].blend_weight[static_cast<std::size_t>(j)]);
    }
    EXPECT_EQ(noisy1[i].node, noisy0[i].node) << i;  // the window changes the output, not the path
    EXPECT_GE(noisy1[i].blend_count, noisy0[i].blend_count) << i;
    more += noisy1[i].blend_count > noisy0[i].blend_count;
  }
  EXPECT_GT(more, 10);
}

// blend_channels: a node blended with itself is itself (rotations through the rotation mean and
// back, positions through the weighted mean); without blend nodes, the committed node.
TEST(TrackerGenerated, BlendOfOneNodeIsThatNode) {
  const Graph& g = generated_graph();
  const int v = g.node_count() / 2;
  const auto ch = g.channels(v);
  std::vector<float> out(ch.size());
  TrackOutput o;
  o.node = static_cast<std::uint32_t>(v);
  blend_channels(g, o, out);
  for (std::size_t c = 0; c < ch.size(); ++c) EXPECT_EQ(out[c], ch[c]);
  o.blend_count = 3;
  o.blend_node = {o.node, o.node, o.node};
  o.blend_weight = {kScoreOne, kScoreOne / 2, 1};
  blend_channels(g, o, out);
  for (std::size_t c = 0; c < ch.size(); ++c) EXPECT_NEAR(out[c], ch[c], 1e-3) << c;
}

namespace {
// A joint's rotation from its three rotation channels in channel order.
Mat3 joint_rotation(const Joint& jt, std::span<const float> ch) {
  Mat3 r;
  for (std::size_t q = 0; q < jt.channels.size(); ++q)
    if (is_rotation(jt.channels[q]))
      r = r * axis_rotation(channel_axis(jt.channels[q]), ch[static_cast<std::size_t>(jt.first_channel) + q]);
  return r;
}
// a * (a^T b)^(1/2): the rotation halfway along the shortest way from a to b (Rodrigues).
Mat3 halfway(const Mat3& a, const Mat3& b) {
  const Mat3 d = a.transposed() * b;
  const double cos_t = std::clamp((d.m[0][0] + d.m[1][1] + d.m[2][2] - 1) / 2, -1.0, 1.0), t = std::acos(cos_t);
  if (t < 1e-9) return a;
  Vec3 k{d.m[2][1] - d.m[1][2], d.m[0][2] - d.m[2][0], d.m[1][0] - d.m[0][1]};
  k = normalized(k);
  const double h = t / 2, c = std::cos(h), s = std::sin(h), v = 1 - c;
  Mat3 r;
  r.m[0][0] = c + k.x * k.x * v, r.m[0][1] = k.x * k.y * v - k.z * s, r.m[0][2] = k.x * k.z * v + k.y * s;
  r.m[1][0] = k.y * k.x * v + k.z * s, r.m[1][1] = c + k.y * k.y * v, r.m[1][2] = k.y * k.z * v - k.x * s;
  r.m[2][0] = k.z * k.x * v - k.y * s, r.m[2][1] = k.z * k.y * v + k.x * s, r.m[2][2] = c + k.z * k.z * v;
  return a * r;
}
}  // namespace

// Two nodes blended with equal weights: every joint's rotation is the rotation halfway between
// theirs (for two rotations the nearest rotation to the mean of their matrices is the midpoint),
// whichever axis moves; a plain mean of the matrices read back as angles shrinks the middle
// axis's angle.
TEST(TrackerGenerated, EqualBlendOfTwoNodesIsTheMidpointRotation) {
  const Graph& g = generated_graph();
  const Skeleton& sk = g.skeleton();
  std::vector<float> out(static_cast<std::size_t>(sk.channel_count));
  int joints = 0;
  double worst = 0, moved = 0;
  for (int u = 1; u + 7 < g.node_count(); u += g.node_count() / 9) {
    const int v = u + 7;
    TrackOutput o;
    o.node = static_cast<std::uint32_t>(u);
    o.blend_count = 2;
    o.blend_node = {o.node, static_cast<std::uint32_t>(v)};
    o.blend_weight = {kScoreOne / 4, kScoreOne / 4};
    blend_channels(g, o, out);
    for (const Joint& jt : sk.joints) {
      int nr = 0;
      for (Channel c : jt.channels) nr += is_rotation(c);
      if (nr != 3) continue;
      const Mat3 a = joint_rotation(jt, g.channels(u)), b = joint_rotation(jt, g.channels(v));
      const Mat3 want = halfway(a, b), got = joint_rotation(jt, out);
      double d = 0, ab = 0;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) d = std::max(d, std::fabs(want.m[i][j] - got.m[i][j])), ab = std::max(ab, std::fabs(a.m[i][j] - b.m[i][j]));
      worst = std::max(worst, d), moved = std::max(moved, ab);
      ++joints;
    }
  }
  EXPECT_GT(joints, 50);
  EXPECT_GT(moved, 0.3);  // some joints turn a long way between the two nodes
  EXPECT_LT(worst, 2e-4);
}

// On clips the graph has not seen, the blended output is nearer the truth than the committed
// nodes (with blend 1 and temporal 0 the two are the same).
TEST(TrackerGenerated, BlendedOutputIsNearerTheTruthThanTheCommittedNodes) {
  const Graph& g = generated_graph();
  double path = 0, blended = 0;
  for (MotionKind k : {MotionKind::WalkInPlace, MotionKind::Squat}) {
    GenOptions go;
    go.seed = 79;  // not among the training seeds
    go.seconds = 3;
    EvalOptions eo;
    eo.compare_full = false;
    auto r = evaluate_clip(g, generate_motion(k, go), motion_kind_name(k), eo);
    ASSERT_TRUE(r.ok()) << r.error();
    std::printf("  %-14s path %6.1f  blended %6.1f mm\n", r->name.c_str(), r->path_mm, r->blend_mm);
    path += r->path_mm, blended += r->blend_mm;
    eo.tracker.blend = 1;
    eo.tracker.temporal = 0;
    auto one = evaluate_clip(g, generate_motion(k, go), motion_kind_name(k), eo);
    ASSERT_TRUE(one.ok()) << one.error();
    EXPECT_NEAR(one->blend_mm, one->path_mm, 0.05);
  }
  EXPECT_LT(blended, path);
}

// The temporal blend (TrackerOptions::temporal): where the cue is less sharp (a body broader
// than the graph's), blending the surrounding frames' candidates brings the output nearer the
// truth than the committed frame's candidates alone, and still nearer than the committed nodes.
TEST(TrackerGenerated, TemporalBlendIsNearerTheTruthThanThePerFrameBlend) {
  const Graph& g = generated_graph();
  double path = 0, frame = 0, temporal = 0;
  for (MotionKind k : {MotionKind::WalkInPlace, MotionKind::Squat}) {
    GenOptions go;
    go.seed = 83;  // not among the training seeds
    go.seconds = 3;
    EvalOptions eo;
    eo.compare_full = false;
    eo.build.girth = 1.25;
    auto r = evaluate_clip(g, generate_motion(k, go), motion_kind_name(k), eo);
    ASSERT_TRUE(r.ok()) << r.error();
    eo.tracker.temporal = 0;
    auto f = evaluate_clip(g, generate_motion(k, go), motion_kind_name(k), eo);
    ASSERT_TRUE(f.ok()) << f.error();
    EXPECT_EQ(f->path_mm, r->path_mm);  // the blend changes the output, not the path
    std::printf("  %-14s path %6.1f  per-frame blend %6.1f  temporal %6.1f mm\n", r->name.c_str(), r->path_mm,
                f->blend_mm, r->blend_mm);
    path += r->path_mm, frame += f->blend_mm, temporal += r->blend_mm;
  }
  EXPECT_LT(temporal, frame);
  EXPECT_LT(temporal, path);
}

namespace {
// The person holds the T-pose for 10 frames, leaves for lost_frames + 2, and comes back in the
// node whose image is least like the T-pose's (far away in the graph and in looks) for 15.
struct LeaveAndReturn {
  int far = 0;
  std::vector<TrackOutput> outs;
  std::uint64_t researches = 0;
};
LeaveAndReturn leave_and_return(const Graph& g, const TrackerOptions& to) {
  const std::size_t px = static_cast<std::size_t>(g.canonical().pixels());
  LeaveAndReturn r;
  Matcher m(g);
  m.set_input({g.image(0), px});
  for (int v = 1; v < g.node_count(); ++v)
    if (m.score(v) < m.score(r.far)) r.far = v;
  Tracker t(g, to);
  TrackOutput o;
  auto push = [&](std::span<const std::uint8_t> q) {
    if (t.push(q, o)) r.outs.push_back(o);
  };
  for (int i = 0; i < 10; ++i) push({g.image(0), px});
  for (int i = 0; i < to.lost_frames + 2; ++i) push({});
  for (int i = 0; i < 15; ++i) push({g.image(r.far), px});
  while (t.flush(o)) r.outs.push_back(o);
  r.researches = t.counters().researches;
  return r;
}
// Hops from v to every node (-1: unreachable).
std::vector<int> hops_from(const Graph& g, int v) {
  const AdjacencyView adj = adjacency_of(g);
  std::vector<int> d(static_cast<std::size_t>(g.node_count()), -1);
  std::vector<int> queue{v};
  d[static_cast<std::size_t>(v)] = 0;
  for (std::size_t i = 0; i < queue.size(); ++i)
    for (std::uint32_t u : adj.neighbours(queue[i]))
      if (d[u] < 0) d[u] = d[static_cast<std::size_t>(queue[i])] + 1, queue.push_back(static_cast<int>(u));
  return d;
}
}  // namespace

// The temporal blend does not reach across a jump of the path: the person holds the T-pose,
// leaves, and comes back in the posture least like it, which a re-search finds; no output blends
// nodes nearer the T-pose with nodes nearer that posture, and the frames next to the jump still
// blend their own side's frames.
TEST(TrackerGenerated, TemporalBlendDoesNotReachAcrossAJump) {
  const Graph& g = generated_graph();
  TrackerOptions to;
  to.lag = 4;
  to.temporal = 3;
  to.blend = 1;  // each frame its node: the blend nodes are the window's path nodes
  const LeaveAndReturn run = leave_and_return(g, to);
  const int far = run.far;
  const std::vector<TrackOutput>& outs = run.outs;
  const std::vector<int> from_t = hops_from(g, 0), from_far = hops_from(g, far);
  ASSERT_GT(from_t[static_cast<std::size_t>(far)], 2);
  ASSERT_EQ(outs.size(), static_cast<std::size_t>(10 + to.lost_frames + 2 + 15));
  ASSERT_EQ(outs.back().node, static_cast<std::uint32_t>(far));
  auto side = [&](std::uint32_t v) {
    const int a = from_t[v], b = from_far[v];
    return b >= 0 && (a < 0 || b < a);
  };
  int near_jump = 0;  // outputs with the other side's frames within the temporal window
  for (std::size_t i = 0; i < outs.size(); ++i) {
    const TrackOutput& x = outs[i];
    ASSERT_GE(x.blend_count, 1);
    ASSERT_LE(x.blend_count, 2 * to.temporal + 1);
    for (int j = 0; j < x.blend_count; ++j)
      EXPECT_EQ(side(x.blend_node[static_cast<std::size_t>(j)]), side(x.node)) << "frame " << x.frame << " blend " << j;
    bool other = false;
    for (std::size_t k = i >= 3 ? i - 3 : 0; k < std::min(outs.size(), i + 4); ++k) other |= side(outs[k].node) != side(x.node);
    near_jump += other;
  }
  EXPECT_GE(near_jump, 4);
}

// At lag 0 there is no look-ahead and the temporal blend is off (a blend of past frames alone
// would lag behind the motion): the output is the committed frame's candidate blend, exactly as
// with temporal 0. With lag 2 it reaches 2 frames each side: at most 5 frames' nodes.
TEST(TrackerGenerated, TemporalBlendIsOffAtLagZeroAndBoundedByTheLag) {
  const Graph& g = generated_graph();
  const std::size_t px = static_cast<std::size_t>(g.canonical().pixels());
  auto run = [&](int lag, int temporal, int blend) {
    TrackerOptions to;
    to.lag = lag, to.temporal = temporal, to.blend = blend;
    Tracker t(g, to);
    std::vector<TrackOutput> outs;
    TrackOutput o;
    for (int i = 0; i < 40; ++i)
      if (t.push({g.image((3 * i) % g.node_count()), px}, o)) outs.push_back(o);
    while (t.flush(o)) outs.push_back(o);
    return outs;
  };
  const auto a = run(0, 3, 8), b = run(0, 0, 8);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    ASSERT_EQ(a[i].blend_count, b[i].blend_count) << i;
    for (int j = 0; j < a[i].blend_count; ++j) {
      EXPECT_EQ(a[i].blend_node[static_cast<std::size_t>(j)], b[i].blend_node[static_cast<std::size_t>(j)]);
      EXPECT_EQ(a[i].blend_weight[static_cast<std::size_t>(j)], b[i].blend_weight[static_cast<std::size_t>(j)]);
    }
  }
  int wide = 0;
  for (const TrackOutput& x : run(2, 3, 1)) {
    EXPECT_LE(x.blend_count, 5);
    wide = std::max(wide, x.blend_count);
  }
  EXPECT_GT(wide, 1);
}

TEST(TrackerGenerated, PersonLeavingAndReturningElsewhereIsReacquired) {
  const Graph& g = generated_graph();
  TrackerOptions to;
  to.lag = 3;
  const LeaveAndReturn run = leave_and_return(g, to);
  const int far = run.far;
  const std::vector<TrackOutput>& outs = run.outs;
  ASSERT_EQ(outs.size(), static_cast<std::size_t>(10 + to.lost_frames + 2 + 15));
  EXPECT_EQ(outs[9].node, 0u);
  EXPECT_EQ(outs[12].status, TrackStatus::NoPerson);
  EXPECT_EQ(outs.back().node, static_cast<std::uint32_t>(far));
  EXPECT_EQ(outs.back().status, TrackStatus::Tracking);
  EXPECT_GE(run.researches, 1u);
}


// Yaw augmentation (BuildOptions::yaw_copies 2): the generated motions all face the camera, so
// the plain graph has no posture facing away; with the copies every node's heading twin is its
// own exact copy turned round, and a clip facing away tracks about as well as facing the camera.
TEST(TrackerGenerated, YawCopiesGiveExactTwinsAndTrackAClipFacingAway) {
  const Graph& plain = generated_graph();
  BuildOptions bo;
  bo.node_threshold = 0.25;
  bo.edge_threshold = 0.6;
  bo.yaw_copies = 2;
  auto built = build_graph(generate_training_set(3, 5), CameraModel{}, bo);
  ASSERT_TRUE(built.ok()) << built.error();
  const Graph& g = *built;
  const int m = plain.node_count();
  ASSERT_EQ(g.node_count(), 2 * m);
  EXPECT_EQ(g.meta().tpose_node, 0u);
  for (int v = 0; v < g.node_count(); ++v) {
    const int twin = v < m ? v + m : v - m;
    ASSERT_EQ(g.heading_twin(v), static_cast<std::uint32_t>(twin)) << "node " << v;
    const auto p = g.positions(v), t = g.positions(twin);
    for (std::size_t j = 0; j < p.size(); j += 3) {
      EXPECT_NEAR(t[j], -p[j], 1e-3);
      EXPECT_NEAR(t[j + 1], p[j + 1], 1e-3);
      EXPECT_NEAR(t[j + 2], -p[j + 2], 1e-3);
    }
  }
  double plain_mm = 0, copies_mm = 0, facing_mm = 0;
  for (MotionKind k : {MotionKind::WalkInPlace, MotionKind::Squat, MotionKind::Wave}) {
    GenOptions go;
    go.seed = 77;  // not among the training seeds
    go.seconds = 4;
    const Motion clip = generate_motion(k, go);
    EvalOptions eo;
    eo.compare_full = false;
    auto facing = evaluate_clip(g, clip, motion_kind_name(k), eo);
    eo.heading_deg = 180;
    auto a = evaluate_clip(plain, clip, motion_kind_name(k), eo);
    auto b = evaluate_clip(g, clip, motion_kind_name(k), eo);
    ASSERT_TRUE(a.ok() && b.ok() && facing.ok());
    std::printf("  %-14s facing away: path %6.1f mm (oracle %5.1f) without copies, %6.1f (oracle %5.1f) with; facing the camera %6.1f\n",
                motion_kind_name(k), a->path_mm, a->oracle_mm, b->path_mm, b->oracle_mm, facing->path_mm);
    plain_mm += a->path_mm, copies_mm += b->path_mm, facing_mm += facing->path_mm;
  }
  EXPECT_LT(copies_mm, 0.5 * plain_mm);
  EXPECT_LT(copies_mm, 1.5 * facing_mm);
}
