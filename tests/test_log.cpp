// The one logger (hal/log/log.h): the level filter holds for every module, Modbus included;
// journald priority prefixes; rate limiting bounds a flood of per-peer messages.
#include "hal/log/log.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <string>

#include "daemon/modbus/server.h"

using namespace posegraph;
using namespace posegraph::daemon;

namespace {

// Captures the log in a pipe for the life of the object; restores stderr, the level and the
// prefixes afterwards.
class Capture {
 public:
  Capture() {
    EXPECT_EQ(::pipe2(fds_, O_NONBLOCK | O_CLOEXEC), 0);
    set_log_fd(fds_[1]);
  }
  ~Capture() {
    set_log_fd(2);
    set_log_level(LogLevel::Info);
    set_journal_prefixes(false);
    ::close(fds_[0]);
    ::close(fds_[1]);
  }
  std::string text() {
    char buf[4096];
    for (ssize_t n; (n = ::read(fds_[0], buf, sizeof buf)) > 0;) text_.append(buf, static_cast<std::size_t>(n));
    return text_;
  }
  int count(const std::string& needle) {
    const std::string t = text();
    int n = 0;
    for (std::size_t p = t.find(needle); p != std::string::npos; p = t.find(needle, p + 1)) ++n;
    return n;
  }

 private:
  int fds_[2] = {-1, -1};
  std::string text_;
};

int connect_to(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

ModbusServerConfig local_config() {
  ModbusServerConfig cfg;
  cfg.bind = "127.0.0.1";
  cfg.port = 0;
  return cfg;
}

}  // namespace

// Starts a server at `level`, connects one client and returns what the server logged.
std::string modbus_log_at(LogLevel level) {
  Capture cap;
  set_log_level(level);
  SnapshotStore store;
  ControlRequests control;
  ModbusServer server(local_config(), store, control);
  EXPECT_TRUE(server.start().ok());
  const int fd = connect_to(server.port());
  EXPECT_GE(fd, 0);
  for (int i = 0; i < 100 && server.counters().accepted < 1; ++i) server.poll_once(10);
  EXPECT_EQ(server.counters().accepted, 1u);
  if (fd >= 0) ::close(fd);
  return cap.text();
}

TEST(Log, LevelFilterHoldsForModbusLines) {
  EXPECT_EQ(modbus_log_at(LogLevel::Error), "") << "level error still printed Modbus lines";
  const std::string info = modbus_log_at(LogLevel::Info);
  EXPECT_NE(info.find("posegraphd[modbus] info: listening on 127.0.0.1:"), std::string::npos) << info;
  EXPECT_NE(info.find(" connected (1 of "), std::string::npos) << info;
}

TEST(Log, LevelFilterDropsLowerLevels) {
  Capture cap;
  set_log_level(LogLevel::Warn);
  log(LogLevel::Debug, "test", "debug %d", 1);
  log(LogLevel::Info, "test", "info %d", 2);
  log(LogLevel::Warn, "test", "warn %d", 3);
  log(LogLevel::Error, "test", "error %d", 4);
  EXPECT_EQ(cap.text(), "posegraphd[test] warn: warn 3\nposegraphd[test] error: error 4\n");
}

TEST(Log, JournalPrefixesAreSyslogPriorities) {
  Capture cap;
  set_log_level(LogLevel::Debug);
  set_journal_prefixes(true);
  log(LogLevel::Debug, "camera", "d");
  log(LogLevel::Info, "camera", "i");
  log(LogLevel::Warn, "modbus", "w");
  log(LogLevel::Error, "daemon", "e");
  set_journal_prefixes(false);
  log(LogLevel::Warn, "modbus", "plain");
  EXPECT_EQ(cap.text(),
            "<7>posegraphd[camera] debug: d\n"
            "<6>posegraphd[camera] info: i\n"
            "<4>posegraphd[modbus] warn: w\n"
            "<3>posegraphd[daemon] error: e\n"
            "posegraphd[modbus] warn: plain\n");
}

TEST(Log, StderrIsTheJournalOnlyWhenJournalStreamNamesIt) {
  struct stat st {};
  ASSERT_EQ(::fstat(2, &st), 0);
  const std::string mine = std::to_string(st.st_dev) + ":" + std::to_string(st.st_ino);
  const char* old = std::getenv("JOURNAL_STREAM");
  const std::string saved = old ? old : "";
  ::unsetenv("JOURNAL_STREAM");
  EXPECT_FALSE(stderr_is_journal());
  ::setenv("JOURNAL_STREAM", mine.c_str(), 1);
  EXPECT_TRUE(stderr_is_journal());
  ::setenv("JOURNAL_STREAM", (std::to_string(st.st_dev) + ":" + std::to_string(st.st_ino + 1)).c_str(), 1);
  EXPECT_FALSE(stderr_is_journal());  // inherited by a child whose stderr went elsewhere
  ::setenv("JOURNAL_STREAM", "garbage", 1);
  EXPECT_FALSE(stderr_is_journal());
  if (old)
    ::setenv("JOURNAL_STREAM", saved.c_str(), 1);
  else
    ::unsetenv("JOURNAL_STREAM");
}

TEST(Log, LimiterAllowsABurstThenCountsAndReports) {
  Capture cap;
  constexpr std::uint64_t kWindow = 10'000'000'000ull;
  LogLimiter lim("peer", 5, kWindow);
  int allowed = 0;
  for (int i = 0; i < 1000; ++i) allowed += lim.allow(1'000 + static_cast<std::uint64_t>(i)) ? 1 : 0;
  EXPECT_EQ(allowed, 5);
  EXPECT_EQ(lim.suppressed_total(), 995u);
  EXPECT_EQ(cap.text(), "");
  EXPECT_FALSE(lim.allow(1'000 + kWindow - 1));  // still the first window
  EXPECT_TRUE(lim.allow(1'000 + kWindow));       // a new window: allowed again, and the report
  EXPECT_EQ(cap.text(), "posegraphd[peer] warn: 996 messages suppressed in the last 10 s\n");
}

// A client reconnecting in a loop (here: refused by the allow list) cannot flood the log.
TEST(Log, ModbusConnectionFloodIsRateLimited) {
  Capture cap;
  SnapshotStore store;
  ControlRequests control;
  ModbusServerConfig cfg = local_config();
  cfg.allow = {"10.0.0.0/8"};
  ModbusServer server(cfg, store, control);
  ASSERT_TRUE(server.start().ok());
  constexpr int kFlood = 200;
  for (int i = 0; i < kFlood; ++i) {
    const int fd = connect_to(server.port());
    ASSERT_GE(fd, 0);
    for (int k = 0; k < 200 && server.counters().refused < static_cast<std::uint64_t>(i + 1); ++k) server.poll_once(5);
    ::close(fd);
  }
  EXPECT_EQ(server.counters().refused, static_cast<std::uint64_t>(kFlood));
  const int lines = cap.count("not in the allow list");
  EXPECT_GE(lines, 1);
  EXPECT_LE(lines, 20) << "every refused connection was logged";
}
