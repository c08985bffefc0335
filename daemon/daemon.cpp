#include "daemon/daemon.h"

#include <algorithm>
#include <string>

#include "daemon/modbus/server.h"
#include "hal/log/log.h"

namespace posegraph::daemon {

Daemon::Daemon(const DaemonConfig& cfg, const DaemonParts& parts)
    : cfg_(cfg),
      parts_(parts),
      queue_(cfg.queue_depth, parts.graph.camera().width, parts.graph.camera().height, &parts.clock),
      latency_(kLatencySamples, 0) {}

Daemon::~Daemon() { stop(); }

int Daemon::modbus_port() const { return modbus_ ? modbus_->port() : 0; }

namespace {
ModbusServerConfig modbus_config(const DaemonConfig& cfg, int joint_count) {
  ModbusServerConfig mc;
  mc.bind = cfg.modbus_bind;
  mc.port = cfg.modbus_port;
  mc.unit_id = cfg.unit_id;
  mc.allow = cfg.allow;
  mc.max_clients = cfg.max_clients;
  mc.idle_timeout_ms = cfg.idle_timeout_ms;
  mc.evict_idle_ms = cfg.evict_idle_ms;
  mc.allow_writes = cfg.allow_writes;
  mc.layout.joint_count = joint_count;
  mc.layout.floats = cfg.floats;
  mc.layout.word_order = cfg.float_low_word_first ? RegisterLayout::LowFirst : RegisterLayout::HighFirst;
  return mc;
}
}  // namespace

Status Daemon::start() {
  auto jm = check_against_graph(cfg_, parts_.graph);
  if (!jm) return Error{jm.error()};
  joints_ = std::move(jm).value();

  if (cfg_.modbus_enabled) {
    modbus_ = std::make_unique<ModbusServer>(modbus_config(cfg_, static_cast<int>(joints_.joints.size())), store_,
                                             control_);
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
  {
    std::lock_guard lock(stop_mu_);
    stop_ = true;
  }
  stop_cv_.notify_all();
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

void Daemon::record_latency(std::uint32_t us) {
  std::lock_guard lock(latency_mu_);
  latency_[static_cast<std::size_t>(latency_n_++ % kLatencySamples)] = us;
}

}  // namespace posegraph::daemon
