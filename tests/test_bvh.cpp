// BVH reader, writer and forward kinematics.
#include "algo/mocap/bvh.h"
#include "algo/core/units.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "tests/mocap_dir.h"

namespace posegraph {
namespace {

constexpr double kCmuScale = kCmuMetresPerUnit;

// Three joints, unusual channel orders, one End Site, two frames.
constexpr const char* kSmall =
    "HIERARCHY\n"                                                                 // 1
    "ROOT Root\n"                                                                 // 2
    "{\n"                                                                         // 3
    "\tOFFSET 0.5 0 0\n"                                                          // 4
    "\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"  // 5
    "\tJOINT Child\n"                                                             // 6
    "\t{\n"                                                                       // 7
    "\t\tOFFSET 1 0 0\n"                                                          // 8
    "\t\tCHANNELS 3 Xrotation Zrotation Yrotation\n"                              // 9
    "\t\tJOINT Grand\n"                                                           // 10
    "\t\t{\n"                                                                     // 11
    "\t\t\tOFFSET 0 2 0\n"                                                        // 12
    "\t\t\tCHANNELS 1 Zrotation\n"                                                // 13
    "\t\t\tEnd Site\n"                                                            // 14
    "\t\t\t{\n"                                                                   // 15
    "\t\t\t\tOFFSET 0 0 3\n"                                                      // 16
    "\t\t\t}\n"                                                                   // 17
    "\t\t}\n"                                                                     // 18
    "\t}\n"                                                                       // 19
    "}\n"                                                                         // 20
    "MOTION\n"                                                                    // 21
    "Frames: 2\n"                                                                 // 22
    "Frame Time: .0083333\n"                                                      // 23
    "1 2 3 0 0 0 0 90 0 0\n"                                                      // 24
    "+4.5 -0.0000 .25 10 20 30 40 50 60 70\n";                                    // 25

Motion parse_ok(const std::string& text, const BvhReadOptions& opt = {}) {
  auto r = parse_bvh(text, "small.bvh", opt);
  EXPECT_TRUE(r.ok()) << r.error();
  return r.ok() ? std::move(r).value() : Motion{};
}

void expect_near(const Vec3& a, const Vec3& b, double tol = 1e-9) {
  EXPECT_NEAR(a.x, b.x, tol);
  EXPECT_NEAR(a.y, b.y, tol);
  EXPECT_NEAR(a.z, b.z, tol);
}

std::vector<double> frame_of(std::initializer_list<double> v) {
  return std::vector<double>(v);
}

// The error must read "bad.bvh:LINE: ..." and mention `what`.
void expect_error(const std::string& text, int line, const std::string& what) {
  auto r = parse_bvh(text, "bad.bvh");
  ASSERT_FALSE(r.ok()) << "parsed unexpectedly:\n" << text;
  const std::string prefix = "bad.bvh:" + std::to_string(line) + ": ";
  EXPECT_EQ(r.error().rfind(prefix, 0), 0u) << "want prefix '" << prefix << "', got: " << r.error();
  EXPECT_NE(r.error().find(what), std::string::npos) << "want '" << what << "' in: " << r.error();
}

// kSmall with line `n` (1-based) replaced; an empty replacement removes the line.
std::string small_with_line(int n, const std::string& replacement) {
  std::istringstream in(kSmall);
  std::string out, line;
  for (int i = 1; std::getline(in, line); ++i) {
    if (i == n) {
      if (!replacement.empty()) out += replacement + "\n";
    } else {
      out += line + "\n";
    }
  }
  return out;
}

std::string hierarchy_of_small() {
  const std::string s = kSmall;
  return s.substr(0, s.find("MOTION"));
}

TEST(BvhChannels, NamesRoundTrip) {
  for (int i = 0; i < 6; ++i) {
    const auto c = static_cast<Channel>(i);
    Channel back{};
    ASSERT_TRUE(parse_channel(channel_name(c), back));
    EXPECT_EQ(back, c);
  }
  Channel c{};
  EXPECT_FALSE(parse_channel("Wrotation", c));
  EXPECT_FALSE(parse_channel("", c));
  EXPECT_TRUE(is_rotation(Channel::Zrotation));
  EXPECT_FALSE(is_rotation(Channel::Zposition));
  EXPECT_EQ(channel_axis(Channel::Yrotation), 1);
  EXPECT_EQ(channel_axis(Channel::Zposition), 2);
}

TEST(BvhParse, SmallHierarchyStructure) {
  const Motion m = parse_ok(kSmall);
  const Skeleton& s = m.skeleton;
  ASSERT_EQ(s.joints.size(), 3u);
  EXPECT_EQ(s.channel_count, 10);
  EXPECT_EQ(s.joints[0].name, "Root");
  EXPECT_EQ(s.joints[1].name, "Child");
  EXPECT_EQ(s.joints[2].name, "Grand");
  EXPECT_EQ(s.joints[0].parent, -1);
  EXPECT_EQ(s.joints[1].parent, 0);
  EXPECT_EQ(s.joints[2].parent, 1);
  EXPECT_EQ(s.joints[0].first_channel, 0);
  EXPECT_EQ(s.joints[1].first_channel, 6);
  EXPECT_EQ(s.joints[2].first_channel, 9);
  EXPECT_EQ(s.joints[0].channels,
            (std::vector<Channel>{Channel::Xposition, Channel::Yposition, Channel::Zposition,
                                  Channel::Zrotation, Channel::Xrotation, Channel::Yrotation}));
  EXPECT_EQ(s.joints[1].channels,
            (std::vector<Channel>{Channel::Xrotation, Channel::Zrotation, Channel::Yrotation}));
  EXPECT_EQ(s.joints[2].channels, std::vector<Channel>{Channel::Zrotation});
  EXPECT_EQ(s.joints[0].offset, (Vec3{0.5, 0, 0}));
  EXPECT_EQ(s.joints[1].offset, (Vec3{1, 0, 0}));
  EXPECT_FALSE(s.joints[1].has_end_site);
  EXPECT_TRUE(s.joints[2].has_end_site);
  EXPECT_EQ(s.joints[2].end_site, (Vec3{0, 0, 3}));
  EXPECT_NEAR(m.frame_time, 0.0083333, 1e-12);
  ASSERT_EQ(m.frame_count(), 2);
  EXPECT_EQ(m.skipped_zero_frames, 0);
  // "+4.5", "-0.0000" and ".25" are numbers.
  EXPECT_EQ(m.frame(1)[0], 4.5);
  EXPECT_EQ(m.frame(1)[1], 0.0);
  EXPECT_EQ(m.frame(1)[2], 0.25);
  EXPECT_EQ(m.frame(1)[9], 70.0);
  EXPECT_EQ(m.frame(0)[7], 90.0);
}

TEST(BvhParse, CrlfBomAndMissingFinalNewline) {
  std::string crlf = "\xEF\xBB\xBF";
  for (const char c : std::string(kSmall)) {
    if (c == '\n') crlf += '\r';
    crlf += c;
  }
  const Motion a = parse_ok(crlf);
  ASSERT_EQ(a.skeleton.joints.size(), 3u);
  EXPECT_EQ(a.skeleton.joints[0].name, "Root");
  EXPECT_EQ(a.skeleton.joints[2].name, "Grand");
  EXPECT_EQ(a.frame_count(), 2);
  std::string no_newline = kSmall;
  no_newline.pop_back();
  EXPECT_EQ(parse_ok(no_newline).frame_count(), 2);
}

TEST(BvhParse, BraceOnTheNameLineAndNamesWithSpaces) {
  const std::string text =
      "HIERARCHY\nROOT My Root {\n OFFSET 0 0 0\n CHANNELS 1 Yrotation\n JOINT Left Arm {\n"
      "  OFFSET 1 0 0\n  CHANNELS 1 Zrotation\n  End Site {\n   OFFSET 1 0 0\n  }\n }\n}\n"
      "MOTION\nFrames: 1\nFrame Time: 0.5\n1 2\n";
  const Motion m = parse_ok(text);
  ASSERT_EQ(m.skeleton.joints.size(), 2u);
  EXPECT_EQ(m.skeleton.joints[0].name, "My Root");
  EXPECT_EQ(m.skeleton.joints[1].name, "Left Arm");
  EXPECT_TRUE(m.skeleton.joints[1].has_end_site);
}

TEST(BvhParse, AcceptsAnyChannelCountAndOrder) {
  const std::string text =
      "HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n CHANNELS 3 Yrotation Xposition Zrotation\n"
      " JOINT B\n {\n  OFFSET 0 1 0\n  CHANNELS 0\n  JOINT C\n  {\n   OFFSET 1 0 0\n"
      "   CHANNELS 6 Zrotation Yrotation Xrotation Zposition Yposition Xposition\n"
      "  }\n }\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n1 2 3 4 5 6 7 8 9\n";
  const Motion m = parse_ok(text);
  ASSERT_EQ(m.skeleton.joints.size(), 3u);
  EXPECT_EQ(m.skeleton.channel_count, 9);
  EXPECT_TRUE(m.skeleton.joints[1].channels.empty());
  EXPECT_FALSE(m.skeleton.joints[2].has_end_site);
  EXPECT_EQ(m.skeleton.joints[2].first_channel, 3);
  EXPECT_EQ(m.skeleton.joints[2].channels.size(), 6u);
  EXPECT_EQ(m.skeleton.joints[2].channels[3], Channel::Zposition);
  EXPECT_EQ(m.frame(0)[8], 9.0);
}

TEST(BvhSkeleton, FindAndSameStructure) {
  const Motion m = parse_ok(kSmall);
  const Skeleton& s = m.skeleton;
  EXPECT_EQ(s.find("Root"), 0);
  EXPECT_EQ(s.find("Grand"), 2);
  EXPECT_EQ(s.find("grand"), -1);
  EXPECT_EQ(s.find(""), -1);

  Skeleton other = s;  // another subject: different bone lengths, same structure
  other.joints[1].offset = {3, 4, 5};
  other.joints[2].end_site = {1, 1, 1};
  EXPECT_TRUE(s.same_structure(other));
  EXPECT_TRUE(s.same_structure(s));

  Skeleton renamed = s;
  renamed.joints[1].name = "Kid";
  EXPECT_FALSE(s.same_structure(renamed));
  Skeleton reordered = s;
  std::swap(reordered.joints[1].channels[0], reordered.joints[1].channels[1]);
  EXPECT_FALSE(s.same_structure(reordered));
  Skeleton reparented = s;
  reparented.joints[2].parent = 0;
  EXPECT_FALSE(s.same_structure(reparented));
  Skeleton fewer = s;
  fewer.joints.pop_back();
  fewer.channel_count -= 1;
  EXPECT_FALSE(s.same_structure(fewer));
}

// --- forward kinematics ---------------------------------------------------------------------

TEST(BvhFk, RotationAboutZMovesChildOffset) {
  const Motion m = parse_ok(kSmall);
  std::vector<Vec3> p(3), e(3);
  std::vector<Mat3> r(3);
  // Root Zrotation 90: Child's offset (1,0,0) becomes (0,1,0).
  const auto f = frame_of({0, 0, 0, 90, 0, 0, 0, 0, 0, 0});
  forward_kinematics(m.skeleton, f, 1.0, p, e, r);
  expect_near(p[0], {0.5, 0, 0});
  expect_near(p[1], {0.5, 1, 0});
  expect_near(p[2], {-1.5, 1, 0});  // Grand: (0,2,0) turned to (-2,0,0)
  expect_near(e[2], {-1.5, 1, 3});  // the End Site offset (0,0,3) is along the Z axis
  expect_near(e[0], p[0]);          // joints without an End Site report their own position
  expect_near(e[1], p[1]);
  expect_near(r[2] * Vec3{1, 0, 0}, {0, 1, 0});
}

TEST(BvhFk, PositionChannelsAddToOffsetAndScaleApplies) {
  const Motion m = parse_ok(kSmall);
  std::vector<Vec3> p(3), e(3);
  forward_kinematics(m.skeleton, m.frame(0), 1.0, p, e);
  // frame 0: root position (1,2,3), Child Zrotation 90 (its second channel).
  expect_near(p[0], {1.5, 2, 3});
  expect_near(p[1], {2.5, 2, 3});
  expect_near(p[2], {0.5, 2, 3});
  expect_near(e[2], {0.5, 2, 6});
  std::vector<Vec3> q(3), qe(3);
  forward_kinematics(m.skeleton, m.frame(0), kCmuScale, q, qe);
  for (int i = 0; i < 3; ++i) {
    expect_near(q[i], p[i] * kCmuScale, 1e-12);
    expect_near(qe[i], e[i] * kCmuScale, 1e-12);
  }
}

TEST(BvhFk, ChannelOrderMatters) {
  // Child "Xrotation Zrotation Yrotation" with X = 90 and Z = 90: R = Rx(90) * Rz(90).
  const Motion xz = parse_ok(kSmall);
  const auto f = frame_of({0, 0, 0, 0, 0, 0, 90, 90, 0, 0});
  std::vector<Vec3> p(3), e(3);
  std::vector<Mat3> r(3);
  forward_kinematics(xz.skeleton, f, 1.0, p, e, r);
  expect_near(p[2], {-0.5, 0, 0});   // Rz turns (0,2,0) to (-2,0,0); Rx leaves it
  expect_near(e[2], {-0.5, -3, 0});  // (0,0,3) -> Rx -> (0,-3,0)

  // Same values, channels listed "Zrotation Xrotation Yrotation": R = Rz(90) * Rx(90).
  std::string text = kSmall;
  text.replace(text.find("Xrotation Zrotation Yrotation"), 29, "Zrotation Xrotation Yrotation");
  const Motion zx = parse_ok(text);
  std::vector<Vec3> q(3), qe(3);
  forward_kinematics(zx.skeleton, f, 1.0, q, qe);
  expect_near(q[2], {1.5, 0, 2});  // Rx turns (0,2,0) to (0,0,2); Rz leaves it
  expect_near(qe[2], {4.5, 0, 2});

  // World rotations: Grand = Root * Child * Grand's own Zrotation.
  auto g = f;
  g[9] = 30;
  forward_kinematics(xz.skeleton, g, 1.0, p, e, r);
  const Mat3 want = axis_rotation(0, 90) * axis_rotation(2, 90) * axis_rotation(2, 30);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(r[2].m[i][j], want.m[i][j], 1e-12);
}

TEST(BvhFk, OptionalAndShortSpansAreSafe) {
  const Motion m = parse_ok(kSmall);
  std::vector<Vec3> p(3);
  forward_kinematics(m.skeleton, m.frame(1), 1.0, p);  // no ends, no rotations
  std::vector<Vec3> ref(3), ref_e(3);
  forward_kinematics(m.skeleton, m.frame(1), 1.0, ref, ref_e);
  for (int i = 0; i < 3; ++i) expect_near(p[i], ref[i], 0);
  // Spans shorter than the skeleton are filled as far as they go.
  std::vector<Vec3> one(1), two_e(2);
  forward_kinematics(m.skeleton, m.frame(1), 1.0, one, two_e);
  expect_near(one[0], ref[0], 0);
  expect_near(two_e[1], ref_e[1], 0);
  // A frame with too few values reads the missing ones as 0.
  const std::vector<double> partial = {1, 2, 3};
  forward_kinematics(m.skeleton, partial, 1.0, p);
  expect_near(p[2], {2.5, 4, 3});
}

// --- zero frames ----------------------------------------------------------------------------

TEST(BvhParse, SkipsAllZeroFrames) {
  std::string text = small_with_line(22, "Frames: 4");
  text = text.substr(0, text.find("1 2 3 0 0 0 0 90 0 0\n"));
  text +=
      "1 2 3 0 0 0 0 90 0 0\n"
      "0 0.0 -0.0000 +0 .0 0 0 0 0 -0\n"
      "0 0 0 0 0 0 0 0 0 0.000001\n"
      "+4.5 -0.0000 .25 10 20 30 40 50 60 70\n";
  const Motion m = parse_ok(text);
  EXPECT_EQ(m.frame_count(), 3);
  EXPECT_EQ(m.skipped_zero_frames, 1);
  EXPECT_EQ(m.frame(0)[0], 1.0);       // the first frame stays at index 0
  EXPECT_EQ(m.frame(1)[9], 0.000001);  // nearly zero is not zero
  EXPECT_EQ(m.frame(2)[0], 4.5);

  BvhReadOptions keep;
  keep.skip_zero_frames = false;
  const Motion k = parse_ok(text, keep);
  EXPECT_EQ(k.frame_count(), 4);
  EXPECT_EQ(k.skipped_zero_frames, 0);
}

// --- errors: "FILE:LINE: what" ----------------------------------------------------------------

TEST(BvhErrors, EmptyFile) {
  expect_error("", 1, "empty file");
  expect_error("  \n\t\n\r\n", 1, "empty file");
}

TEST(BvhErrors, FileNotFoundNamesTheFile) {
  const std::string path = "/nonexistent-posegraph-dir/missing_clip.bvh";
  auto r = read_bvh(path);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find(path), std::string::npos) << r.error();
}

TEST(BvhErrors, MissingHierarchy) {
  expect_error(small_with_line(1, "HIERARCH"), 1, "missing HIERARCHY");
  expect_error(small_with_line(1, ""), 1, "missing HIERARCHY");
  expect_error("\n\n  MOTION\n", 3, "missing HIERARCHY");
}

TEST(BvhErrors, MissingMotion) {
  expect_error(hierarchy_of_small(), 21, "missing MOTION");
  expect_error(hierarchy_of_small() + "\n\n", 23, "missing MOTION");
  expect_error(hierarchy_of_small() + "MOTIONS\n", 21, "expected MOTION");
}

TEST(BvhErrors, MissingFramesOrFrameTime) {
  expect_error(small_with_line(22, ""), 22, "missing Frames:");
  expect_error(small_with_line(22, "Frames:"), 22, "missing frame count");
  expect_error(small_with_line(22, "Frames: -1"), 22, "bad frame count");
  expect_error(small_with_line(22, "Frames: two"), 22, "bad frame count");
  expect_error(small_with_line(23, ""), 23, "missing Frame Time:");
  expect_error(small_with_line(23, "Frame Time:"), 23, "missing value after Frame Time:");
  expect_error(small_with_line(23, "Frame Time: 0"), 23, "must be positive");
  expect_error(small_with_line(23, "Frame Time: fast"), 23, "not a number");
  expect_error(hierarchy_of_small() + "MOTION\n", 22, "missing Frames:");
  expect_error(hierarchy_of_small() + "MOTION\nFrames: 2\n", 23, "missing Frame Time:");
}

TEST(BvhErrors, UnknownChannelName) {
  expect_error(small_with_line(9, "\t\tCHANNELS 3 Xrotation Wrotation Yrotation"), 9,
               "unknown channel name 'Wrotation'");
  // Fewer names than the count: the next token (line 14) is not a channel.
  expect_error(small_with_line(13, "\t\t\tCHANNELS 2 Zrotation"), 14, "unknown channel name 'End'");
  expect_error(small_with_line(13, "\t\t\tCHANNELS 2 Zrotation Zrotation"), 13,
               "duplicate channel");
}

TEST(BvhErrors, BadChannelsCount) {
  expect_error(small_with_line(13, "\t\t\tCHANNELS 7 Zrotation"), 13, "bad CHANNELS count '7'");
  expect_error(small_with_line(13, "\t\t\tCHANNELS -1 Zrotation"), 13, "bad CHANNELS count");
  expect_error(small_with_line(13, "\t\t\tCHANNELS x Zrotation"), 13, "bad CHANNELS count 'x'");
  expect_error(small_with_line(13, "\t\t\tCHANNELS"), 13, "bad CHANNELS count");
  expect_error(small_with_line(13, "\t\t\tCHANNELS 1.5 Zrotation"), 13, "bad CHANNELS count");
}

TEST(BvhErrors, UnbalancedBraces) {
  // Child's '}' missing: MOTION (now line 20) is still inside the ROOT block.
  expect_error(small_with_line(19, ""), 20, "unbalanced braces");
  // One '}' too many (line 21).
  expect_error(small_with_line(20, "}\n}"), 21, "unbalanced braces");
  // End of file inside the hierarchy: the open '{' of line 3 is reported.
  std::string cut = hierarchy_of_small();
  cut = cut.substr(0, cut.rfind("}\n"));  // drop the root's '}'
  expect_error(cut, 20, "unbalanced braces");
  expect_error(cut, 20, "line 3");
  // No '{' after a JOINT name: found OFFSET on line 7 instead.
  expect_error(small_with_line(7, ""), 7, "expected '{'");
  expect_error(small_with_line(15, ""), 15, "expected '{'");  // End Site
  // A stray '{'.
  expect_error(small_with_line(8, "\t\t{"), 8, "unbalanced braces");
}

TEST(BvhErrors, OtherHierarchyMistakes) {
  expect_error(small_with_line(8, ""), 18, "missing OFFSET");  // Grand's '}' is on line 17 now
  expect_error(small_with_line(20, "}\nROOT Again\n{\nOFFSET 0 0 0\n}"), 21, "more than one ROOT");
  expect_error(small_with_line(10, "\t\tCHANNELS 1 Yrotation\n\t\tJOINT Grand"), 10,
               "second CHANNELS");
  expect_error(small_with_line(19, "\t\tCHANNELS 1 Yrotation\n\t}"), 19, "second CHANNELS");
  expect_error(small_with_line(2, "ROOT"), 2, "missing joint name");
  expect_error(small_with_line(12, "\t\t\tOFFSET 0 2"), 13, "not a number: 'CHANNELS'");
}

TEST(BvhErrors, NonNumber) {
  expect_error(small_with_line(8, "\t\tOFFSET 1 x 0"), 8, "not a number: 'x'");
  for (const char* bad :
       {"3O", "nan", "inf", "-inf", "1e999", "--1", "+-1", "1.2.3", "0x10", "+", "-", ".", "1,5"}) {
    expect_error(small_with_line(25, std::string("+4.5 -0.0000 .25 10 20 ") + bad + " 40 50 60 70"),
                 25, "not a number");
  }
  expect_error(small_with_line(24, "1 2 3 0 0 \x01\xff 0 90 0 0"), 24, "'\\x01\\xff'");
}

TEST(BvhErrors, TruncatedFileReportsWhereDataRanOut) {
  const std::string t = small_with_line(22, "Frames: 4");
  expect_error(t, 26, "truncated file");
  expect_error(t, 26, "says 4 frames but only 2 are present");
  expect_error(t + "\n\n", 28, "truncated file");
  // A claim far beyond the data neither allocates it nor passes.
  expect_error(small_with_line(22, "Frames: 2000000000"), 26, "only 2 are present");
  expect_error(small_with_line(22, "Frames: 999999999999"), 22, "too large");
  expect_error(small_with_line(22, "Frames: 99999999999999999999999"), 22, "bad frame count");
}

TEST(BvhErrors, WrongValueCountOnALine) {
  expect_error(small_with_line(24, "1 2 3 0 0 0 0 90 0"), 24, "has 9 values, expected 10");
  expect_error(small_with_line(25, "1 2 3 0 0 0 0 90 0 0 11"), 25, "has 11 values, expected 10");
  // Strictly one frame per line: two frames on line 24.
  std::string two = small_with_line(22, "Frames: 1");
  two = two.substr(0, two.find("1 2 3")) + "1 2 3 0 0 0 0 90 0 0 1 2 3 0 0 0 0 90 0 0\n";
  expect_error(two, 24, "has 20 values, expected 10");
  // A frame split over two lines.
  expect_error(small_with_line(24, "1 2 3 0 0\n0 0 90 0 0"), 24, "has 5 values");
}

TEST(BvhErrors, ExtraDataAfterTheFrames) {
  expect_error(std::string(kSmall) + "1 2 3 4 5 6 7 8 9 10\n", 26, "more data");
}

std::string nested(int levels) {
  std::string s = "HIERARCHY\n";
  for (int i = 0; i < levels; ++i)
    s += (i == 0 ? "ROOT J" : "JOINT J") + std::to_string(i) + "\n{\nOFFSET 0 1 0\n";
  s += "CHANNELS 1 Zrotation\n";
  for (int i = 0; i < levels; ++i) s += "}\n";
  s += "MOTION\nFrames: 1\nFrame Time: 0.1\n5\n";
  return s;
}

TEST(BvhErrors, NestingDepthIsCapped) {
  const Motion ok = parse_ok(nested(256));
  EXPECT_EQ(ok.skeleton.joints.size(), 256u);
  // The 257th level's '{' is on line 3 + 3 * 256.
  expect_error(nested(100000), 3 + 3 * 256, "nested deeper than 256");
}

TEST(BvhErrors, ArbitraryBytesNeverCrash) {
  std::mt19937 rng(12345);
  const std::string base = kSmall;
  int ok = 0;
  for (int it = 0; it < 4000; ++it) {
    std::string s = base;
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int e = 0; e < edits && !s.empty(); ++e) {
      const std::size_t pos = rng() % s.size();
      switch (rng() % 4) {
        case 0:
          s[pos] = static_cast<char>(rng() & 0xff);
          break;
        case 1:
          s.erase(pos, 1 + rng() % 8);
          break;
        case 2:
          s.insert(pos, 1, "{} \n\t0.-+eE"[rng() % 11]);
          break;
        default:
          s.resize(pos);
          break;
      }
    }
    auto r = parse_bvh(s, "fuzz.bvh");
    if (r.ok()) {
      ++ok;
      const Motion& m = r.value();
      EXPECT_EQ(m.values.size(),
                static_cast<std::size_t>(m.frame_count()) * m.skeleton.channel_count);
    } else {
      EXPECT_EQ(r.error().rfind("fuzz.bvh:", 0), 0u) << r.error();
    }
  }
  for (int it = 0; it < 200; ++it) {
    std::string s(static_cast<std::size_t>(rng() % 512), '\0');
    for (char& c : s) c = static_cast<char>(rng() & 0xff);
    if (it % 2) s = "HIERARCHY\nROOT x\n{" + s;
    (void)parse_bvh(s, "fuzz.bvh");
  }
  EXPECT_GT(ok, 0);  // some mutations (in values) still parse
}

// --- writer -----------------------------------------------------------------------------------

void expect_same_motion(const Motion& a, const Motion& b, double tol) {
  ASSERT_TRUE(a.skeleton.same_structure(b.skeleton));
  for (std::size_t i = 0; i < a.skeleton.joints.size(); ++i) {
    const Joint& x = a.skeleton.joints[i];
    const Joint& y = b.skeleton.joints[i];
    expect_near(x.offset, y.offset, tol);
    EXPECT_EQ(x.has_end_site, y.has_end_site);
    expect_near(x.end_site, y.end_site, tol);
  }
  EXPECT_DOUBLE_EQ(a.frame_time, b.frame_time);
  ASSERT_EQ(a.values.size(), b.values.size());
  for (std::size_t i = 0; i < a.values.size(); ++i)
    ASSERT_NEAR(a.values[i], b.values[i], tol) << "value " << i;
}

TEST(BvhWrite, FormatRoundTrips) {
  Motion m = parse_ok(kSmall);
  m.values[4] = 1.23456789;
  m.values[5] = -98765.4321234;
  m.frame_time = 1.0 / 120.0;
  const std::string text = format_bvh(m);
  EXPECT_NE(text.find("\tOFFSET "), std::string::npos);
  EXPECT_NE(text.find("\t\tCHANNELS 3 Xrotation Zrotation Yrotation\n"), std::string::npos);
  EXPECT_NE(text.find("End Site"), std::string::npos);
  EXPECT_NE(text.find("Frames: 2\n"), std::string::npos);
  const Motion back = parse_ok(text);
  expect_same_motion(m, back, 1e-6);
  EXPECT_EQ(format_bvh(back), text);  // stable
}

TEST(BvhWrite, WriteIsAtomicAndReadable) {
  const auto dir =
      std::filesystem::temp_directory_path() /
      ("posegraph_test_bvh_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
       "_" + std::to_string(std::chrono::steady_clock::now().time_since_epoch().count()));
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "clip.bvh").string();
  const Motion m = parse_ok(kSmall);
  const Status s = write_bvh(path, m);
  ASSERT_TRUE(s.ok()) << s.error();
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  auto r = read_bvh(path);
  ASSERT_TRUE(r.ok()) << r.error();
  expect_same_motion(m, r.value(), 1e-6);
  // Overwrites an existing file.
  Motion m2 = m;
  m2.values[0] = 42;
  ASSERT_TRUE(write_bvh(path, m2).ok());
  EXPECT_EQ(read_bvh(path).value().values[0], 42.0);
  // Non-finite values are refused (they would not read back), leaving nothing behind.
  Motion nan = m;
  nan.values[3] = std::nan("");
  const std::string nan_path = (dir / "nan.bvh").string();
  const Status n = write_bvh(nan_path, nan);
  ASSERT_FALSE(n.ok());
  EXPECT_NE(n.error().find(nan_path), std::string::npos) << n.error();
  EXPECT_NE(n.error().find("non-finite"), std::string::npos) << n.error();
  EXPECT_FALSE(std::filesystem::exists(nan_path));
  EXPECT_FALSE(std::filesystem::exists(nan_path + ".tmp"));
  std::filesystem::remove_all(dir);

  const std::string bad = "/nonexistent-posegraph-dir/out.bvh";
  const Status e = write_bvh(bad, m);
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.error().find(bad), std::string::npos) << e.error();
}

// --- the CMU data, when present ---------------------------------------------------------------

using test::mocap_dir;

// The "Frames:" value of a BVH file, read naively.
long declared_frames(const std::string& path) {
  std::ifstream in(path);
  std::string word;
  while (in >> word)
    if (word == "Frames:" && in >> word) return std::stol(word);
  return -1;
}

#define REQUIRE_MOCAP(file)                        \
  const std::string path = mocap_dir() + "/" file; \
  if (!std::filesystem::exists(path))              \
  GTEST_SKIP() << "CMU motion capture not found at " << path << "; set POSEGRAPH_MOCAP_DIR"

TEST(BvhCmu, Reads02_01) {
  REQUIRE_MOCAP("02_01.bvh");
  auto r = read_bvh(path);
  ASSERT_TRUE(r.ok()) << r.error();
  const Motion& m = r.value();
  const Skeleton& s = m.skeleton;
  ASSERT_EQ(s.joints.size(), 31u);
  EXPECT_EQ(s.channel_count, 96);
  EXPECT_EQ(s.joints[0].name, "Hips");
  EXPECT_EQ(s.joints[0].channels.size(), 6u);
  EXPECT_EQ(s.joints[30].name, "RThumb");
  EXPECT_EQ(s.joints[s.find("Head")].parent, s.find("Neck1"));
  EXPECT_EQ(m.frame_count() + m.skipped_zero_frames, declared_frames(path));
  EXPECT_NEAR(m.frame_time, 1.0 / 120.0, 1e-6);

  // Frame 0 is the T-pose (legs straightened with Z = -21 / +21) and stays at index 0.
  const auto f0 = m.frame(0);
  EXPECT_EQ(f0[static_cast<std::size_t>(s.joints[s.find("LeftUpLeg")].first_channel)], -21.0);
  EXPECT_EQ(f0[static_cast<std::size_t>(s.joints[s.find("RightUpLeg")].first_channel)], 21.0);

  std::vector<Vec3> p(31), e(31);
  forward_kinematics(s, f0, kCmuScale, p, e);
  const auto at = [&](const char* n) { return p[static_cast<std::size_t>(s.find(n))]; };
  const auto end = [&](const char* n) { return e[static_cast<std::size_t>(s.find(n))]; };
  const double toes = std::min(end("LeftToeBase").y, end("RightToeBase").y);
  const double height = end("Head").y - toes;  // top of the head above the toes
  EXPECT_GT(height, 1.35);  // subject 02: about 1.47 m (the CMU head End Site, scaled)
  EXPECT_LT(height, 1.65);
  EXPECT_NEAR(at("Hips").y - toes, 0.97, 0.08);
  EXPECT_NEAR(at("LeftUpLeg").x, at("LeftFoot").x, 0.03);  // legs straight down
  EXPECT_NEAR(at("RightUpLeg").x, at("RightFoot").x, 0.03);
  EXPECT_NEAR(at("LeftHand").y, at("LeftArm").y, 0.1);  // arms roughly horizontal
  EXPECT_GT(at("LeftHand").x - at("LeftArm").x, 0.4);   // left arm along +X
  EXPECT_LT(at("RightHand").x - at("RightArm").x, -0.4);
  EXPECT_GT(end("LeftToeBase").z, at("LeftFoot").z + 0.1);  // facing +Z
}

TEST(BvhCmu, SkipsZeroFramesIn09_10) {
  REQUIRE_MOCAP("09_10.bvh");
  auto r = read_bvh(path);
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ(r->skipped_zero_frames, 4);
  EXPECT_EQ(r->frame_count(), declared_frames(path) - 4);
  EXPECT_EQ(r->frame(0)[9], -21.0);  // the T-pose frame is still first
  EXPECT_NE(r->frame(1)[0], 0.0);
}

TEST(BvhCmu, ReadsAllClips) {
  const std::string dir = mocap_dir();
  if (!std::filesystem::is_directory(dir))
    GTEST_SKIP() << "CMU motion capture not found at " << dir << "; set POSEGRAPH_MOCAP_DIR";
  std::vector<std::string> files;
  for (const auto& entry : std::filesystem::directory_iterator(dir))
    if (entry.path().extension() == ".bvh") files.push_back(entry.path().string());
  ASSERT_FALSE(files.empty());
  long frames = 0, declared = 0, skipped = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (const std::string& f : files) {
    auto r = read_bvh(f);
    ASSERT_TRUE(r.ok()) << r.error();
    EXPECT_EQ(r->skeleton.channel_count, 96) << f;
    frames += r->frame_count();
    skipped += r->skipped_zero_frames;
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (const std::string& f : files) declared += declared_frames(f);
  EXPECT_EQ(frames + skipped, declared);
  std::printf("[ BVH      ] %zu files, %ld frames (%ld all-zero skipped) read in %.3f s\n",
              files.size(), frames, skipped, secs);
}

}  // namespace
}  // namespace posegraph
