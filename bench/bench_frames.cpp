// The whole per-frame path (FramePipeline::process: decoded 640x480 BGR frame -> segmentation
// -> distance image -> trimmed matching -> path selection -> committed pose) over a fixed set of
// frames, once, with no benchmark framework: a program to count instructions with (callgrind,
// a QEMU plugin) and to time, natively and under emulation. See docs/arm-performance.md and
// scripts/count-instructions.sh.
//
//   bench_frames --make GRAPH FRAMES.raw N   build a graph and render N test frames, save both
//   bench_frames GRAPH FRAMES.raw N [--lag L]
//                                            load them, run the pipeline over the first N
//                                            frames (N = 0: start-up only, the baseline to
//                                            subtract), print a checksum of the committed nodes
//
// FRAMES.raw is N frames of BGR24 640x480, 921,600 bytes each, back to back, no header.
// The matcher kernel is the process default ($POSEGRAPH_MATCHER_KERNEL, else the fastest).
//
// --make builds a graph (BuildOptions defaults) from the CMU clips in $POSEGRAPH_MOCAP_DIR (or
// ../shared/mocap/train next to the source tree; subject 08 held out), else from
// generated motions (generate_training_set(4, 5), node threshold 0.25, edge 0.6). The frames are
// generate_demo_motion({}) every 4th frame (30 fps), on the green screen (cycling through the
// clip if N needs more).
#include <algorithm>
#include <chrono>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "algo/match/matcher.h"
#include "algo/mocap/motion_gen.h"
#include "algo/offline/build.h"
#include "algo/offline/clip_renderer.h"
#include "algo/track/frame_pipeline.h"
#include "tests/mocap_dir.h"

using namespace posegraph;
namespace fs = std::filesystem;

namespace {

constexpr int kWidth = 640, kHeight = 480;
constexpr std::size_t kFrameBytes = static_cast<std::size_t>(kWidth) * kHeight * 3;

int usage() {
  std::fprintf(stderr,
               "usage: bench_frames GRAPH FRAMES.raw N [--lag L]\n"
               "       bench_frames --make GRAPH FRAMES.raw N\n");
  return 2;
}

bool parse_int(const char* s, int& out) {
  char* end = nullptr;
  const long v = std::strtol(s, &end, 10);
  if (!*s || *end || v < 0 || v > 1000000) return false;
  out = static_cast<int>(v);
  return true;
}

std::vector<Motion> cmu_clips(const std::string& dir) {
  std::vector<std::string> files;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.path().extension() == ".bvh") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  std::vector<Motion> out;
  for (const auto& f : files) {
    if (fs::path(f).filename().string().rfind("08_", 0) == 0) continue;  // held-out subject
    auto m = read_bvh(f);
    if (m) out.push_back(std::move(m).value());
    else std::fprintf(stderr, "bench_frames: skipping %s: %s\n", f.c_str(), m.error().c_str());
  }
  return out;
}

int make(const std::string& graph_path, const std::string& frames_path, int n) {
  const std::string mocap = test::mocap_dir();
  BuildOptions bo;
  std::vector<Motion> clips;
  const char* source = "CMU clips";
  if (fs::exists(mocap + "/02_01.bvh")) clips = cmu_clips(mocap);
  if (clips.empty()) {
    clips = generate_training_set(4, 5);
    bo.node_threshold = 0.25;
    bo.edge_threshold = 0.6;
    source = "generated motions";
  }
  BuildReport rep;
  auto g = build_graph(clips, CameraModel{}, bo, {}, &rep);
  if (!g) {
    std::fprintf(stderr, "bench_frames: %s\n", g.error().c_str());
    return 1;
  }
  if (Status s = g->save(graph_path); !s) {
    std::fprintf(stderr, "bench_frames: %s\n", s.error().c_str());
    return 1;
  }
  std::printf("graph: %d nodes, %d edges from %d %s (%zu bytes) -> %s\n", g->node_count(), g->edge_count(),
              rep.clips, source, g->bytes().size(), graph_path.c_str());

  const CameraModel cam = g->camera();
  if (cam.width != kWidth || cam.height != kHeight) {
    std::fprintf(stderr, "bench_frames: the graph camera is %dx%d, not %dx%d\n", cam.width, cam.height, kWidth,
                 kHeight);
    return 1;
  }
  const Motion clip = generate_demo_motion({});
  const BodyModel model(clip.skeleton);
  SilhouetteRenderer ren(model, cam);
  Image8 mask(cam.width, cam.height, 1), parts(cam.width, cam.height, 1), bgr;
  std::vector<Vec3> pts(2 * clip.skeleton.joints.size());
  std::FILE* f = std::fopen(frames_path.c_str(), "wb");
  if (!f) {
    std::fprintf(stderr, "bench_frames: cannot write %s: %s\n", frames_path.c_str(), std::strerror(errno));
    return 1;
  }
  const int clip_frames = clip.frame_count();
  for (int k = 0; k < n; ++k) {
    const int i = (4 * k) % clip_frames;
    pose_points(clip.skeleton, clip.frame(i), bo.scale, pts);
    ren.render(pts, mask, &parts);
    GreenScreenOptions so;
    so.seed = static_cast<unsigned>(4 * k);
    compose_green_screen(mask, &parts, so, bgr);
    if (bgr.data.size() != kFrameBytes || std::fwrite(bgr.data.data(), 1, kFrameBytes, f) != kFrameBytes) {
      std::fprintf(stderr, "bench_frames: writing %s failed\n", frames_path.c_str());
      std::fclose(f);
      return 1;
    }
  }
  if (std::fclose(f) != 0) {
    std::fprintf(stderr, "bench_frames: writing %s failed\n", frames_path.c_str());
    return 1;
  }
  std::printf("frames: %d of %dx%d BGR24 (demo motion, %d frames at 120 fps, every 4th%s) -> %s\n", n, kWidth,
              kHeight, clip_frames, 4 * n > clip_frames ? ", cycled" : "", frames_path.c_str());
  return 0;
}

// FNV-1a over the committed outputs (frame, node, score, status, jumped): equal across kernels
// and architectures, since every kernel returns the same scores bit for bit.
struct Checksum {
  std::uint64_t h = 1469598103934665603ull;
  void add(std::uint64_t v) {
    for (int i = 0; i < 8; ++i) h = (h ^ ((v >> (8 * i)) & 0xFF)) * 1099511628211ull;
  }
  void add(const TrackOutput& o) {
    add(static_cast<std::uint64_t>(o.frame));
    add(o.node);
    add(static_cast<std::uint32_t>(o.score));
    add(static_cast<std::uint64_t>(o.status) | (o.jumped ? 0x100u : 0u));
  }
};

int run(const std::string& graph_path, const std::string& frames_path, int n, int lag) {
  auto g = Graph::load(graph_path);
  if (!g) {
    std::fprintf(stderr, "bench_frames: %s\n", g.error().c_str());
    return 1;
  }
  const CameraModel& cam = g->camera();
  if (cam.width != kWidth || cam.height != kHeight) {
    std::fprintf(stderr, "bench_frames: the graph camera is %dx%d, not %dx%d\n", cam.width, cam.height, kWidth,
                 kHeight);
    return 1;
  }
  // Uninitialised on purpose: the kernel's read() fills it, so the program itself spends no
  // instructions per frame outside the pipeline.
  const std::size_t bytes = static_cast<std::size_t>(n) * kFrameBytes;
  std::unique_ptr<std::uint8_t[]> frames(new std::uint8_t[std::max<std::size_t>(bytes, 1)]);
  if (n > 0) {
    std::FILE* f = std::fopen(frames_path.c_str(), "rb");
    if (!f) {
      std::fprintf(stderr, "bench_frames: cannot open %s: %s\n", frames_path.c_str(), std::strerror(errno));
      return 1;
    }
    std::setvbuf(f, nullptr, _IONBF, 0);  // straight into `frames`
    const std::size_t got = std::fread(frames.get(), 1, bytes, f);
    std::fclose(f);
    if (got != bytes) {
      std::fprintf(stderr, "bench_frames: %s holds %zu whole frames, %d asked for\n", frames_path.c_str(),
                   got / kFrameBytes, n);
      return 1;
    }
  }

  PipelineOptions po;
  po.tracker.lag = lag;
  FramePipeline p(*g, po);
  TrackOutput o;
  Checksum sum;
  int committed = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < n; ++i) {
    FrameView v;
    v.format = PixelFormat::BGR24;
    v.width = kWidth, v.height = kHeight;
    v.planes[0] = frames.get() + static_cast<std::size_t>(i) * kFrameBytes;
    v.strides[0] = kWidth * 3;
    if (p.process(v, o)) sum.add(o), ++committed;
  }
  const auto t1 = std::chrono::steady_clock::now();
  while (p.flush(o)) sum.add(o), ++committed;
  const double ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
  const auto& c = p.tracker().counters();
  const double fr = c.frames ? static_cast<double>(c.frames) : 1.0;
  std::printf("graph %d nodes, kernel %s, lag %d, frames %d, committed %d, checksum %016llx\n", g->node_count(),
              matcher_kernel_name(), lag, n, committed, static_cast<unsigned long long>(sum.h));
  std::printf("candidates/frame %.1f, full dot products/frame %.1f, re-searches %llu, loop %.3f ms (%.3f ms/frame)\n",
              static_cast<double>(c.cascade.candidates) / fr, static_cast<double>(c.cascade.full) / fr,
              static_cast<unsigned long long>(c.researches), ms, n ? ms / n : 0.0);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 2 && std::strcmp(argv[1], "--make") == 0) {
    int n = 0;
    if (argc != 5 || !parse_int(argv[4], n)) return usage();
    return make(argv[2], argv[3], n);
  }
  int n = 0, lag = 12;
  if (argc != 4 && argc != 6) return usage();
  if (!parse_int(argv[3], n)) return usage();
  if (argc == 6 && (std::strcmp(argv[4], "--lag") != 0 || !parse_int(argv[5], lag))) return usage();
  return run(argv[1], argv[2], n, lag);
}
