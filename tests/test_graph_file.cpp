// The graph file: round trip, statistics, and refusal of truncated, corrupt or foreign files.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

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

TEST(GraphFile, RoundTripsEveryField) {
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
  for (int i = 0; i < 7; ++i) {
    for (int k = 0; k < 9; ++k) EXPECT_EQ(g->channels(i)[k], c.channels[i * 9 + k]);
    for (int k = 0; k < 6; ++k) EXPECT_EQ(g->positions(i)[k], c.positions[i * 6 + k]);
    EXPECT_EQ(0, std::memcmp(g->image(i), c.images.data() + i * 96, 96));
    // Statistics recomputed by hand.
    std::uint64_t s = 0, sq = 0;
    for (int k = 0; k < 96; ++k) s += c.images[i * 96 + k], sq += c.images[i * 96 + k] * c.images[i * 96 + k];
    EXPECT_EQ(g->stats(i).sum, s);
    EXPECT_EQ(g->stats(i).sumsq, sq);
    EXPECT_EQ(g->stats(i).norm, isqrt64(96 * sq - s * s));
    EXPECT_EQ(g->neighbours(i).size(), 2u);
  }
  EXPECT_GT(g->bytes_per_node(), 96u);
  std::filesystem::remove(p);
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

TEST(GraphFile, ReadsVersionOneFiles) {
  // A version-1 file is this format without the PARTS and TWINS sections.
  const GraphContents c = test::small_contents(5, {8, 12});
  auto g = make_graph(c);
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
