#include "daemon/joint_map.h"

#include <algorithm>

#include "algo/mocap/joints.h"
#include "daemon/snapshot.h"

namespace posegraph::daemon {

Result<JointMap> resolve_joints(const Skeleton& skel, const std::vector<std::string>& names) {
  JointMap m;
  if (names.empty()) {
    m.joints.push_back(0);  // the root: its rotation is which way the person faces
    for (int j : major_joints(skel))
      if (j >= 0 && std::find(m.joints.begin(), m.joints.end(), j) == m.joints.end()) m.joints.push_back(j);
  } else {
    for (const std::string& n : names) {
      const int j = skel.find(n);
      if (j < 0) return Error{"modbus.joints: \"" + n + "\" is not a joint of the graph's skeleton"};
      m.joints.push_back(j);
    }
  }
  if (m.joints.size() > static_cast<std::size_t>(kMaxJoints))
    return Error{"modbus.joints: at most " + std::to_string(kMaxJoints) + " joints"};
  for (int j : m.joints) {
    const Joint& jt = skel.joints[static_cast<std::size_t>(j)];
    int k = 0;
    for (std::size_t c = 0; c < jt.channels.size() && k < 3; ++c)
      if (is_rotation(jt.channels[c])) m.channels.push_back(jt.first_channel + static_cast<int>(c)), ++k;
    for (; k < 3; ++k) m.channels.push_back(-1);
  }
  return m;
}

Result<JointMap> check_against_graph(const DaemonConfig& cfg, const Graph& graph) {
  const CameraModel& gc = graph.camera();
  if (cfg.width != gc.width || cfg.height != gc.height)
    return Error{cfg.source + ": camera.width/height " + std::to_string(cfg.width) + "x" + std::to_string(cfg.height) +
                 " differ from the graph's camera " + std::to_string(gc.width) + "x" + std::to_string(gc.height)};
  auto jm = resolve_joints(graph.skeleton(), cfg.joints);
  if (!jm) return Error{cfg.source + ": " + jm.error()};
  return jm;
}

}  // namespace posegraph::daemon
