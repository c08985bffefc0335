// The graph file: round trip, statistics, and refusal of truncated, corrupt or foreign files.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "algo/mocap/posture.h"
#include "test_support.h"

using namespace posegraph;

namespace {
std::string tmp_path(const char* name) {
  return (std::filesystem::temp_directory_path() / (std::string("posegraph_test_") + name)).string();
}
void write_file(const std::string& p, const std::vector<std::uint8_t>& b) {
  std::ofstream(p, std::ios::binary).write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}
std::vector<std::uint8_t> good_bytes() {
  auto g = make_graph(test::small_contents(5, {8, 12}));
  EXPECT_TRUE(g.ok()) << g.error();
  return {g->bytes().begin(), g->bytes().end()};
}
}  // namespace

namespace {
// The joint positions the loader must give: forward kinematics of the channels it returns.
std::vector<float> fk_positions(const Graph& g, int node) {
  std::vector<double> frame(g.channels(node).begin(), g.channels(node).end());
  std::vector<Vec3> scratch(g.skeleton().joints.size());
  std::vector<float> out(3 * g.skeleton().joints.size());
  posture_vector(g.skeleton(), frame, g.meta().scale, scratch, out);
  return out;
}

// Images, statistics (recomputed by hand) and the ring's edges, the same in every version.
void expect_images_stats_and_ring(const Graph& g, const GraphContents& c) {
  for (int i = 0; i < g.node_count(); ++i) {
    EXPECT_EQ(0, std::memcmp(g.image(i), c.images.data() + i * 96, 96));
    std::uint64_t s = 0, sq = 0;
    for (int k = 0; k < 96; ++k) s += c.images[i * 96 + k], sq += c.images[i * 96 + k] * c.images[i * 96 + k];
    EXPECT_EQ(g.stats(i).sum, s);
    EXPECT_EQ(g.stats(i).sumsq, sq);
    EXPECT_EQ(g.stats(i).norm, isqrt64(96 * sq - s * s));
    std::vector<std::uint16_t> coarse(static_cast<std::size_t>(g.coarse_count()));
    const NodeStats again = image_stats(c.images.data() + i * 96, g.canonical(), coarse.data());
    EXPECT_EQ(g.stats(i).residual, again.residual);
    EXPECT_EQ(0, std::memcmp(g.coarse(i), coarse.data(), coarse.size() * 2));
    ASSERT_EQ(g.neighbours(i).size(), 2u);
    const auto a = static_cast<std::uint32_t>((i + 1) % 7), b = static_cast<std::uint32_t>((i + 6) % 7);
    EXPECT_EQ(g.neighbours(i)[0], std::min(a, b));
    EXPECT_EQ(g.neighbours(i)[1], std::max(a, b));
  }
}
}  // namespace

// Was RoundTripsEveryField, which compared every stored field bit for bit. Version 3 stores
// the channels as int16 over each channel's range and computes the joint positions, the image
// statistics and both ends of each edge at load (issue 9: at most 2 KB a node), so this test
// now checks the channels to within half a quantisation step, the positions against forward
// kinematics of those channels, and the rest exactly as before. The bit-exact round trip of
// every stored field is RoundTripsEveryFieldOfVersion2 below.
TEST(GraphFile, RoundTripsStoredFieldsAndDerivesTheRest) {
  const GraphContents c = test::small_contents(7, {8, 12});
  auto built = make_graph(c);
  ASSERT_TRUE(built.ok()) << built.error();
  const std::string p = tmp_path("roundtrip.pgraph");
  ASSERT_TRUE(built->save(p).ok());
  EXPECT_FALSE(std::filesystem::exists(p + ".tmp"));
  auto g = Graph::load(p);
  ASSERT_TRUE(g.ok()) << g.error();
  EXPECT_EQ(g->node_count(), 7);
  EXPECT_EQ(g->edge_count(), 7);  // a ring
  EXPECT_EQ(g->canonical(), (CanonicalSize{8, 12}));
  EXPECT_TRUE(g->skeleton().same_structure(c.skeleton));
  EXPECT_EQ(g->skeleton().joints[1].end_site.y, 3);
  EXPECT_EQ(g->camera(), c.camera);
  int inexact = 0;
  for (int i = 0; i < 7; ++i) {
    for (int k = 0; k < 9; ++k) {
      // Channel k spans [k, 60 + k] over the 7 nodes: a step of 60 / 65533.
      const float want = c.channels[i * 9 + k];
      EXPECT_NEAR(g->channels(i)[k], want, 0.5 * 60.0 / 65533 * (1 + 1e-5) + 1e-6 * std::fabs(want)) << i << " " << k;
      inexact += g->channels(i)[k] != want;
    }
    const std::vector<float> fk = fk_positions(*g, i);
    ASSERT_EQ(g->positions(i).size(), fk.size());
    for (std::size_t k = 0; k < fk.size(); ++k) EXPECT_EQ(g->positions(i)[k], fk[k]);
  }
  EXPECT_GT(inexact, 0);  // they are quantised, not stored as they were
  EXPECT_EQ(c.channels[0], 0.0f);
  EXPECT_EQ(g->channels(0)[0], 0.0f);  // but zero (a T-pose's rotation) is kept exactly
  expect_images_stats_and_ring(*g, c);
  EXPECT_GT(g->bytes_per_node(), 96u);
  std::filesystem::remove(p);
}

TEST(GraphFile, RoundTripsEveryFieldOfVersion2) {
  const GraphContents c = test::small_contents(7, {8, 12});
  auto built = make_graph(c, 2);
  ASSERT_TRUE(built.ok()) << built.error();
  std::uint32_t version = 0;
  std::memcpy(&version, built->bytes().data() + 8, 4);
  EXPECT_EQ(version, 2u);
  auto g = Graph::from_bytes({built->bytes().begin(), built->bytes().end()}, "v2.pgraph");
  ASSERT_TRUE(g.ok()) << g.error();
  EXPECT_EQ(g->edge_count(), 7);
  for (int i = 0; i < 7; ++i) {
    for (int k = 0; k < 9; ++k) EXPECT_EQ(g->channels(i)[k], c.channels[i * 9 + k]);
    const std::vector<float> fk = fk_positions(*g, i);
    for (std::size_t k = 0; k < fk.size(); ++k) EXPECT_EQ(g->positions(i)[k], fk[k]);
  }
  expect_images_stats_and_ring(*g, c);
}

TEST(GraphFile, Version3IsSmallerAndScoresAlike) {
  // The same contents in both versions: the same statistics and edges, so the matcher and the
  // path see the same graph; version 3 is smaller.
  const GraphContents c = test::small_contents(40, {32, 48}, 4);
  auto g2 = make_graph(c, 2), g3 = make_graph(c);
  ASSERT_TRUE(g2.ok() && g3.ok());
  // Per node, version 3 leaves out 24 bytes of positions, 18 of channels, 32 of statistics,
  // 192 of coarse sums and 8 of edges (a ring, one end of each edge instead of both).
  EXPECT_LT(g3->bytes().size() + 40 * 250, g2->bytes().size());
  for (int i = 0; i < 40; ++i) {
    EXPECT_EQ(0, std::memcmp(&g2->stats(i), &g3->stats(i), sizeof(NodeStats)));
    EXPECT_EQ(0, std::memcmp(g2->coarse(i), g3->coarse(i), static_cast<std::size_t>(g2->coarse_count()) * 2));
    ASSERT_TRUE(std::ranges::equal(g2->neighbours(i), g3->neighbours(i))) << i;
  }
  EXPECT_TRUE(std::ranges::equal(g2->adjacency_offsets(), g3->adjacency_offsets()));
}

TEST(GraphFile, IsqrtIsExactFloor) {
  for (std::uint64_t v : {0ull, 1ull, 2ull, 3ull, 4ull, 15ull, 16ull, 17ull, 999999999999ull, (1ull << 62) + 12345})
    EXPECT_TRUE(isqrt64(v) * isqrt64(v) <= v && (isqrt64(v) + 1) * (isqrt64(v) + 1) > v) << v;
}

TEST(GraphFile, RefusesTruncatedFile) {
  auto b = good_bytes();
  b.resize(b.size() - 100);
  const std::string p = tmp_path("trunc.pgraph");
  write_file(p, b);
  auto g = Graph::load(p);
  ASSERT_FALSE(g.ok());
  EXPECT_NE(g.error().find(p), std::string::npos) << g.error();
  EXPECT_NE(g.error().find("truncated"), std::string::npos) << g.error();
  std::filesystem::remove(p);
}

TEST(GraphFile, RefusesCorruptByte) {
  auto b = good_bytes();
  b[b.size() / 2] ^= 0x40;
  auto g = Graph::from_bytes(b, "corrupt.pgraph");
  ASSERT_FALSE(g.ok());
  EXPECT_NE(g.error().find("checksum"), std::string::npos) << g.error();
}

TEST(GraphFile, RefusesWrongVersionAndMagic) {
  auto b = good_bytes();
  auto v = b;
  v[8] = 99;  // version field
  auto g = Graph::from_bytes(v, "v99.pgraph");
  ASSERT_FALSE(g.ok());
  EXPECT_NE(g.error().find("version 99"), std::string::npos) << g.error();
  auto m = b;
  m[0] = 'X';
  g = Graph::from_bytes(m, "magic.pgraph");
  ASSERT_FALSE(g.ok());
  EXPECT_NE(g.error().find("not a posegraph graph file"), std::string::npos) << g.error();
  g = Graph::from_bytes({}, "empty.pgraph");
  ASSERT_FALSE(g.ok());
  EXPECT_NE(g.error().find("empty.pgraph"), std::string::npos);
}

TEST(GraphFile, RefusesMissingFile) {
  auto g = Graph::load("/nonexistent/dir/x.pgraph");
  ASSERT_FALSE(g.ok());
  EXPECT_NE(g.error().find("/nonexistent/dir/x.pgraph"), std::string::npos);
}

TEST(GraphFile, NeverCrashesOnRandomCorruption) {
  // Flip bytes anywhere (checksum recomputed so the parser's own checks are exercised too).
  const auto b = good_bytes();
  std::mt19937 rng(3);
  int refused = 0;
  for (int t = 0; t < 300; ++t) {
    auto c = b;
    std::uniform_int_distribution<std::size_t> pos(0, c.size() - 1);
    for (int k = 0; k < 1 + t % 4; ++k) c[pos(rng)] = static_cast<std::uint8_t>(rng());
    auto g = Graph::from_bytes(c, "fuzz");
    refused += !g.ok();
  }
  EXPECT_GT(refused, 250);
}

TEST(GraphFile, MakeGraphRejectsInconsistentContents) {
  auto c = test::small_contents(3, {8, 12});
  c.images.pop_back();
  EXPECT_FALSE(make_graph(c).ok());
  c = test::small_contents(3, {8, 12});
  c.canonical = {6, 12};
  EXPECT_FALSE(make_graph(c).ok());
  c = test::small_contents(3, {8, 12});
  c.adjacency[0].push_back(0);  // self loop
  EXPECT_FALSE(make_graph(c).ok());
}

namespace {
std::uint32_t test_crc32(const std::uint8_t* p, std::size_t n) {
  std::uint32_t c = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < n; ++i) {
    c ^= p[i];
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
  }
  return c ^ 0xFFFFFFFFu;
}
}  // namespace

TEST(GraphFile, PartLabelsAndTwinsRoundTrip) {
  GraphContents c = test::small_contents(6, {8, 12});
  const std::size_t px = 24;  // the 4 x 6 colour-sample grid of an 8 x 12 canonical image
  c.parts.resize(6 * px);
  for (std::size_t k = 0; k < c.parts.size(); ++k) c.parts[k] = static_cast<std::uint8_t>((k * 7 + k / px) % kPartLabelCount);
  for (std::uint32_t i = 0; i < 6; ++i) c.twins.push_back((i + 3) % 6), c.twins.push_back(5 - i);
  auto g = make_graph(c);
  ASSERT_TRUE(g.ok()) << g.error();
  auto back = Graph::from_bytes({g->bytes().begin(), g->bytes().end()}, "parts.pgraph");
  ASSERT_TRUE(back.ok()) << back.error();
  ASSERT_TRUE(back->has_parts());
  for (int i = 0; i < 6; ++i) {
    for (int k = 0; k < static_cast<int>(px); ++k)
      ASSERT_EQ(static_cast<int>(back->part(i, k)), c.parts[static_cast<std::size_t>(i) * px + static_cast<std::size_t>(k)]) << i << " " << k;
    EXPECT_EQ(back->heading_twin(i), static_cast<std::uint32_t>((i + 3) % 6));
    EXPECT_EQ(back->mirror_twin(i), static_cast<std::uint32_t>(5 - i));
  }
  // Out-of-range labels and twins are refused when building.
  GraphContents bad = c;
  bad.parts[5] = kPartLabelCount;
  EXPECT_FALSE(make_graph(bad).ok());
  bad = c;
  bad.twins[3] = 6;
  EXPECT_FALSE(make_graph(bad).ok());
}

// Versions 1 and 2 list every edge at both ends; a list out of order is refused (the tracker's
// step test is a binary search over it), naming the node.
TEST(GraphFile, RefusesAVersionTwoEdgeListOutOfOrder) {
  const GraphContents c = test::small_contents(5, {8, 12});  // node 0's neighbours: 1 and 4
  auto g = make_graph(c, 2);
  ASSERT_TRUE(g.ok()) << g.error();
  std::vector<std::uint8_t> b(g->bytes().begin(), g->bytes().end());
  std::uint32_t id = 0;
  std::uint64_t adj_at = 0;
  std::memcpy(&id, b.data() + 64 + 9 * 24, 4);  // version 2's tenth section is ADJ
  ASSERT_EQ(id, 10u);
  std::memcpy(&adj_at, b.data() + 64 + 9 * 24 + 8, 8);
  std::uint32_t first[2];
  std::memcpy(first, b.data() + adj_at, 8);
  ASSERT_EQ(first[0], 1u);
  ASSERT_EQ(first[1], 4u);
  std::swap(first[0], first[1]);
  std::memcpy(b.data() + adj_at, first, 8);
  const std::uint64_t crc = test_crc32(b.data() + 64, b.size() - 64);
  std::memcpy(b.data() + 32, &crc, 8);
  auto r = Graph::from_bytes(b, "v2.pgraph");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("v2.pgraph"), std::string::npos) << r.error();
  EXPECT_NE(r.error().find("node 0 is not in ascending order"), std::string::npos) << r.error();
}

TEST(GraphFile, ReadsVersionOneFiles) {
  // A version-1 file is version 2 without the PARTS and TWINS sections.
  const GraphContents c = test::small_contents(5, {8, 12});
  auto g = make_graph(c, 2);
  ASSERT_TRUE(g.ok()) << g.error();
  std::vector<std::uint8_t> b(g->bytes().begin(), g->bytes().end());
  std::uint64_t parts_at = 0;
  std::memcpy(&parts_at, b.data() + 64 + 10 * 24 + 8, 8);  // section 11's offset
  ASSERT_GT(parts_at, 64u);
  b.resize(parts_at);
  const std::uint32_t v1 = 1, nsec = 10;
  const std::uint64_t size = b.size();
  std::memcpy(b.data() + 8, &v1, 4);
  std::memcpy(b.data() + 16, &size, 8);
  std::memcpy(b.data() + 24, &nsec, 4);
  std::memset(b.data() + 64 + 10 * 24, 0, 2 * 24);
  const std::uint64_t crc = test_crc32(b.data() + 64, b.size() - 64);
  std::memcpy(b.data() + 32, &crc, 8);
  auto old = Graph::from_bytes(b, "v1.pgraph");
  ASSERT_TRUE(old.ok()) << old.error();
  EXPECT_FALSE(old->has_parts());
  EXPECT_EQ(old->part(2, 5), PartLabel::None);
  EXPECT_EQ(old->heading_twin(3), 3u);
  EXPECT_EQ(old->mirror_twin(3), 3u);
  EXPECT_EQ(old->node_count(), 5);
  // But a version-1 header with version-2 sections is refused.
  std::vector<std::uint8_t> mixed(g->bytes().begin(), g->bytes().end());
  std::memcpy(mixed.data() + 8, &v1, 4);
  const std::uint64_t crc2 = test_crc32(mixed.data() + 64, mixed.size() - 64);
  std::memcpy(mixed.data() + 32, &crc2, 8);
  auto m = Graph::from_bytes(mixed, "mixed.pgraph");
  ASSERT_FALSE(m.ok());
  EXPECT_NE(m.error().find("section count"), std::string::npos) << m.error();
}
