// posegraph eval: render BVH clips, track them and report MPJPE against the truth.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <mutex>
#include <thread>

#include "cli/commands.h"
#include "cli/common.h"

namespace posegraph::cli {
namespace fs = std::filesystem;

int print_eval(const std::vector<ClipEval>& rows) {
  std::printf("%-16s %6s %9s %9s %9s %9s %9s %9s %8s %8s %8s %9s\n", "clip", "frames", "path_mm", "greedy", "global", "oracle",
              "single", "path/orc", "trim!=full", "head!", "grd_hd!", "blend_mm");
  ClipEval tot;
  double w = 0;
  for (const auto& r : rows) {
    std::printf("%-16s %6d %9.1f %9.1f %9.1f %9.1f %9.1f %9.2f %7.1f%% %7.1f%% %7.1f%% %9.1f\n", r.name.c_str(), r.frames,
                r.path_mm, r.greedy_mm, r.global_mm, r.oracle_mm, r.single_mm, r.path_mm / r.oracle_mm,
                100.0 * r.trimmed_differs / r.frames, 100.0 * r.heading_wrong / r.frames,
                100.0 * r.greedy_heading_wrong / r.frames, r.blend_mm);
    const double f = r.frames;
    tot.path_mm += r.path_mm * f, tot.blend_mm += r.blend_mm * f, tot.greedy_mm += r.greedy_mm * f, tot.global_mm += r.global_mm * f;
    tot.oracle_mm += r.oracle_mm * f, tot.single_mm += r.single_mm * f;
    tot.trimmed_differs += r.trimmed_differs, tot.frames += r.frames;
    tot.heading_wrong += r.heading_wrong, tot.greedy_heading_wrong += r.greedy_heading_wrong;
    w += f;
  }
  if (w > 0)
    std::printf("%-16s %6d %9.1f %9.1f %9.1f %9.1f %9.1f %9.2f %7.1f%% %7.1f%% %7.1f%% %9.1f\n", "overall", tot.frames,
                tot.path_mm / w, tot.greedy_mm / w, tot.global_mm / w, tot.oracle_mm / w, tot.single_mm / w,
                tot.path_mm / tot.oracle_mm, 100.0 * tot.trimmed_differs / tot.frames,
                100.0 * tot.heading_wrong / tot.frames, 100.0 * tot.greedy_heading_wrong / tot.frames, tot.blend_mm / w);
  return 0;
}

std::vector<ClipEval> eval_parallel(const Graph& g, const std::vector<Motion>& clips,
                                    const std::vector<std::string>& names, const EvalOptions& opt, std::string& err) {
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

namespace {

struct EvalArgs {
  std::string graph, camera, trace;
  std::vector<std::string> bvh, exclude;
  int lag = 12;
  double fps = 30;
  bool no_full = false;
  double girth = 1, limbs = 1, heading = 0, turn = 0, appearance = score_to_double(AppearanceOptions{}.weight),
         facing = score_to_double(AppearanceOptions{}.facing_weight),
         absent_head = score_to_double(AppearanceOptions{}.absent_head),
         turn_cost = score_to_double(TrackerOptions{}.turn_cost);
  unsigned colours = 0;
  bool no_twins = false;
  int head_weight = AppearanceOptions{}.head_weight;
  bool excess_cost = AppearanceOptions{}.excess_cost;
  bool assume_facing = false;
  int blend = TrackerOptions{}.blend;
  double blend_window = score_to_double(TrackerOptions{}.blend_window);
  double blend_widen = score_to_double(TrackerOptions{}.blend_widen);
  int temporal = TrackerOptions{}.temporal;
  bool temporal_nodes = !TrackerOptions{}.temporal_candidates;
};

// One row per clip and frame.
int write_trace(const std::string& path, const std::vector<ClipEval>& rows) {
  return write_text_file(path, [&](std::FILE* f) {
    std::fprintf(f, "clip,frame,node,truth_heading,path_heading,heading_wrong,path_mm,single_mm,oracle_mm,swap_mm,blend_mm\n");
    for (const auto& r : rows)
      for (std::size_t i = 0; i < r.trace.size(); ++i) {
        const EvalFrame& e = r.trace[i];
        std::fprintf(f, "%s,%zu,%u,%.1f,%.1f,%d,%.1f,%.1f,%.1f,%.1f,%.1f\n", r.name.c_str(), i, e.node, e.truth_heading,
                     e.path_heading, e.heading_wrong ? 1 : 0, e.path_mm, e.single_mm, e.oracle_mm, e.swap_mm, e.blend_mm);
      }
  });
}

int run_eval(const EvalArgs& a) {
  auto g = Graph::load(a.graph);
  if (!g) return fail(g.error());
  CameraModel cam = g->camera();
  if (!a.camera.empty()) {
    auto c = load_camera(a.camera);
    if (!c) return fail(c.error());
    cam = *c;
    if (cam.width != g->camera().width || cam.height != g->camera().height)
      return fail(a.camera + ": the camera's image size " + std::to_string(cam.width) + "x" + std::to_string(cam.height) +
                  " differs from the graph's, " + std::to_string(g->camera().width) + "x" +
                  std::to_string(g->camera().height) + " (" + a.graph + ")");
  }
  std::vector<std::string> files;
  auto clips = read_clips(a.bvh, a.exclude, files);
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
  opt.tracker.appearance.facing_weight = static_cast<Score>(std::lround(a.facing * kScoreOne));
  opt.tracker.appearance.absent_head = static_cast<Score>(std::lround(a.absent_head * kScoreOne));
  opt.tracker.turn_cost = static_cast<Score>(std::lround(a.turn_cost * kScoreOne));
  opt.tracker.appearance.head_weight = a.head_weight;
  opt.tracker.appearance.excess_cost = a.excess_cost;
  opt.tracker.twins = !a.no_twins;
  opt.tracker.blend = a.blend;
  opt.tracker.blend_window = static_cast<Score>(std::lround(a.blend_window * kScoreOne));
  opt.tracker.blend_widen = static_cast<Score>(std::lround(a.blend_widen * kScoreOne));
  opt.tracker.temporal = a.temporal;
  opt.tracker.temporal_candidates = !a.temporal_nodes;
  opt.tracker.open_heading = !a.assume_facing;
  opt.trace = !a.trace.empty();
  std::string err;
  auto rows = eval_parallel(*g, *clips, names, opt, err);
  if (!err.empty()) return fail(err);
  if (opt.trace && write_trace(a.trace, rows) != 0) return 1;
  return print_eval(rows);
}

}  // namespace

Command add_eval(CLI::App& app) {
  auto a = std::make_shared<EvalArgs>();
  auto* cmd = app.add_subcommand("eval", "Render clips, track them and report MPJPE against the truth");
  cmd->add_option("--graph", a->graph, "Graph file")->required()->check(CLI::ExistingFile);
  cmd->add_option("--camera", a->camera, "Camera file (TOML); default: the graph's")->check(CLI::ExistingFile);
  cmd->add_option("--bvh", a->bvh, "BVH clips or folders")->required()->check(CLI::ExistingPath);
  cmd->add_option("--exclude", a->exclude, "File-name patterns to leave out");
  cmd->add_option("--lag", a->lag, "Look-ahead frames L")->capture_default_str()->check(CLI::Range(0, 120));
  cmd->add_option("--fps", a->fps, "Render the clips at this rate (0: every frame)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_flag("--no-full", a->no_full, "Skip the every-node comparison run");
  cmd->add_option("--blend", a->blend,
                  "Output pose: blend of this many best candidates facing the committed node's way (1: the node; "
                  "column blend_mm)")
      ->capture_default_str()
      ->check(CLI::Range(1, kMaxBlend));
  cmd->add_option("--blend-window", a->blend_window, "... of those scoring within this of the best")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 2.0));
  cmd->add_option("--blend-widen", a->blend_widen,
                  "... or within this times (1 - the best score) where that is more: wider where no node fits well "
                  "(0: a fixed window)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 8.0));
  cmd->add_option("--temporal", a->temporal,
                  "... and over this many frames before and after the committed one (at most the lag; 0: that "
                  "frame only)")
      ->capture_default_str()
      ->check(CLI::Range(0, kMaxTemporal));
  cmd->add_flag("--temporal-nodes", a->temporal_nodes,
                "The other frames contribute their path node, not their candidate blend");
  cmd->add_option("--trace", a->trace,
                  "Write the path's frames against the truth to this CSV (heading, error, best single node, "
                  "oracle, left/right swap)");
  cmd->add_option("--girth", a->girth, "Render a body this much broader (capsule radii)")
      ->capture_default_str()
      ->check(CLI::Range(0.5, 2.0));
  cmd->add_option("--limbs", a->limbs, "Render arms and legs this much longer")
      ->capture_default_str()
      ->check(CLI::Range(0.5, 2.0));
  cmd->add_option("--colours", a->colours, "Clothing, skin and hair colours from this seed (0: the default)")
      ->capture_default_str();
  cmd->add_option("--heading", a->heading, "Turn the clip about the vertical by this many degrees (180: facing away)")
      ->capture_default_str();
  cmd->add_option("--turn", a->turn, "... and turn it by this many degrees more over one second mid-clip")
      ->capture_default_str();
  cmd->add_option("--appearance", a->appearance, "Weight of the colour cue against the silhouette (0: off)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 8.0));
  cmd->add_option("--facing", a->facing, "Weight of the facing cue (skin or hair under the head labels; 0: off)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 8.0));
  cmd->add_option("--absent-head", a->absent_head,
                  "How wrong the facing cue counts each head sample a node lacks below its floor of 8 (0: not at all)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--turn-cost", a->turn_cost, "What the path pays for turning round in one step (0: nothing)")
      ->capture_default_str()
      ->check(CLI::Range(0.0, 8.0));
  cmd->add_flag("--no-twins", a->no_twins, "Leave the hypotheses' heading and mirror twins out of the candidates");
  cmd->add_option("--head-weight", a->head_weight, "How many times the colour cue counts the head's samples")
      ->capture_default_str()
      ->check(CLI::Range(0, 8));
  cmd->add_flag("--excess-cost,!--no-excess-cost", a->excess_cost,
                "Cost a colour sample by how much worse its label's class explains it than the best class (the default; "
                "--no-excess-cost: by its distance to its label's class)");
  cmd->add_flag("--assume-facing", a->assume_facing,
                "Start from the T-pose facing the camera instead of leaving the heading open until the colours decide it");
  return {cmd, [a] { return run_eval(*a); }};
}

}  // namespace posegraph::cli
