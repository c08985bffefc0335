#pragma once
// posegraphd assembled from its parts. The parts (graph, camera, GPIO, clock, notifier) are
// handed in by reference — main.cpp and backends.cpp choose the real backends, tests pass
// mocks — so two daemons can run side by side in one test process. The core sees only the
// HAL roles (hal/camera.h, hal/gpio.h, hal/clock.h), never a backend.
//
// Threads: capture (camera -> FrameQueue, capture.cpp), vision (FrameQueue -> pipeline ->
// snapshot, GPIO, watchdog, vision.cpp), Modbus (poll loop answering from the snapshot,
// modbus/server.cpp). No thread blocks another: the queue drops the oldest frame, the snapshot
// is copied under a short lock. Every wait is on the Clock, so a MockClock drives them all.
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "algo/core/result.h"
#include "algo/graph/graph.h"
#include "daemon/config.h"
#include "daemon/frame_log.h"
#include "daemon/frame_queue.h"
#include "daemon/joint_map.h"
#include "daemon/notify.h"
#include "daemon/snapshot.h"
#include "daemon/status_word.h"
#include "hal/camera.h"
#include "hal/clock.h"
#include "hal/gpio.h"

namespace posegraph::daemon {

class ModbusServer;

// The camera request a configuration makes (the daemon's, and --check-config's).
hal::CameraConfig camera_config(const DaemonConfig& c);

struct DaemonParts {
  const Graph& graph;
  hal::Camera& camera;  // started with cfg.camera_id; lossless() decides how frames queue
  hal::Gpio* gpio;      // nullptr: no GPIO
  const hal::Clock& clock;
  Notifier& notifier;
};

class Daemon {
 public:
  Daemon(const DaemonConfig& cfg, const DaemonParts& parts);
  ~Daemon();
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  // Checks the configuration against the graph (check_against_graph), binds Modbus, opens
  // GPIO, starts the threads. A GPIO that cannot be opened is a fault (logged, error code), not
  // a reason to exit.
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
  struct Vision;  // the vision loop's state (vision.cpp)

  // capture.cpp
  void capture_loop();
  bool stream_frames(int& backoff);  // true: restart the camera
  void set_camera_error(ErrorCode e, const std::string& why);
  bool sleep_interruptible(int ms);  // on the clock; false once stop() was called
  void pause_briefly();              // one short wait on the clock (no busy spin)

  // vision.cpp: vision_loop() runs these steps once per frame (or per wake-up without one).
  void vision_loop();
  void take_control_requests(Vision& v);
  void poll_reacquire_input(Vision& v);
  void process_frame(Vision& v, QueuedFrame& f);
  StatusWord publish_status(Vision& v, std::uint64_t now);
  void record_latency(std::uint32_t us);
  void feed_watchdog(Vision& v, std::uint64_t now);
  void notify_status(Vision& v, std::uint64_t now, const StatusWord& w);

  DaemonConfig cfg_;
  DaemonParts parts_;
  JointMap joints_;
  FrameQueue queue_;
  SnapshotStore store_;
  ControlRequests control_;
  std::unique_ptr<ModbusServer> modbus_;
  FrameLog frame_log_;
  std::atomic<bool> stop_{false};
  std::mutex stop_mu_;  // with stop_cv_: wakes sleep_interruptible() at stop()
  std::condition_variable stop_cv_;
  std::atomic<bool> streaming_{false};
  std::atomic<ErrorCode> camera_error_{ErrorCode::None};
  std::atomic<bool> gpio_fault_{false};
  std::atomic<std::uint64_t> processed_{0};
  std::atomic<std::uint64_t> captured_{0};  // frames the camera delivered (for the achieved rate)
  mutable std::mutex latency_mu_;
  std::vector<std::uint32_t> latency_;  // ring, written by the vision thread
  std::uint64_t latency_n_ = 0;
  std::thread capture_, vision_, modbus_thread_;
  bool started_ = false;
};

}  // namespace posegraph::daemon
