// posegraph export-nodes: every node's posture as one BVH frame (frame i = node i).
#include <algorithm>
#include <cstdio>
#include <memory>

#include "cli/commands.h"
#include "cli/common.h"

namespace posegraph::cli {
namespace {

struct ExportArgs {
  std::string graph, out;
};

int run_export(const ExportArgs& a) {
  auto g = Graph::load(a.graph);
  if (!g) return fail(g.error());
  std::vector<std::uint32_t> all(static_cast<std::size_t>(g->node_count()));
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = static_cast<std::uint32_t>(i);
  if (Status s = write_bvh(a.out, motion_of_nodes(*g, all, 1.0 / std::max(1.0, g->meta().fps))); !s)
    return fail(s.error());
  std::printf("wrote %d frames (frame i = node i) to %s\n", g->node_count(), a.out.c_str());
  return 0;
}

}  // namespace

Command add_export_nodes(CLI::App& app) {
  auto a = std::make_shared<ExportArgs>();
  auto* cmd = app.add_subcommand("export-nodes", "Write one BVH frame per node (frame i = node i)");
  cmd->add_option("GRAPH", a->graph, "Graph file")->required()->check(CLI::ExistingFile);
  cmd->add_option("--out", a->out, "BVH file to write")->required();
  return {cmd, [a] { return run_export(*a); }};
}

}  // namespace posegraph::cli
