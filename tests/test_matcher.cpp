// The fixed-point matcher against the floating-point reference, and the cascade's exactness.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "algo/matcher.h"
#include "test_support.h"

using namespace posegraph;

TEST(Matcher, FixedPointAgreesWithReferenceOnQuantisedImages) {
  const CanonicalSize size{32, 48};
  auto g = make_graph(test::small_contents(40, size, 5));
  ASSERT_TRUE(g.ok()) << g.error();
  Matcher m(*g);
  std::mt19937 rng(11);
  std::vector<std::uint8_t> in(static_cast<std::size_t>(size.pixels()));
  double worst = 0;
  for (int t = 0; t < 20; ++t) {
    test::smooth_image(rng, size, in.data());
    m.set_input(in);
    const std::vector<float> a(in.begin(), in.end());
    for (int v = 0; v < g->node_count(); ++v) {
      const std::vector<float> b(g->image(v), g->image(v) + size.pixels());
      const double ref = ncc_reference(a, b);
      worst = std::max(worst, std::abs(score_to_double(m.score(v)) - ref));
    }
  }
  // Integer square roots and Q15 truncation: a few units of 2^-15 at most.
  EXPECT_LT(worst, 2e-4) << "largest difference " << worst;
}

TEST(Matcher, IdenticalImageScoresOne) {
  auto g = make_graph(test::small_contents(4, {16, 16}, 2));
  ASSERT_TRUE(g.ok());
  Matcher m(*g);
  m.set_input({g->image(2), 256});
  EXPECT_GE(m.score(2), kScoreOne - 2);
  EXPECT_LT(m.score(1), kScoreOne - 100);
}

TEST(Matcher, FlatImageScoresZero) {
  auto g = make_graph(test::small_contents(4, {16, 16}, 2));
  ASSERT_TRUE(g.ok());
  Matcher m(*g);
  std::vector<std::uint8_t> flat(256, 77);
  m.set_input(flat);
  EXPECT_EQ(m.score(0), 0);
}

TEST(Matcher, CascadeKeepsExactlyTheCandidatesWithinTheMarginInAnyOrder) {
  const CanonicalSize size{32, 48};
  auto g = make_graph(test::small_contents(300, size, 9));
  ASSERT_TRUE(g.ok());
  Matcher m(*g);
  std::mt19937 rng(4);
  std::vector<std::uint8_t> in(static_cast<std::size_t>(size.pixels()));
  CascadeCounters cc;
  for (int t = 0; t < 10; ++t) {
    test::smooth_image(rng, size, in.data());
    m.set_input(in);
    std::vector<std::uint32_t> cand(300);
    for (std::uint32_t i = 0; i < 300; ++i) cand[i] = i;
    Score best = -kScoreOne;
    for (std::uint32_t v : cand) best = std::max(best, m.score(static_cast<int>(v)));
    const Score margin = kScoreOne / 10;
    std::vector<std::uint32_t> expect;
    for (std::uint32_t v : cand)
      if (m.score(static_cast<int>(v)) >= best - margin) expect.push_back(v);
    std::shuffle(cand.begin(), cand.end(), rng);
    std::vector<Scored> out(300);
    const int k = m.score_candidates(cand, margin, out, &cc);
    std::vector<std::uint32_t> got;
    for (int i = 0; i < k; ++i) {
      got.push_back(out[i].node);
      EXPECT_EQ(out[i].score, m.score(static_cast<int>(out[i].node)));
    }
    std::sort(got.begin(), got.end());
    EXPECT_EQ(got, expect);
  }
  // The coarse bound does skip work on smooth images.
  EXPECT_GT(cc.coarse_rejected, cc.candidates / 4);
}
