// The appearance model's penalty: the vector forms (SSE2 on x86-64, NEON on aarch64, the latter
// run under qemu-user by the cross build) give the same integers as the per-sample tables, for
// every node, on sample counts that do and do not fill 16-sample blocks.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <random>

#include "algo/graph/graph.h"
#include "algo/track/appearance.h"
#include "algo/vision/colour.h"
#include "test_support.h"

using namespace posegraph;

namespace {

// A graph of n nodes with random part labels; nodes 2k and 2k + 1 are each other's mirror twins
// with the same labels and opposite headings (so hair is learned too).
struct PartsGraph {
  Graph graph;
  std::vector<std::uint8_t> heading;
};

PartsGraph parts_graph(int n, CanonicalSize size, std::mt19937& rng) {
  GraphContents c = test::small_contents(n, size);
  const int samples = colour_sample_count(size);
  std::uniform_int_distribution<int> label(0, kPartLabelCount - 1);
  c.parts.resize(static_cast<std::size_t>(n) * samples);
  for (int i = 0; i < n; ++i)
    for (int s = 0; s < samples; ++s)
      c.parts[static_cast<std::size_t>(i) * samples + s] =
          i % 2 ? c.parts[static_cast<std::size_t>(i - 1) * samples + s] : static_cast<std::uint8_t>(label(rng));
  for (int i = 0; i < n; ++i)
    for (int k = 0; k < 2; ++k) c.twins.push_back(static_cast<std::uint32_t>(i ^ 1));
  auto g = make_graph(c);
  EXPECT_TRUE(g.ok()) << g.error();
  PartsGraph out{std::move(g).value(), std::vector<std::uint8_t>(static_cast<std::size_t>(n))};
  for (int i = 0; i < n; ++i) out.heading[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(i % 2 ? 128 : 0);
  return out;
}

std::vector<std::uint8_t> random_samples(int samples, double covered, std::mt19937& rng) {
  std::vector<std::uint8_t> v(static_cast<std::size_t>(4 * samples));
  std::uniform_int_distribution<int> byte(0, 255);
  std::bernoulli_distribution cover(covered);
  for (int s = 0; s < samples; ++s) {
    for (int k = 0; k < 3; ++k) v[static_cast<std::size_t>(4 * s + k)] = static_cast<std::uint8_t>(byte(rng));
    v[static_cast<std::size_t>(4 * s + 3)] = cover(rng) ? 1 : 0;
  }
  return v;
}

// Hand-drawn scenes at the colour grid (kColourStep): part labels of `nodes` postures and one
// live frame of sample colours, painted a rectangle at a time (x0 <= x < x1, y0 <= y < y1).
struct Scene {
  CanonicalSize size;
  GraphContents c;
  int gw, samples;
  std::vector<std::uint8_t> live;
  Scene(int nodes, CanonicalSize s)
      : size(s), c(test::small_contents(nodes, s)), gw(s.width / kColourStep), samples(colour_sample_count(s)),
        live(static_cast<std::size_t>(4 * samples), 0) {
    c.parts.assign(static_cast<std::size_t>(nodes * samples), static_cast<std::uint8_t>(PartLabel::None));
    for (int i = 0; i < nodes; ++i)
      for (int k = 0; k < 2; ++k) c.twins.push_back(static_cast<std::uint32_t>(i ^ 1));
  }
  // Labels: `label(x, y)` over the rectangle of `node`.
  template <class F>
  void label(int node, int x0, int x1, int y0, int y1, F label) {
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x)
        c.parts[static_cast<std::size_t>(node * samples + y * gw + x)] = static_cast<std::uint8_t>(label(x, y));
  }
  void label(int node, int x0, int x1, int y0, int y1, PartLabel l) {
    label(node, x0, x1, y0, y1, [l](int, int) { return l; });
  }
  // The live frame: colour `colour(x, y)` (covered) over the rectangle.
  template <class F>
  void see(int x0, int x1, int y0, int y1, F colour) {
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) {
        const std::array<std::uint8_t, 3> col = colour(x, y);
        std::uint8_t* p = live.data() + 4 * (y * gw + x);
        std::copy(col.begin(), col.end(), p);
        p[3] = 1;
      }
  }
  void see(int x0, int x1, int y0, int y1, const std::array<std::uint8_t, 3>& col) {
    see(x0, x1, y0, y1, [&col](int, int) { return col; });
  }
};

}  // namespace

TEST(Appearance, PenaltyIsVectorisedWhereItCanBe) {
  // Otherwise the comparison below compares the scalar form with itself.
#if defined(__SSE2__) && defined(__x86_64__)
  __builtin_cpu_init();
  EXPECT_STREQ(AppearanceModel::penalty_form(), __builtin_cpu_supports("ssse3") ? "ssse3" : "sse2");
#elif defined(__aarch64__)
  EXPECT_STREQ(AppearanceModel::penalty_form(), "neon");
#else
  EXPECT_STREQ(AppearanceModel::penalty_form(), "scalar");
#endif
}

TEST(Appearance, PenaltyEqualsThePerSampleTables) {
  std::mt19937 rng(9);
  int compared = 0, nonzero = 0;
  // 384 samples (the default 32x48: 24 full blocks), 308 (a part block at the end), 2,560 (160 blocks:
  // the byte counters are folded on the way).
  for (const CanonicalSize size : {CanonicalSize{32, 48}, CanonicalSize{28, 44}, CanonicalSize{128, 80}}) {
    const PartsGraph pg = parts_graph(12, size, rng);
    ASSERT_TRUE(pg.graph.has_parts());
    const int samples = pg.graph.part_samples();
    for (int variant = 0; variant < 4; ++variant) {
      AppearanceOptions o;
      o.head_weight = variant == 1 ? 4 : variant == 2 ? 0 : 1;
      o.excess_cost = variant != 3;
      o.facing_weight = variant == 2 ? 0 : kScoreOne / 2;
      o.tolerance = 24 + 40 * variant;
      AppearanceModel m(pg.graph, o, pg.heading);
      for (int frame = 0; frame < 12; ++frame) {
        const std::vector<std::uint8_t> colours = random_samples(samples, frame == 5 ? 1.0 : 0.7, rng);
        m.prepare(colours);  // before learning anything: every class neutral
        for (int node = 0; node < pg.graph.node_count(); ++node, ++compared) {
          const Score p = m.penalty(node);
          ASSERT_EQ(p, m.penalty_scalar(node)) << size.width << "x" << size.height << " variant " << variant
                                               << " frame " << frame << " node " << node;
#if defined(__SSE2__) && defined(__x86_64__)
          // Both x86 forms, whichever penalty() uses.
          ASSERT_EQ(m.penalty_sse2(node), p) << "sse2, node " << node;
          if (__builtin_cpu_supports("ssse3")) {
            ASSERT_EQ(m.penalty_ssse3(node), p) << "ssse3, node " << node;
          }
#endif
          nonzero += p != 0;
        }
        m.learn(frame % pg.graph.node_count(), colours);
      }
      EXPECT_GE(m.stat(AppearanceClass::Hair).frames, 1);
      EXPECT_GE(m.stat(AppearanceClass::Skin).frames, 1);
      m.prepare({});  // no colours: nothing covered
      for (int node = 0; node < pg.graph.node_count(); ++node) EXPECT_EQ(m.penalty(node), 0);
    }
  }
  EXPECT_EQ(compared, 3 * 4 * 12 * 12);
  EXPECT_GT(nonzero, compared / 2);
}

TEST(Appearance, ANodeShowingNoHeadDoesNotBeatAHeadThatMatches) {
  // Three postures at 32x48 (16x24 samples): the head (row 0 hair, rows 1-3 face) facing the
  // camera, its twin facing away (rows 0-3 hair), and one whose labels show shirt where the head
  // is (a bowed head hidden behind the shoulders). The live head is hair on top and skin below,
  // but for one face sample that reads hair. The facing cue alone (colour weight 0) must rank the
  // matching head first and the head facing away last; without AppearanceOptions::absent_head the
  // node without a head pays nothing and comes first (held-out 02_05, issue 9).
  Scene sc(4, {32, 48});
  ASSERT_EQ(sc.samples, sc.gw * (sc.size.height / kColourStep));
  const std::array<std::uint8_t, 3> hair{40, 128, 128}, skin{150, 110, 150}, shirt{90, 190, 70};
  for (int node = 0; node < 4; ++node) {
    sc.label(node, 6, 10, 0, 4, [node](int, int y) {
      return node >= 2 ? PartLabel::Torso : y == 0 || node == 1 ? PartLabel::Hair : PartLabel::Face;
    });
    sc.label(node, 4, 12, 4, 16, PartLabel::Torso);
    sc.label(node, 0, 4, 8, 12, PartLabel::ForeArmL);
  }
  sc.see(6, 10, 0, 4, [&](int x, int y) { return y == 0 || (y == 1 && x == 6) ? hair : skin; });
  sc.see(4, 12, 4, 16, shirt);
  sc.see(0, 4, 8, 12, skin);
  const std::vector<std::uint8_t>& live = sc.live;
  auto g = make_graph(sc.c);
  ASSERT_TRUE(g.ok()) << g.error();
  const std::vector<std::uint8_t> heading{0, 128, 0, 128};
  AppearanceOptions o;
  o.weight = 0;
  AppearanceModel m(*g, o, heading);
  for (int frame = 0; frame < o.warmup; ++frame) m.learn(0, live);
  ASSERT_TRUE(m.ready());
  ASSERT_GE(m.stat(AppearanceClass::Hair).frames, 1);
  m.prepare(live);
  for (int node = 0; node < 4; ++node) ASSERT_EQ(m.penalty(node), m.penalty_scalar(node)) << node;
  EXPECT_LT(m.penalty(0), m.penalty(2));  // the matching head beats no head
  EXPECT_LT(m.penalty(2), m.penalty(1));  // no head is weaker evidence than a head facing away
  EXPECT_EQ(m.penalty(2), m.penalty(3));
}

TEST(Appearance, AThinPartShowingItsNeighbourDoesNotMoveItsColour) {
  // The forearm is two samples wide; one frame in three its labels show the sleeve beside it in
  // six of its eight samples (a pose a little off). Skin and hair differ mainly in brightness
  // (scripts/heldout-eval.sh --tuning's c5: palette 5, YCbCr skin 105/103/160, hair 69/106/165,
  // sleeve 168/159/133). A mean of the forearm's samples moves a quarter of the way to the sleeve
  // (Cb 117) and the face then reads hair, so the facing cue turns a person facing the camera
  // round (01_01, issue 9, heading7 note); the median of the samples stays the skin.
  const std::array<std::uint8_t, 3> hair{69, 106, 165}, skin{105, 103, 160}, shirt{168, 159, 133},
      sleeve{168, 159, 133};
  Scene sc(2, {32, 48});
  for (int node = 0; node < 2; ++node) {
    sc.label(node, 6, 10, 0, 4, [node](int, int y) { return y == 0 || node == 1 ? PartLabel::Hair : PartLabel::Face; });
    sc.label(node, 4, 12, 4, 16, PartLabel::Torso);
    sc.label(node, 0, 4, 4, 8, PartLabel::UpperArmL);
    sc.label(node, 0, 2, 8, 12, PartLabel::ForeArmL);
  }
  auto frame = [&](bool off) {
    sc.see(6, 10, 0, 4, [&](int, int y) { return y == 0 ? hair : skin; });
    sc.see(4, 12, 4, 16, shirt);
    sc.see(0, 4, 4, 8, sleeve);
    sc.see(0, 2, 8, 12, [&](int, int y) { return off && y < 11 ? sleeve : skin; });
    return sc.live;
  };
  auto g = make_graph(sc.c);
  ASSERT_TRUE(g.ok()) << g.error();
  const std::vector<std::uint8_t> heading{0, 128};
  AppearanceOptions o;
  o.weight = 0;
  AppearanceModel m(*g, o, heading);
  for (int f = 0; f < 96; ++f) m.learn(0, frame(f % 3 == 1));
  ASSERT_TRUE(m.ready());
  const auto& st = m.stat(AppearanceClass::Skin);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(st.mean[k] >> 8, skin[static_cast<std::size_t>(k)], 2) << k;
  const std::vector<std::uint8_t> live = frame(false);
  m.prepare(live);
  EXPECT_LT(m.penalty(0), m.penalty(1));  // the face reads skin: facing the camera wins
  EXPECT_EQ(m.penalty(0), m.penalty_scalar(0));
  EXPECT_EQ(m.penalty(1), m.penalty_scalar(1));
}
