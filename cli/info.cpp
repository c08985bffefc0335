// posegraph info: what a graph file holds.
#include <cstdio>
#include <memory>

#include "cli/commands.h"
#include "cli/common.h"

namespace posegraph::cli {
namespace {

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

}  // namespace

Command add_info(CLI::App& app) {
  auto path = std::make_shared<std::string>();
  auto* cmd = app.add_subcommand("info", "Describe a graph file");
  cmd->add_option("GRAPH", *path, "Graph file")->required()->check(CLI::ExistingFile);
  return {cmd, [path] { return run_info(*path); }};
}

}  // namespace posegraph::cli
