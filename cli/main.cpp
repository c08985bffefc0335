// posegraph: the offline command line — build a posture graph from BVH motion capture, inspect
// it, render test clips, track recorded video, and measure accuracy. Each subcommand lives in
// its own file (cli/build.cpp, ...); this file only wires them into one CLI11 app.
#include <CLI/CLI.hpp>
#include <exception>
#include <vector>

#include "cli/commands.h"
#include "cli/common.h"

using namespace posegraph::cli;

int main(int argc, char** argv) {
  CLI::App app{"posegraph: markerless motion capture with a posture graph (offline tools)"};
  app.require_subcommand(1);
  app.set_help_all_flag("--help-all", "Help for every subcommand");
  app.set_version_flag("--version", "posegraph " POSEGRAPH_VERSION);
  const std::vector<Command> commands{add_build(app),  add_info(app), add_export_nodes(app), add_render(app),
                                      add_track(app), add_eval(app), add_demo(app)};
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : kExitUsage;
  }
  try {
    for (const Command& c : commands)
      if (*c.app) return c.run();
  } catch (const std::exception& e) {  // e.g. out of memory or an OpenCV failure
    return fail(e.what());
  }
  return kExitUsage;
}
