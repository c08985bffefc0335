// The vision thread: FrameQueue -> pipeline -> snapshot, in named steps, once per frame (or
// per wake-up without one: at most 100 ms apart, and at once when the camera's state changes).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "algo/track/frame_pipeline.h"
#include "daemon/daemon.h"
#include "daemon/modbus/server.h"
#include "daemon/plate_keeper.h"
#include "daemon/setup_monitor.h"
#include "daemon/status_lines.h"
#include "hal/log/log.h"

namespace posegraph::daemon {
namespace {
constexpr std::uint64_t kWatchdogPeriodNs = 1'000'000'000ull;
constexpr std::uint64_t kStatusNotePeriodNs = 5'000'000'000ull;
constexpr std::uint64_t kPlateHoldNs = 2'000'000'000ull;  // REACQUIRE held this long: learn a plate
constexpr std::uint64_t kHeartbeatWindowNs = 600'000'000ull;  // frames this recent keep HEARTBEAT going

PipelineOptions pipeline_options(const DaemonConfig& cfg) {
  PipelineOptions po;
  po.tracker.lag = cfg.lag;
  po.tracker.lost_score = static_cast<Score>(std::lround(cfg.lost_threshold * kScoreOne));
  po.tracker.lost_frames = cfg.lost_frames;
  po.tracker.appearance.weight = static_cast<Score>(std::lround(cfg.colour_weight * kScoreOne));
  if (cfg.colour_weight == 0) po.tracker.appearance.facing_weight = 0;  // colour off: silhouette only
  po.tracker.turn_cost = static_cast<Score>(std::lround(cfg.turn_cost * kScoreOne));
  po.tracker.blend = cfg.blend;
  po.tracker.temporal = cfg.temporal;
  po.segment.mix_person = cfg.mix_person;
  return po;
}
}  // namespace

// The vision loop's state, owned by the vision thread.
struct Daemon::Vision {
  Vision(const Graph& graph, const DaemonConfig& cfg)
      : pipeline(graph, pipeline_options(cfg)), plate(cfg, graph.camera().width, graph.camera().height),
        setup(graph), pose(static_cast<std::size_t>(graph.skeleton().channel_count)) {}
  FramePipeline pipeline;
  PlateKeeper plate;
  SetupMonitor setup;  // check-setup's checks on the first frames: log and STATUS
  std::uint64_t input_since = 0;  // when the REACQUIRE input went active
  bool input_long = false;        // held long enough: a plate was requested
  std::unique_ptr<StatusLines> lines;  // nullptr: no GPIO (or it failed to open)
  PoseSnapshot snap;
  TrackStatus last_status = TrackStatus::NoPerson;
  bool have_pose = false, announced_ready = false, input_level = false, any_processed = false;
  std::uint64_t last_processed = 0, last_watchdog = 0, last_status_note = 0;
  std::uint64_t captured_at_note = 0, processed_at_note = 0;  // counts at the last STATUS note
  std::uint32_t sequence = 0;
  std::vector<float> pose;  // the published pose's channels (blend_channels), sized once
};

void Daemon::vision_loop() {
  Vision v(parts_.graph, cfg_);
  if (parts_.gpio && !gpio_fault_) {
    v.lines = std::make_unique<StatusLines>(*parts_.gpio, parts_.clock);
    v.lines->begin();
  }
  v.snap = store_.read();
  v.plate.start(v.pipeline.segmenter());
  while (!stop_) {
    QueuedFrame* f = queue_.pop(std::chrono::milliseconds(100));
    take_control_requests(v);
    poll_reacquire_input(v);
    if (f) process_frame(v, *f);
    const std::uint64_t now = parts_.clock.now_ns();
    const StatusWord w = publish_status(v, now);
    if (f) frame_log_.write(v.snap, static_cast<int>(joints_.joints.size()));
    feed_watchdog(v, now);
    notify_status(v, now, w);
  }
  if (v.lines) v.lines->safe_state();
  PoseSnapshot last = store_.read();
  last.status = static_cast<std::uint16_t>((last.status & ~(kStatusReady | kStatusTracking)) | kStatusFault);
  store_.publish(last);
  parts_.notifier.notify("STOPPING=1");
}

// Requests from the Modbus control block.
void Daemon::take_control_requests(Vision& v) {
  if (control_.reacquire.exchange(false)) {
    v.pipeline.tracker().request_research();
    log(LogLevel::Info, "vision", "re-acquire requested over Modbus: searching the whole graph");
  }
  if (control_.reset_counters.exchange(false)) queue_.reset_dropped();
  if (control_.learn_plate.exchange(false)) {
    log(LogLevel::Info, "vision", "plate requested over Modbus: learning a new clean plate once nobody is in view");
    v.plate.request();
    v.setup.restart_scene();
  }
}

// The REACQUIRE input: a rising edge asks for a global re-search.
void Daemon::poll_reacquire_input(Vision& v) {
  if (!v.lines || !parts_.gpio->has_input()) return;
  bool level = false;
  if (parts_.gpio->read_input(level) != 0) return;
  const std::uint64_t now = parts_.clock.now_ns();
  if (level && !v.input_level) {
    v.pipeline.tracker().request_research();
    log(LogLevel::Info, "vision", "REACQUIRE input: searching the whole graph");
    v.input_since = now, v.input_long = false;
  }
  // Held for 2 s: learn a new clean plate (once nobody is in view).
  if (level && !v.input_long && now - v.input_since >= kPlateHoldNs) {
    v.input_long = true;
    log(LogLevel::Info, "vision", "REACQUIRE input held 2 s: learning a new clean plate");
    v.plate.request();
    v.setup.restart_scene();
  }
  v.input_level = level;
}

// One frame through the pipeline into the snapshot (published by publish_status()).
void Daemon::process_frame(Vision& v, QueuedFrame& f) {
  TrackOutput out;
  const bool got = v.pipeline.process(f.view, out);
  if (got) v.last_status = out.status;
  v.plate.on_frame(f.view, v.pipeline.silhouette(), v.last_status == TrackStatus::Tracking, parts_.clock.now_ns(),
                   v.pipeline.segmenter());
  v.setup.on_frame(f.view, v.pipeline, got ? &out : nullptr);
  const std::uint64_t captured = f.timestamp_ns;
  queue_.done(&f);
  ++v.sequence;
  v.last_processed = parts_.clock.now_ns();
  v.any_processed = true;
  PoseSnapshot& snap = v.snap;
  if (got) {
    v.have_pose = true;
    snap.node = out.node;
    snap.confidence = static_cast<std::uint16_t>(
        std::clamp<std::int64_t>(static_cast<std::int64_t>(out.score) * 10000 / kScoreOne, 0, 10000));
    // The joint angles: the blend of the committed frame's best candidates (TrackerOptions::blend).
    blend_channels(parts_.graph, out, v.pose);
    for (std::size_t i = 0; i < joints_.channels.size(); ++i)
      snap.angles_deg[i] = joints_.channels[i] >= 0 ? v.pose[static_cast<std::size_t>(joints_.channels[i])] : 0.0f;
  }
  snap.sequence = v.sequence;
  snap.timestamp_ms = static_cast<std::uint32_t>(captured / 1'000'000ull);
  const std::uint64_t lat = parts_.clock.now_ns() - captured;
  snap.latency_us = static_cast<std::uint32_t>(std::min<std::uint64_t>(lat / 1000, 0xFFFFFFFFu));
  record_latency(snap.latency_us);
  ++processed_;
  if (!v.announced_ready) {
    parts_.notifier.notify("READY=1\nSTATUS=streaming, tracking starts at the T-pose");
    v.announced_ready = true;
  }
}

// The status word and error code into the snapshot, the snapshot to Modbus, the lines to GPIO.
StatusWord Daemon::publish_status(Vision& v, std::uint64_t now) {
  const std::uint64_t timeout_ns = static_cast<std::uint64_t>(cfg_.timeout_ms) * 1'000'000ull;
  StatusInputs in;
  in.streaming = streaming_;
  in.camera_error = camera_error_.load();
  in.gpio_fault = gpio_fault_;
  in.output_enabled = control_.output_enabled;
  in.have_pose = v.have_pose;
  in.fresh = v.any_processed && now - v.last_processed <= timeout_ns;
  in.track = v.last_status;
  in.plate_in_use = v.pipeline.segmenter().plate_state() == PlateState::InUse;
  in.bad_frame = v.any_processed && v.pipeline.segment_status() == SegmentStatus::BadFrame;
  const StatusWord w = status_word(in);
  v.snap.status = w.bits;
  v.snap.error = w.error;
  v.snap.dropped = static_cast<std::uint32_t>(queue_.dropped());
  v.snap.joint_count = static_cast<std::uint16_t>(joints_.joints.size());
  store_.publish(v.snap);
  if (v.lines) v.lines->update(w.bits, v.any_processed && now - v.last_processed < kHeartbeatWindowNs);
  return w;
}

// The watchdog is fed from this loop only, so a hung vision loop gets the daemon restarted.
void Daemon::feed_watchdog(Vision& v, std::uint64_t now) {
  if (now - v.last_watchdog < kWatchdogPeriodNs) return;
  parts_.notifier.notify("WATCHDOG=1");
  v.last_watchdog = now;
}

// STATUS= for `systemctl status`, every few seconds.
void Daemon::notify_status(Vision& v, std::uint64_t now, const StatusWord& w) {
  if (now - v.last_status_note < kStatusNotePeriodNs) return;
  // The frame rates achieved since the last note: delivered by the camera, and tracked.
  const std::uint64_t captured = captured_.load(), processed = processed_.load();
  const double secs = v.last_status_note ? static_cast<double>(now - v.last_status_note) * 1e-9 : 0.0;
  const double camera_fps = secs > 0 ? static_cast<double>(captured - v.captured_at_note) / secs : 0.0;
  const double tracked_fps = secs > 0 ? static_cast<double>(processed - v.processed_at_note) / secs : 0.0;
  v.captured_at_note = captured, v.processed_at_note = processed;
  char note[320];
  if (w.error != ErrorCode::None)
    std::snprintf(note, sizeof note, "STATUS=fault: %s", error_code_name(w.error));
  else
    std::snprintf(note, sizeof note,
                  "STATUS=%s, node %u, confidence %.2f, %u frames, %u dropped, camera %.1f fps, tracked %.1f fps, "
                  "modbus %d clients %llu evicted, plate %s%s, setup %s",
                  (w.bits & kStatusBadFrame)   ? "bad frame"
                  : (w.bits & kStatusTracking) ? "tracking"
                  : (w.bits & kStatusNoPerson) ? "no person"
                                               : "searching",
                  v.snap.node, v.snap.confidence / 10000.0, v.snap.sequence, v.snap.dropped, camera_fps, tracked_fps,
                  modbus_ ? modbus_->counters().clients : 0,
                  static_cast<unsigned long long>(modbus_ ? modbus_->counters().evicted : 0),
                  plate_state_name(v.pipeline.segmenter().plate_state()), v.plate.learning() ? " (learning)" : "",
                  v.setup.summary());
  parts_.notifier.notify(note);
  v.last_status_note = now;
}

}  // namespace posegraph::daemon
