// posegraph track: a recorded video or frame folder through the per-frame pipeline, written as
// BVH (one frame per input frame), optionally CSV and preview pictures. Needs OpenCV (video and
// image decoding); a build without it (a cross build) says so.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#if POSEGRAPH_HAVE_OPENCV
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#endif

#include "algo/offline/render.h"
#include "algo/track/frame_pipeline.h"
#include "cli/commands.h"
#include "cli/common.h"
#include "cli/frame_source.h"
#include "algo/vision/plate.h"

namespace posegraph::cli {
namespace fs = std::filesystem;

#if POSEGRAPH_HAVE_OPENCV
namespace {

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

// frame,node,score,status per output.
int write_csv(const std::string& path, const std::vector<TrackOutput>& outs) {
  return write_text_file(path, [&](std::FILE* f) {
    std::fprintf(f, "frame,node,score,status\n");
    for (const auto& x : outs)
      std::fprintf(f, "%lld,%u,%.4f,%s\n", static_cast<long long>(x.frame), x.node, score_to_double(x.score),
                   track_status_name(x.status));
  });
}

}  // namespace

int run_track(const TrackArgs& a) {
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
  po.tracker.mode = a.mode;
  FramePipeline pipe(*g, po);
  const CameraModel& cam = g->camera();
  CleanPlate plate;
  if (!a.plate.empty()) {
    auto p = CleanPlate::load(a.plate, cam.width, cam.height);
    if (!p) return fail(p.error());
    plate = std::move(p).value();
    pipe.segmenter().set_plate(&plate);
  }
  const BodyModel model(g->skeleton());
  SilhouetteRenderer renderer(model, cam);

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
        std::fprintf(stderr, "posegraph: warning: %s: frames are %dx%d, the graph's camera is %dx%d: resizing\n",
                     a.input.c_str(), frame.cols, frame.rows, cam.width, cam.height);
      warned = true;
      cv::resize(frame, sized, {cam.width, cam.height}, 0, 0, cv::INTER_AREA);
    } else {
      sized = frame;
    }
    if (!sized.isContinuous()) sized = sized.clone();
    TrackOutput o;
    const bool got = pipe.process(bgr_view(sized), o);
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

  const double fps = a.fps > 0 ? a.fps : (src.fps() > 0 ? src.fps() : 30.0);
  if (Status s = write_bvh(a.out, motion_of_outputs(*g, outs, 1.0 / fps)); !s) return fail(s.error());
  if (!a.csv.empty())
    if (int rc = write_csv(a.csv, outs); rc) return rc;
  int tracking = 0;
  for (const auto& x : outs) tracking += x.status == TrackStatus::Tracking;
  std::printf("tracked %zu frames in %.2f s (%.1f fps incl. decoding): %d tracking, %d other; wrote %s\n", outs.size(),
              secs, static_cast<double>(outs.size()) / secs, tracking, static_cast<int>(outs.size()) - tracking, a.out.c_str());
  return 0;
}
#else
// Built without OpenCV (a cross build for a board): no image or video files to read.
int run_track(const TrackArgs&) {
  return fail("this posegraph was built without OpenCV: `track` is not available; use a build with OpenCV");
}
#endif

Command add_track(CLI::App& app) {
  auto a = std::make_shared<TrackArgs>();
  const std::map<std::string, TrackMode> modes{
      {"path", TrackMode::Trimmed}, {"full", TrackMode::Full}, {"global", TrackMode::Global}};
  auto* cmd = app.add_subcommand("track", "Track a recorded video or frame folder with a graph");
  cmd->add_option("--graph", a->graph, "Graph file")->required()->check(CLI::ExistingFile);
  cmd->add_option("--input", a->input, "Video file or folder of PNG/JPEG frames (name order)")
      ->required()
      ->check(CLI::ExistingPath);
  cmd->add_option("--out", a->out, "BVH to write: one frame per input frame")->required();
  cmd->add_option("--csv", a->csv, "CSV to write: frame, node, score, status");
  cmd->add_option("--lag", a->lag, "Look-ahead frames L (0: greedy)")->capture_default_str()->check(CLI::Range(0, 120));
  cmd->add_option("--fps", a->fps, "Frame rate of the input (default: the video's, else 30)")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option_function<std::string>(
         "--mode", [a, modes](const std::string& m) { a->mode = modes.at(m); },
         "path (trimmed), full (every node) or global (no graph)")
      ->check(CLI::IsMember({"path", "full", "global"}))
      ->default_str("path");
  cmd->add_option("--plate", a->plate, "Clean plate of the empty scene (from `posegraph plate`)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--preview", a->preview, "Folder for preview pictures");
  cmd->add_option("--preview-every", a->preview_every, "Preview every N-th frame")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  return {cmd, [a] { return run_track(*a); }};
}

}  // namespace posegraph::cli
