// posegraph: the offline command line — build a posture graph from BVH motion capture, inspect
// it, render test clips, track recorded video, and measure accuracy.
#include <fnmatch.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <mutex>
#if POSEGRAPH_HAVE_OPENCV
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#endif
#include <string>
#include <thread>
#include <vector>

#include "algo/offline/evaluate.h"
#include "algo/mocap/motion_gen.h"
#include "algo/offline/build.h"
#include "algo/offline/clip_renderer.h"
#include "algo/track/frame_pipeline.h"

namespace fs = std::filesystem;
using namespace posegraph;

namespace {

constexpr int kExitUsage = 2;
// The generated training set of the demo and of `build --generated`.
constexpr unsigned kGeneratedSeeds = 4;
constexpr double kGeneratedSeconds = 5;
constexpr int kExitFail = 1;

int fail(const std::string& msg) {
  std::fprintf(stderr, "posegraph: error: %s\n", msg.c_str());
  return kExitFail;
}

// Progress on stderr, redrawn in place on a terminal, one line per stage otherwise.
class ProgressLine {
 public:
  void operator()(const char* stage, int done, int total) {
    const auto now = std::chrono::steady_clock::now();
    const bool finished = done >= total;
    if (!finished && now - last_ < std::chrono::milliseconds(200) && stage == stage_) return;
    last_ = now;
    stage_ = stage;
    if (tty_) {
      std::fprintf(stderr, "\r  %-10s %d/%d", stage, done, total);
      if (finished) std::fputc('\n', stderr);
    } else if (finished) {
      std::fprintf(stderr, "  %-10s %d/%d done\n", stage, done, total);
    }
  }

 private:
  bool tty_ = isatty(2) != 0;
  std::string stage_;
  std::chrono::steady_clock::time_point last_{};
};

std::vector<std::string> collect_bvh(const std::vector<std::string>& inputs, const std::vector<std::string>& exclude,
                                     std::string& err) {
  std::vector<std::string> files;
  for (const std::string& in : inputs) {
    std::error_code ec;
    if (fs::is_directory(in, ec)) {
      std::vector<std::string> found;
      for (const auto& e : fs::directory_iterator(in, ec))
        if (e.is_regular_file() && (e.path().extension() == ".bvh" || e.path().extension() == ".BVH"))
          found.push_back(e.path().string());
      std::sort(found.begin(), found.end());
      if (found.empty()) err = in + ": no .bvh files in this folder";
      files.insert(files.end(), found.begin(), found.end());
    } else if (fs::exists(in, ec)) {
      files.push_back(in);
    } else {
      err = in + ": no such file or folder";
    }
  }
  std::erase_if(files, [&](const std::string& f) {
    const std::string base = fs::path(f).filename().string();
    return std::any_of(exclude.begin(), exclude.end(),
                       [&](const std::string& pat) { return fnmatch(pat.c_str(), base.c_str(), 0) == 0; });
  });
  return files;
}

Result<std::vector<Motion>> read_clips(const std::vector<std::string>& files) {
  std::vector<Motion> clips;
  ProgressLine progress;
  for (std::size_t i = 0; i < files.size(); ++i) {
    Result<Motion> m = read_bvh(files[i]);
    if (!m) return Error{m.error()};
    clips.push_back(std::move(m).value());
    progress("reading", static_cast<int>(i + 1), static_cast<int>(files.size()));
  }
  return clips;
}

Result<CameraModel> camera_or_default(const std::string& path) {
  if (path.empty()) return CameraModel{};
  return load_camera(path);
}

// ---- build -----------------------------------------------------------------------------------

struct BuildArgs {
  std::vector<std::string> bvh, exclude;
  bool generated = false;
  std::string camera, out;
  BuildOptions opt;
  std::string canonical = "32x48";
};

bool parse_size(const std::string& s, CanonicalSize& out) {
  int w = 0, h = 0;
  if (std::sscanf(s.c_str(), "%dx%d", &w, &h) != 2 || w <= 0 || h <= 0 || w % 4 || h % 4) return false;
  out = {w, h};
  return true;
}

int print_build(const BuildReport& r, const std::string& out) {
  std::printf("graph %s: %d clips, %d postures -> %d nodes, %d edges, mean degree %.1f, %zu bytes (%zu per node), %.1f s\n",
              out.c_str(), r.clips, r.frames, r.nodes, r.edges, r.mean_degree, r.bytes,
              r.nodes ? r.bytes / static_cast<std::size_t>(r.nodes) : 0, r.seconds);
  return 0;
}

int run_build(BuildArgs& a) {
  if (!parse_size(a.canonical, a.opt.canonical)) return fail("--canonical must be WxH, multiples of 4, e.g. 32x48");
  auto cam = camera_or_default(a.camera);
  if (!cam) return fail(cam.error());
  std::vector<Motion> clips;
  if (a.generated) {
    if (!a.bvh.empty()) return fail("--generated and --bvh exclude each other");
    clips = generate_training_set(kGeneratedSeeds, kGeneratedSeconds);
  } else {
    if (a.bvh.empty()) return fail("--bvh is required (or --generated)");
    std::string err;
    const auto files = collect_bvh(a.bvh, a.exclude, err);
    if (!err.empty()) return fail(err);
    if (files.empty()) return fail("no BVH files to build from");
    auto read = read_clips(files);
    if (!read) return fail(read.error());
    clips = std::move(read).value();
  }
  ProgressLine progress;
  BuildReport rep;
  auto g = build_graph(clips, *cam, a.opt, std::ref(progress), &rep);
  if (!g) return fail(g.error());
  if (Status s = g->save(a.out); !s) return fail(s.error());
  return print_build(rep, a.out);
}

// ---- info / export-nodes --------------------------------------------------------------------------

int run_info(const std::string& path) {
  auto g = Graph::load(path);
  if (!g) return fail(g.error());
  const auto& m = g->meta();
  const auto& c = g->camera();
  std::printf("graph:          %s (format version %u)\n", path.c_str(), kGraphVersion);
  std::printf("nodes:          %d (T-pose node %u)\n", g->node_count(), m.tpose_node);
  std::printf("edges:          %d (mean degree %.2f)\n", g->edge_count(), 2.0 * g->edge_count() / g->node_count());
  std::printf("size:           %zu bytes, %zu bytes per node\n", g->bytes().size(), g->bytes_per_node());
  std::printf("canonical:      %dx%d distance images\n", g->canonical().width, g->canonical().height);
  std::printf("skeleton:       %zu joints, %d channels, root %s\n", g->skeleton().joints.size(),
              g->skeleton().channel_count, g->skeleton().joints[0].name.c_str());
  std::printf("source:         %u clips, %u postures at %.1f fps, scale %.6f m/unit\n", m.source_clips, m.source_frames,
              m.fps, m.scale);
  std::printf("thresholds:     node %.3f m, edge %.3f m\n", m.node_threshold, m.edge_threshold);
  std::printf("camera:         %dx%d, fov_y %.1f deg, position [%.2f, %.2f, %.2f], look_at [%.2f, %.2f, %.2f]\n", c.width,
              c.height, c.fov_y_deg, c.position.x, c.position.y, c.position.z, c.look_at.x, c.look_at.y, c.look_at.z);
  return 0;
}

Motion motion_of_nodes(const Graph& g, const std::vector<std::uint32_t>& nodes, double frame_time) {
  Motion m;
  m.skeleton = g.skeleton();
  m.frame_time = frame_time;
  m.values.reserve(nodes.size() * static_cast<std::size_t>(m.skeleton.channel_count));
  for (std::uint32_t v : nodes) {
    const auto c = g.channels(static_cast<int>(v));
    m.values.insert(m.values.end(), c.begin(), c.end());
  }
  return m;
}

int run_export(const std::string& path, const std::string& out) {
  auto g = Graph::load(path);
  if (!g) return fail(g.error());
  std::vector<std::uint32_t> all(static_cast<std::size_t>(g->node_count()));
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<std::uint32_t>(i);
  if (Status s = write_bvh(out, motion_of_nodes(*g, all, 1.0 / std::max(1.0, g->meta().fps))); !s) return fail(s.error());
  std::printf("wrote %d frames (frame i = node i) to %s\n", g->node_count(), out.c_str());
  return 0;
}

struct TrackArgs {
  std::string graph, input, out, csv, preview, mode = "path";
  int lag = 12, preview_every = 1;
  double fps = 0;
};

#if POSEGRAPH_HAVE_OPENCV
// ---- render -----------------------------------------------------------------------------------

int render_clip(const Motion& clip, const CameraModel& cam, double scale, int every, const std::string& out, unsigned seed) {
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) return fail(out + ": cannot create folder: " + ec.message());
  ClipRenderer renderer(clip.skeleton, cam, scale);
  ProgressLine progress;
  int written = 0;
  const int total = (clip.frame_count() + every - 1) / every;
  for (int f = 0; f < clip.frame_count(); f += every) {
    const Image8& bgr = renderer.render(clip.frame(f), seed + static_cast<unsigned>(f));
    char name[32];
    std::snprintf(name, sizeof name, "frame_%05d.png", written);
    const cv::Mat m(bgr.height, bgr.width, CV_8UC3, const_cast<std::uint8_t*>(bgr.data.data()));
    if (!cv::imwrite((fs::path(out) / name).string(), m)) return fail(out + "/" + name + ": cannot write");
    progress("rendering", ++written, total);
  }
  std::printf("wrote %d frames to %s\n", written, out.c_str());
  return 0;
}

// ---- track -----------------------------------------------------------------------------------

// Frames from a video file or a folder of images (name order), converted to the graph's size.
class FrameSource {
 public:
  Status open(const std::string& input) {
    std::error_code ec;
    if (fs::is_directory(input, ec)) {
      for (const auto& e : fs::directory_iterator(input, ec)) {
        std::string ext = e.path().extension().string();
        std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
        if (ext == ".png" || ext == ".jpg" || ext == ".jpeg") files_.push_back(e.path().string());
      }
      std::sort(files_.begin(), files_.end());
      if (files_.empty()) return Error{input + ": no PNG or JPEG frames in this folder"};
      return {};
    }
    if (!fs::exists(input, ec)) return Error{input + ": no such file or folder"};
    if (!cap_.open(input)) return Error{input + ": OpenCV cannot open this video"};
    video_ = true;
    return {};
  }
  double fps() { return video_ ? cap_.get(cv::CAP_PROP_FPS) : 0; }
  // Returns false at the end; err is set when a frame cannot be read.
  bool next(cv::Mat& frame, std::string& err) {
    if (video_) return cap_.read(frame);
    if (i_ >= files_.size()) return false;
    frame = cv::imread(files_[i_], cv::IMREAD_COLOR);
    if (frame.empty()) err = files_[i_] + ": cannot decode image";
    ++i_;
    return !frame.empty();
  }
  std::size_t count() const { return video_ ? 0 : files_.size(); }

 private:
  cv::VideoCapture cap_;
  bool video_ = false;
  std::vector<std::string> files_;
  std::size_t i_ = 0;
};


cv::Mat to_mat(const Image8& img) {
  return cv::Mat(img.height, img.width, img.channels == 3 ? CV_8UC3 : CV_8UC1, const_cast<std::uint8_t*>(img.data.data()));
}

// Input | extracted silhouette | matched node's silhouette | skeleton over the input.
void write_preview(const std::string& dir, std::int64_t index, const cv::Mat& input, const Silhouette& sil, bool person,
                   const Graph& g, const TrackOutput& o, SilhouetteRenderer& renderer) {
  const CameraModel& cam = g.camera();
  const Skeleton& skel = g.skeleton();
  std::vector<Vec3> pts(2 * skel.joints.size());
  std::vector<double> frame(g.channels(0).size());
  const auto c = g.channels(static_cast<int>(o.node));
  std::copy(c.begin(), c.end(), frame.begin());
  pose_points(skel, frame, g.meta().scale, pts);
  Image8 node_mask(cam.width, cam.height, 1);
  renderer.render(pts, node_mask);
  cv::Mat sil_bgr, node_bgr, skel_bgr = input.clone();
  cv::cvtColor(person ? to_mat(sil.mask) : cv::Mat::zeros(cam.height, cam.width, CV_8UC1), sil_bgr, cv::COLOR_GRAY2BGR);
  cv::cvtColor(to_mat(node_mask), node_bgr, cv::COLOR_GRAY2BGR);
  // Draw the matched pose, placed over the input silhouette's box.
  const Projector proj(cam);
  std::vector<cv::Point> px(skel.joints.size());
  for (std::size_t j = 0; j < skel.joints.size(); ++j) {
    double x = 0, y = 0, d = 0;
    proj.project(pts[j], x, y, d);
    px[j] = {static_cast<int>(x), static_cast<int>(y)};
  }
  const Rect nb = mask_bounds(node_mask);
  if (person && !nb.empty()) {
    for (auto& p : px) {
      p.x = static_cast<int>(sil.box.x + (p.x - nb.x) * double(sil.box.width) / nb.width);
      p.y = static_cast<int>(sil.box.y + (p.y - nb.y) * double(sil.box.height) / nb.height);
    }
  }
  for (std::size_t j = 1; j < skel.joints.size(); ++j)
    cv::line(skel_bgr, px[j], px[static_cast<std::size_t>(skel.joints[j].parent)], {0, 0, 255}, 2, cv::LINE_AA);
  for (const auto& p : px) cv::circle(skel_bgr, p, 3, {255, 255, 0}, -1, cv::LINE_AA);
  if (person) cv::rectangle(sil_bgr, {sil.box.x, sil.box.y, sil.box.width, sil.box.height}, {0, 200, 255}, 1);
  cv::Mat row;
  cv::hconcat(std::vector<cv::Mat>{input, sil_bgr, node_bgr, skel_bgr}, row);
  cv::Mat small;
  cv::resize(row, small, {}, 0.5, 0.5, cv::INTER_AREA);
  char text[160];
  std::snprintf(text, sizeof text, "frame %lld  node %u  score %.3f  %s", static_cast<long long>(o.frame), o.node,
                score_to_double(o.score), track_status_name(o.status));
  cv::putText(small, text, {8, 18}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {255, 255, 255}, 1, cv::LINE_AA);
  char name[32];
  std::snprintf(name, sizeof name, "preview_%05lld.jpg", static_cast<long long>(index));
  cv::imwrite((fs::path(dir) / name).string(), small);
}

int run_track(TrackArgs& a) {
  auto g = Graph::load(a.graph);
  if (!g) return fail(g.error());
  FrameSource src;
  if (Status s = src.open(a.input); !s) return fail(s.error());
  if (!a.preview.empty()) {
    std::error_code ec;
    fs::create_directories(a.preview, ec);
    if (ec) return fail(a.preview + ": cannot create folder: " + ec.message());
  }
  PipelineOptions po;
  po.tracker.lag = a.lag;
  if (a.mode == "global") po.tracker.mode = TrackMode::Global;
  else if (a.mode == "full") po.tracker.mode = TrackMode::Full;
  else if (a.mode != "path") return fail("--mode must be path, full or global");
  FramePipeline pipe(*g, po);
  const CameraModel& cam = g->camera();
  const BodyModel model(g->skeleton());
  SilhouetteRenderer renderer(model, cam);

  std::vector<std::uint32_t> nodes;
  std::vector<TrackOutput> outs;
  // The preview needs the input frame and silhouette of the frame being committed, which is
  // `lag` frames old: keep that many in a small ring.
  const int lag = pipe.tracker().lag();
  std::vector<cv::Mat> ring_in(static_cast<std::size_t>(lag + 1));
  std::vector<Silhouette> ring_sil(static_cast<std::size_t>(lag + 1));
  std::vector<char> ring_person(static_cast<std::size_t>(lag + 1));
  auto emit = [&](const TrackOutput& o) {
    outs.push_back(o);
    if (!a.preview.empty() && o.frame % a.preview_every == 0) {
      const std::size_t k = static_cast<std::size_t>(o.frame % (lag + 1));
      write_preview(a.preview, o.frame, ring_in[k], ring_sil[k], ring_person[k], *g, o, renderer);
    }
  };
  cv::Mat frame, sized;
  std::string err;
  std::int64_t index = 0;
  bool warned = false;
  ProgressLine progress;
  const auto t0 = std::chrono::steady_clock::now();
  while (src.next(frame, err)) {
    if (frame.cols != cam.width || frame.rows != cam.height) {
      if (!warned)
        std::fprintf(stderr, "posegraph: warning: frames are %dx%d, the graph's camera is %dx%d: resizing\n",
                     frame.cols, frame.rows, cam.width, cam.height);
      warned = true;
      cv::resize(frame, sized, {cam.width, cam.height}, 0, 0, cv::INTER_AREA);
    } else {
      sized = frame;
    }
    if (!sized.isContinuous()) sized = sized.clone();
    FrameView v;
    v.format = PixelFormat::BGR24;
    v.width = sized.cols, v.height = sized.rows;
    v.planes[0] = sized.data;
    v.strides[0] = static_cast<int>(sized.step);
    TrackOutput o;
    const bool got = pipe.process(v, o);
    if (!a.preview.empty()) {
      const std::size_t k = static_cast<std::size_t>(index % (lag + 1));
      ring_in[k] = sized.clone();
      ring_sil[k] = pipe.silhouette();
      ring_person[k] = pipe.person();
    }
    if (got) emit(o);
    ++index;
    if (src.count()) progress("tracking", static_cast<int>(index), static_cast<int>(src.count()));
  }
  if (!err.empty()) return fail(err);
  TrackOutput o;
  while (pipe.flush(o)) emit(o);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (outs.empty()) return fail(a.input + ": no frames");

  for (const auto& x : outs) nodes.push_back(x.node);
  const double fps = a.fps > 0 ? a.fps : (src.fps() > 0 ? src.fps() : 30.0);
  if (Status s = write_bvh(a.out, motion_of_nodes(*g, nodes, 1.0 / fps)); !s) return fail(s.error());
  if (!a.csv.empty()) {
    const std::string tmp = a.csv + ".tmp";
    std::FILE* f = std::fopen(tmp.c_str(), "w");
    if (!f) return fail(tmp + ": cannot create");
    std::fprintf(f, "frame,node,score,status\n");
    for (const auto& x : outs)
      std::fprintf(f, "%lld,%u,%.4f,%s\n", static_cast<long long>(x.frame), x.node, score_to_double(x.score),
                   track_status_name(x.status));
    if (std::fclose(f) != 0 || std::rename(tmp.c_str(), a.csv.c_str()) != 0) return fail(a.csv + ": cannot write");
  }
  int tracking = 0;
  for (const auto& x : outs) tracking += x.status == TrackStatus::Tracking;
  std::printf("tracked %zu frames in %.2f s (%.1f fps incl. decoding): %d tracking, %d other; wrote %s\n", outs.size(),
              secs, static_cast<double>(outs.size()) / secs, tracking, static_cast<int>(outs.size()) - tracking, a.out.c_str());
  return 0;
}

#else
// Built without OpenCV (a cross build for a board): no image or video files to read or write.
int render_clip(const Motion&, const CameraModel&, double, int, const std::string&, unsigned) {
  return fail("this posegraph was built without OpenCV: `render` (and the demo) are not available");
}
int run_track(TrackArgs&) {
  return fail("this posegraph was built without OpenCV: `track` is not available; use a build with OpenCV");
}
#endif

// ---- eval -------------------------------------------------------------------------------------

struct EvalArgs {
  std::string graph, camera;
  std::vector<std::string> bvh, exclude;
  int lag = 12;
  double fps = 30;
  bool no_full = false;
  double girth = 1, limbs = 1, heading = 0, turn = 0, appearance = 1;
  unsigned colours = 0;
  bool no_twins = false;
};

int print_eval(const std::vector<ClipEval>& rows) {
  std::printf("%-16s %6s %9s %9s %9s %9s %9s %9s %8s %8s %8s\n", "clip", "frames", "path_mm", "greedy", "global", "oracle",
              "single", "path/orc", "trim!=full", "head!", "grd_hd!");
  ClipEval tot;
  double w = 0;
  for (const auto& r : rows) {
    std::printf("%-16s %6d %9.1f %9.1f %9.1f %9.1f %9.1f %9.2f %7.1f%% %7.1f%% %7.1f%%\n", r.name.c_str(), r.frames, r.path_mm,
                r.greedy_mm, r.global_mm, r.oracle_mm, r.single_mm, r.path_mm / r.oracle_mm,
                100.0 * r.trimmed_differs / r.frames, 100.0 * r.heading_wrong / r.frames,
                100.0 * r.greedy_heading_wrong / r.frames);
    const double f = r.frames;
    tot.path_mm += r.path_mm * f, tot.greedy_mm += r.greedy_mm * f, tot.global_mm += r.global_mm * f;
    tot.oracle_mm += r.oracle_mm * f, tot.single_mm += r.single_mm * f;
    tot.trimmed_differs += r.trimmed_differs, tot.frames += r.frames;
    tot.heading_wrong += r.heading_wrong, tot.greedy_heading_wrong += r.greedy_heading_wrong;
    w += f;
  }
  if (w > 0)
    std::printf("%-16s %6d %9.1f %9.1f %9.1f %9.1f %9.1f %9.2f %7.1f%% %7.1f%% %7.1f%%\n", "overall", tot.frames, tot.path_mm / w,
                tot.greedy_mm / w, tot.global_mm / w, tot.oracle_mm / w, tot.single_mm / w, tot.path_mm / tot.oracle_mm,
                100.0 * tot.trimmed_differs / tot.frames, 100.0 * tot.heading_wrong / tot.frames,
                100.0 * tot.greedy_heading_wrong / tot.frames);
  return 0;
}

std::vector<ClipEval> eval_parallel(const Graph& g, const std::vector<Motion>& clips, const std::vector<std::string>& names,
                                    const EvalOptions& opt, std::string& err) {
  std::vector<ClipEval> rows(clips.size());
  std::atomic<std::size_t> next{0}, done{0};
  std::mutex mu;
  ProgressLine progress;
  auto work = [&] {
    for (std::size_t i; (i = next++) < clips.size();) {
      auto r = evaluate_clip(g, clips[i], names[i], opt);
      std::lock_guard lock(mu);
      if (!r) err = r.error();
      else rows[i] = r.value();
      progress("evaluating", static_cast<int>(++done), static_cast<int>(clips.size()));
    }
  };
  std::vector<std::thread> pool;
  const unsigned threads = std::max(1u, std::min<unsigned>(std::thread::hardware_concurrency(), 8));
  for (unsigned t = 0; t < threads; ++t) pool.emplace_back(work);
  for (auto& t : pool) t.join();
  return rows;
}

int run_eval(EvalArgs& a) {
  auto g = Graph::load(a.graph);
  if (!g) return fail(g.error());
  CameraModel cam = g->camera();
  if (!a.camera.empty()) {
    auto c = load_camera(a.camera);
    if (!c) return fail(c.error());
    cam = *c;
  }
  std::string err;
  const auto files = collect_bvh(a.bvh, a.exclude, err);
  if (!err.empty()) return fail(err);
  if (files.empty()) return fail("no BVH clips to evaluate");
  auto clips = read_clips(files);
  if (!clips) return fail(clips.error());
  std::vector<std::string> names;
  for (const auto& f : files) names.push_back(fs::path(f).stem().string());
  EvalOptions opt;
  opt.fps = a.fps;
  opt.tracker.lag = a.lag;
  opt.camera = &cam;
  opt.compare_full = !a.no_full;
  opt.build.girth = a.girth, opt.build.limbs = a.limbs;
  opt.screen.palette = palette_from_seed(a.colours);
  opt.heading_deg = a.heading, opt.turn_deg = a.turn;
  opt.tracker.appearance.weight = static_cast<Score>(std::lround(a.appearance * kScoreOne));
  opt.tracker.twins = !a.no_twins;
  auto rows = eval_parallel(*g, *clips, names, opt, err);
  if (!err.empty()) return fail(err);
  return print_eval(rows);
}

// ---- demo -------------------------------------------------------------------------------------

// The embedded default: everything from generated motions, no data or hardware needed.
int run_demo(const std::string& out_dir) {
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) return fail(out_dir + ": cannot create folder: " + ec.message());
  std::printf("posegraph demo: generated motions -> graph -> rendered clip -> tracking -> accuracy\n");
  const std::vector<Motion> train = generate_training_set(kGeneratedSeeds, kGeneratedSeconds);
  const CameraModel cam;
  BuildOptions bo;
  bo.node_threshold = 0.25;
  bo.edge_threshold = 0.6;
  ProgressLine progress;
  BuildReport rep;
  auto g = build_graph(train, cam, bo, std::ref(progress), &rep);
  if (!g) return fail(g.error());
  const std::string graph_path = (fs::path(out_dir) / "demo.pgraph").string();
  if (Status s = g->save(graph_path); !s) return fail(s.error());
  print_build(rep, graph_path);

  GenOptions test;
  test.seed = 99;  // a different performance of the same kinds of motion
  const Motion demo = generate_demo_motion(test);
  const std::string clip_path = (fs::path(out_dir) / "demo_clip.bvh").string();
  if (Status s = write_bvh(clip_path, demo); !s) return fail(s.error());
  Motion at30 = demo;  // render the clip at the graph's rate
  at30.values.clear();
  for (int f = 0; f < demo.frame_count(); f += 4)
    at30.values.insert(at30.values.end(), demo.frame(f).begin(), demo.frame(f).end());
  at30.frame_time = demo.frame_time * 4;
  const std::string frames_dir = (fs::path(out_dir) / "demo_frames").string();
  if (int rc = render_clip(at30, cam, bo.scale, 1, frames_dir, 7); rc) return rc;

  TrackArgs ta;
  ta.graph = graph_path;
  ta.input = frames_dir;
  ta.out = (fs::path(out_dir) / "tracked.bvh").string();
  ta.csv = (fs::path(out_dir) / "tracked.csv").string();
  ta.preview = (fs::path(out_dir) / "preview").string();
  ta.preview_every = 10;
  ta.fps = 30;
  if (int rc = run_track(ta); rc) return rc;

  EvalOptions eo;
  std::vector<std::string> names{"demo_clip"};
  std::string err;
  auto rows = eval_parallel(*g, {demo}, names, eo, err);
  if (!err.empty()) return fail(err);
  print_eval(rows);
  std::printf("outputs in %s: demo.pgraph, demo_clip.bvh, demo_frames/, tracked.bvh, tracked.csv, preview/\n",
              out_dir.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"posegraph: markerless motion capture with a posture graph (offline tools)"};
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all", "Help for every subcommand");

  BuildArgs ba;
  auto* build = app.add_subcommand("build", "Build a posture graph from BVH motion capture");
  build->add_option("--bvh", ba.bvh, "BVH files or folders of .bvh files");
  build->add_flag("--generated", ba.generated,
                  "Build from the project's generated motions instead (no data needed; use with "
                  "--node-threshold 0.25 --edge-threshold 0.6)");
  build->add_option("--exclude", ba.exclude, "File-name patterns to leave out, e.g. '08_*'");
  build->add_option("--camera", ba.camera, "Camera file (TOML); default: 640x480, 45 deg, at [0,1,4]");
  build->add_option("--out", ba.out, "Graph file to write")->required();
  build->add_option("--scale", ba.opt.scale, "Metres per BVH unit")->capture_default_str()->check(CLI::PositiveNumber);
  build->add_option("--fps", ba.opt.fps, "Sample the clips at this rate (0: every frame)")->capture_default_str();
  build->add_option("--node-threshold", ba.opt.node_threshold, "Thinning threshold, metres")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  build->add_option("--edge-threshold", ba.opt.edge_threshold, "Edge threshold, metres")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  build->add_option("--max-degree", ba.opt.max_degree,
                    "Keep each node's k nearest neighbours within the edge threshold, plus temporal edges (0: all)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  build->add_option("--canonical", ba.canonical, "Canonical distance-image size WxH")->capture_default_str();
  build->add_option("--threads", ba.opt.threads, "Rendering threads (0: all cores)")->capture_default_str();

  std::string info_path;
  auto* info = app.add_subcommand("info", "Describe a graph file");
  info->add_option("GRAPH", info_path, "Graph file")->required();

  std::string ex_graph, ex_out;
  auto* exp = app.add_subcommand("export-nodes", "Write one BVH frame per node (frame i = node i)");
  exp->add_option("GRAPH", ex_graph, "Graph file")->required();
  exp->add_option("--out", ex_out, "BVH file to write")->required();

  std::string r_clip, r_camera, r_out;
  int r_every = 1;
  double r_scale = kCmuMetresPerUnit;
  auto* render = app.add_subcommand("render", "Render green-screen PNG frames of a clip");
  render->add_option("CLIP", r_clip, "BVH clip")->required();
  render->add_option("--camera", r_camera, "Camera file (TOML)");
  render->add_option("--out", r_out, "Output folder")->required();
  render->add_option("--every", r_every, "Render every K-th frame")->capture_default_str()->check(CLI::PositiveNumber);
  render->add_option("--scale", r_scale, "Metres per BVH unit")->capture_default_str()->check(CLI::PositiveNumber);

  TrackArgs ta;
  auto* track = app.add_subcommand("track", "Track a recorded video or frame folder with a graph");
  track->add_option("--graph", ta.graph, "Graph file")->required();
  track->add_option("--input", ta.input, "Video file or folder of PNG/JPEG frames (name order)")->required();
  track->add_option("--out", ta.out, "BVH to write: one frame per input frame")->required();
  track->add_option("--csv", ta.csv, "CSV to write: frame, node, score, status");
  track->add_option("--lag", ta.lag, "Look-ahead frames L (0: greedy)")->capture_default_str()->check(CLI::Range(0, 120));
  track->add_option("--fps", ta.fps, "Frame rate of the input (default: the video's, else 30)");
  track->add_option("--mode", ta.mode, "path (trimmed), full (every node) or global (no graph)")->capture_default_str();
  track->add_option("--preview", ta.preview, "Folder for preview pictures");
  track->add_option("--preview-every", ta.preview_every, "Preview every N-th frame")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);

  EvalArgs ea;
  auto* eval = app.add_subcommand("eval", "Render clips, track them and report MPJPE against the truth");
  eval->add_option("--graph", ea.graph, "Graph file")->required();
  eval->add_option("--camera", ea.camera, "Camera file (TOML); default: the graph's");
  eval->add_option("--bvh", ea.bvh, "BVH clips or folders")->required();
  eval->add_option("--exclude", ea.exclude, "File-name patterns to leave out");
  eval->add_option("--lag", ea.lag, "Look-ahead frames L")->capture_default_str()->check(CLI::Range(0, 120));
  eval->add_option("--fps", ea.fps, "Render the clips at this rate")->capture_default_str();
  eval->add_flag("--no-full", ea.no_full, "Skip the every-node comparison run");
  eval->add_option("--girth", ea.girth, "Render a body this much broader (capsule radii)")->capture_default_str()->check(CLI::Range(0.5, 2.0));
  eval->add_option("--limbs", ea.limbs, "Render arms and legs this much longer")->capture_default_str()->check(CLI::Range(0.5, 2.0));
  eval->add_option("--colours", ea.colours, "Clothing, skin and hair colours from this seed (0: the default)");
  eval->add_option("--heading", ea.heading, "Turn the clip about the vertical by this many degrees (180: facing away)")->capture_default_str();
  eval->add_option("--turn", ea.turn, "... and turn it by this many degrees more over one second mid-clip")->capture_default_str();
  eval->add_option("--appearance", ea.appearance, "Weight of the colour cue against the silhouette (0: off)")->capture_default_str()->check(CLI::Range(0.0, 8.0));
  eval->add_flag("--no-twins", ea.no_twins, "Leave the hypotheses' heading and mirror twins out of the candidates");

  std::string demo_out = "posegraph-demo";
  auto* demo = app.add_subcommand("demo", "The embedded default: generated motions, graph, clip, tracking, accuracy");
  demo->add_option("--out", demo_out, "Output folder")->capture_default_str();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : kExitUsage;
  }
  try {
    if (*build) return run_build(ba);
    if (*info) return run_info(info_path);
    if (*exp) return run_export(ex_graph, ex_out);
    if (*render) {
      auto m = read_bvh(r_clip);
      if (!m) return fail(m.error());
      auto cam = camera_or_default(r_camera);
      if (!cam) return fail(cam.error());
      return render_clip(*m, *cam, r_scale, r_every, r_out, 1);
    }
    if (*track) return run_track(ta);
    if (*eval) return run_eval(ea);
    if (*demo) return run_demo(demo_out);
  } catch (const std::exception& e) {  // e.g. out of memory or an OpenCV failure
    return fail(e.what());
  }
  return kExitUsage;
}
