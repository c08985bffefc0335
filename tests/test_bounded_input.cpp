// Hostile input from outside (issue 10): files that are not regular files or are too large,
// size products that overflow 32 bits, TOML that would exhaust toml++'s stack or reach its
// undefined corners. Every input is crafted here; each must be refused with a message naming
// the file (and the line where there is one), without hanging or crashing.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "algo/core/read_file.h"
#include "algo/core/toml_input.h"
#include "daemon/config.h"
#include "test_support.h"

using namespace posegraph;
namespace fs = std::filesystem;

namespace {

fs::path scratch() {
  static const fs::path dir = [] {
    fs::path d = fs::temp_directory_path() / ("posegraph_bounded_" + std::to_string(::getpid()));
    fs::create_directories(d);
    return d;
  }();
  return dir;
}
std::string write_file(const std::string& name, const std::string& body) {
  const std::string p = (scratch() / name).string();
  std::ofstream(p, std::ios::binary) << body;
  return p;
}
std::string make_fifo(const std::string& name) {
  const std::string p = (scratch() / name).string();
  ::unlink(p.c_str());
  EXPECT_EQ(::mkfifo(p.c_str(), 0600), 0) << std::strerror(errno);
  return p;
}
void expect_has(const std::string& msg, const std::string& part) {
  EXPECT_NE(msg.find(part), std::string::npos) << "message: " << msg << "\nexpected to contain: " << part;
}

// A dotted key of `parts` parts: a.a.a...a = 1 (the 40,000-part key overflowed toml++'s stack).
std::string dotted_key(int parts) {
  std::string s;
  for (int i = 0; i < parts; ++i) s += i ? ".a" : "a";
  return s + " = 1\n";
}

struct TearDownScratch : ::testing::Environment {
  void TearDown() override { fs::remove_all(scratch()); }
};
const auto* const kTearDown = ::testing::AddGlobalTestEnvironment(new TearDownScratch);

}  // namespace

// (2), (4): directories, FIFOs and devices are refused before a byte is read, by every loader.
TEST(BoundedRead, RefusesDirectoryFifoAndDevice) {
  const std::string dir = scratch().string();
  const std::string fifo = make_fifo("pipe");  // no writer: a blocking open or read would hang
  for (const std::string& p : {dir, fifo, std::string("/dev/zero")}) {
    const char* why = p == dir ? "is a directory" : p == fifo ? "FIFO" : "character device";
    auto g = Graph::load(p);
    ASSERT_FALSE(g.ok());
    expect_has(g.error(), p + ": cannot read graph file: ");
    expect_has(g.error(), why);
    auto b = read_bvh(p);
    ASSERT_FALSE(b.ok());
    expect_has(b.error(), p + ": cannot read BVH file: ");
    expect_has(b.error(), why);
    auto c = load_camera(p);
    ASSERT_FALSE(c.ok());
    expect_has(c.error(), p + ": cannot read camera file: ");
    auto d = daemon::load_config(p);
    ASSERT_FALSE(d.ok());
    expect_has(d.error(), p + ": cannot read configuration file: ");
    expect_has(d.error(), why);
  }
}

TEST(BoundedRead, RefusesMissingAndUnreadableFiles) {
  auto r = read_regular_file((scratch() / "absent").string(), 100, "thing");
  ASSERT_FALSE(r.ok());
  expect_has(r.error(), "absent: cannot read thing: No such file or directory");
  const std::string p = write_file("secret", "x");
  ::chmod(p.c_str(), 0);
  if (::geteuid() != 0) {  // root reads anything
    r = read_regular_file(p, 100, "thing");
    ASSERT_FALSE(r.ok());
    expect_has(r.error(), "Permission denied");
  }
}

// (4): the size cap is checked against the file's size before reading (a sparse file of 2 GB
// costs nothing here; reading it would).
TEST(BoundedRead, RefusesFilesOverTheirCapBeforeReading) {
  const std::string p = write_file("big.toml", "");
  ASSERT_EQ(::truncate(p.c_str(), static_cast<off_t>(kMaxConfigBytes + 1)), 0);
  auto d = daemon::load_config(p);
  ASSERT_FALSE(d.ok());
  expect_has(d.error(), p + ": cannot read configuration file: it has " + std::to_string(kMaxConfigBytes + 1) +
                            " bytes, more than the " + std::to_string(kMaxConfigBytes) + "-byte limit");
  ASSERT_EQ(::truncate(p.c_str(), static_cast<off_t>(kMaxCameraBytes + 1)), 0);
  auto c = load_camera(p);
  ASSERT_FALSE(c.ok());
  expect_has(c.error(), "more than the " + std::to_string(kMaxCameraBytes) + "-byte limit");
  ASSERT_EQ(::truncate(p.c_str(), static_cast<off_t>(kMaxBvhBytes + 1)), 0);
  auto b = read_bvh(p);
  ASSERT_FALSE(b.ok());
  expect_has(b.error(), "more than the " + std::to_string(kMaxBvhBytes) + "-byte limit");
  // Exactly at the cap is read (and then judged by the parser).
  ASSERT_EQ(::truncate(p.c_str(), 4096), 0);
  auto r = read_regular_file(p, 4096, "thing");
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ(r->size(), 4096u);
}

// (1): width x height wraps in 32 bits (0x40000010 x 4 = 0x40) with a valid checksum and
// sections sized for the wrapped product. Loading used to succeed, then image_stats crashed.
TEST(GraphOverflow, CanonicalSizeProductIsCheckedIn64Bits) {
  auto built = make_graph(test::small_contents(3, {8, 12}), 2);  // version 2 has a COARSE section to resize
  ASSERT_TRUE(built.ok()) << built.error();
  std::vector<std::uint8_t> b(built->bytes().begin(), built->bytes().end());
  auto u32 = [&](std::size_t at) -> std::uint32_t& { return *reinterpret_cast<std::uint32_t*>(b.data() + at); };
  auto u64 = [&](std::size_t at) -> std::uint64_t& { return *reinterpret_cast<std::uint64_t*>(b.data() + at); };
  // Section table at 64: {id u32, reserved u32, offset u64, size u64}; META is id 1, COARSE 8.
  const std::size_t meta_end = u64(64 + 8) + u64(64 + 16);
  ASSERT_EQ(u32(64 + 7 * 24), 8u);
  u32(meta_end - 16) = 0x40000010u;  // canonical width
  u32(meta_end - 12) = 4;            // canonical height: 32-bit product 0x40 pixels
  u32(meta_end - 4) = 0x40 / 16;     // coarse cells of the wrapped product
  u64(64 + 7 * 24 + 16) = 3 * (0x40 / 16) * 2;  // COARSE section sized to match
  // Stride stays 96 >= 0x40, so every check done in 32 bits passes.
  seal_graph_bytes(b);
  auto g = Graph::from_bytes(b, "wrap.pgraph");
  ASSERT_FALSE(g.ok());
  expect_has(g.error(), "wrap.pgraph: canonical size 1073741840x4 invalid");
  // The same file through the loader.
  const std::string p = (scratch() / "wrap.pgraph").string();
  std::ofstream(p, std::ios::binary).write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
  g = Graph::load(p);
  ASSERT_FALSE(g.ok());
  expect_has(g.error(), p + ": canonical size 1073741840x4 invalid");
}

TEST(GraphOverflow, SealedUnmodifiedBytesStillLoad) {
  auto built = make_graph(test::small_contents(3, {8, 12}));
  ASSERT_TRUE(built.ok()) << built.error();
  std::vector<std::uint8_t> b(built->bytes().begin(), built->bytes().end());
  seal_graph_bytes(b);
  EXPECT_TRUE(std::equal(b.begin(), b.end(), built->bytes().begin()));
  b.push_back(0);
  b.resize(b.size() + 63, 0);  // header size follows the bytes; the sections do not change
  seal_graph_bytes(b);
  auto g = Graph::from_bytes(b, "sealed.pgraph");
  EXPECT_TRUE(g.ok()) << g.error();
}

// (3): a 40,000-part dotted key (80 KB) used to overflow the stack inside toml++; refused
// before parsing, with the line, by the daemon configuration and the camera file alike.
TEST(TomlFrontDoor, RefusesHugeDottedKeysAndDeepNesting) {
  const std::string big = "# comment\n" + dotted_key(40000);
  auto d = daemon::parse_config(big, "deep.toml");
  ASSERT_FALSE(d.ok());
  expect_has(d.error(), "deep.toml:2:");
  expect_has(d.error(), "dotted key has more than 16 parts");
  auto c = parse_camera("# comment\n" + dotted_key(20000), "cam.toml");  // under the camera cap
  ASSERT_FALSE(c.ok());
  expect_has(c.error(), "cam.toml:2:");
  const std::string p = write_file("deep.toml", big);
  d = daemon::load_config(p);
  ASSERT_FALSE(d.ok());
  expect_has(d.error(), p + ":2:");
  // Table headers, inline tables and quoted parts count too; 16 parts are allowed.
  std::string header = "[" + dotted_key(17).substr(0, 33) + "]\n";
  expect_has(parse_toml(header, "h.toml", kMaxConfigBytes).error(), "h.toml:1:");
  expect_has(parse_toml("x = {" + dotted_key(17).substr(0, 33) + " = 1}\n", "i.toml", kMaxConfigBytes).error(),
             "dotted key has more than 16 parts");
  EXPECT_TRUE(parse_toml(dotted_key(16), "ok.toml", kMaxConfigBytes).ok());
  EXPECT_TRUE(parse_toml("\"a.b.c.d.e.f.g.h.i.j.k.l.m.n.o.p.q.r\" = 1\nv = 1.5\nw = [1.0, 2.0, 3.0]\n", "q.toml",
                         kMaxConfigBytes)
                  .ok());
  // Arrays and inline tables nested deeper than 16.
  const std::string nested = "a = " + std::string(17, '[') + std::string(17, ']') + "\n";
  auto n = parse_toml(nested, "n.toml", kMaxConfigBytes);
  ASSERT_FALSE(n.ok());
  expect_has(n.error(), "n.toml:1:");
  expect_has(n.error(), "nested more than 16 deep");
  std::string inl = "a = ";
  for (int i = 0; i < 40; ++i) inl += "{b = ";
  expect_has(parse_toml(inl + "1" + std::string(40, '}') + "\n", "t.toml", kMaxConfigBytes).error(),
             "nested more than 16 deep");
  EXPECT_TRUE(parse_toml("a = " + std::string(16, '[') + std::string(16, ']') + "\n", "ok.toml", kMaxConfigBytes).ok());
  // Multi-line arrays of inline tables keep their key state across lines.
  EXPECT_TRUE(parse_toml("a = [\n  {x.y = 1},\n  {z = 2},\n]\nb.c = 3\n", "m.toml", kMaxConfigBytes).ok());
}

// (5): the 7-byte line `a¡= 1` reached __builtin_unreachable in toml++ 3.3.0; non-ASCII
// outside strings and comments, malformed UTF-8 and control characters are refused first.
TEST(TomlFrontDoor, ValidatesUtf8AndCodePointsBeforeParsing) {
  const std::string seven = "a\xC2\xA1= 1\n";
  ASSERT_EQ(seven.size(), 7u);
  auto d = daemon::parse_config(seven, "u.toml");
  ASSERT_FALSE(d.ok());
  expect_has(d.error(), "u.toml:1:2: non-ASCII character U+00A1 outside a string or comment");
  expect_has(parse_camera(seven, "c.toml").error(), "c.toml:1:2: non-ASCII");
  struct Case {
    std::string text, what;
  };
  const Case cases[] = {
      {"a = \"\xC3\x28\"\n", "malformed UTF-8"},                 // bad continuation
      {"a = \"\xC0\xAF\"\n", "malformed UTF-8"},                 // overlong '/'
      {"a = \"\xED\xA0\x80\"\n", "malformed UTF-8"},             // surrogate U+D800
      {"a = \"\xF4\x90\x80\x80\"\n", "malformed UTF-8"},         // beyond U+10FFFF
      {"a = \"\xE2\x82\"", "malformed UTF-8"},                   // truncated at the end
      {"a = 1\nb = \"x\x01y\"\n", "2:7: control character U+0001"},
      {"a = \"\xC2\x85\"\n", "C1 control character U+0085"},
      {"a = \"\xEF\xBF\xBF\"\n", "Unicode noncharacter U+FFFF"},
      {"a = 1 \xEF\xBB\xBF\n", "byte-order mark inside the text"},
      {std::string("a = 1\0", 6), "control character U+0000"},
  };
  for (const Case& k : cases) {
    auto r = parse_toml(k.text, "x.toml", kMaxConfigBytes);
    ASSERT_FALSE(r.ok()) << k.what;
    expect_has(r.error(), "x.toml:");
    expect_has(r.error(), k.what);
  }
  // Non-ASCII is fine in strings (all four kinds) and comments, and a leading BOM is allowed.
  auto ok = parse_toml("\xEF\xBB\xBF# caf\xC3\xA9\na = \"\xC2\xA1\"\nb = '\xE2\x82\xAC'\nc = \"\"\"\n\xF0\x9F\x98\x80\n\"\"\"\n"
                       "d = '''\xC3\xA9'''\n\"k\xC3\xA9y\" = 1\n",
                       "ok.toml", kMaxConfigBytes);
  ASSERT_TRUE(ok.ok()) << ok.error();
  EXPECT_EQ((*ok)["a"].value_or(std::string()), "\xC2\xA1");
  EXPECT_EQ((*ok)["k\xC3\xA9y"].value_or(0), 1);
}

TEST(TomlFrontDoor, TextOverTheCapIsRefused) {
  const std::string big(kMaxCameraBytes + 1, '\n');
  auto c = parse_camera(big, "big.toml");
  ASSERT_FALSE(c.ok());
  expect_has(c.error(), "big.toml: " + std::to_string(kMaxCameraBytes + 1) + " bytes, more than the");
}
