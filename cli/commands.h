#pragma once
// The posegraph subcommands, one file each (cli/build.cpp, info.cpp, ...). add_X() registers
// the subcommand, its options and their validators with the CLI11 app; the returned run()
// executes it once the command line parsed. The functions below the Command list are what the
// demo reuses from the other subcommands.
#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

#include "algo/graph/graph.h"
#include "algo/mocap/bvh.h"
#include "algo/offline/build.h"
#include "algo/offline/evaluate.h"
#include "algo/track/tracker.h"
#include "algo/vision/camera_model.h"

namespace posegraph::cli {

struct Command {
  CLI::App* app;           // the subcommand: true when it was given
  std::function<int()> run;  // its exit code
};

Command add_build(CLI::App& app);
Command add_info(CLI::App& app);
Command add_export_nodes(CLI::App& app);
Command add_render(CLI::App& app);
Command add_track(CLI::App& app);
Command add_eval(CLI::App& app);
Command add_demo(CLI::App& app);

// build
int print_build(const BuildReport& r, const std::string& out);

// render: every `every`-th frame of `clip` as out/frame_NNNNN.png.
int render_clip(const Motion& clip, const CameraModel& cam, double scale, int every, const std::string& out,
                unsigned seed);

// track
struct TrackArgs {
  std::string graph, input, out, csv, preview;
  TrackMode mode = TrackMode::Trimmed;
  int lag = 12, preview_every = 1;
  double fps = 0;
};
int run_track(const TrackArgs& a);

// eval: the clips evaluated on a few threads; `err` gets the first error (it names the clip).
std::vector<ClipEval> eval_parallel(const Graph& g, const std::vector<Motion>& clips,
                                    const std::vector<std::string>& names, const EvalOptions& opt, std::string& err);
int print_eval(const std::vector<ClipEval>& rows);

}  // namespace posegraph::cli
