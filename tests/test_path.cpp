// Path selection by dynamic programming, checked against brute-force enumeration.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "algo/track/path.h"

using namespace posegraph;

namespace {
struct SmallGraph {
  std::vector<std::uint32_t> off, adj;
  AdjacencyView view() const { return {off, adj}; }
};

SmallGraph random_graph(int n, double p, std::mt19937& rng) {
  std::vector<std::vector<std::uint32_t>> a(static_cast<std::size_t>(n));
  std::bernoulli_distribution coin(p);
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      if (coin(rng)) a[i].push_back(j), a[j].push_back(i);
  SmallGraph g;
  g.off.push_back(0);
  for (auto& l : a) {
    std::sort(l.begin(), l.end());
    g.adj.insert(g.adj.end(), l.begin(), l.end());
    g.off.push_back(static_cast<std::uint32_t>(g.adj.size()));
  }
  return g;
}
}  // namespace

// The step rule the path, the brute force and the tracker's temporal blend all use: a binary
// search over the sorted neighbour list, checked against a plain scan of it.
TEST(PathSelection, AdjacentOrSameIsTheClosedNeighbourhood) {
  std::mt19937 rng(11);
  int yes = 0, no = 0;
  for (int trial = 0; trial < 50; ++trial) {
    const SmallGraph g = random_graph(2 + trial % 9, 0.3, rng);
    const AdjacencyView v = g.view();
    for (int a = 0; a < v.node_count(); ++a)
      for (int b = 0; b < v.node_count(); ++b) {
        const auto l = v.neighbours(a);
        const bool expect = a == b || std::find(l.begin(), l.end(), static_cast<std::uint32_t>(b)) != l.end();
        EXPECT_EQ(v.adjacent_or_same(static_cast<std::uint32_t>(a), static_cast<std::uint32_t>(b)), expect) << a << "-" << b;
        (expect ? yes : no) += 1;
      }
  }
  EXPECT_GT(yes, 100);  // both answers are exercised
  EXPECT_GT(no, 100);
}

TEST(PathSelection, MatchesBruteForceOnRandomSmallGraphs) {
  std::mt19937 rng(7);
  int compared = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const int n = 3 + trial % 5;
    const int frames = 1 + trial % 5;
    SmallGraph g = random_graph(n, 0.4, rng);
    std::uniform_int_distribution<int> score(-kScoreOne, kScoreOne);
    std::bernoulli_distribution keep(trial % 2 ? 1.0 : 0.7);  // half the trials drop states
    std::vector<std::vector<Scored>> st(static_cast<std::size_t>(frames));
    for (auto& f : st) {
      for (int v = 0; v < n; ++v)
        if (keep(rng)) f.push_back({static_cast<std::uint32_t>(v), score(rng)});
      if (f.empty()) f.push_back({0, score(rng)});
    }
    std::vector<std::span<const Scored>> views(st.begin(), st.end());
    const int start = trial % n;
    const std::int64_t brute = brute_force_best_total(g.view(), start, views);
    PathSelector sel(n, frames, n);
    std::vector<std::uint32_t> path(static_cast<std::size_t>(frames));
    const PathResult r = sel.best_path(g.view(), start, views, path);
    ASSERT_TRUE(r.valid);
    if (r.restarts == 0) {
      ++compared;
      EXPECT_EQ(r.total, brute) << "trial " << trial;
      // The path is feasible and its scores add up to the total.
      EXPECT_TRUE(g.view().adjacent_or_same(static_cast<std::uint32_t>(start), path[0]));
      std::int64_t sum = 0;
      for (int k = 0; k < frames; ++k) {
        if (k) {
          EXPECT_TRUE(g.view().adjacent_or_same(path[k - 1], path[k]));
        }
        bool found = false;
        for (const Scored& s : st[k])
          if (s.node == path[k]) sum += s.score, found = true;
        EXPECT_TRUE(found);
      }
      EXPECT_EQ(sum, r.total);
    } else {
      // Only when no feasible path exists does the selector restart.
      EXPECT_EQ(brute, std::numeric_limits<std::int64_t>::min()) << "trial " << trial;
    }
  }
  EXPECT_GT(compared, 300);
}

TEST(PathSelection, LookAheadAvoidsAGreedyWrongTurn) {
  // Line graph 0 - 1 - 2 and 0 - 3 - 4 (two branches from 0). Frame 0 slightly prefers 3, but
  // frames 1-2 strongly favour the other branch: the window picks 1 where greedy picks 3.
  SmallGraph g;
  g.off = {0, 2, 4, 5, 7, 8};
  g.adj = {1, 3, 0, 2, 1, 0, 4, 3};
  auto all = [](std::initializer_list<Score> s) {
    std::vector<Scored> v;
    std::uint32_t i = 0;
    for (Score x : s) v.push_back({i++, x});
    return v;
  };
  std::vector<std::vector<Scored>> st{all({0, 900, 0, 1000, 0}), all({0, 500, 2000, 0, 100}),
                                      all({0, 0, 3000, 0, 200})};
  std::vector<std::span<const Scored>> views(st.begin(), st.end());
  PathSelector sel(5, 3, 5);
  std::vector<std::uint32_t> path(3);
  ASSERT_TRUE(sel.best_path(g.view(), 0, views, path).valid);
  EXPECT_EQ(path, (std::vector<std::uint32_t>{1, 2, 2}));
  std::vector<std::uint32_t> one(1);
  ASSERT_TRUE(sel.best_path(g.view(), 0, std::span(views).first(1), one).valid);
  EXPECT_EQ(one[0], 3u);  // greedy (window of one frame)
}

TEST(PathSelection, StayingWinsTies) {
  SmallGraph g;
  g.off = {0, 1, 2};
  g.adj = {1, 0};
  std::vector<std::vector<Scored>> st{{{0, 100}, {1, 100}}, {{0, 100}, {1, 100}}};
  std::vector<std::span<const Scored>> views(st.begin(), st.end());
  PathSelector sel(2, 2, 2);
  std::vector<std::uint32_t> path(2);
  ASSERT_TRUE(sel.best_path(g.view(), 1, views, path).valid);
  EXPECT_EQ(path[0], path[1]);
}

TEST(PathSelection, HeadingCostMatchesBruteForce) {
  // Random headings (some a half turn apart) and a turn cost: the DP's total is the brute
  // force's, and a path's total is its scores minus the cost of each turn it makes.
  std::mt19937 rng(11);
  int compared = 0, turned = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int n = 3 + trial % 5;
    const int frames = 1 + trial % 5;
    SmallGraph g = random_graph(n, 0.5, rng);
    std::vector<std::uint8_t> heading(static_cast<std::size_t>(n));
    std::uniform_int_distribution<int> yaw(0, 255);
    for (auto& h : heading) h = static_cast<std::uint8_t>(yaw(rng));
    const HeadingCost cost{heading, kScoreOne / 4};
    std::uniform_int_distribution<int> score(-kScoreOne, kScoreOne);
    std::vector<std::vector<Scored>> st(static_cast<std::size_t>(frames));
    for (auto& f : st)
      for (int v = 0; v < n; ++v) f.push_back({static_cast<std::uint32_t>(v), score(rng)});
    std::vector<std::span<const Scored>> views(st.begin(), st.end());
    const int start = trial % n;
    PathSelector sel(n, frames, n);
    std::vector<std::uint32_t> path(static_cast<std::size_t>(frames));
    const PathResult r = sel.best_path(g.view(), start, views, path, cost);
    ASSERT_TRUE(r.valid);
    if (r.restarts) continue;
    ++compared;
    EXPECT_EQ(r.total, brute_force_best_total(g.view(), start, views, cost)) << "trial " << trial;
    std::int64_t sum = 0;
    std::uint32_t prev = static_cast<std::uint32_t>(start);
    for (int k = 0; k < frames; ++k) {
      for (const Scored& s : st[static_cast<std::size_t>(k)])
        if (s.node == path[static_cast<std::size_t>(k)]) sum += s.score;
      if (prev != path[static_cast<std::size_t>(k)] && HeadingCost::flipped(heading[prev], heading[path[static_cast<std::size_t>(k)]]))
        sum -= cost.cost, ++turned;
      prev = path[static_cast<std::size_t>(k)];
    }
    EXPECT_EQ(sum, r.total) << "trial " << trial;
  }
  EXPECT_GT(compared, 250);
  EXPECT_GT(turned, 0);  // some best paths still turn
}

TEST(PathSelection, ATurnNeedsSupportOverSeveralFrames) {
  // 0 and 1 are adjacent and face opposite ways. One frame favouring 1 does not pay for the
  // turn; three frames that do, do.
  SmallGraph g;
  g.off = {0, 1, 2};
  g.adj = {1, 0};
  const std::vector<std::uint8_t> heading{0, 128};
  const HeadingCost cost{heading, 1000};
  auto frame = [](Score a, Score b) { return std::vector<Scored>{{0, a}, {1, b}}; };
  std::vector<std::vector<Scored>> one{frame(0, 600), frame(0, 0), frame(0, 0)};
  std::vector<std::vector<Scored>> three{frame(0, 600), frame(0, 600), frame(0, 600)};
  PathSelector sel(2, 3, 2);
  std::vector<std::uint32_t> path(3);
  std::vector<std::span<const Scored>> v1(one.begin(), one.end()), v3(three.begin(), three.end());
  ASSERT_TRUE(sel.best_path(g.view(), 0, v1, path, cost).valid);
  EXPECT_EQ(path, (std::vector<std::uint32_t>{0, 0, 0}));
  ASSERT_TRUE(sel.best_path(g.view(), 0, v1, path).valid);  // without the cost it turns
  EXPECT_EQ(path[0], 1u);
  ASSERT_TRUE(sel.best_path(g.view(), 0, v3, path, cost).valid);
  EXPECT_EQ(path, (std::vector<std::uint32_t>{1, 1, 1}));
}

TEST(PathSelection, KeptStepsOfASlidingWindowGiveTheSameResult) {
  // A tracker-like sliding window: each call drops the oldest frame and adds one, the scores of
  // frames already in the window change between calls (as the appearance cue rescores them),
  // the start moves. A selector that keeps the steps between frames (ids given) returns the
  // same path, totals and last-frame totals as one that works them out every call; coarse
  // scores make ties common, so the tie rules are exercised too. One trial's step budget is too
  // small, which must fall back to the direct computation.
  std::mt19937 rng(23);
  int calls = 0, ties = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const int n = 6 + trial % 10, window = 1 + trial % 6;
    SmallGraph g = random_graph(n, 0.35, rng);
    std::vector<std::uint8_t> heading(static_cast<std::size_t>(n));
    std::uniform_int_distribution<int> yaw(0, 255), score(-4, 4);
    for (auto& h : heading) h = static_cast<std::uint8_t>(yaw(rng));
    const HeadingCost cost{heading, trial % 3 ? 2 : 0};
    const std::size_t budget = trial == 7 ? 3 : static_cast<std::size_t>(n) + g.adj.size();
    PathSelector direct(n, window, n), kept(n, window, n, budget);
    std::bernoulli_distribution keep(0.6);
    std::vector<std::vector<Scored>> ring;
    std::vector<std::int64_t> ids;
    for (std::int64_t frame = 0; frame < 40; ++frame) {
      std::vector<Scored> f;
      for (int v = 0; v < n; ++v)
        if (keep(rng)) f.push_back({static_cast<std::uint32_t>(v), score(rng)});
      if (f.empty()) f.push_back({static_cast<std::uint32_t>(frame % n), 0});
      ring.push_back(std::move(f)), ids.push_back(frame);
      if (static_cast<int>(ring.size()) > window) ring.erase(ring.begin()), ids.erase(ids.begin());
      for (auto& fr : ring)  // rescore (nodes unchanged)
        for (Scored& s : fr) s.score += score(rng) / 2;
      std::vector<std::span<const Scored>> views(ring.begin(), ring.end());
      const int start = frame % 4 == 0 ? -1 : static_cast<int>(frame % n);
      std::vector<std::uint32_t> p1(ring.size()), p2(ring.size());
      const PathResult a = direct.best_path(g.view(), start, views, p1, cost);
      const PathResult b = kept.best_path(g.view(), start, views, p2, cost, ids);
      ASSERT_EQ(a.valid, b.valid);
      EXPECT_EQ(a.total, b.total);
      EXPECT_EQ(a.restarts, b.restarts);
      EXPECT_EQ(p1, p2) << "trial " << trial << " frame " << frame;
      const auto ta = direct.last_totals(), tb = kept.last_totals();
      ASSERT_EQ(ta.size(), tb.size());
      for (std::size_t i = 0; i < ta.size(); ++i) EXPECT_EQ(ta[i], tb[i]);
      for (std::size_t i = 1; i < ta.size(); ++i) ties += ta[i] == ta[i - 1];
      ++calls;
    }
  }
  EXPECT_EQ(calls, 60 * 40);
  EXPECT_GT(ties, 100);
}
