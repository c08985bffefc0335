#include "daemon.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "algo/mocap/joints.h"
#include "algo/track/frame_pipeline.h"
#include "log.h"
#include "modbus_server.h"
#include "status_lines.h"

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

Daemon::Daemon(const DaemonConfig& cfg, const DaemonParts& parts)
    : cfg_(cfg),
      parts_(parts),
      queue_(cfg.queue_depth, parts.graph.camera().width, parts.graph.camera().height),
      latency_(kLatencySamples, 0) {}

Daemon::~Daemon() { stop(); }

int Daemon::modbus_port() const { return modbus_ ? modbus_->port() : 0; }

Status Daemon::start() {
  const CameraModel& gc = parts_.graph.camera();
  if (cfg_.width != gc.width || cfg_.height != gc.height)
    return Error{cfg_.source + ": camera.width/height " + std::to_string(cfg_.width) + "x" + std::to_string(cfg_.height) +
                 " differ from the graph's camera " + std::to_string(gc.width) + "x" + std::to_string(gc.height)};
  auto jm = resolve_joints(parts_.graph.skeleton(), cfg_.joints);
  if (!jm) return Error{cfg_.source + ": " + jm.error()};
  joints_ = std::move(jm).value();

  if (cfg_.modbus_enabled) {
    ModbusServerConfig mc;
    mc.bind = cfg_.modbus_bind;
    mc.port = cfg_.modbus_port;
    mc.unit_id = cfg_.unit_id;
    mc.allow = cfg_.allow;
    mc.max_clients = cfg_.max_clients;
    mc.idle_timeout_ms = cfg_.idle_timeout_ms;
    mc.evict_idle_ms = cfg_.evict_idle_ms;
    mc.allow_writes = cfg_.allow_writes;
    mc.layout.joint_count = static_cast<int>(joints_.joints.size());
    mc.layout.floats = cfg_.floats;
    mc.layout.word_order = cfg_.float_low_word_first ? RegisterLayout::LowFirst : RegisterLayout::HighFirst;
    modbus_ = std::make_unique<ModbusServer>(mc, store_, control_);
    if (Status s = modbus_->start(); !s) return s;
  }
  if (!cfg_.frames_log.empty())
    if (Status s = frame_log_.open(cfg_.frames_log); !s) return s;
  if (parts_.gpio && parts_.gpio->open() != 0) {
    gpio_fault_ = true;
    log(LogLevel::Error, "gpio", "%s (continuing without status lines)", parts_.gpio->message().c_str());
  }
  // An initial snapshot so the PLC sees "online, not ready" from the first request.
  PoseSnapshot s;
  s.status = kStatusOnline | (control_.output_enabled ? kStatusOutputEnabled : 0);
  s.joint_count = static_cast<std::uint16_t>(joints_.joints.size());
  store_.publish(s);

  stop_ = false;
  started_ = true;
  capture_ = std::thread([this] { capture_loop(); });
  vision_ = std::thread([this] { vision_loop(); });
  if (modbus_) modbus_thread_ = std::thread([this] { modbus_->run(stop_); });
  log(LogLevel::Info, "daemon", "started: graph %d nodes, camera %s, lag %d, modbus %s", parts_.graph.node_count(),
      parts_.camera.backend_name(), cfg_.lag,
      modbus_ ? (cfg_.modbus_bind + ":" + std::to_string(cfg_.modbus_port)).c_str() : "off");
  return {};
}

void Daemon::stop() {
  if (!started_) return;
  stop_ = true;
  queue_.wake();
  if (capture_.joinable()) capture_.join();
  if (vision_.joinable()) vision_.join();
  if (modbus_thread_.joinable()) modbus_thread_.join();
  frame_log_.close();
  if (parts_.gpio && !gpio_fault_) parts_.gpio->close();
  started_ = false;
  log(LogLevel::Info, "daemon", "stopped");
}

std::vector<std::uint32_t> Daemon::latency_samples() const {
  std::lock_guard lock(latency_mu_);
  const std::size_t n = static_cast<std::size_t>(std::min<std::uint64_t>(latency_n_, kLatencySamples));
  return {latency_.begin(), latency_.begin() + static_cast<std::ptrdiff_t>(n)};
}

void Daemon::set_camera_error(ErrorCode e, const std::string& why) {
  const ErrorCode old = camera_error_.exchange(e);
  if (old == e) return;
  if (e == ErrorCode::None)
    log(LogLevel::Info, "camera", "recovered: frames are arriving");
  else
    log(LogLevel::Error, "camera", "%s: %s", error_code_name(e), why.c_str());
}

bool Daemon::sleep_interruptible(int ms) {
  for (int t = 0; t < ms && !stop_; t += 50) std::this_thread::sleep_for(std::chrono::milliseconds(std::min(50, ms - t)));
  return !stop_;
}

namespace {
ErrorCode error_of(hal::CameraStatus s) {
  switch (s) {
    case hal::CameraStatus::Ok: return ErrorCode::None;
    case hal::CameraStatus::Timeout: return ErrorCode::CameraTimeout;
    case hal::CameraStatus::NoCamera: return ErrorCode::NoCamera;
    case hal::CameraStatus::Disconnected: return ErrorCode::CameraDisconnected;
    case hal::CameraStatus::BadFrame: return ErrorCode::BadFrames;
    case hal::CameraStatus::EndOfStream: return ErrorCode::EndOfInput;
    case hal::CameraStatus::Error: return ErrorCode::CameraError;
  }
  return ErrorCode::CameraError;
}
}  // namespace

void Daemon::capture_loop() {
  hal::CameraConfig cc;
  cc.id = cfg_.camera_backend == "file" ? cfg_.file_path : cfg_.camera_id;
  cc.width = cfg_.width, cc.height = cfg_.height, cc.fps = cfg_.fps;
  const bool lossless = cfg_.camera_backend == "file" && !cfg_.file_realtime;
  const std::uint64_t timeout_ns = static_cast<std::uint64_t>(cfg_.timeout_ms) * 1'000'000ull;
  int backoff = cfg_.retry_initial_ms;
  const auto& clock = parts_.clock;
  while (!stop_) {
    const hal::CameraStatus st = parts_.camera.start(cc);
    if (st != hal::CameraStatus::Ok) {
      set_camera_error(error_of(st), parts_.camera.message());
      log(LogLevel::Warn, "camera", "start failed (%s); retrying in %d ms", hal::camera_status_name(st), backoff);
      if (!sleep_interruptible(backoff)) break;
      backoff = std::min(backoff * 2, cfg_.retry_max_ms);
      continue;
    }
    log(LogLevel::Info, "camera", "streaming %dx%d from %s", cc.width, cc.height, parts_.camera.backend_name());
    std::uint64_t last_good = clock.now_ns();
    last_frame_ns_ = last_good;
    bool restart = false;
    while (!stop_ && !restart) {
      hal::Frame f;
      // Short waits so that a stop request is seen within ~100 ms; the stall timeout is
      // measured here against the clock, not by the camera.
      const auto asked = std::chrono::steady_clock::now();
      const hal::CameraStatus r = parts_.camera.next_frame(f, std::chrono::milliseconds(100));
      const std::uint64_t now = clock.now_ns();
      // A backend that answers Timeout at once (a broken driver, or a simulated clock) must
      // not turn this loop into a busy spin.
      if (r == hal::CameraStatus::Timeout && std::chrono::steady_clock::now() - asked < std::chrono::milliseconds(1))
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
      switch (r) {
        case hal::CameraStatus::Ok:
          queue_.push(f, lossless, stop_);
          parts_.camera.release(f);
          last_good = now;
          last_frame_ns_ = now;
          streaming_ = true;
          backoff = cfg_.retry_initial_ms;
          set_camera_error(ErrorCode::None, "");
          break;
        case hal::CameraStatus::Timeout:
          if (now - last_good > timeout_ns)
            set_camera_error(ErrorCode::CameraTimeout,
                             "no frame for " + std::to_string((now - last_good) / 1'000'000) + " ms");
          break;
        case hal::CameraStatus::BadFrame:
          if (now - last_good > timeout_ns)
            set_camera_error(ErrorCode::BadFrames, "only unusable frames for " + std::to_string(cfg_.timeout_ms) + " ms");
          break;
        case hal::CameraStatus::EndOfStream:
          set_camera_error(ErrorCode::EndOfInput, parts_.camera.message());
          streaming_ = false;
          while (!stop_) sleep_interruptible(100);
          break;
        default:
          set_camera_error(error_of(r), parts_.camera.message());
          streaming_ = false;
          restart = true;
          break;
      }
    }
    parts_.camera.stop();
    streaming_ = false;
    if (restart && !stop_) {
      log(LogLevel::Warn, "camera", "restarting in %d ms", backoff);
      sleep_interruptible(backoff);
      backoff = std::min(backoff * 2, cfg_.retry_max_ms);
    }
  }
}

void Daemon::vision_loop() {
  PipelineOptions po;
  po.tracker.lag = cfg_.lag;
  po.tracker.lost_score = static_cast<Score>(std::lround(cfg_.lost_threshold * kScoreOne));
  po.tracker.lost_frames = cfg_.lost_frames;
  FramePipeline pipeline(parts_.graph, po);
  const auto& clock = parts_.clock;
  std::unique_ptr<StatusLines> lines;
  if (parts_.gpio && !gpio_fault_) {
    lines = std::make_unique<StatusLines>(*parts_.gpio, clock);
    lines->begin();
  }
  PoseSnapshot snap = store_.read();
  TrackStatus last_status = TrackStatus::NoPerson;
  bool have_pose = false, announced_ready = false, input_level = false, any_processed = false;
  std::uint64_t last_processed = 0, last_watchdog = 0, last_status_note = 0;
  std::uint32_t sequence = 0;
  const std::uint64_t timeout_ns = static_cast<std::uint64_t>(cfg_.timeout_ms) * 1'000'000ull;
  char note[256];

  while (!stop_) {
    QueuedFrame* f = queue_.pop(std::chrono::milliseconds(100));
    // Control requests from Modbus and the REACQUIRE input (rising edge).
    if (control_.reacquire.exchange(false)) {
      pipeline.tracker().request_research();
      log(LogLevel::Info, "vision", "re-acquire requested over Modbus: searching the whole graph");
    }
    if (lines && parts_.gpio->has_input()) {
      bool level = false;
      if (parts_.gpio->read_input(level) == 0) {
        if (level && !input_level) {
          pipeline.tracker().request_research();
          log(LogLevel::Info, "vision", "REACQUIRE input: searching the whole graph");
        }
        input_level = level;
      }
    }
    if (control_.reset_counters.exchange(false)) queue_.reset_dropped();

    if (f) {
      TrackOutput out;
      const bool got = pipeline.process(f->view, out);
      const std::uint64_t captured = f->timestamp_ns;
      queue_.done(f);
      ++sequence;
      last_processed = clock.now_ns();
      any_processed = true;
      if (got) {
        have_pose = true;
        last_status = out.status;
        snap.node = out.node;
        snap.confidence = static_cast<std::uint16_t>(std::clamp<std::int64_t>(
            static_cast<std::int64_t>(out.score) * 10000 / kScoreOne, 0, 10000));
        const auto ch = parts_.graph.channels(static_cast<int>(out.node));
        for (std::size_t i = 0; i < joints_.channels.size(); ++i)
          snap.angles_deg[i] = joints_.channels[i] >= 0 ? ch[static_cast<std::size_t>(joints_.channels[i])] : 0.0f;
      }
      snap.sequence = sequence;
      snap.timestamp_ms = static_cast<std::uint32_t>(captured / 1'000'000ull);
      const std::uint64_t lat = clock.now_ns() - captured;
      snap.latency_us = static_cast<std::uint32_t>(std::min<std::uint64_t>(lat / 1000, 0xFFFFFFFFu));
      {
        std::lock_guard lock(latency_mu_);
        latency_[static_cast<std::size_t>(latency_n_++ % kLatencySamples)] = snap.latency_us;
      }
      ++processed_;
      if (!announced_ready) {
        parts_.notifier.notify("READY=1\nSTATUS=streaming, tracking starts at the T-pose");
        announced_ready = true;
      }
    }
    const std::uint64_t now = clock.now_ns();
    const ErrorCode err = gpio_fault_ ? (camera_error_.load() != ErrorCode::None ? camera_error_.load() : ErrorCode::GpioError)
                                      : camera_error_.load();
    const bool fresh = any_processed && now - last_processed <= timeout_ns;
    std::uint16_t st = kStatusOnline;
    if (streaming_ && camera_error_ == ErrorCode::None) st |= kStatusReady;
    if (err != ErrorCode::None) st |= kStatusFault;
    if (control_.output_enabled) st |= kStatusOutputEnabled;
    if (have_pose && !fresh) st |= kStatusStale;
    if (have_pose && fresh) {
      switch (last_status) {
        case TrackStatus::Tracking: st |= kStatusTracking; break;
        case TrackStatus::Lost: st |= kStatusLost; break;
        case TrackStatus::Searching: st |= kStatusSearching; break;
        case TrackStatus::NoPerson: st |= kStatusNoPerson; break;
      }
    }
    snap.status = st;
    snap.error = err;
    snap.dropped = static_cast<std::uint32_t>(queue_.dropped());
    snap.joint_count = static_cast<std::uint16_t>(joints_.joints.size());
    store_.publish(snap);
    if (f) frame_log_.write(snap, static_cast<int>(joints_.joints.size()));
    if (lines) lines->update(st, any_processed && now - last_processed < 600'000'000ull);

    // The watchdog is fed from this loop only, so a hung vision loop gets the daemon restarted.
    if (now - last_watchdog >= 1'000'000'000ull) {
      parts_.notifier.notify("WATCHDOG=1");
      last_watchdog = now;
    }
    if (now - last_status_note >= 5'000'000'000ull) {
      if (err != ErrorCode::None)
        std::snprintf(note, sizeof note, "STATUS=fault: %s", error_code_name(err));
      else
        std::snprintf(note, sizeof note,
                      "STATUS=%s, node %u, confidence %.2f, %u frames, %u dropped, modbus %d clients %llu evicted",
                      (st & kStatusTracking) ? "tracking" : (st & kStatusNoPerson) ? "no person" : "searching", snap.node,
                      snap.confidence / 10000.0, snap.sequence, snap.dropped, modbus_ ? modbus_->counters().clients : 0,
                      static_cast<unsigned long long>(modbus_ ? modbus_->counters().evicted : 0));
      parts_.notifier.notify(note);
      last_status_note = now;
    }
  }
  if (lines) lines->safe_state();
  PoseSnapshot last = store_.read();
  last.status = static_cast<std::uint16_t>((last.status & ~(kStatusReady | kStatusTracking)) | kStatusFault);
  store_.publish(last);
  parts_.notifier.notify("STOPPING=1");
}

}  // namespace posegraph::daemon
