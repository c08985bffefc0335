// posegraphd figures, printed as medians and p99 (a bench command, not a test):
//   1. frame arrival -> snapshot published, with frames arriving at 30 fps;
//   2. the vision loop's throughput with frames offered as fast as possible, alone and with 16
//      Modbus clients polling at 100 Hz over loopback, in the same run;
//   3. the Modbus round trip those clients see.
//
//   ./build/bench/bench_daemon [seconds per phase, default 5]
//
// The daemon is the real one (capture, vision and Modbus threads) on a MockCamera and the
// system clock; the graph is built from the generated motions, or from the CMU clips when
// ../shared/mocap/train (or $POSEGRAPH_MOCAP_DIR) is there (BuildOptions' defaults: about
// 5,700 nodes).
#include <modbus/modbus.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <thread>

#include "algo/mocap/motion_gen.h"
#include "algo/offline/build.h"
#include "algo/offline/clip_renderer.h"
#include "daemon/daemon.h"
#include "daemon/mock/recording_notifier.h"
#include "hal/log/log.h"
#include "hal/mock/mock_camera.h"
#include "hal/system/system_clock.h"
#include "tests/mocap_dir.h"

using namespace posegraph;
using namespace posegraph::daemon;
namespace fs = std::filesystem;
using clk = std::chrono::steady_clock;

namespace {

double pct(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * static_cast<double>(v.size() - 1))];
}

Graph make_graph(std::string& source) {
  const std::string dir = test::mocap_dir();
  std::vector<Motion> clips;
  BuildOptions bo;
  if (fs::exists(dir + "/02_01.bvh")) {
    for (const auto& e : fs::directory_iterator(dir))
      if (e.path().extension() == ".bvh")
        if (auto m = read_bvh(e.path().string())) clips.push_back(std::move(m).value());
    source = "CMU clips";
  } else {
    clips = generate_training_set(4, 5);
    bo.node_threshold = 0.25;
    bo.edge_threshold = 0.6;
    source = "generated motions";
  }
  auto g = build_graph(clips, CameraModel{}, bo);
  if (!g) {
    std::fprintf(stderr, "bench_daemon: %s\n", g.error().c_str());
    std::exit(1);
  }
  return std::move(g).value();
}

std::vector<Image8> make_frames(const Graph& g) {
  std::vector<Image8> frames;
  const Motion clip = generate_demo_motion({});
  ClipRenderer r(clip.skeleton, g.camera(), g.meta().scale);
  for (int i = 0; i < clip.frame_count() && frames.size() < 150; i += 4)
    frames.push_back(r.render(clip.frame(i), static_cast<unsigned>(i)));
  return frames;
}

DaemonConfig config() {
  DaemonConfig c;
  c.source = "bench";
  c.graph_path = "(in memory)";
  c.modbus_bind = "127.0.0.1";
  c.modbus_port = 0;
  c.lag = 6;
  return c;
}

struct Pollers {
  std::atomic<bool> stop{false};
  std::vector<std::thread> threads;
  std::vector<std::vector<double>> rtt_us;
  std::atomic<int> failures{0};
  void start(int port, int clients, int hz) {
    rtt_us.resize(static_cast<std::size_t>(clients));
    for (int i = 0; i < clients; ++i)
      threads.emplace_back([this, port, hz, i] {
        modbus_t* c = modbus_new_tcp("127.0.0.1", port);
        modbus_set_response_timeout(c, 1, 0);
        if (modbus_connect(c) != 0) {
          ++failures;
          modbus_free(c);
          return;
        }
        std::uint16_t regs[125];
        auto next = clk::now();
        while (!stop) {
          const auto t0 = clk::now();
          if (modbus_read_input_registers(c, 0, 66, regs) != 66) ++failures;
          rtt_us[static_cast<std::size_t>(i)].push_back(std::chrono::duration<double, std::micro>(clk::now() - t0).count());
          next += std::chrono::microseconds(1'000'000 / hz);
          std::this_thread::sleep_until(next);
        }
        modbus_close(c);
        modbus_free(c);
      });
  }
  void finish() {
    stop = true;
    for (auto& t : threads) t.join();
  }
};

// Frames offered as fast as the camera can: how many the vision loop processes per second.
double throughput(const Graph& g, const std::vector<Image8>& frames, int seconds, int clients, Pollers* pollers) {
  hal::SystemClock clock;
  hal::MockCamera cam(clock);
  for (const auto& f : frames) cam.queue_frame(f);
  RecordingNotifier notes;
  // Lossless hand-over: the capture thread waits for room instead of copying frames that would
  // be dropped, so the figure is the vision loop's own rate, not the copy loop's CPU appetite.
  DaemonConfig cfg = config();
  cfg.camera_backend = "file";
  cfg.file_realtime = false;
  Daemon d(cfg, DaemonParts{g, cam, nullptr, clock, notes});
  if (!d.start()) std::exit(1);
  if (clients) pollers->start(d.modbus_port(), clients, 100);
  std::this_thread::sleep_for(std::chrono::milliseconds(500));  // warm up
  const std::uint64_t n0 = d.frames_processed();
  const auto t0 = clk::now();
  std::this_thread::sleep_for(std::chrono::seconds(seconds));
  const double fps = static_cast<double>(d.frames_processed() - n0) / std::chrono::duration<double>(clk::now() - t0).count();
  if (clients) pollers->finish();
  d.stop();
  return fps;
}

}  // namespace

int main(int argc, char** argv) {
  const int seconds = argc > 1 ? std::max(1, std::atoi(argv[1])) : 5;
  set_log_level(LogLevel::Warn);
  std::string source;
  const Graph g = make_graph(source);
  const std::vector<Image8> frames = make_frames(g);
  std::printf("graph: %d nodes from %s; %zu test frames; %d s per phase; lag 6\n", g.node_count(), source.c_str(),
              frames.size(), seconds);

  // 1. Latency at 30 fps: a feeder queues one frame every 33.3 ms.
  {
    hal::SystemClock clock;
    hal::MockCamera cam(clock);
    cam.set_loop(false);
    RecordingNotifier notes;
    Daemon d(config(), DaemonParts{g, cam, nullptr, clock, notes});
    if (!d.start()) return 1;
    const auto end = clk::now() + std::chrono::seconds(seconds);
    auto next = clk::now();
    for (std::size_t i = 0; clk::now() < end; ++i) {
      cam.queue_frame(frames[i % frames.size()]);
      next += std::chrono::microseconds(33'333);
      std::this_thread::sleep_until(next);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    const auto lat = d.latency_samples();
    std::vector<double> v(lat.begin(), lat.end());
    std::printf("frame arrival -> snapshot published at 30 fps: median %.0f us, p99 %.0f us (%zu frames, %llu dropped)\n",
                pct(v, 0.5), pct(v, 0.99), v.size(), static_cast<unsigned long long>(d.dropped()));
    d.stop();
  }

  // 2 and 3. Throughput alone, then with 16 clients polling at 100 Hz, in the same run.
  Pollers none, sixteen;
  const double alone = throughput(g, frames, seconds, 0, &none);
  const double loaded = throughput(g, frames, seconds, 16, &sixteen);
  std::vector<double> all;
  for (const auto& r : sixteen.rtt_us) all.insert(all.end(), r.begin(), r.end());
  std::printf("vision throughput, frames offered as fast as possible: %.1f fps alone, %.1f fps with 16 clients "
              "(%+.1f%%)\n",
              alone, loaded, 100.0 * (loaded - alone) / alone);
  std::printf("Modbus round trip (FC04, 66 registers), 16 clients at 100 Hz: median %.0f us, p99 %.0f us, "
              "%zu requests, %d failures\n",
              pct(all, 0.5), pct(all, 0.99), all.size(), sixteen.failures.load());
  return 0;
}
