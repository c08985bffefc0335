// posegraph demo: the embedded default, everything from generated motions, no data or hardware
// needed: generated motions -> graph -> rendered clip -> tracking -> accuracy.
#include <cstdio>
#include <filesystem>
#include <memory>

#include "algo/mocap/motion_gen.h"
#include "cli/commands.h"
#include "cli/common.h"

namespace posegraph::cli {
namespace fs = std::filesystem;
namespace {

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

Command add_demo(CLI::App& app) {
  auto out = std::make_shared<std::string>("posegraph-demo");
  auto* cmd = app.add_subcommand("demo", "The embedded default: generated motions, graph, clip, tracking, accuracy");
  cmd->add_option("--out", *out, "Output folder")->capture_default_str();
  return {cmd, [out] { return run_demo(*out); }};
}

}  // namespace posegraph::cli
