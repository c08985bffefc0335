// The libcamera backend end to end against libcamera's virtual camera (vendored 0.7.1): the
// negotiated format and its pixels, busy and unknown cameras, restarts without leaks, the demo
// frames tracked like offline tracking of the same JPEGs, and the real posegraphd streaming
// from it. libcamera needs two things this machine lacks (sysfs media devices, a dma-buf
// provider): the program re-executes itself with the LD_PRELOAD shim (libcamera_shim.c).
// The virtual.yaml it writes holds two 640x480 cameras at 30 fps: "Bars0" (colour bars) and
// "Demo0" (the demo clip's frames as JPEGs, each shown for 4 camera frames).
#include <dlfcn.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <modbus/modbus.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "algo/mocap/motion_gen.h"
#include "algo/offline/build.h"
#include "algo/offline/clip_renderer.h"
#include "algo/offline/render.h"
#include "algo/track/frame_pipeline.h"
#include "daemon/config.h"
#include "daemon/modbus/registers.h"
#include "hal/libcamera/libcamera_camera.h"
#include "test_support.h"

using namespace posegraph;
using namespace posegraph::hal;
using namespace std::chrono_literals;
namespace fs = std::filesystem;
using posegraph::test::eventually;

namespace {

constexpr int kFrameRepeat = 4;  // the virtual camera shows each JPEG for 4 frames
constexpr int kDemoFrames = 40;

bool vendored() { return POSEGRAPH_LIBCAMERA_VENDORED && POSEGRAPH_LIBCAMERA_VERSION >= 100; }

#define REQUIRE_VIRTUAL_CAMERA()                                                                \
  if (!vendored())                                                                              \
  GTEST_SKIP() << "needs a build against the vendored libcamera 0.7.1 in the build tree, with its " \
                  "virtual camera (scripts/ci-libcamera.sh); this build's libcamera is elsewhere"

const fs::path kWork = POSEGRAPH_LIBCAMERA_WORK;

// Writes `text` to `path` through a temporary and a rename: test processes running side by side
// (ctest -j) never see a half-written file.
void write_atomically(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp." + std::to_string(getpid());
  std::ofstream(tmp) << text;
  fs::rename(tmp, path);
}

// The demo clip's frames as JPEGs (made once per build tree; a folder is renamed into place).
const fs::path& demo_frames() {
  static const fs::path dir = [] {
    const fs::path d = kWork / "demo-frames";
    if (fs::exists(d)) return d;
    const fs::path tmp = kWork / ("demo-frames.tmp." + std::to_string(getpid()));
    fs::create_directories(tmp);
    const Motion clip = generate_demo_motion({});
    const BodyModel model(clip.skeleton);
    SilhouetteRenderer r(model, CameraModel{});
    Image8 mask(640, 480, 1), parts(640, 480, 1), bgr;
    std::vector<Vec3> pts(2 * clip.skeleton.joints.size());
    for (int i = 0, k = 0; i < clip.frame_count() && k < kDemoFrames; i += 8, ++k) {
      pose_points(clip.skeleton, clip.frame(i), BuildOptions{}.scale, pts);
      r.render(pts, mask, &parts);
      compose_green_screen(mask, &parts, {}, bgr);
      char name[32];
      std::snprintf(name, sizeof name, "frame_%03d.jpg", k);
      cv::imwrite((tmp / name).string(), cv::Mat(480, 640, CV_8UC3, bgr.data.data()),
                  {cv::IMWRITE_JPEG_QUALITY, 95});
    }
    std::error_code ec;
    fs::rename(tmp, d, ec);  // another process may have been first: then use its folder
    if (ec) fs::remove_all(tmp);
    return d;
  }();
  return dir;
}

std::vector<fs::path> demo_files() {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(demo_frames())) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}

// The virtual camera's configuration, in the vendored prefix (the only place it reads).
void write_virtual_yaml() {
  std::string formats =
      "  supported_formats:\n  - width: 640\n    height: 480\n    frame_rates:\n    - 30\n";
  const std::string yaml = "%YAML 1.1\n---\n\"Bars0\":\n" + formats +
                           "  test_pattern: \"bars\"\n  model: \"posegraph colour bars\"\n"
                           "\"Demo0\":\n" + formats + "  frames:\n    path: \"" +
                           demo_frames().string() + "/\"\n  model: \"posegraph demo clip\"\n";
  fs::create_directories(fs::path(POSEGRAPH_LIBCAMERA_VIRTUAL_YAML).parent_path());
  write_atomically(POSEGRAPH_LIBCAMERA_VIRTUAL_YAML, yaml);
}

// The graph the demo frames are tracked against (per process, removed at exit).
const fs::path& graph_path() {
  static const fs::path p = [] {
    const fs::path d = kWork / ("run." + std::to_string(getpid()));
    fs::create_directories(d);
    BuildOptions bo;
    bo.node_threshold = 0.3;
    bo.edge_threshold = 0.7;
    auto g = build_graph(generate_training_set(1, 3), CameraModel{}, bo);
    EXPECT_TRUE(g.ok()) << g.error();
    EXPECT_TRUE(g->save((d / "g.pgraph").string()).ok());
    static struct Cleanup {
      fs::path p;
      ~Cleanup() {
        std::error_code ec;
        fs::remove_all(p, ec);
      }
    } cleanup{d};
    return d / "g.pgraph";
  }();
  return p;
}

CameraConfig config(const std::string& id, PixelFormat format = PixelFormat::YUV420, double fps = 30) {
  CameraConfig c;
  c.id = id;
  c.width = 640, c.height = 480, c.fps = fps, c.format = format;
  return c;
}

// What the process holds: open fds, and the memfd-backed (buffer) mappings and their bytes.
struct Held {
  int fds = 0, mappings = 0;
  long long mapped_bytes = 0;
};
Held held() {
  Held h;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator("/proc/self/fd")) ++h.fds;
  std::ifstream maps("/proc/self/maps");
  for (std::string line; std::getline(maps, line);) {
    if (line.find("/memfd:") == std::string::npos) continue;
    unsigned long long lo = 0, hi = 0;
    std::sscanf(line.c_str(), "%llx-%llx", &lo, &hi);
    ++h.mappings;
    h.mapped_bytes += static_cast<long long>(hi - lo);
  }
  return h;
}

// The pipeline posegraphd runs, with the daemon's default tracking options.
PipelineOptions daemon_pipeline_options() {
  const daemon::DaemonConfig c;
  PipelineOptions po;
  po.tracker.lag = c.lag;
  po.tracker.lost_score = static_cast<Score>(std::lround(c.lost_threshold * kScoreOne));
  po.tracker.lost_frames = c.lost_frames;
  return po;
}

// The demo JPEGs decoded by OpenCV (BGR), and a view of one.
std::vector<cv::Mat> demo_images() {
  std::vector<cv::Mat> images;
  for (const auto& f : demo_files()) images.push_back(cv::imread(f.string(), cv::IMREAD_COLOR));
  return images;
}
FrameView bgr_view(const cv::Mat& m) {
  FrameView v;
  v.format = PixelFormat::BGR24;
  v.width = m.cols, v.height = m.rows;
  v.planes[0] = m.data;
  v.strides[0] = static_cast<int>(m.step);
  return v;
}
// The JPEG the virtual camera shows as camera frame k.
const cv::Mat& image_of_frame(const std::vector<cv::Mat>& images, int k) {
  return images[static_cast<std::size_t>(k / kFrameRepeat) % images.size()];
}

// Offline tracking of the demo JPEGs, each fed kFrameRepeat times as the virtual camera shows
// them, for `frames` camera frames.
std::vector<TrackOutput> track_offline(const Graph& g, int frames) {
  const std::vector<cv::Mat> images = demo_images();
  FramePipeline pipe(g, daemon_pipeline_options());
  std::vector<TrackOutput> outs;
  TrackOutput o;
  for (int k = 0; k < frames; ++k)
    if (pipe.process(bgr_view(image_of_frame(images, k)), o)) outs.push_back(o);
  while (pipe.flush(o)) outs.push_back(o);
  return outs;
}

}  // namespace

TEST(VirtualCamera, ColourBarsArriveAsNv12WhicheverFormatIsPreferred) {
  REQUIRE_VIRTUAL_CAMERA();
  for (PixelFormat pref : {PixelFormat::YUV420, PixelFormat::NV12, PixelFormat::BGR24, PixelFormat::RGB24}) {
    auto cam = make_libcamera_camera();
    ASSERT_EQ(cam->start(config("Bars0", pref)), CameraStatus::Ok) << cam->message();
    const StreamInfo info = cam->stream_info();
    std::printf("  %s\n", info.text.c_str());
    // The virtual camera offers NV12 only: that is what every preference gets.
    EXPECT_EQ(info.format, PixelFormat::NV12) << info.text;
    EXPECT_EQ(info.width, 640);
    EXPECT_EQ(info.height, 480);
    EXPECT_EQ(info.stride, 640);
    EXPECT_NEAR(info.fps, 30.0, 0.01);
    EXPECT_NE(info.text.find("NV12 640x480 stride 640"), std::string::npos) << info.text;
    EXPECT_NE(info.text.find("offers NV12"), std::string::npos) << info.text;
    std::uint64_t last_seq = 0;
    for (int i = 0; i < 6; ++i) {
      Frame f;
      ASSERT_EQ(cam->next_frame(f, 2000ms), CameraStatus::Ok) << cam->message();
      EXPECT_EQ(f.view.format, PixelFormat::NV12);
      if (i > 0) {
        EXPECT_GT(f.sequence, last_seq);
      }
      last_seq = f.sequence;
      // Eight vertical bars, white to black: luma falls bar by bar; the white bar is grey in chroma.
      const std::uint8_t* y = f.view.planes[0] + 240 * f.view.strides[0];
      for (int b = 1; b < 8; ++b) EXPECT_LT(y[40 + 80 * b], y[40 + 80 * (b - 1)]) << "bar " << b;
      const std::uint8_t* uv = f.view.planes[1] + 120 * f.view.strides[1];
      EXPECT_NEAR(uv[40], 128, 12);
      EXPECT_NEAR(uv[41], 128, 12);
      cam->release(f);
    }
    cam->stop();
    EXPECT_TRUE(cam->stream_info().text.empty());
  }
}

TEST(VirtualCamera, FrameRateIsClampedToWhatTheCameraOffers) {
  REQUIRE_VIRTUAL_CAMERA();
  auto cam = make_libcamera_camera();
  ASSERT_EQ(cam->start(config("Bars0", PixelFormat::YUV420, 60)), CameraStatus::Ok) << cam->message();
  EXPECT_NEAR(cam->stream_info().fps, 30.0, 0.01) << cam->stream_info().text;
}

TEST(VirtualCamera, UnknownIdNamesItAndTheCamerasThereAre) {
  REQUIRE_VIRTUAL_CAMERA();
  auto cam = make_libcamera_camera();
  EXPECT_EQ(cam->start(config("/base/posegraph/no-such-camera")), CameraStatus::NoCamera);
  const std::string m = cam->message();
  EXPECT_NE(m.find("no camera"), std::string::npos) << m;
  EXPECT_NE(m.find("/base/posegraph/no-such-camera"), std::string::npos) << m;
  EXPECT_NE(m.find("Bars0"), std::string::npos) << m;
  EXPECT_NE(m.find("Demo0"), std::string::npos) << m;
}

TEST(VirtualCamera, ASecondOwnerOfOneCameraIsBusy) {
  REQUIRE_VIRTUAL_CAMERA();
  auto a = make_libcamera_camera(), b = make_libcamera_camera();
  ASSERT_EQ(a->start(config("Bars0")), CameraStatus::Ok) << a->message();
  EXPECT_EQ(b->start(config("Bars0")), CameraStatus::Error);
  EXPECT_NE(b->message().find("camera busy"), std::string::npos) << b->message();
  EXPECT_NE(b->message().find("Bars0"), std::string::npos) << b->message();
  EXPECT_EQ(b->start(config("Demo0")), CameraStatus::Ok) << b->message();  // another camera is free
  Frame f;
  EXPECT_EQ(a->next_frame(f, 2000ms), CameraStatus::Ok) << a->message();  // a streams on
  a->release(f);
  a->stop();
  EXPECT_EQ(b->start(config("Bars0")), CameraStatus::Ok) << b->message();  // released: free again
  EXPECT_EQ(b->next_frame(f, 2000ms), CameraStatus::Ok) << b->message();
  b->release(f);
}

// Two instances starting one camera at once: libcamera's acquire() is not synchronised within
// a process (both succeeded, then libcamera aborted in start()); now one owns it at a time.
TEST(VirtualCamera, ConcurrentStartsOfOneCameraGiveOneOwnerAtATime) {
  REQUIRE_VIRTUAL_CAMERA();
  std::atomic<int> ok{0}, busy{0}, other{0}, owners{0}, max_owners{0};
  auto run = [&] {
    auto cam = make_libcamera_camera();
    for (int i = 0; i < 10; ++i) {
      const CameraStatus st = cam->start(config("Bars0"));
      if (st == CameraStatus::Ok) {
        ++ok;
        const int n = ++owners;
        int m = max_owners.load();
        while (n > m && !max_owners.compare_exchange_weak(m, n)) {}
        Frame f;
        if (cam->next_frame(f, 2000ms) == CameraStatus::Ok) cam->release(f);
        --owners;
        cam->stop();
      } else if (cam->message().find("camera busy") != std::string::npos) {
        ++busy;
      } else {
        ++other;
        ADD_FAILURE() << camera_status_name(st) << ": " << cam->message();
      }
    }
  };
  std::thread t1(run), t2(run);
  t1.join();
  t2.join();
  std::printf("  20 starts: %d ok, %d busy\n", ok.load(), busy.load());
  EXPECT_EQ(ok + busy, 20);
  EXPECT_EQ(other.load(), 0);
  EXPECT_GE(ok.load(), 1);
  EXPECT_EQ(max_owners.load(), 1);
}

// Fifty rounds of failure and restart: a busy second owner, a size the camera cannot deliver
// (fails after acquire), then streaming stopped with a frame still held; each round ends with
// no instance started, so libcamera's camera manager is torn down and rebuilt every round.
// Open fds and buffer mappings come back to what they were after the first round.
TEST(VirtualCamera, FiftyRestartsAfterFailuresLeakNoFdsOrMappings) {
  REQUIRE_VIRTUAL_CAMERA();
  auto cam = make_libcamera_camera(), other = make_libcamera_camera();
  Held first{}, peak{}, streaming{};
  for (int round = 0; round < 50; ++round) {
    ASSERT_EQ(cam->start(config("Bars0")), CameraStatus::Ok) << cam->message();
    ASSERT_EQ(other->start(config("Bars0")), CameraStatus::Error);
    ASSERT_NE(other->message().find("camera busy"), std::string::npos) << other->message();
    CameraConfig bad = config("Demo0");
    bad.width = 800;  // the virtual camera offers 640x480 only
    ASSERT_EQ(other->start(bad), CameraStatus::Error);
    ASSERT_NE(other->message().find("cannot deliver 800x480"), std::string::npos) << other->message();
    Frame f, kept;
    for (int i = 0; i < 3; ++i) {
      ASSERT_EQ(cam->next_frame(f, 2000ms), CameraStatus::Ok) << cam->message();
      cam->release(f);
    }
    ASSERT_EQ(cam->next_frame(kept, 2000ms), CameraStatus::Ok) << cam->message();
    streaming = held();
    cam->stop();         // with `kept` still held
    cam->release(kept);  // stale: a no-op
    const Held h = held();
    if (round == 0) first = h;
    peak.fds = std::max(peak.fds, h.fds), peak.mappings = std::max(peak.mappings, h.mappings);
  }
  const Held last = held();
  std::printf("  after round 1: %d fds, %d memfd mappings (%lld bytes); while streaming: %d fds, %d mappings "
              "(%lld bytes); after round 50: %d fds, %d mappings (%lld bytes); peak between rounds %d fds, %d mappings\n",
              first.fds, first.mappings, first.mapped_bytes, streaming.fds, streaming.mappings,
              streaming.mapped_bytes, last.fds, last.mappings, last.mapped_bytes, peak.fds, peak.mappings);
  EXPECT_GT(streaming.mappings, last.mappings);  // the count sees the buffers while streaming
  EXPECT_GT(streaming.fds, last.fds);
  EXPECT_EQ(last.fds, first.fds);
  EXPECT_EQ(last.mappings, first.mappings);
  EXPECT_EQ(last.mapped_bytes, first.mapped_bytes);
  EXPECT_EQ(peak.fds, first.fds);
  EXPECT_EQ(peak.mappings, first.mappings);
}

// Every camera frame of the demo clip through the daemon's FramePipeline, beside offline
// tracking of the same JPEGs decoded by OpenCV to BGR. The virtual camera decodes JPEG straight
// to NV12 (libyuv), so the pixels differ a little from OpenCV's BGR: the silhouettes, the nodes
// and the joint angles of those nodes are compared and the differences measured.
TEST(VirtualCamera, DemoFramesTrackLikeOfflineTrackingOfTheJpegs) {
  REQUIRE_VIRTUAL_CAMERA();
  auto g = Graph::load(graph_path().string());
  ASSERT_TRUE(g.ok()) << g.error();
  const std::vector<cv::Mat> images = demo_images();
  const int frames = 2 * kDemoFrames * kFrameRepeat;  // the clip twice
  auto cam = make_libcamera_camera();
  ASSERT_EQ(cam->start(config("Demo0")), CameraStatus::Ok) << cam->message();
  FramePipeline live_pipe(*g, daemon_pipeline_options()), offline_pipe(*g, daemon_pipeline_options());
  std::vector<TrackOutput> live, offline;
  TrackOutput o;
  double iou_sum = 0, iou_min = 1;
  int person_frames = 0;
  for (int k = 0; k < frames; ++k) {
    Frame f;
    ASSERT_EQ(cam->next_frame(f, 2000ms), CameraStatus::Ok) << cam->message();
    ASSERT_EQ(f.sequence, static_cast<std::uint64_t>(k));  // every frame, in order
    if (live_pipe.process(f.view, o)) live.push_back(o);
    cam->release(f);
    if (offline_pipe.process(bgr_view(image_of_frame(images, k)), o)) offline.push_back(o);
    ASSERT_EQ(live_pipe.person(), offline_pipe.person()) << "frame " << k;
    if (!live_pipe.person()) continue;
    const auto& a = live_pipe.silhouette().mask.data;
    const auto& b = offline_pipe.silhouette().mask.data;
    std::size_t both = 0, either = 0;
    for (std::size_t i = 0; i < a.size(); ++i) both += a[i] && b[i], either += a[i] || b[i];
    const double iou = either ? static_cast<double>(both) / static_cast<double>(either) : 1.0;
    iou_sum += iou, iou_min = std::min(iou_min, iou), ++person_frames;
  }
  while (live_pipe.flush(o)) live.push_back(o);
  while (offline_pipe.flush(o)) offline.push_back(o);
  ASSERT_EQ(live.size(), offline.size());
  int same = 0;
  double worst_deg = 0, sum_deg = 0;
  std::set<std::uint32_t> nodes;
  for (std::size_t i = 0; i < live.size(); ++i) {
    EXPECT_EQ(live[i].frame, offline[i].frame);
    nodes.insert(live[i].node);
    if (live[i].node == offline[i].node) {
      ++same;
      continue;
    }
    // How far apart the two nodes' poses are: the largest joint-angle difference.
    const auto ca = g->channels(static_cast<int>(live[i].node));
    const auto cb = g->channels(static_cast<int>(offline[i].node));
    double d = 0;
    for (std::size_t c = 0; c < ca.size(); ++c) {
      double x = std::fabs(static_cast<double>(ca[c]) - static_cast<double>(cb[c]));
      d = std::max(d, std::min(x, 360.0 - x));
    }
    worst_deg = std::max(worst_deg, d), sum_deg += d;
  }
  const int differ = static_cast<int>(live.size()) - same;
  std::printf("  %d frames, %d with a person: silhouette IoU NV12 vs BGR mean %.4f, min %.4f\n", frames, person_frames,
              iou_sum / std::max(1, person_frames), iou_min);
  std::printf("  %zu outputs: %d (%.1f%%) with the offline node; where they differ (%d) the nodes' largest "
              "joint-angle difference is mean %.1f, max %.1f deg; %zu distinct nodes\n",
              live.size(), same, 100.0 * same / static_cast<double>(live.size()), differ,
              differ ? sum_deg / differ : 0.0, worst_deg, nodes.size());
  EXPECT_GT(nodes.size(), 5u);  // the pose changes
  EXPECT_GT(person_frames, frames / 2);
  // The stated tolerance (measured here: IoU min 0.956, mean 0.963; 87.5% the same node, the
  // others at most 19.7 degrees away): the silhouettes differ only at their edges, and where
  // the nodes differ they are neighbouring poses, never a different posture.
  EXPECT_GE(iou_min, 0.93);
  EXPECT_LE(worst_deg, 30.0);
}

namespace {

int free_port() {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t len = sizeof a;
  ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len);
  ::close(s);
  return ntohs(a.sin_port);
}

bool read_block(int port, std::uint16_t* regs, int n) {
  modbus_t* c = modbus_new_tcp("127.0.0.1", port);
  if (!c) return false;
  modbus_set_response_timeout(c, 1, 0);
  const bool ok = modbus_connect(c) == 0 && modbus_read_input_registers(c, 0, n, regs) == n;
  modbus_close(c);
  modbus_free(c);
  return ok;
}

// posegraphd with args, stdout and stderr to `log`, NOTIFY_SOCKET = `notify` if given.
pid_t spawn_daemon(const std::vector<std::string>& args, const fs::path& log, const fs::path& notify = {}) {
  std::vector<std::string> words{POSEGRAPHD_PATH};
  words.insert(words.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(fd, 1);
    dup2(fd, 2);
    if (!notify.empty()) setenv("NOTIFY_SOCKET", notify.c_str(), 1);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

int wait_exit(pid_t pid, int ms) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(ms);
  int st = 0;
  while (std::chrono::steady_clock::now() < end) {
    if (waitpid(pid, &st, WNOHANG) == pid) return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    std::this_thread::sleep_for(5ms);
  }
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
  return -1;
}

// A bound unix datagram socket standing in for systemd's notify socket.
struct NotifySocket {
  int fd = -1;
  explicit NotifySocket(const fs::path& path) {
    fs::remove(path);
    fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::snprintf(a.sun_path, sizeof a.sun_path, "%s", path.c_str());
    EXPECT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0) << path;
  }
  ~NotifySocket() { ::close(fd); }
  NotifySocket(const NotifySocket&) = delete;
  NotifySocket& operator=(const NotifySocket&) = delete;
  // Every message received so far.
  std::vector<std::string> drain() const {
    std::vector<std::string> out;
    char buf[512];
    for (ssize_t n; (n = ::recv(fd, buf, sizeof buf, 0)) > 0;) out.emplace_back(buf, static_cast<std::size_t>(n));
    return out;
  }
};

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  return {std::istreambuf_iterator<char>(f), {}};
}

}  // namespace

// The real posegraphd with backend = "libcamera" on the demo camera: READY and TRACKING over
// Modbus, the nodes it serves are nodes offline tracking of the same JPEGs visits, and SIGTERM
// exits 0. (The virtual camera delivers as fast as buffers come back, so the daemon drops
// frames and its frames cannot be paired one to one: the pairing is the test above.)
TEST(PosegraphdLibcamera, TracksTheVirtualDemoCamera) {
  REQUIRE_VIRTUAL_CAMERA();
  auto g = Graph::load(graph_path().string());
  ASSERT_TRUE(g.ok()) << g.error();
  std::set<std::uint32_t> offline_nodes;
  for (const TrackOutput& o : track_offline(*g, 4 * kDemoFrames * kFrameRepeat)) offline_nodes.insert(o.node);

  const fs::path dir = graph_path().parent_path();
  const int port = free_port();
  const fs::path cfg = dir / "virtual.toml";
  std::ofstream(cfg) << "[graph]\npath = \"" << graph_path().string()
                     << "\"\n[camera]\nbackend = \"libcamera\"\nid = \"Demo0\"\nwidth = 640\nheight = 480\n"
                        "[modbus]\nbind = \"127.0.0.1\"\nport = "
                     << port << "\n";
  // --check-config opens the camera and shows what it negotiates.
  const fs::path check_log = dir / "check.log";
  const pid_t check = spawn_daemon({"--check-config", cfg.string()}, check_log);
  EXPECT_EQ(wait_exit(check, 20000), 0) << slurp(check_log);
  EXPECT_NE(slurp(check_log).find("camera: camera Demo0: NV12 640x480 stride 640, 30 fps"), std::string::npos)
      << slurp(check_log);

  const fs::path log = dir / "posegraphd.log";
  const NotifySocket notify(dir / "notify.sock");
  const pid_t pid = spawn_daemon({"--config", cfg.string()}, log, dir / "notify.sock");
  std::uint16_t regs[16] = {};
  ASSERT_TRUE(eventually([&] {
    return read_block(port, regs, 16) && (regs[daemon::reg::kStatus] & daemon::kStatusTracking);
  })) << slurp(log);
  int samples = 0, known = 0;
  std::set<std::uint32_t> served;
  const auto end = std::chrono::steady_clock::now() + 6s;  // past the second STATUS note (every 5 s)
  // Drained while sampling: a datagram socket queues only a few messages (net.unix.max_dgram_qlen),
  // and WATCHDOG=1 arrives every second.
  std::vector<std::string> notes;
  while (std::chrono::steady_clock::now() < end) {
    for (std::string& m : notify.drain()) notes.push_back(std::move(m));
    if (read_block(port, regs, 16) && (regs[daemon::reg::kStatus] & daemon::kStatusTracking)) {
      const std::uint32_t node = (std::uint32_t{regs[daemon::reg::kNode]} << 16) | regs[daemon::reg::kNode + 1];
      ++samples;
      known += offline_nodes.count(node) > 0;
      served.insert(node);
      EXPECT_EQ(regs[daemon::reg::kError], 0);
      EXPECT_GT(regs[daemon::reg::kConfidence], 5000);
    }
    std::this_thread::sleep_for(20ms);
  }
  std::printf("  %d samples over Modbus: %d with a node offline tracking visits, %zu distinct nodes\n", samples,
              known, served.size());
  EXPECT_GT(samples, 20);
  EXPECT_GT(served.size(), 3u);
  EXPECT_GE(known, samples * 9 / 10);
  // STATUS= reports the frame rates achieved (the virtual camera delivers as fast as buffers
  // come back, so the camera's rate is well above what is tracked).
  double camera_fps = 0, tracked_fps = 0;
  for (std::string& m : notify.drain()) notes.push_back(std::move(m));
  for (const std::string& m : notes) {
    const auto at = m.find(", camera ");
    if (m.find("STATUS=tracking") == std::string::npos || at == std::string::npos) continue;
    std::sscanf(m.c_str() + at, ", camera %lf fps, tracked %lf fps", &camera_fps, &tracked_fps);
    std::printf("  %s\n", m.c_str());
  }
  EXPECT_GT(camera_fps, 0.0);
  EXPECT_GT(tracked_fps, 0.0);
  EXPECT_GE(camera_fps, tracked_fps);
  kill(pid, SIGTERM);
  EXPECT_EQ(wait_exit(pid, 5000), 0) << slurp(log);
  // The negotiated stream, logged once at start.
  const std::string text = slurp(log);
  const std::string line = "negotiated camera Demo0: NV12 640x480 stride 640, 30 fps (asked YUV420; offers NV12)";
  const auto first = text.find(line);
  EXPECT_NE(first, std::string::npos) << text;
  EXPECT_EQ(text.find(line, first + 1), std::string::npos) << text;
}

// Runs the tests with the shim preloaded (re-executing this program once if it is not).
int main(int argc, char** argv) {
  if (vendored() && !dlsym(RTLD_DEFAULT, "posegraph_libcamera_shim") && !getenv("POSEGRAPH_SHIM_REEXEC")) {
    const fs::path media = kWork / "empty-media-devices";
    fs::create_directories(media);
    setenv("LD_PRELOAD", POSEGRAPH_LIBCAMERA_SHIM, 1);
    setenv("POSEGRAPH_SHIM_MEDIA_DIR", media.c_str(), 1);
    setenv("POSEGRAPH_SHIM_REEXEC", "1", 1);
    execv("/proc/self/exe", argv);
    std::perror("test_libcamera_virtual: re-executing with the shim");
    return 1;
  }
  testing::InitGoogleTest(&argc, argv);
  if (vendored() && !GTEST_FLAG_GET(list_tests)) {
    fs::create_directories(kWork);
    write_virtual_yaml();
  }
  return RUN_ALL_TESTS();
}
