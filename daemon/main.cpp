// posegraphd: the capture daemon. This is the one place that chooses backends and assembles
// the daemon; everything else receives its parts by reference.
#include <signal.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <exception>
#include <memory>
#include <string>

#include "algo/graph/graph.h"
#include "config.h"
#include "daemon.h"
#include "hal/file/file_camera.h"
#include "hal/gpiod/gpiod_gpio.h"
#include "hal/libcamera/libcamera_camera.h"
#include "hal/system/system_clock.h"
#include "log.h"
#include "notify.h"

using namespace posegraph;
using namespace posegraph::daemon;

namespace {

constexpr const char* kDefaultConfig = POSEGRAPH_SYSCONFDIR "/posegraph/posegraphd.toml";

void usage(std::FILE* to) {
  std::fprintf(to,
               "usage: posegraphd [--config FILE]     run the daemon (default %s)\n"
               "       posegraphd --check-config FILE check a configuration and its graph, then exit\n"
               "       posegraphd --version\n"
               "exit codes: 0 clean stop, 1 failure at start, 78 configuration error\n",
               kDefaultConfig);
}

// Loads the configuration and the graph it names, and checks one against the other.
struct Loaded {
  DaemonConfig cfg;
  Graph graph;
};
int load(const std::string& path, Loaded& out) {
  auto cfg = load_config(path);
  if (!cfg) {
    std::fprintf(stderr, "posegraphd: configuration error: %s\n", cfg.error().c_str());
    return kExitConfig;
  }
  out.cfg = std::move(cfg).value();
  auto g = Graph::load(out.cfg.graph_path);
  if (!g) {
    std::fprintf(stderr, "posegraphd: configuration error: %s: graph.path: %s\n", path.c_str(), g.error().c_str());
    return kExitConfig;
  }
  out.graph = std::move(g).value();
  const CameraModel& gc = out.graph.camera();
  if (gc.width != out.cfg.width || gc.height != out.cfg.height) {
    std::fprintf(stderr,
                 "posegraphd: configuration error: %s: camera.width/height %dx%d differ from the graph's camera %dx%d\n",
                 path.c_str(), out.cfg.width, out.cfg.height, gc.width, gc.height);
    return kExitConfig;
  }
  if (auto jm = resolve_joints(out.graph.skeleton(), out.cfg.joints); !jm) {
    std::fprintf(stderr, "posegraphd: configuration error: %s: %s\n", path.c_str(), jm.error().c_str());
    return kExitConfig;
  }
  return 0;
}

void stop_during_startup(int) { _exit(0); }

}  // namespace

int main(int argc, char** argv) {
  std::string config = kDefaultConfig;
  bool check = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if ((a == "--config" || a == "-c" || a == "--check-config") && i + 1 < argc) {
      check = check || a == "--check-config";
      config = argv[++i];
    } else if (a == "--version") {
      std::printf("posegraphd %s\n", POSEGRAPH_VERSION);
      return 0;
    } else if (a == "--help" || a == "-h") {
      usage(stdout);
      return 0;
    } else {
      std::fprintf(stderr, "posegraphd: unknown argument '%s'\n", a.c_str());
      usage(stderr);
      return 2;
    }
  }

  // Modbus peers that vanish must not kill us with SIGPIPE.
  signal(SIGPIPE, SIG_IGN);
  // While loading (a large graph, a slow disk) SIGTERM/SIGINT end the process at once with the
  // documented clean-stop code; loading writes nothing, so there is nothing to undo.
  signal(SIGTERM, stop_during_startup);
  signal(SIGINT, stop_during_startup);
  Loaded l;
  try {
    if (int rc = load(config, l); rc) return rc;
  } catch (const std::exception& e) {  // out of memory; every other failure is a Result
    std::fprintf(stderr, "posegraphd: %s: cannot load: %s\n", config.c_str(), e.what());
    return 1;
  }
  // From here on signals are taken synchronously by the main thread; every thread started
  // later inherits the mask.
  sigset_t sigs;
  sigemptyset(&sigs);
  sigaddset(&sigs, SIGTERM);
  sigaddset(&sigs, SIGINT);
  pthread_sigmask(SIG_BLOCK, &sigs, nullptr);
  if (check) {
    std::printf("%s: OK (graph %s: %d nodes; camera %s %dx%d; modbus %s:%d unit %d%s)\n", config.c_str(),
                l.cfg.graph_path.c_str(), l.graph.node_count(), l.cfg.camera_backend.c_str(), l.cfg.width,
                l.cfg.height, l.cfg.modbus_bind.c_str(), l.cfg.modbus_port, l.cfg.unit_id,
                l.cfg.modbus_enabled ? "" : " (disabled)");
    return 0;
  }
  LogLevel level = LogLevel::Info;
  parse_log_level(l.cfg.log_level.c_str(), level);
  set_log_level(level);

  try {
    hal::SystemClock clock;
    std::unique_ptr<hal::Camera> camera;
    if (l.cfg.camera_backend == "file") {
      hal::FileCameraOptions fo;
      fo.path = l.cfg.file_path;
      fo.loop = l.cfg.file_loop;
      fo.realtime = l.cfg.file_realtime;
      fo.fps = l.cfg.fps;
      fo.clock = &clock;
      camera = std::make_unique<hal::FileCamera>(fo);
    } else {
      camera = hal::make_libcamera_camera();
    }
    std::unique_ptr<hal::Gpio> gpio;
    if (l.cfg.gpio_backend == "gpiod") {
      hal::GpiodConfig gc;
      gc.chip = l.cfg.gpio_chip;
      gc.offsets = l.cfg.line_offsets;
      gc.active_low = l.cfg.line_active_low;
      gc.input_offset = l.cfg.reacquire_offset;
      gc.input_active_low = l.cfg.reacquire_active_low;
      gpio = hal::make_gpiod_gpio(gc);
    }
    SystemdNotifier notifier;
    Daemon d(l.cfg, DaemonParts{l.graph, *camera, gpio.get(), clock, notifier});
    if (Status s = d.start(); !s) {
      log(LogLevel::Error, "daemon", "%s", s.error().c_str());
      return 1;
    }
    int sig = 0;
    while (sigwait(&sigs, &sig) != 0) {
    }
    log(LogLevel::Info, "daemon", "%s: stopping", strsignal(sig));
    d.stop();
  } catch (const std::exception& e) {  // only start-up can throw (e.g. out of memory)
    log(LogLevel::Error, "daemon", "%s", e.what());
    return 1;
  }
  return 0;
}
