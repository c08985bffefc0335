// posegraph build: BVH motion capture (or the generated motions) -> a posture graph file.
#include <cstdio>
#include <memory>

#include "algo/mocap/motion_gen.h"
#include "cli/commands.h"
#include "cli/common.h"

namespace posegraph::cli {
namespace {

struct BuildArgs {
  std::vector<std::string> bvh, exclude;
  bool generated = false;
  std::string camera, out;
  BuildOptions opt;
};

int run_build(BuildArgs& a) {
  auto cam = camera_or_default(a.camera);
  if (!cam) return fail(cam.error());
  std::vector<Motion> clips;
  if (a.generated) {
    clips = generate_training_set(kGeneratedSeeds, kGeneratedSeconds);
  } else {
    std::vector<std::string> files;
    auto read = read_clips(a.bvh, a.exclude, files);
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

}  // namespace

int print_build(const BuildReport& r, const std::string& out) {
  std::printf("graph %s: %d clips, %d postures -> %d nodes, %d edges, mean degree %.1f, %zu bytes (%zu per node), %.1f s\n",
              out.c_str(), r.clips, r.frames, r.nodes, r.edges, r.mean_degree, r.bytes,
              r.nodes ? r.bytes / static_cast<std::size_t>(r.nodes) : 0, r.seconds);
  return 0;
}

Command add_build(CLI::App& app) {
  auto a = std::make_shared<BuildArgs>();
  auto* cmd = app.add_subcommand("build", "Build a posture graph from BVH motion capture");
  auto* bvh = cmd->add_option("--bvh", a->bvh, "BVH files or folders of .bvh files")->check(CLI::ExistingPath);
  auto* gen = cmd->add_flag("--generated", a->generated,
                            "Build from the project's generated motions instead (no data needed; use with "
                            "--node-threshold 0.25 --edge-threshold 0.6)");
  bvh->excludes(gen);
  gen->excludes(bvh);
  cmd->final_callback([a] {
    if (a->bvh.empty() && !a->generated) throw CLI::RequiredError("--bvh or --generated");
  });
  cmd->add_option("--exclude", a->exclude, "File-name patterns to leave out, e.g. '08_*'");
  cmd->add_option("--camera", a->camera, "Camera file (TOML); default: 640x480, 45 deg, at [0,1,4]")
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", a->out, "Graph file to write")->required();
  cmd->add_option("--scale", a->opt.scale, "Metres per BVH unit")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--fps", a->opt.fps, "Sample the clips at this rate (0: every frame)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--node-threshold", a->opt.node_threshold, "Thinning threshold, metres")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--edge-threshold", a->opt.edge_threshold, "Edge threshold, metres")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--max-degree", a->opt.max_degree,
                  "Keep each node's k nearest neighbours within the edge threshold, plus temporal edges (0: all)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--yaw-copies", a->opt.yaw_copies,
                  "Also add every node turned about the vertical by k*360/N degrees, k = 1..N-1 (1: none; 2: "
                  "facing the other way too)")
      ->capture_default_str()
      ->check(CLI::Range(1, 12));
  cmd->add_option_function<std::string>(
         "--canonical", [a](const std::string& s) { parse_canonical(s, a->opt.canonical); },
         "Canonical distance-image size WxH, multiples of 4")
      ->check(canonical_size_validator())
      ->default_str("32x48");
  cmd->add_option("--threads", a->opt.threads, "Rendering threads (0: all cores)")
      ->capture_default_str()
      ->check(CLI::Range(0, 1024));
  return {cmd, [a] { return run_build(*a); }};
}

}  // namespace posegraph::cli
