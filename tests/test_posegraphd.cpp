// The real posegraphd binary: configuration errors, the no-camera case with the libcamera
// backend, serving a replayed clip over Modbus, and SIGTERM. In a cross build posegraphd runs
// through the emulator (POSEGRAPHD_EMULATOR), and without OpenCV the replay becomes a check
// that the stub file camera is a NoCamera fault.
#include <gtest/gtest.h>
#include <modbus/modbus.h>
#include <signal.h>
#include <unistd.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#if POSEGRAPH_HAVE_OPENCV
#include <opencv2/imgcodecs.hpp>
#endif
#include <sstream>
#include <thread>

#include "algo/mocap/motion_gen.h"
#include "algo/offline/build.h"
#include "algo/offline/clip_renderer.h"
#include "daemon/config.h"
#include "daemon/modbus/registers.h"
#include "daemon/snapshot.h"
#include "process.h"
#include "loopback.h"
#include "test_support.h"

using namespace posegraph;
using namespace posegraph::daemon;
namespace fs = std::filesystem;

using posegraph::test::eventually;
using posegraph::test::free_port;
using posegraph::test::read_block;

namespace {

#if POSEGRAPH_HAVE_OPENCV
// Renders `count` green-screen PNG frames of the generated demo motion (every `step`-th frame)
// into `dir` as frame_000.png, ...
void render_demo_frames(const fs::path& dir, const CameraModel& cam, int count, int step,
                        const GreenScreenOptions& look = {}) {
  const Motion clip = generate_demo_motion({});
  const BodyModel model(clip.skeleton);
  SilhouetteRenderer r(model, cam);
  Image8 mask(cam.width, cam.height, 1), parts(cam.width, cam.height, 1), bgr;
  std::vector<Vec3> pts(2 * clip.skeleton.joints.size());
  for (int i = 0, k = 0; i < clip.frame_count() && k < count; i += step, ++k) {
    pose_points(clip.skeleton, clip.frame(i), BuildOptions{}.scale, pts);
    r.render(pts, mask, &parts);
    compose_green_screen(mask, &parts, look, bgr);
    char name[32];
    std::snprintf(name, sizeof name, "frame_%03d.png", k);
    cv::imwrite((dir / name).string(), cv::Mat(cam.height, cam.width, CV_8UC3, bgr.data.data()));
  }
}
#endif

// A graph and a short replay folder, made once per test run in a temp folder.
const fs::path& workdir() {
  static const fs::path dir = [] {
    fs::path d = fs::temp_directory_path() / ("posegraphd_test_" + std::to_string(getpid()));
    fs::create_directories(d / "frames");
    BuildOptions bo;
    bo.node_threshold = 0.3;
    bo.edge_threshold = 0.7;
    auto g = build_graph(generate_training_set(1, 3), CameraModel{}, bo);
    EXPECT_TRUE(g.ok()) << g.error();
    EXPECT_TRUE(g->save((d / "g.pgraph").string()).ok());
#if POSEGRAPH_HAVE_OPENCV
    render_demo_frames(d / "frames", CameraModel{}, 40, 8);
#endif
    // Removed when the test program exits.
    static struct Cleanup {
      fs::path p;
      ~Cleanup() {
        std::error_code ec;
        fs::remove_all(p, ec);
      }
    } cleanup{d};
    return d;
  }();
  return dir;
}


std::string write_config(const std::string& name, const std::string& body) {
  const fs::path p = workdir() / name;
  std::ofstream(p) << body;
  return p.string();
}

struct Proc {
  pid_t pid = -1;
  std::string err_path;
  std::string stderr_text() const {
    std::ifstream f(err_path);
    return {std::istreambuf_iterator<char>(f), {}};
  }
};

Proc spawn(const std::vector<std::string>& args, const std::string& tag) {
  Proc p;
  p.err_path = (workdir() / (tag + ".stderr")).string();
  // The command line, built before fork(): [emulator and its arguments] posegraphd args...
  std::vector<std::string> words;
#ifdef POSEGRAPHD_EMULATOR
  std::istringstream emulator(POSEGRAPHD_EMULATOR);
  for (std::string w; emulator >> w;) words.push_back(w);
#endif
  words.push_back(POSEGRAPHD_PATH);
  words.insert(words.end(), args.begin(), args.end());
  p.pid = test::spawn(words, p.err_path);
  return p;
}

using test::OnTimeout;
using test::wait_exit;

int run(const std::vector<std::string>& args, std::string& out, const std::string& tag) {
  Proc p = spawn(args, tag);
  const int rc = wait_exit(p.pid, 20000, OnTimeout::Kill);
  out = p.stderr_text();
  return rc;
}



std::string graph_section() { return "[graph]\npath = \"" + (workdir() / "g.pgraph").string() + "\"\n"; }

}  // namespace

// Test 5: config errors exit 78 and name the file, the line and the key.
TEST(Posegraphd, ConfigErrorsExit78WithFileLineAndKey) {
  std::string out;
  const std::string bad_key = write_config("bad_key.toml", graph_section() + "[modbus]\nport = 1502\nbindd = \"x\"\n");
  EXPECT_EQ(run({"--config", bad_key}, out, "bad_key"), kExitConfig);
  EXPECT_NE(out.find(bad_key + ":5: modbus.bindd: unknown key"), std::string::npos) << out;

  const std::string bad_val = write_config("bad_val.toml", graph_section() + "[tracking]\nlag = -3\n");
  EXPECT_EQ(run({"--check-config", bad_val}, out, "bad_val"), kExitConfig);
  EXPECT_NE(out.find(bad_val + ":4: tracking.lag: -3 is out of range"), std::string::npos) << out;

  const std::string no_graph = write_config("no_graph.toml", "[graph]\npath = \"/nonexistent.pgraph\"\n");
  EXPECT_EQ(run({"--check-config", no_graph}, out, "no_graph"), kExitConfig);
  EXPECT_NE(out.find("/nonexistent.pgraph"), std::string::npos) << out;

  const std::string bad_joint =
      write_config("bad_joint.toml", graph_section() + "[modbus]\njoints = [\"Hips\", \"Tail\"]\n");
  EXPECT_EQ(run({"--check-config", bad_joint}, out, "bad_joint"), kExitConfig);
  EXPECT_NE(out.find("modbus.joints: \"Tail\""), std::string::npos) << out;

  EXPECT_EQ(run({"--config", (workdir() / "missing.toml").string()}, out, "missing"), kExitConfig);
  EXPECT_NE(out.find("missing.toml"), std::string::npos) << out;

  const std::string good = write_config("good.toml", graph_section());
  EXPECT_EQ(run({"--check-config", good}, out, "good"), 0) << out;
  EXPECT_NE(out.find("OK"), std::string::npos) << out;
}

// Test 7: the libcamera backend with no camera: a clear error and FAULT, not a crash; and
// test 4: SIGTERM stops it cleanly (exit 0) within a second.
// Issue 10, cases 2-4: files that are not regular or not sane are configuration errors (78)
// naming the file, even under --check-config, and are refused before they are read.
TEST(Posegraphd, BadInputFilesExit78NamingTheFile) {
  std::string out;
  const std::string dir = (workdir() / "frames").string();
  const std::string as_dir = write_config("graph_dir.toml", "[graph]\npath = \"" + dir + "\"\n");
  EXPECT_EQ(run({"--check-config", as_dir}, out, "graph_dir"), kExitConfig) << out;
  EXPECT_NE(out.find(as_dir + ": graph.path: " + dir + ": cannot read graph file: is a directory"), std::string::npos)
      << out;
  EXPECT_EQ(run({"--check-config", "/dev/zero"}, out, "dev_zero"), kExitConfig) << out;
  EXPECT_NE(out.find("/dev/zero: cannot read configuration file: is a character device"), std::string::npos) << out;
  const std::string fifo = (workdir() / "config.fifo").string();
  ::unlink(fifo.c_str());
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_EQ(run({"--config", fifo}, out, "fifo"), kExitConfig) << out;  // no writer: must not hang
  EXPECT_NE(out.find(fifo + ": cannot read configuration file: is a FIFO"), std::string::npos) << out;
  std::string deep = graph_section() + "a";
  for (int i = 0; i < 40000; ++i) deep += ".a";
  const std::string deep_cfg = write_config("deep.toml", deep + " = 1\n");
  EXPECT_EQ(run({"--check-config", deep_cfg}, out, "deep"), kExitConfig) << out;
  EXPECT_NE(out.find(deep_cfg + ":3:"), std::string::npos) << out;
  const std::string odd = write_config("odd.toml", graph_section() + "a\xC2\xA1= 1\n");
  EXPECT_EQ(run({"--check-config", odd}, out, "odd"), kExitConfig) << out;
  EXPECT_NE(out.find(odd + ":3:2: non-ASCII character U+00A1"), std::string::npos) << out;
}

// SIGTERM while a large graph is still being read and checked: the daemon stops at once.
TEST(Posegraphd, SigtermDuringStartupStopsWithinOneSecond) {
  // 1 GiB with a valid header (sparse: costs no disk); reading and checksumming it takes seconds.
  std::vector<char> header(64);
  std::ifstream((workdir() / "g.pgraph").string(), std::ios::binary).read(header.data(), 64);
  const std::uint64_t size = std::uint64_t{1} << 30;
  std::memcpy(header.data() + 16, &size, sizeof size);
  const std::string big = (workdir() / "big.pgraph").string();
  std::ofstream(big, std::ios::binary).write(header.data(), 64);
  ASSERT_EQ(::truncate(big.c_str(), static_cast<off_t>(size)), 0);
  const std::string cfg = write_config("big.toml", "[graph]\npath = \"" + big + "\"\n");
  Proc p = spawn({"--config", cfg}, "big");
  // Wait until it is reading the graph (its descriptor is open), so the signal comes mid-load.
  auto reading = [&] {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator("/proc/" + std::to_string(p.pid) + "/fd", ec))
      if (fs::read_symlink(e.path(), ec) == big) return true;
    return false;
  };
  ASSERT_TRUE(eventually(reading)) << p.stderr_text();
  ASSERT_EQ(wait_exit(p.pid, 0, OnTimeout::LeaveRunning), -1) << "finished loading 1 GiB at once: " << p.stderr_text();
  const auto t0 = std::chrono::steady_clock::now();
  kill(p.pid, SIGTERM);
  const int rc = wait_exit(p.pid, 5000, OnTimeout::Kill);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ::unlink(big.c_str());
  EXPECT_EQ(rc, 0) << p.stderr_text();
  std::printf("  SIGTERM during start-up -> exit in %.3f s\n", secs);
  EXPECT_LT(secs, 1.0);  // the unit's stop contract, as for a running daemon
}

TEST(Posegraphd, NoCameraIsAFaultAndSigtermStopsCleanly) {
  const int port = free_port();
  const std::string cfg = write_config(
      "nocam.toml", graph_section() + "[camera]\nbackend = \"libcamera\"\nretry_initial_ms = 100\nretry_max_ms = 200\n"
                                      "[modbus]\nbind = \"127.0.0.1\"\nport = " + std::to_string(port) + "\n");
  Proc p = spawn({"--config", cfg}, "nocam");
  std::uint16_t regs[16] = {};
  ASSERT_TRUE(eventually([&] { return read_block(port, regs, 16) && (regs[reg::kStatus] & kStatusFault); }))
      << p.stderr_text();
  EXPECT_EQ(regs[reg::kError], static_cast<std::uint16_t>(ErrorCode::NoCamera));
  EXPECT_TRUE(regs[reg::kStatus] & kStatusOnline);
  EXPECT_FALSE(regs[reg::kStatus] & kStatusReady);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // a few retries
  EXPECT_EQ(wait_exit(p.pid, 0, OnTimeout::LeaveRunning), -1) << "exited on its own: " << p.stderr_text();
  const auto t0 = std::chrono::steady_clock::now();
  kill(p.pid, SIGTERM);
  const int rc = wait_exit(p.pid, 5000, OnTimeout::Kill);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(rc, 0) << p.stderr_text();
  std::printf("  SIGTERM -> exit in %.3f s\n", secs);
  EXPECT_LT(secs, 1.0);  // a functional bound (the unit's stop contract), not a benchmark
  const std::string err = p.stderr_text();
  EXPECT_NE(err.find("no camera"), std::string::npos) << err;
}

#if POSEGRAPH_HAVE_OPENCV
// The daemon replays a frame folder through the file camera and serves the pose over Modbus:
// sequence advances, READY and TRACKING, and SIGINT stops it too.
TEST(Posegraphd, ServesAReplayedClip) {
  const int port = free_port();
  const std::string cfg = write_config(
      "replay.toml", graph_section() + "[camera]\nbackend = \"file\"\nfile = \"" + (workdir() / "frames").string() +
                         "\"\nloop = true\nrealtime = true\n[tracking]\nlag = 2\n[modbus]\nbind = \"127.0.0.1\"\nport = " +
                         std::to_string(port) + "\n");
  Proc p = spawn({"--config", cfg}, "replay");
  std::uint16_t regs[20] = {};
  ASSERT_TRUE(eventually([&] { return read_block(port, regs, 20) && (regs[reg::kStatus] & kStatusReady); }))
      << p.stderr_text();
  const std::uint32_t seq0 = (std::uint32_t{regs[2]} << 16) | regs[3];
  ASSERT_TRUE(eventually([&] {
    return read_block(port, regs, 20) && ((std::uint32_t{regs[2]} << 16) | regs[3]) > seq0 + 10 &&
           (regs[reg::kStatus] & kStatusTracking);
  })) << p.stderr_text();
  EXPECT_EQ(regs[reg::kError], 0);
  EXPECT_GT(regs[reg::kConfidence], 5000);
  kill(p.pid, SIGINT);
  EXPECT_EQ(wait_exit(p.pid, 5000, OnTimeout::Kill), 0) << p.stderr_text();
}
#else
// Built without OpenCV (a cross build): the file backend is a NoCamera fault that says why,
// and SIGINT stops the daemon.
TEST(Posegraphd, FileBackendWithoutOpenCvIsANoCameraFault) {
  const int port = free_port();
  const std::string cfg = write_config(
      "replay.toml", graph_section() + "[camera]\nbackend = \"file\"\nfile = \"" + (workdir() / "frames").string() +
                         "\"\nretry_initial_ms = 100\nretry_max_ms = 200\n[modbus]\nbind = \"127.0.0.1\"\nport = " +
                         std::to_string(port) + "\n");
  Proc p = spawn({"--config", cfg}, "replay");
  std::uint16_t regs[16] = {};
  ASSERT_TRUE(eventually([&] { return read_block(port, regs, 16) && (regs[reg::kStatus] & kStatusFault); }))
      << p.stderr_text();
  EXPECT_EQ(regs[reg::kError], static_cast<std::uint16_t>(ErrorCode::NoCamera));
  EXPECT_FALSE(regs[reg::kStatus] & kStatusReady);
  kill(p.pid, SIGINT);
  EXPECT_EQ(wait_exit(p.pid, 5000, OnTimeout::Kill), 0) << p.stderr_text();
  const std::string err = p.stderr_text();
  EXPECT_NE(err.find("built without OpenCV"), std::string::npos) << err;
}
#endif

#if POSEGRAPH_HAVE_OPENCV
// Golden replay (as gpsd does with its recorded device logs): the session recorded in
// tests/data/golden (frames and configuration) through the real daemon with the default graph,
// lossless, compared frame by frame with tests/data/golden/expected.txt. The status word is
// compared without READY, FAULT and STALE, which depend on when the camera thread reports the
// end of the input relative to the last frames. A change that alters the output regenerates
// the expected file with scripts/regen-golden.sh and says why in its commit.
TEST(Posegraphd, GoldenReplay) {
  const fs::path golden = fs::path(POSEGRAPH_SOURCE_DIR) / "tests" / "data" / "golden";
  const bool regen = std::getenv("POSEGRAPH_REGEN_GOLDEN") != nullptr;
  ASSERT_TRUE(fs::exists(POSEGRAPH_DEFAULT_GRAPH)) << POSEGRAPH_DEFAULT_GRAPH << " (target default_graph)";
  if (regen) {
    auto cam = load_camera(std::string(POSEGRAPH_SOURCE_DIR) + "/config/camera.toml");
    ASSERT_TRUE(cam.ok()) << cam.error();
    fs::remove_all(golden / "frames");
    fs::create_directories(golden / "frames");
    GreenScreenOptions look;
    look.noise_sigma = 0;  // keeps the committed PNGs small: noise and gradients do not compress
    look.gradient = 0;
    render_demo_frames(golden / "frames", *cam, 24, 7, look);
  }
  int frames = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(golden / "frames")) ++frames;
  ASSERT_GT(frames, 0);

  std::ifstream tf(golden / "posegraphd.toml");
  std::string cfg{std::istreambuf_iterator<char>(tf), {}};
  const int port = free_port();
  const std::string log_path = (workdir() / "golden_frames.txt").string();
  for (const auto& [key, value] : {std::pair<std::string, std::string>{"@GRAPH@", POSEGRAPH_DEFAULT_GRAPH},
                                   {"@FRAMES@", (golden / "frames").string()},
                                   {"@PORT@", std::to_string(port)},
                                   {"@LOG@", log_path}})
    for (std::size_t at; (at = cfg.find(key)) != std::string::npos;) cfg.replace(at, key.size(), value);
  Proc p = spawn({"--config", write_config("golden.toml", cfg)}, "golden");
  std::uint16_t regs[4] = {};
  ASSERT_TRUE(eventually(
      [&] {
        return read_block(port, regs, 4) && regs[reg::kError] == static_cast<std::uint16_t>(ErrorCode::EndOfInput) &&
               ((std::uint32_t{regs[2]} << 16) | regs[3]) == static_cast<std::uint32_t>(frames);
      },
      60000))
      << p.stderr_text();
  kill(p.pid, SIGTERM);
  ASSERT_EQ(wait_exit(p.pid, 5000, OnTimeout::Kill), 0) << p.stderr_text();

  // sequence node status error confidence angles... -> the compared columns.
  constexpr unsigned kTimingBits = kStatusReady | kStatusFault | kStatusStale;
  std::vector<std::string> got;
  std::ifstream lf(log_path);
  for (std::string line; std::getline(lf, line);) {
    std::istringstream in(line);
    unsigned seq = 0, node = 0, status = 0, error = 0, confidence = 0;
    in >> seq >> node >> status >> error >> confidence;
    std::string out = std::to_string(seq) + " " + std::to_string(node) + " " + std::to_string(status & ~kTimingBits) +
                      " " + std::to_string(confidence);
    for (int a; in >> a;) out += " " + std::to_string(a);
    got.push_back(out);
  }
  const fs::path expected_path = golden / "expected.txt";
  if (regen) {
    std::ofstream out(expected_path);
    out << "# Golden per-frame output of posegraphd for the recorded session in this folder\n"
           "# (tests/test_posegraphd.cpp, GoldenReplay; regenerate with scripts/regen-golden.sh).\n"
           "# sequence node status(without READY/FAULT/STALE) confidence angle registers (0.01 deg)\n";
    for (const std::string& l : got) out << l << "\n";
  }
  std::vector<std::string> want;
  std::ifstream ef(expected_path);
  for (std::string line; std::getline(ef, line);)
    if (!line.empty() && line[0] != '#') want.push_back(line);
  ASSERT_EQ(got.size(), static_cast<std::size_t>(frames)) << "frames in the log";
  ASSERT_EQ(want.size(), got.size()) << expected_path;
  int differ = 0;
  for (std::size_t i = 0; i < got.size(); ++i)
    if (got[i] != want[i] && differ++ < 5) ADD_FAILURE() << "frame " << i + 1 << "\n  want: " << want[i] << "\n  got:  " << got[i];
  EXPECT_EQ(differ, 0) << "frames differing from " << expected_path;
  // Something was tracked: the replay is not a run of empty frames.
  EXPECT_TRUE(std::any_of(got.begin(), got.end(), [](const std::string& l) {
    std::istringstream in(l);
    unsigned seq = 0, node = 0, status = 0;
    in >> seq >> node >> status;
    return (status & kStatusTracking) != 0;
  }));
}
#endif
