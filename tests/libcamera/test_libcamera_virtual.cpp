// The libcamera backend end to end against libcamera's virtual camera (vendored 0.7.1): the
// negotiated format and its pixels, busy and unknown cameras, restarts without leaks, the demo
// frames tracked like offline tracking of the same JPEGs, and the real posegraphd streaming
// from it. libcamera needs two things this machine lacks (sysfs media devices, a dma-buf
// provider): the program re-executes itself with the LD_PRELOAD shim (libcamera_shim.c).
// The virtual.yaml it writes holds 640x480 cameras at 30 fps: "Bars0" (colour bars) and
// "Demo0" (the demo clip's frames as JPEGs, each shown for 4 camera frames), which offer NV12
// only as the stock virtual camera does, and, through the test-only patch to the virtual
// pipeline (virtual-camera-test-knobs.patch), cameras that offer YUV420, RGB888 and BGR888 too
// ("BarsAll0", "DemoAll0"), BGR888 only ("BarsRgb0"), or stop delivering after a few frames
// ("Stall0", "StallDemo0").
#include <dlfcn.h>
#include <gtest/gtest.h>
#include <modbus/modbus.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/un.h>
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
#include "daemon/snapshot.h"
#include "hal/file/frame_folder.h"
#include "hal/libcamera/libcamera_camera.h"
#include "process.h"
#include "loopback.h"
#include "test_support.h"

using namespace posegraph;
using namespace posegraph::hal;
using namespace std::chrono_literals;
using posegraph::test::free_port;
using posegraph::test::read_block;
namespace fs = std::filesystem;
using posegraph::test::eventually;

namespace {

constexpr int kFrameRepeat = 4;  // the virtual camera shows each JPEG for 4 frames
constexpr int kDemoFrames = 40;
constexpr int kStallFrames = 12;       // Stall0 stops delivering after this many frames per start
constexpr int kStallDemoFrames = 240;  // StallDemo0 likewise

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


// The first 8 demo JPEGs, for StallDemo0: every camera manager start decodes each camera's
// JPEGs, and the restart tests start it 50 times.
const fs::path& short_demo_frames() {
  static const fs::path dir = [] {
    const fs::path d = kWork / "demo-frames-8";
    if (fs::exists(d)) return d;
    const fs::path tmp = kWork / ("demo-frames-8.tmp." + std::to_string(getpid()));
    fs::create_directories(tmp);
    const auto files = hal::list_frame_folder(demo_frames().string()).files;
    for (std::size_t i = 0; i < 8 && i < files.size(); ++i)
      fs::copy_file(files[i], tmp / fs::path(files[i]).filename());
    std::error_code ec;
    fs::rename(tmp, d, ec);  // another process may have been first: then use its folder
    if (ec) fs::remove_all(tmp);
    return d;
  }();
  return dir;
}

// The virtual camera's configuration, in the vendored prefix (the only place it reads).
// pixel_formats and stop_after_frames are the test patch's keys.
void write_virtual_yaml() {
  std::string formats =
      "  supported_formats:\n  - width: 640\n    height: 480\n    frame_rates:\n    - 30\n";
  const std::string bars = "  test_pattern: \"bars\"\n  model: \"posegraph colour bars\"\n";
  auto frames = [](const fs::path& dir) {
    return "  frames:\n    path: \"" + dir.string() + "/\"\n  model: \"posegraph demo clip\"\n";
  };
  const std::string demo = frames(demo_frames());
  const std::string all = "  pixel_formats: [ \"NV12\", \"YUV420\", \"RGB888\", \"BGR888\" ]\n";
  const std::string stall = "  stop_after_frames: ";
  const std::string yaml = "%YAML 1.1\n---\n\"Bars0\":\n" + formats + bars + "\"Demo0\":\n" + formats + demo +
                           "\"BarsAll0\":\n" + formats + bars + all + "\"DemoAll0\":\n" + formats + demo + all +
                           "\"BarsRgb0\":\n" + formats + bars + "  pixel_formats: [ \"BGR888\" ]\n" +
                           "\"Stall0\":\n" + formats + bars + stall + std::to_string(kStallFrames) + "\n" +
                           "\"StallDemo0\":\n" + formats + frames(short_demo_frames()) + stall + std::to_string(kStallDemoFrames) + "\n";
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

// The demo JPEGs (in name order, as the virtual camera and `posegraph track` read a folder)
// decoded by OpenCV (BGR), and a view of one.
std::vector<cv::Mat> demo_images() {
  std::vector<cv::Mat> images;
  for (const auto& f : hal::list_frame_folder(demo_frames().string()).files)
    images.push_back(cv::imread(f, cv::IMREAD_COLOR));
  return images;
}
FrameView bgr_view(const cv::Mat& m) { return posegraph::bgr_view(m.data, m.cols, m.rows, static_cast<int>(m.step)); }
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

// libcamera's name of each of our formats (RGB888 is B,G,R in memory: our BGR24).
const char* libcamera_name(PixelFormat f) {
  switch (f) {
    case PixelFormat::YUV420: return "YUV420";
    case PixelFormat::NV12: return "NV12";
    case PixelFormat::BGR24: return "RGB888";
    case PixelFormat::RGB24: return "BGR888";
  }
  return "?";
}

// The colour bars, left to right, as R, G, B (libcamera's test_pattern_generator.cpp).
constexpr std::uint8_t kBarColours[8][3] = {{255, 255, 255}, {255, 255, 0}, {0, 255, 255}, {0, 255, 0},
                                            {255, 0, 255}, {255, 0, 0}, {0, 0, 255}, {0, 0, 0}};

// The column of camera frame `seq` that shows the middle of bar b of 8 across 640 columns: the
// pattern moves one column to the left per frame, starting with frame 0.
int bar_middle(int b, std::uint64_t seq) { return static_cast<int>((40 + 80 * b + 640 * 64 - (seq + 1) % 640) % 640); }

// A BT.601 limited-range Y, U or V of an R, G, B colour (libyuv's ARGBToI420 and ARGBToNV12).
int bt601(const std::uint8_t* rgb, int channel) {
  const double r = rgb[0], g = rgb[1], b = rgb[2];
  const double v[3] = {16 + (65.481 * r + 128.553 * g + 24.966 * b) / 255,
                       128 + (-37.797 * r - 74.203 * g + 112.0 * b) / 255,
                       128 + (112.0 * r - 93.786 * g - 18.214 * b) / 255};
  return static_cast<int>(std::lround(v[channel]));
}

// Checks frame f of the colour bars at the middle of each bar, row 240, in f's format: the
// R, G, B bytes exactly for the RGB formats; Y, U and V within 3 of BT.601 for YUV (U and V
// from their planes: YUV420's U plane, then V; NV12's interleaved U, V).
void expect_colour_bars(const Frame& f) {
  const FrameView& v = f.view;
  for (int b = 0; b < 8; ++b) {
    const int x = bar_middle(b, f.sequence), y = 240;
    const std::uint8_t* want = kBarColours[b];
    if (v.format == PixelFormat::BGR24 || v.format == PixelFormat::RGB24) {
      const std::uint8_t* px = v.planes[0] + y * v.strides[0] + 3 * x;
      const bool bgr = v.format == PixelFormat::BGR24;
      EXPECT_EQ(px[bgr ? 2 : 0], want[0]) << "bar " << b << " red, frame " << f.sequence;
      EXPECT_EQ(px[1], want[1]) << "bar " << b << " green, frame " << f.sequence;
      EXPECT_EQ(px[bgr ? 0 : 2], want[2]) << "bar " << b << " blue, frame " << f.sequence;
      continue;
    }
    int u = 0, vv = 0;
    if (v.format == PixelFormat::YUV420) {
      u = v.planes[1][(y / 2) * v.strides[1] + x / 2];
      vv = v.planes[2][(y / 2) * v.strides[2] + x / 2];
    } else {
      u = v.planes[1][(y / 2) * v.strides[1] + 2 * (x / 2)];
      vv = v.planes[1][(y / 2) * v.strides[1] + 2 * (x / 2) + 1];
    }
    EXPECT_NEAR(v.planes[0][y * v.strides[0] + x], bt601(want, 0), 3) << "bar " << b << " Y, frame " << f.sequence;
    EXPECT_NEAR(u, bt601(want, 1), 3) << "bar " << b << " U, frame " << f.sequence;
    EXPECT_NEAR(vv, bt601(want, 2), 3) << "bar " << b << " V, frame " << f.sequence;
  }
}

// How live tracking of a demo camera agrees with offline tracking of the same JPEGs.
struct Agreement {
  int frames = 0, person_frames = 0, outputs = 0, same = 0;
  double iou_mean = 0, iou_min = 1, deg_mean = 0, deg_max = 0;
  int max_hops = 0;  // where the nodes differ: graph edges between them (1, 2; 3: further)
  std::size_t nodes = 0;
  std::vector<std::uint32_t> live_nodes;
};

// Every camera frame of the demo clip (twice) from camera `id`, asked for `format`, through the
// daemon's FramePipeline, beside offline tracking of the same JPEGs decoded by OpenCV to BGR.
// The virtual camera decodes JPEG to NV12 (libyuv) and converts from there, so the pixels
// differ a little from OpenCV's BGR: the silhouettes, the nodes and the joint angles of those
// nodes are compared and the differences measured.
void track_beside_offline(const Graph& g, const std::string& id, PixelFormat format, Agreement& a,
                          const PipelineOptions& po = daemon_pipeline_options()) {
  const std::vector<cv::Mat> images = demo_images();
  a.frames = 2 * kDemoFrames * kFrameRepeat;  // the clip twice
  auto cam = make_libcamera_camera();
  ASSERT_EQ(cam->start(config(id, format)), CameraStatus::Ok) << cam->message();
  std::printf("  %s\n", cam->stream_info().text.c_str());
  ASSERT_EQ(cam->stream_info().format, format) << cam->stream_info().text;
  FramePipeline live_pipe(g, po), offline_pipe(g, po);
  std::vector<TrackOutput> live, offline;
  TrackOutput o;
  double iou_sum = 0;
  for (int k = 0; k < a.frames; ++k) {
    Frame f;
    ASSERT_EQ(cam->next_frame(f, 2000ms), CameraStatus::Ok) << cam->message();
    ASSERT_EQ(f.sequence, static_cast<std::uint64_t>(k));  // every frame, in order
    ASSERT_EQ(f.view.format, format);
    if (live_pipe.process(f.view, o)) live.push_back(o);
    cam->release(f);
    if (offline_pipe.process(bgr_view(image_of_frame(images, k)), o)) offline.push_back(o);
    ASSERT_EQ(live_pipe.person(), offline_pipe.person()) << "frame " << k;
    if (!live_pipe.person()) continue;
    const auto& ma = live_pipe.silhouette().mask.data;
    const auto& mb = offline_pipe.silhouette().mask.data;
    std::size_t both = 0, either = 0;
    for (std::size_t i = 0; i < ma.size(); ++i) both += ma[i] && mb[i], either += ma[i] || mb[i];
    const double iou = either ? static_cast<double>(both) / static_cast<double>(either) : 1.0;
    iou_sum += iou, a.iou_min = std::min(a.iou_min, iou), ++a.person_frames;
  }
  while (live_pipe.flush(o)) live.push_back(o);
  while (offline_pipe.flush(o)) offline.push_back(o);
  ASSERT_EQ(live.size(), offline.size());
  std::set<std::uint32_t> nodes;
  double sum_deg = 0;
  for (std::size_t i = 0; i < live.size(); ++i) {
    EXPECT_EQ(live[i].frame, offline[i].frame);
    nodes.insert(live[i].node);
    a.live_nodes.push_back(live[i].node);
    if (live[i].node == offline[i].node) {
      ++a.same;
      continue;
    }
    // How far apart the two nodes' poses are: the largest joint-angle difference.
    const auto ca = g.channels(static_cast<int>(live[i].node));
    const auto cb = g.channels(static_cast<int>(offline[i].node));
    double d = 0;
    for (std::size_t c = 0; c < ca.size(); ++c) {
      double x = std::fabs(static_cast<double>(ca[c]) - static_cast<double>(cb[c]));
      d = std::max(d, std::min(x, 360.0 - x));
    }
    a.deg_max = std::max(a.deg_max, d), sum_deg += d;
    const auto nb = g.neighbours(static_cast<int>(offline[i].node));
    int hops = std::binary_search(nb.begin(), nb.end(), live[i].node) ? 1 : 3;
    for (std::size_t k = 0; k < nb.size() && hops == 3; ++k) {
      const auto n2 = g.neighbours(static_cast<int>(nb[k]));
      if (std::binary_search(n2.begin(), n2.end(), live[i].node)) hops = 2;
    }
    a.max_hops = std::max(a.max_hops, hops);
  }
  a.outputs = static_cast<int>(live.size());
  a.nodes = nodes.size();
  a.iou_mean = iou_sum / std::max(1, a.person_frames);
  const int differ = a.outputs - a.same;
  a.deg_mean = differ ? sum_deg / differ : 0.0;
  std::printf("  %s: %d frames, %d with a person: silhouette IoU %s vs BGR mean %.4f, min %.4f\n", id.c_str(),
              a.frames, a.person_frames, libcamera_name(format), a.iou_mean, a.iou_min);
  std::printf("  %d outputs: %d (%.1f%%) with the offline node; where they differ (%d) the nodes' largest "
              "joint-angle difference is mean %.1f, max %.1f deg, at most %d graph edges apart; %zu distinct nodes\n",
              a.outputs, a.same, 100.0 * a.same / std::max(1, a.outputs), differ, a.deg_mean, a.deg_max, a.max_hops,
              a.nodes);
}

// The stated tolerance (measured with NV12: IoU min 0.956, mean 0.963; 87.5% the same node,
// the others at most 19.7 degrees away): the silhouettes differ only at their edges, and where
// the nodes differ they are neighbouring poses, never a different posture.
void expect_within_tolerance(const Agreement& a) {
  EXPECT_GT(a.nodes, 5u);  // the pose changes
  EXPECT_GT(a.person_frames, a.frames / 2);
  EXPECT_GE(a.iou_min, 0.93);
  EXPECT_LE(a.deg_max, 30.0);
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

// A camera offering all four formats (the test patch): each preference gets its format, with
// its stride and plane layout, and the colour bars read right in it.
TEST(VirtualCamera, EachFormatPreferredIsChosenWithItsLayoutAndPixels) {
  REQUIRE_VIRTUAL_CAMERA();
  for (PixelFormat pref : {PixelFormat::YUV420, PixelFormat::NV12, PixelFormat::BGR24, PixelFormat::RGB24}) {
    SCOPED_TRACE(libcamera_name(pref));
    auto cam = make_libcamera_camera();
    ASSERT_EQ(cam->start(config("BarsAll0", pref)), CameraStatus::Ok) << cam->message();
    const StreamInfo info = cam->stream_info();
    std::printf("  %s\n", info.text.c_str());
    const bool rgb = pref == PixelFormat::BGR24 || pref == PixelFormat::RGB24;
    EXPECT_EQ(info.format, pref) << info.text;
    EXPECT_EQ(info.stride, rgb ? 3 * 640 : 640);
    const std::string chosen = std::string(libcamera_name(pref)) + " 640x480 stride " + std::to_string(info.stride);
    EXPECT_NE(info.text.find(chosen), std::string::npos) << info.text;
    EXPECT_NE(info.text.find(std::string("asked ") + libcamera_name(pref) + ";"), std::string::npos) << info.text;
    const std::string offers = info.text.substr(info.text.find("offers "));
    for (const char* name : {"NV12", "YUV420", "RGB888", "BGR888"})
      EXPECT_NE(offers.find(name), std::string::npos) << info.text;
    for (int i = 0; i < 6; ++i) {
      Frame f;
      ASSERT_EQ(cam->next_frame(f, 2000ms), CameraStatus::Ok) << cam->message();
      ASSERT_EQ(f.view.format, pref);
      EXPECT_EQ(f.view.width, 640);
      EXPECT_EQ(f.view.height, 480);
      EXPECT_EQ(f.view.strides[0], rgb ? 1920 : 640);
      if (pref == PixelFormat::YUV420) {
        EXPECT_EQ(f.view.strides[1], 320);
        EXPECT_EQ(f.view.strides[2], 320);
      }
      if (pref == PixelFormat::NV12) {
        EXPECT_EQ(f.view.strides[1], 640);
      }
      expect_colour_bars(f);
      cam->release(f);
    }
  }
}

// Asked for YUV420, a camera offering only BGR888 gives BGR888 (our RGB24), right in colour.
TEST(VirtualCamera, AnRgbOnlyCameraGivesRgbWhenYuvIsPreferred) {
  REQUIRE_VIRTUAL_CAMERA();
  auto cam = make_libcamera_camera();
  ASSERT_EQ(cam->start(config("BarsRgb0", PixelFormat::YUV420)), CameraStatus::Ok) << cam->message();
  const StreamInfo info = cam->stream_info();
  std::printf("  %s\n", info.text.c_str());
  EXPECT_EQ(info.format, PixelFormat::RGB24) << info.text;
  EXPECT_NE(info.text.find("BGR888 640x480 stride 1920"), std::string::npos) << info.text;
  EXPECT_NE(info.text.find("(asked YUV420; offers BGR888)"), std::string::npos) << info.text;
  Frame f;
  ASSERT_EQ(cam->next_frame(f, 2000ms), CameraStatus::Ok) << cam->message();
  EXPECT_EQ(f.view.format, PixelFormat::RGB24);
  expect_colour_bars(f);
  cam->release(f);
}

// A camera that stops delivering (the test patch's stop_after_frames): after its frames,
// next_frame() times out, again and again; stop() with requests still in the camera cancels
// them, and a restart delivers again. Three rounds leave fds and mappings as after the first.
TEST(VirtualCamera, ACameraThatStopsDeliveringTimesOutAndRestarts) {
  REQUIRE_VIRTUAL_CAMERA();
  auto cam = make_libcamera_camera();
  Held first{};
  for (int round = 0; round < 3; ++round) {
    ASSERT_EQ(cam->start(config("Stall0")), CameraStatus::Ok) << cam->message();
    int got = 0;
    Frame f;
    CameraStatus st;
    while ((st = cam->next_frame(f, 500ms)) == CameraStatus::Ok && got <= kStallFrames) {
      EXPECT_EQ(f.sequence, static_cast<std::uint64_t>(got));
      ++got;
      cam->release(f);
    }
    EXPECT_EQ(got, kStallFrames) << "round " << round;
    EXPECT_EQ(st, CameraStatus::Timeout) << camera_status_name(st) << ": " << cam->message();
    EXPECT_NE(cam->message().find("camera Stall0: no frame within 500 ms"), std::string::npos) << cam->message();
    EXPECT_EQ(cam->next_frame(f, 100ms), CameraStatus::Timeout) << cam->message();  // stays stalled
    cam->stop();
    const Held h = held();
    if (round == 0) first = h;
    EXPECT_EQ(h.fds, first.fds) << "round " << round;
    EXPECT_EQ(h.mappings, first.mappings) << "round " << round;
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
// tracking of the same JPEGs decoded by OpenCV to BGR (track_beside_offline): in NV12, the
// format the stock virtual camera offers, and in YUV420 from a camera offering all four.
// YUV420 carries the same samples as NV12 (only the chroma layout differs), so it tracks
// exactly as NV12 does.
TEST(VirtualCamera, DemoFramesTrackLikeOfflineTrackingOfTheJpegs) {
  REQUIRE_VIRTUAL_CAMERA();
  auto g = Graph::load(graph_path().string());
  ASSERT_TRUE(g.ok()) << g.error();
  Agreement nv12, yuv420;
  track_beside_offline(*g, "Demo0", PixelFormat::NV12, nv12);
  if (HasFatalFailure()) return;
  expect_within_tolerance(nv12);
  track_beside_offline(*g, "DemoAll0", PixelFormat::YUV420, yuv420);
  if (HasFatalFailure()) return;
  expect_within_tolerance(yuv420);
  EXPECT_EQ(yuv420.live_nodes, nv12.live_nodes);
  EXPECT_EQ(yuv420.iou_min, nv12.iou_min);
  EXPECT_EQ(yuv420.iou_mean, nv12.iou_mean);
}

// The RGB formats, converted from the NV12 samples by the virtual camera (libyuv, full-range
// BT.601 as JPEG has it), hold the same tolerance with the silhouette alone (the options the
// tolerance was measured with). With the colour cue (on by default since issue 9) the colours
// under the silhouettes' edges differ too: the nodes chosen are one graph edge from the offline
// ones in every frame where the two differ. Measured with the default options: 92.8 % the
// offline node at stop 16; 88.8 % with the facing weight 0.125 and the absent-head rule while
// the class colours were means (the contaminated skin colour made the facing cue depend on the
// conversion); 90.0 % (288 of 320, at most 21.1 degrees apart) with median class colours.
// That is asserted for the default options.
TEST(VirtualCamera, DemoFramesInRgb888AndBgr888TrackLikeOfflineTracking) {
  REQUIRE_VIRTUAL_CAMERA();
  auto g = Graph::load(graph_path().string());
  ASSERT_TRUE(g.ok()) << g.error();
  PipelineOptions silhouette = daemon_pipeline_options();
  silhouette.tracker.appearance.weight = silhouette.tracker.appearance.facing_weight = 0;
  for (PixelFormat f : {PixelFormat::BGR24, PixelFormat::RGB24}) {
    SCOPED_TRACE(libcamera_name(f));
    Agreement a, colour;
    track_beside_offline(*g, "DemoAll0", f, a, silhouette);
    if (HasFatalFailure()) return;
    expect_within_tolerance(a);
    track_beside_offline(*g, "DemoAll0", f, colour);
    if (HasFatalFailure()) return;
    EXPECT_GT(colour.nodes, 5u);
    EXPECT_GE(colour.iou_min, 0.93);
    EXPECT_LE(colour.max_hops, 1);
    EXPECT_GE(colour.same * 10, colour.outputs * 9);  // at least 90 % the offline node
  }
}

namespace {



// posegraphd with args, stdout and stderr to `log`, NOTIFY_SOCKET = `notify` if given.
pid_t spawn_daemon(const std::vector<std::string>& args, const fs::path& log, const fs::path& notify = {}) {
  std::vector<std::string> words{POSEGRAPHD_PATH};
  words.insert(words.end(), args.begin(), args.end());
  std::vector<std::pair<std::string, std::string>> env;
  if (!notify.empty()) env.emplace_back("NOTIFY_SOCKET", notify.string());
  return test::spawn(words, log, env);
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
  EXPECT_EQ(test::wait_exit(check, 20000, test::OnTimeout::Kill), 0) << slurp(check_log);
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
  EXPECT_EQ(test::wait_exit(pid, 5000, test::OnTimeout::Kill), 0) << slurp(log);
  // The negotiated stream, logged once at start.
  const std::string text = slurp(log);
  const std::string line = "negotiated camera Demo0: NV12 640x480 stride 640, 30 fps (asked YUV420; offers NV12)";
  const auto first = text.find(line);
  EXPECT_NE(first, std::string::npos) << text;
  EXPECT_EQ(text.find(line, first + 1), std::string::npos) << text;
}

// posegraphd on a camera that stops delivering (StallDemo0: the first 8 demo JPEGs, and the test
// patch's stop_after_frames): it tracks, then the stall timeout (camera.timeout_ms) turns into a
// camera_timeout fault over Modbus (FAULT and STALE set, READY and TRACKING clear, error
// register 2) and the journal, and SIGTERM still exits 0 with requests stuck in the camera.
TEST(PosegraphdLibcamera, ACameraThatStopsDeliveringIsACameraTimeoutFault) {
  REQUIRE_VIRTUAL_CAMERA();
  const fs::path dir = graph_path().parent_path();
  const int port = free_port();
  const fs::path cfg = dir / "stall.toml";
  std::ofstream(cfg) << "[graph]\npath = \"" << graph_path().string()
                     << "\"\n[camera]\nbackend = \"libcamera\"\nid = \"StallDemo0\"\nwidth = 640\nheight = 480\n"
                        "timeout_ms = 500\n[modbus]\nbind = \"127.0.0.1\"\nport = "
                     << port << "\n";
  const fs::path log = dir / "stall.log";
  const pid_t pid = spawn_daemon({"--config", cfg.string()}, log);
  std::uint16_t regs[16] = {};
  auto sequence = [&] { return (std::uint32_t{regs[daemon::reg::kSequence]} << 16) | regs[daemon::reg::kSequence + 1]; };
  EXPECT_TRUE(eventually([&] { return read_block(port, regs, 16) && sequence() > 0; })) << slurp(log);
  const std::uint16_t timeout = static_cast<std::uint16_t>(daemon::ErrorCode::CameraTimeout);
  EXPECT_TRUE(eventually([&] {
    return read_block(port, regs, 16) && regs[daemon::reg::kError] == timeout;
  })) << "error register " << regs[daemon::reg::kError] << "\n" << slurp(log);
  // The pose goes stale a moment later: the capture thread measures the stall from the last
  // frame it got, the vision loop from the last frame it processed (up to a queue's delay on).
  EXPECT_TRUE(eventually([&] {
    return read_block(port, regs, 16) && (regs[daemon::reg::kStatus] & daemon::kStatusStale);
  }, 2000)) << "status " << regs[daemon::reg::kStatus];
  const std::uint16_t status = regs[daemon::reg::kStatus];
  std::printf("  stalled after %u frames processed: status 0x%04x, error %u\n", sequence(), status,
              regs[daemon::reg::kError]);
  EXPECT_TRUE(status & daemon::kStatusFault) << status;
  EXPECT_TRUE(status & daemon::kStatusStale) << status;
  EXPECT_FALSE(status & daemon::kStatusReady) << status;
  EXPECT_FALSE(status & daemon::kStatusTracking) << status;
  EXPECT_LE(sequence(), static_cast<std::uint32_t>(kStallDemoFrames));
  const std::uint32_t stalled_at = sequence();
  std::this_thread::sleep_for(700ms);  // nothing more arrives
  ASSERT_TRUE(read_block(port, regs, 16));
  EXPECT_EQ(sequence(), stalled_at);
  EXPECT_EQ(regs[daemon::reg::kError], timeout);
  kill(pid, SIGTERM);
  EXPECT_EQ(test::wait_exit(pid, 5000, test::OnTimeout::Kill), 0) << slurp(log);
  const std::string text = slurp(log);
  EXPECT_NE(text.find("camera_timeout: no frame for"), std::string::npos) << text;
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
