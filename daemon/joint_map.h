#pragma once
// The configuration checked against the graph it names: the one place these checks live.
// posegraphd --check-config and start-up (exit 78 on failure) and Daemon::start() all use it.
#include <string>
#include <vector>

#include "algo/core/result.h"
#include "algo/graph/graph.h"
#include "daemon/config.h"

namespace posegraph::daemon {

// The joints published over Modbus and, for each, the indices of its rotation channels in a
// node's channel values (-1 where the joint has fewer than three). Errors name the joint.
struct JointMap {
  std::vector<int> joints;
  std::vector<int> channels;  // 3 per joint
};
Result<JointMap> resolve_joints(const Skeleton& skel, const std::vector<std::string>& names);

// camera.width/height against the graph's camera, then modbus.joints against its skeleton.
// Errors start with cfg.source ("FILE: camera.width/height 320x240 differ from ...").
Result<JointMap> check_against_graph(const DaemonConfig& cfg, const Graph& graph);

}  // namespace posegraph::daemon
