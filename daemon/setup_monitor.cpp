#include "daemon/setup_monitor.h"

#include <cstdio>

#include "algo/mocap/posture.h"
#include "algo/offline/clip_renderer.h"
#include "hal/log/log.h"

namespace posegraph::daemon {

SetupMonitor::SetupMonitor(const Graph& graph, int margin_px)
    : graph_(graph), margin_(margin_px), expected_(standard_tstance_box(graph.camera())),
      scene_(graph.camera().width, graph.camera().height) {}

void SetupMonitor::restart_scene() noexcept {
  scene_.reset();
  scene_fd_.clear();
  scene_done_ = false;
}

// The tracked posture is the T-stance: within the graph's own thinning distance of its T-pose
// node (nodes closer than that are one posture to the graph).
bool SetupMonitor::in_tstance(std::uint32_t node) const noexcept {
  const std::uint32_t t = graph_.meta().tpose_node;
  if (node == t) return true;
  if (static_cast<int>(node) >= graph_.node_count() || static_cast<int>(t) >= graph_.node_count()) return false;
  return posture_distance(graph_.positions(static_cast<int>(node)), graph_.positions(static_cast<int>(t))) <=
         graph_.meta().node_threshold;
}

void SetupMonitor::log_findings(const SetupFindings& fd, const char* part) noexcept {
  for (int i = 0; i < fd.count; ++i) {
    const SetupFindings::Line& l = fd.lines[static_cast<std::size_t>(i)];
    const LogLevel level = l.level == SetupFindings::Level::Unusable  ? LogLevel::Error
                           : l.level == SetupFindings::Level::Warning ? LogLevel::Warn
                                                                       : LogLevel::Info;
    log(level, "setup", "%s%s: %s", l.level == SetupFindings::Level::Unusable ? "UNUSABLE: " : "", part, l.text);
  }
}

void SetupMonitor::on_frame(const FrameView& frame, FramePipeline& p, const TrackOutput* out) noexcept {
  const SegmentStatus st = p.segment_status();
  if (!scene_done_ && (st == SegmentStatus::NoPerson || st == SegmentStatus::BadFrame)) {
    scene_.add(frame, p.segmenter(), p.silhouette());
    if (scene_.frames() >= kSceneFrames) {
      scene_.report(scene_fd_);
      scene_done_ = true;
      log_findings(scene_fd_, "empty scene");
    }
  }
  if (!person_done_ && out) {
    tstance_run_ = out->status == TrackStatus::Tracking && in_tstance(out->node) ? tstance_run_ + 1 : 0;
    if (tstance_run_ >= kPersonFrames && st == SegmentStatus::Person) {
      PersonCheckOptions po;
      po.margin = margin_;
      po.expected = expected_;
      check_person(frame, p.silhouette(), p.segmenter().screen(), po, person_fd_);
      person_done_ = true;
      log_findings(person_fd_, "person in the T-stance");
    }
  }
}

const char* SetupMonitor::summary() noexcept {
  using L = SetupFindings::Level;
  if (!scene_fd_.usable() || !person_fd_.usable()) return "UNUSABLE (see the log)";
  if (!scene_done_ || !person_done_) {
    std::snprintf(summary_, sizeof summary_, "checking (%s)",
                  !scene_done_ && !person_done_ ? "empty scene, T-stance"
                  : !scene_done_                ? "empty scene"
                                                : "T-stance");
    return summary_;
  }
  const int w = scene_fd_.count_of(L::Warning) + person_fd_.count_of(L::Warning);
  if (w == 0) return "ok";
  std::snprintf(summary_, sizeof summary_, "%d warning%s (see the log)", w, w == 1 ? "" : "s");
  return summary_;
}

}  // namespace posegraph::daemon
