// posegraphd: the capture daemon. Parses its arguments, loads and checks the configuration and
// the graph, and assembles the daemon from the backends backends.cpp makes; everything else
// receives its parts by reference.
#include <signal.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstring>
#include <exception>
#include <memory>
#include <string>

#include "algo/graph/graph.h"
#include "daemon/backends.h"
#include "daemon/config.h"
#include "daemon/daemon.h"
#include "daemon/joint_map.h"
#include "daemon/notify.h"
#include "hal/log/log.h"
#include "hal/system/system_clock.h"

using namespace posegraph;
using namespace posegraph::daemon;

namespace {

constexpr const char* kDefaultConfig = POSEGRAPH_SYSCONFDIR "/posegraph/posegraphd.toml";
constexpr int kExitUsage = 2;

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
  if (auto jm = check_against_graph(out.cfg, out.graph); !jm) {
    std::fprintf(stderr, "posegraphd: configuration error: %s\n", jm.error().c_str());
    return kExitConfig;
  }
  return 0;
}

int run(const Loaded& l, sigset_t& sigs) {
  hal::SystemClock clock;
  std::unique_ptr<hal::Camera> camera = make_camera(l.cfg, clock);
  std::unique_ptr<hal::Gpio> gpio = make_gpio(l.cfg);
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
  return 0;
}

void stop_during_startup(int) { _exit(0); }

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"posegraphd: the posegraph capture daemon (camera -> pose -> Modbus/TCP, GPIO)"};
  app.footer("exit codes: 0 clean stop, 1 failure at start, 2 bad arguments, 78 configuration error");
  std::string config = kDefaultConfig, check_config;
  app.add_option("-c,--config", config, "run the daemon with this configuration")
      ->type_name("FILE")
      ->capture_default_str();
  app.add_option("--check-config", check_config, "check a configuration and its graph, then exit")
      ->type_name("FILE");
  app.set_version_flag("--version", std::string("posegraphd ") + POSEGRAPH_VERSION);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);  // prints help, the version or the error
    return rc == 0 ? 0 : kExitUsage;
  }
  const bool check = !check_config.empty();
  if (check) config = check_config;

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
    // The camera opened and closed again: what it negotiates (format, size, stride, frame
    // rate), or why it is not available now (not a configuration error).
    const hal::SystemClock clock;
    const auto camera = make_camera(l.cfg, clock);
    if (camera->start(camera_config(l.cfg)) != hal::CameraStatus::Ok)
      std::printf("camera: not available now: %s\n", camera->message().c_str());
    else if (const hal::StreamInfo info = camera->stream_info(); !info.text.empty())
      std::printf("camera: %s\n", info.text.c_str());
    camera->stop();
    return 0;
  }
  LogLevel level = LogLevel::Info;
  parse_log_level(l.cfg.log_level.c_str(), level);
  set_log_level(level);
  use_journal_prefixes_if_journal();  // "<4>..." priorities when stderr is the journal

  try {
    return run(l, sigs);
  } catch (const std::exception& e) {  // only start-up can throw (e.g. out of memory)
    log(LogLevel::Error, "daemon", "%s", e.what());
    return 1;
  }
}
