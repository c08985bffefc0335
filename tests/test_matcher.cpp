// The fixed-point matcher against the floating-point reference, and the cascade's exactness.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <random>
#include <string>
#include <string_view>
#include <vector>

#include "algo/match/matcher.h"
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

// ---- Kernels: every instruction-set path returns the scalar reference's bits exactly. ----------

namespace {

// Taken before any test changes it: what the process chose on its own.
const std::string g_initial_kernel = matcher_kernel_name();

std::vector<const MatcherKernel*> all_kernels() {
  std::vector<const MatcherKernel*> ks;
  for (std::string_view name : available_matcher_kernels()) ks.push_back(find_matcher_kernel(name));
  return ks;
}

std::vector<int> test_lengths() {
  std::vector<int> ns;
  for (int n = 0; n <= 67; ++n) ns.push_back(n);
  for (int n : {95, 96, 97, 127, 128, 129, 255, 256, 257, 560, 1000, 1535, 1536, 1537, 3071, 3072})
    ns.push_back(n);
  return ns;
}

// Restores the process-wide kernel when a test that changes it ends.
struct KernelRestorer {
  std::string name = matcher_kernel_name();
  ~KernelRestorer() { set_matcher_kernel(name); }
};

}  // namespace

TEST(MatcherKernels, ListNamesAndSelection) {
  const auto names = available_matcher_kernels();
  ASSERT_FALSE(names.empty());
  EXPECT_EQ(names.front(), "scalar");
#if defined(__x86_64__)
  EXPECT_NE(std::find(names.begin(), names.end(), "sse2"), names.end());
#endif
#if defined(__aarch64__)
  EXPECT_NE(std::find(names.begin(), names.end(), "neon"), names.end());
#endif
  for (std::string_view n : names) {
    const MatcherKernel* k = find_matcher_kernel(n);
    ASSERT_NE(k, nullptr) << n;
    EXPECT_EQ(std::string_view(k->name), n);
  }
  EXPECT_EQ(find_matcher_kernel("bogus"), nullptr);
  EXPECT_EQ(find_matcher_kernel(""), nullptr);

  // Chosen at start: $POSEGRAPH_MATCHER_KERNEL if this CPU has it, else the fastest.
  const char* env = std::getenv("POSEGRAPH_MATCHER_KERNEL");
  if (env && find_matcher_kernel(env))
    EXPECT_EQ(g_initial_kernel, env);
  else
    EXPECT_EQ(g_initial_kernel, names.back());

  KernelRestorer restore;
  auto g = make_graph(test::small_contents(4, {16, 16}, 2));
  ASSERT_TRUE(g.ok());
  for (std::string_view n : names) {
    ASSERT_TRUE(set_matcher_kernel(n)) << n;
    EXPECT_EQ(std::string_view(matcher_kernel_name()), n);
    EXPECT_EQ(std::string_view(Matcher(*g).kernel().name), n);
  }
  const std::string current = matcher_kernel_name();
  EXPECT_FALSE(set_matcher_kernel("bogus"));
  EXPECT_FALSE(set_matcher_kernel("SCALAR"));
  EXPECT_EQ(matcher_kernel_name(), current);  // unchanged by a refused name
}

TEST(MatcherKernels, DotU8EqualsScalarForEveryLengthAndAlignment) {
  std::mt19937 rng(21);
  std::uniform_int_distribution<int> byte(0, 255);
  std::vector<std::uint8_t> a(3072 + 64), b(3072 + 64);
  for (auto& x : a) x = static_cast<std::uint8_t>(byte(rng));
  for (auto& x : b) x = static_cast<std::uint8_t>(byte(rng));
  for (const MatcherKernel* k : all_kernels())
    for (int n : test_lengths())
      for (int oa : {0, 1, 3, 8, 15, 16, 33})
        for (int ob : {0, 1, 7, 32}) {
          const std::uint8_t* pa = a.data() + oa;
          const std::uint8_t* pb = b.data() + ob;
          ASSERT_EQ(k->dot_u8(pa, pb, n), dot_u8_scalar(pa, pb, n))
              << k->name << " n=" << n << " offsets " << oa << "," << ob;
        }
}

TEST(MatcherKernels, DotU8Extremes) {
  const int n = 65000;  // 65000 * 255^2 = 4,226,625,000: just below 2^32
  std::vector<std::uint8_t> full(n, 255), zero(n, 0), rnd(n);
  std::mt19937 rng(5);
  for (auto& x : rnd) x = static_cast<std::uint8_t>(rng());
  const std::uint32_t top = 65000u * 65025u;
  ASSERT_EQ(dot_u8_scalar(full.data(), full.data(), n), top);
  for (const MatcherKernel* k : all_kernels()) {
    EXPECT_EQ(k->dot_u8(full.data(), full.data(), n), top) << k->name;
    EXPECT_EQ(k->dot_u8(full.data() + 1, full.data() + 3, n - 3),
              dot_u8_scalar(full.data(), full.data(), n - 3))
        << k->name;
    EXPECT_EQ(k->dot_u8(full.data(), zero.data(), n), 0u) << k->name;
    EXPECT_EQ(k->dot_u8(rnd.data(), full.data(), n), dot_u8_scalar(rnd.data(), full.data(), n))
        << k->name;
    EXPECT_EQ(k->dot_u8(rnd.data(), rnd.data(), n), dot_u8_scalar(rnd.data(), rnd.data(), n))
        << k->name;
    EXPECT_EQ(k->dot_u8(rnd.data() + 1, rnd.data(), n - 1),
              dot_u8_scalar(rnd.data() + 1, rnd.data(), n - 1))
        << k->name;
  }
}

TEST(MatcherKernels, CoarseDotEqualsScalar) {
  std::mt19937 rng(8);
  std::uniform_int_distribution<int> any(0, 65535), block(0, 16 * 255);
  std::vector<std::uint16_t> a(3072 + 8), b(3072 + 8), ca(3072 + 8), cb(3072 + 8);
  for (auto& x : a) x = static_cast<std::uint16_t>(any(rng));  // any uint16: beyond int16 too
  for (auto& x : b) x = static_cast<std::uint16_t>(any(rng));
  for (auto& x : ca) x = static_cast<std::uint16_t>(block(rng));  // real 4x4 block sums
  for (auto& x : cb) x = static_cast<std::uint16_t>(block(rng));
  for (const MatcherKernel* k : all_kernels())
    for (int n : test_lengths())
      for (int oa : {0, 1, 3, 8})
        for (int ob : {0, 1, 5}) {
          ASSERT_EQ(k->dot_u16(a.data() + oa, b.data() + ob, n),
                    dot_u16_scalar(a.data() + oa, b.data() + ob, n))
              << k->name << " n=" << n << " offsets " << oa << "," << ob;
          ASSERT_EQ(k->dot_u16(ca.data() + oa, cb.data() + ob, n),
                    dot_u16_scalar(ca.data() + oa, cb.data() + ob, n))
              << k->name << " n=" << n << " offsets " << oa << "," << ob;
        }
  // Every product at its largest (65535^2, needs all 32 bits), and sums past 2^32.
  std::vector<std::uint16_t> full(70000, 65535);
  for (const MatcherKernel* k : all_kernels())
    for (int n : {96, 97, 1000, 70000}) {
      EXPECT_EQ(k->dot_u16(full.data(), full.data(), n),
                static_cast<std::uint64_t>(n) * 65535u * 65535u)
          << k->name << " n=" << n;
      EXPECT_EQ(k->dot_u16(full.data() + 1, a.data(), std::min(n, 3000)),
                dot_u16_scalar(full.data() + 1, a.data(), std::min(n, 3000)))
          << k->name << " n=" << n;
    }
}

// Whole matcher: every node's score, and the cascade's output and counters (the coarse bound goes
// through dot_u16), equal to the scalar matcher's on canonical and odd-sized images.
TEST(MatcherKernels, ScoresAndCascadeBitIdenticalToScalar) {
  const MatcherKernel* scalar = find_matcher_kernel("scalar");
  ASSERT_NE(scalar, nullptr);
  for (const CanonicalSize size :
       {CanonicalSize{32, 48}, CanonicalSize{20, 28}, CanonicalSize{64, 96}}) {
    const int nodes = 150;
    auto g = make_graph(test::small_contents(nodes, size, 13));
    ASSERT_TRUE(g.ok()) << g.error();
    std::mt19937 rng(17);
    std::vector<std::uint8_t> in(static_cast<std::size_t>(size.pixels()));
    std::vector<std::uint32_t> cand(nodes);
    for (int i = 0; i < nodes; ++i)
      cand[static_cast<std::size_t>(i)] = static_cast<std::uint32_t>(i);
    for (int t = 0; t < 6; ++t) {
      if (t == 5)
        std::fill(in.begin(), in.end(), std::uint8_t{255});
      else
        test::smooth_image(rng, size, in.data());
      std::shuffle(cand.begin(), cand.end(), rng);
      Matcher ref(*g, *scalar);
      ref.set_input(in);
      std::vector<Score> want(nodes);
      for (int v = 0; v < nodes; ++v) want[static_cast<std::size_t>(v)] = ref.score(v);
      std::vector<Scored> want_out(nodes);
      CascadeCounters want_cc;
      const int want_k = ref.score_candidates(cand, kScoreOne / 10, want_out, &want_cc);
      for (const MatcherKernel* k : all_kernels()) {
        Matcher m(*g, *k);
        m.set_input(in);
        for (int v = 0; v < nodes; ++v)
          ASSERT_EQ(m.score(v), want[static_cast<std::size_t>(v)])
              << k->name << " node " << v << " size " << size.width << "x" << size.height;
        std::vector<Scored> out(nodes);
        CascadeCounters cc;
        const int got_k = m.score_candidates(cand, kScoreOne / 10, out, &cc);
        ASSERT_EQ(got_k, want_k) << k->name;
        for (int i = 0; i < got_k; ++i) {
          EXPECT_EQ(out[static_cast<std::size_t>(i)].node,
                    want_out[static_cast<std::size_t>(i)].node)
              << k->name;
          EXPECT_EQ(out[static_cast<std::size_t>(i)].score,
                    want_out[static_cast<std::size_t>(i)].score)
              << k->name;
        }
        EXPECT_EQ(cc.coarse_rejected, want_cc.coarse_rejected) << k->name;
        EXPECT_EQ(cc.full, want_cc.full) << k->name;
      }
    }
  }
}

// dot_coarse (the bound's int16 multiply-adds) equals the scalar sum wherever every value is a
// possible coarse sum (0 to kCoarseMax), for every length and alignment, and past 2^32.
TEST(MatcherKernels, CoarseKernelEqualsScalarOnBlockSums) {
  std::mt19937 rng(31);
  std::uniform_int_distribution<int> block(0, kCoarseMax);
  std::vector<std::uint16_t> a(3072 + 8), b(3072 + 8);
  for (auto& x : a) x = static_cast<std::uint16_t>(block(rng));
  for (auto& x : b) x = static_cast<std::uint16_t>(block(rng));
  for (const MatcherKernel* k : all_kernels())
    for (int n : test_lengths())
      for (int oa : {0, 1, 3, 8})
        for (int ob : {0, 1, 5})
          ASSERT_EQ(k->dot_coarse(a.data() + oa, b.data() + ob, n), dot_u16_scalar(a.data() + oa, b.data() + ob, n))
              << k->name << " n=" << n << " offsets " << oa << "," << ob;
  // Every product at its largest: the 32-bit lanes are widened before they could overflow.
  std::vector<std::uint16_t> top(70000, static_cast<std::uint16_t>(kCoarseMax));
  for (const MatcherKernel* k : all_kernels())
    for (int n : {96, 511, 512, 513, 1023, 1024, 1025, 8200, 70000})
      EXPECT_EQ(k->dot_coarse(top.data(), top.data(), n), static_cast<std::uint64_t>(n) * kCoarseMax * kCoarseMax)
          << k->name << " n=" << n;
}

// A graph whose stored coarse sums (a version-2 file's) exceed kCoarseMax: the matcher notices at
// construction and bounds with dot_u16, so every kernel still gives the scalar matcher's output.
TEST(MatcherKernels, CoarseSumsOutOfRangeFallBackToTheWideKernel) {
  const CanonicalSize size{32, 48};
  const int nodes = 60;
  auto built = make_graph(test::small_contents(nodes, size, 7), 2);
  ASSERT_TRUE(built.ok()) << built.error();
  for (const MatcherKernel* k : all_kernels()) EXPECT_TRUE(Matcher(*built, *k).coarse_in_range()) << k->name;
  std::vector<std::uint8_t> bytes(built->bytes().begin(), built->bytes().end());
  const std::size_t at = static_cast<std::size_t>(reinterpret_cast<const std::uint8_t*>(built->coarse(5)) -
                                                  built->bytes().data());
  ASSERT_LT(at + 2 * static_cast<std::size_t>(built->coarse_count()), bytes.size());
  for (int i = 0; i < built->coarse_count(); i += 3) {  // 65535: -1 to a signed multiply
    bytes[at + 2 * static_cast<std::size_t>(i)] = 0xff;
    bytes[at + 2 * static_cast<std::size_t>(i) + 1] = 0xff;
  }
  seal_graph_bytes(bytes);
  auto g = Graph::from_bytes(std::move(bytes), "patched.pgraph");
  ASSERT_TRUE(g.ok()) << g.error();
  ASSERT_EQ(g->coarse(5)[0], 65535);
  const MatcherKernel* scalar = find_matcher_kernel("scalar");
  ASSERT_NE(scalar, nullptr);
  std::mt19937 rng(3);
  std::vector<std::uint8_t> in(static_cast<std::size_t>(size.pixels()));
  std::vector<std::uint32_t> cand(nodes);
  for (int i = 0; i < nodes; ++i) cand[static_cast<std::size_t>(i)] = static_cast<std::uint32_t>(i);
  for (int t = 0; t < 4; ++t) {
    test::smooth_image(rng, size, in.data());
    Matcher ref(*g, *scalar);
    ref.set_input(in);
    std::vector<Scored> want(nodes);
    CascadeCounters want_cc;
    const int want_k = ref.score_candidates(cand, kScoreOne / 10, want, &want_cc);
    for (const MatcherKernel* k : all_kernels()) {
      Matcher m(*g, *k);
      EXPECT_FALSE(m.coarse_in_range()) << k->name;
      m.set_input(in);
      std::vector<Scored> out(nodes);
      CascadeCounters cc;
      ASSERT_EQ(m.score_candidates(cand, kScoreOne / 10, out, &cc), want_k) << k->name;
      for (int i = 0; i < want_k; ++i) {
        EXPECT_EQ(out[static_cast<std::size_t>(i)].node, want[static_cast<std::size_t>(i)].node) << k->name;
        EXPECT_EQ(out[static_cast<std::size_t>(i)].score, want[static_cast<std::size_t>(i)].score) << k->name;
      }
      EXPECT_EQ(cc.coarse_rejected, want_cc.coarse_rejected) << k->name;
      EXPECT_EQ(cc.full, want_cc.full) << k->name;
    }
  }
}
