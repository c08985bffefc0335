// soak_posegraphd [FRAMES] [POSEGRAPHD] [GRAPH]: the real posegraphd replaying the golden
// session's frames in a loop (file camera, lossless, as fast as it goes) while 16 Modbus
// clients poll and one more connects, reads and disconnects in a loop (max_clients 17). Samples the daemon's
// RSS, open descriptors and threads every 0.5 s and prints the series summary: the values at
// the end of warm-up (the first 10% of the frames) against the end and the maximum after
// warm-up. Exits 1 if descriptors or threads grew after warm-up, or a client saw errors.
#include <modbus/modbus.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

struct Sample {
  double t = 0;
  std::uint32_t frames = 0;
  long rss_kb = 0;
  int fds = 0, threads = 0;
};

long status_field(pid_t pid, const char* key) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/status");
  for (std::string line; std::getline(f, line);)
    if (line.rfind(key, 0) == 0) return std::strtol(line.c_str() + std::strlen(key), nullptr, 10);
  return -1;
}
int count_fds(pid_t pid) {
  std::error_code ec;
  int n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator("/proc/" + std::to_string(pid) + "/fd", ec)) ++n;
  return n;
}

modbus_t* connect(int port) {
  modbus_t* c = modbus_new_tcp("127.0.0.1", port);
  if (!c) return nullptr;
  modbus_set_response_timeout(c, 2, 0);
  if (modbus_connect(c) != 0) {
    modbus_free(c);
    return nullptr;
  }
  return c;
}
void close_client(modbus_t* c) {
  if (!c) return;
  modbus_close(c);
  modbus_free(c);
}
bool read_sequence(modbus_t* c, std::uint32_t& seq) {
  std::uint16_t r[4];
  if (modbus_read_input_registers(c, 0, 4, r) != 4) return false;
  seq = (std::uint32_t{r[2]} << 16) | r[3];
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  const long frames = argc > 1 ? std::atol(argv[1]) : 100000;
  const std::string daemon = argc > 2 ? argv[2] : POSEGRAPHD_PATH;
  const std::string graph = argc > 3 ? argv[3] : POSEGRAPH_DEFAULT_GRAPH;
  const fs::path dir = fs::temp_directory_path() / ("posegraph_soak_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const int port = 20000 + getpid() % 20000;
  const std::string cfg = (dir / "soak.toml").string();
  std::ofstream(cfg) << "[graph]\npath = \"" << graph << "\"\n[camera]\nbackend = \"file\"\nfile = \""
                     << POSEGRAPH_SOURCE_DIR << "/tests/data/golden/frames\"\nloop = true\nrealtime = false\n"
                     << "[modbus]\nbind = \"127.0.0.1\"\nmax_clients = 17\nport = " << port << "\n[log]\nlevel = \"warn\"\n";
  const pid_t pid = fork();
  if (pid == 0) {
    std::freopen((dir / "posegraphd.log").c_str(), "w", stderr);
    execl(daemon.c_str(), daemon.c_str(), "--config", cfg.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  std::atomic<bool> stop{false};
  std::atomic<long> polls{0}, poll_errors{0}, reconnects{0}, reconnect_errors{0};
  std::atomic<std::uint32_t> latest{0};
  // Wait for the daemon to answer.
  for (int i = 0; i < 300; ++i) {
    modbus_t* c = connect(port);
    std::uint32_t s = 0;
    const bool ok = c && read_sequence(c, s);
    close_client(c);
    if (ok) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  std::vector<std::thread> threads;
  for (int k = 0; k < 16; ++k)
    threads.emplace_back([&] {
      modbus_t* c = connect(port);
      while (!stop) {
        std::uint32_t s = 0;
        if (c && read_sequence(c, s)) {
          ++polls;
          if (s > latest) latest = s;
        } else {
          ++poll_errors;
          close_client(c);
          c = connect(port);
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(10));  // 100 Hz per client
      }
      close_client(c);
    });
  threads.emplace_back([&] {
    while (!stop) {
      modbus_t* c = connect(port);
      std::uint32_t s = 0;
      if (c && read_sequence(c, s)) ++reconnects;
      else ++reconnect_errors;
      close_client(c);
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  });

  std::vector<Sample> samples;
  const auto t0 = Clock::now();
  while (latest < frames) {
    int st = 0;
    if (waitpid(pid, &st, WNOHANG) == pid) {
      std::fprintf(stderr, "soak: posegraphd exited early (%d); see %s\n", st, (dir / "posegraphd.log").c_str());
      stop = true;
      for (auto& t : threads) t.join();
      return 1;
    }
    Sample s;
    s.t = std::chrono::duration<double>(Clock::now() - t0).count();
    s.frames = latest;
    s.rss_kb = status_field(pid, "VmRSS:");
    s.threads = static_cast<int>(status_field(pid, "Threads:"));
    s.fds = count_fds(pid);
    samples.push_back(s);
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
  }
  stop = true;
  for (auto& t : threads) t.join();
  kill(pid, SIGTERM);
  int st = 0;
  waitpid(pid, &st, 0);
  fs::remove_all(dir);

  std::size_t warm = 0;
  while (warm + 1 < samples.size() && samples[warm].frames < frames / 10) ++warm;
  const Sample& w = samples[warm];
  const Sample& e = samples.back();
  long rss_max = 0;
  int fd_max = 0, th_max = 0, fd_min = 1 << 30;
  for (std::size_t i = warm; i < samples.size(); ++i) {
    rss_max = std::max(rss_max, samples[i].rss_kb);
    fd_max = std::max(fd_max, samples[i].fds);
    fd_min = std::min(fd_min, samples[i].fds);
    th_max = std::max(th_max, samples[i].threads);
  }
  const double secs = e.t > 0 ? e.t : 1;
  std::printf("soak: %u frames in %.1f s (%.0f frames/s), %zu samples, warm-up ends at %u frames (%.1f s)\n", e.frames,
              secs, e.frames / secs, samples.size(), w.frames, w.t);
  std::printf("soak: RSS kB     warm-up %ld  end %ld  max %ld  growth %+ld\n", w.rss_kb, e.rss_kb, rss_max,
              e.rss_kb - w.rss_kb);
  std::printf("soak: open fds   warm-up %d  end %d  min %d  max %d (the reconnecting client makes it vary by 1)\n",
              w.fds, e.fds, fd_min, fd_max);
  std::printf("soak: threads    warm-up %d  end %d  max %d\n", w.threads, e.threads, th_max);
  std::printf("soak: modbus     %ld polls by 16 clients (%ld errors), %ld reconnect-and-read cycles (%ld errors)\n",
              polls.load(), poll_errors.load(), reconnects.load(), reconnect_errors.load());
  std::printf("soak: posegraphd exit status %d\n", WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st));
  const bool grew = fd_max > w.fds + 1 || th_max > w.threads;
  return grew || poll_errors > 0 || reconnect_errors > 0 || !WIFEXITED(st) || WEXITSTATUS(st) != 0 ? 1 : 0;
}
