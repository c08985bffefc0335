#pragma once
// posegraphd assembled from its parts. The parts (graph, camera, GPIO, clock, notifier) are
// handed in by reference — main.cpp chooses the real backends, tests pass mocks — so two
// daemons can run side by side in one test process.
//
// Threads: capture (camera -> FrameQueue), vision (FrameQueue -> pipeline -> snapshot, GPIO,
// watchdog), Modbus (poll loop answering from the snapshot). No thread blocks another: the
// queue drops the oldest frame, the snapshot is copied under a short lock.
#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "algo/graph/graph.h"
#include "algo/core/result.h"
#include "config.h"
#include "frame_log.h"
#include "frame_queue.h"
#include "hal/camera.h"
#include "hal/clock.h"
#include "hal/gpio.h"
#include "notify.h"
#include "snapshot.h"

namespace posegraph::daemon {

class ModbusServer;

struct DaemonParts {
  const Graph& graph;
  hal::Camera& camera;
  hal::Gpio* gpio;  // nullptr: no GPIO
  const hal::Clock& clock;
  Notifier& notifier;
};

// The joints published over Modbus and, for each, the indices of its rotation channels in a
// node's channel values (-1 where the joint has fewer than three). Errors name the joint.
struct JointMap {
  std::vector<int> joints;
  std::vector<int> channels;  // 3 per joint
};
Result<JointMap> resolve_joints(const Skeleton& skel, const std::vector<std::string>& names);

class Daemon {
 public:
  Daemon(const DaemonConfig& cfg, const DaemonParts& parts);
  ~Daemon();
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  // Checks the configuration against the graph, binds Modbus, opens GPIO, starts the threads.
  // A GPIO that cannot be opened is a fault (logged, error code), not a reason to exit.
  Status start();
  void stop();  // idempotent; lines go to the safe state

  const SnapshotStore& snapshots() const { return store_; }
  ControlRequests& control() { return control_; }
  std::uint64_t dropped() const { return queue_.dropped(); }
  // Frame arrival -> snapshot published, microseconds, last kLatencySamples frames.
  static constexpr int kLatencySamples = 4096;
  std::vector<std::uint32_t> latency_samples() const;
  std::uint64_t frames_processed() const { return processed_.load(); }
  int modbus_port() const;  // the bound port (useful with port 0), 0 without Modbus

 private:
  void capture_loop();
  void vision_loop();
  void set_camera_error(ErrorCode e, const std::string& why);
  bool sleep_interruptible(int ms);

  DaemonConfig cfg_;
  DaemonParts parts_;
  JointMap joints_;
  FrameQueue queue_;
  SnapshotStore store_;
  ControlRequests control_;
  std::unique_ptr<ModbusServer> modbus_;
  FrameLog frame_log_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> streaming_{false};
  std::atomic<ErrorCode> camera_error_{ErrorCode::None};
  std::atomic<bool> gpio_fault_{false};
  std::atomic<std::uint64_t> last_frame_ns_{0};
  std::atomic<std::uint64_t> processed_{0};
  mutable std::mutex latency_mu_;
  std::vector<std::uint32_t> latency_;  // ring, written by the vision thread
  std::uint64_t latency_n_ = 0;
  std::thread capture_, vision_, modbus_thread_;
  bool started_ = false;
};

}  // namespace posegraph::daemon
