// The posegraph command line, run as a program: errors name the file they are about, the
// command line is checked by CLI11 (exit 2), --version. Cross builds run it through the
// emulator (POSEGRAPH_EMULATOR).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "algo/mocap/bvh.h"
#include "algo/mocap/motion_gen.h"
#include "tests/test_support.h"

using namespace posegraph;
namespace fs = std::filesystem;

namespace {

struct CliRun {
  int rc = -1;
  std::string out;  // stdout and stderr
};

CliRun posegraph_cli(const std::string& args) {
  std::string cmd;
#ifdef POSEGRAPH_EMULATOR
  cmd = POSEGRAPH_EMULATOR " ";
#endif
  cmd += "'" POSEGRAPH_CLI_PATH "' " + args + " 2>&1";
  CliRun r;
  std::FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) r.out.append(buf, n);
  const int st = pclose(p);
  r.rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

using test::TempFolder;

// Two short generated clips; the second has one joint renamed, so its skeleton differs.
void write_two_skeletons(const TempFolder& d) {
  GenOptions o;
  o.seconds = 1;
  const Motion a = generate_motion(MotionKind::WalkInPlace, o);
  Motion b = generate_motion(MotionKind::Wave, o);
  b.skeleton.joints[3].name += "_renamed";
  ASSERT_TRUE(write_bvh(d / "a_first.bvh", a).ok());
  ASSERT_TRUE(write_bvh(d / "b_other_skeleton.bvh", b).ok());
}

TEST(Cli, BuildNamesTheClipWhoseSkeletonDiffers) {
  TempFolder d;
  write_two_skeletons(d);
  const CliRun r = posegraph_cli("build --bvh '" + d.path.string() + "' --out '" + d / "g.pgraph" + "'");
  EXPECT_EQ(r.rc, 1) << r.out;
  EXPECT_NE(r.out.find(d / "b_other_skeleton.bvh" + ": skeleton differs"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find(d / "a_first.bvh"), std::string::npos) << r.out;  // the clip it differs from
  EXPECT_FALSE(fs::exists(d / "g.pgraph"));                              // nothing half-written
}

TEST(Cli, EvalNamesTheClipWhoseSkeletonDiffers) {
  TempFolder d;
  write_two_skeletons(d);
  const CliRun b = posegraph_cli("build --bvh '" + d / "a_first.bvh" + "' --node-threshold 0.25 --edge-threshold 0.6 --out '" +
                              d / "g.pgraph" + "'");
  ASSERT_EQ(b.rc, 0) << b.out;
  const CliRun r = posegraph_cli("eval --graph '" + d / "g.pgraph" + "' --bvh '" + d / "b_other_skeleton.bvh" + "'");
  EXPECT_EQ(r.rc, 1) << r.out;
  EXPECT_NE(r.out.find(d / "b_other_skeleton.bvh" + ": skeleton differs"), std::string::npos) << r.out;
}

TEST(Cli, VersionIsTheProjectVersion) {
  const CliRun r = posegraph_cli("--version");
  EXPECT_EQ(r.rc, 0);
  EXPECT_EQ(r.out, "posegraph " POSEGRAPH_VERSION "\n");
}

TEST(Cli, BadCommandLinesExitTwoNamingTheOption) {
  TempFolder d;
  const std::string out = " --out '" + d / "x" + "'";
  struct Case {
    std::string args, says;
  } cases[] = {
      {"build --generated --canonical 30x48" + out, "--canonical"},
      {"build --generated --canonical 32x48x" + out, "--canonical"},
      {"build --generated --bvh '" + d.path.string() + "'" + out, "--generated"},
      {"build" + out, "--bvh or --generated"},
      {"build --generated --node-threshold -1" + out, "--node-threshold"},
      {"track --graph '" + d / "missing.pgraph" + "' --input . " + out, d / "missing.pgraph"},
      {"track --graph /dev/null --input . --mode sideways" + out, "--mode"},
      {"track --graph /dev/null --input . --lag 500" + out, "--lag"},
      {"info '" + d / "none.pgraph" + "'", d / "none.pgraph"},
      {"frobnicate", "subcommand"},
  };
  for (const Case& c : cases) {
    const CliRun r = posegraph_cli(c.args);
    EXPECT_EQ(r.rc, 2) << c.args << "\n" << r.out;
    EXPECT_NE(r.out.find(c.says), std::string::npos) << c.args << "\n" << r.out;
  }
  EXPECT_FALSE(fs::exists(d / "x"));
}

}  // namespace
