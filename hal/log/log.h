#pragma once
// The one logger of every module (hal, daemon, modbus): a level and a module tag, to stderr,
// which journald keeps:
//   posegraphd[camera] warn: no frame for 1000 ms
// Lines below the level (set_log_level, `[log] level` in posegraphd.toml) are dropped, for
// every module alike. One write() per line, so lines from different threads never interleave;
// formats into a stack buffer, so it never allocates.
//
// journald priorities: when stderr is the journal (systemd sets JOURNAL_STREAM to its
// device:inode, see sd-daemon(3)) posegraphd turns on sd-daemon.h prefixes ("<3>" error,
// "<4>" warn, "<6>" info, "<7>" debug), so `journalctl -p warning -u posegraphd` works. On a
// terminal or a pipe lines carry no prefix. posegraphd calls use_journal_prefixes_if_journal()
// at start-up; set_journal_prefixes() forces either way.
//
// Per-connection or per-peer messages go through a LogLimiter, so a port scanner or a client
// reconnecting in a loop cannot flood the journal over months.
//
// This library sits below hal/ and daemon/ and depends on nothing of posegraph.
#include <cstdint>

namespace posegraph {

enum class LogLevel : int { Debug = 0, Info = 1, Warn = 2, Error = 3 };

void set_log_level(LogLevel level);
LogLevel log_level();
bool log_enabled(LogLevel level);  // not filtered out by the level
bool parse_log_level(const char* name, LogLevel& out);  // "debug", "info", "warn", "error"
const char* log_level_name(LogLevel level);
int journal_priority(LogLevel level);  // syslog priority: 7 debug, 6 info, 4 warn, 3 error

void set_journal_prefixes(bool on);
bool journal_prefixes();
bool stderr_is_journal();  // JOURNAL_STREAM names the device:inode of fd 2
void use_journal_prefixes_if_journal();

// Where lines go (default 2, stderr). For tests that read the lines back from a pipe.
void set_log_fd(int fd);

[[gnu::format(printf, 3, 4)]] void log(LogLevel level, const char* module, const char* fmt, ...);

// At most `lines` messages per `window_ns`; the rest are counted and reported as one warning
// ("N messages suppressed in the last S s") when the next window opens. Time comes from the
// caller (a Clock's now_ns()), so tests drive it. Not thread-safe: one per thread or loop.
class LogLimiter {
 public:
  LogLimiter(const char* module, int lines, std::uint64_t window_ns)
      : module_(module), lines_max_(lines), window_ns_(window_ns) {}
  // True: log this message. Counts it as suppressed otherwise.
  bool allow(std::uint64_t now_ns);
  std::uint64_t suppressed_total() const { return suppressed_total_; }

 private:
  const char* module_;
  int lines_max_;
  std::uint64_t window_ns_;
  std::uint64_t window_start_ = 0;
  bool started_ = false;
  int lines_ = 0;
  int suppressed_ = 0;
  std::uint64_t suppressed_total_ = 0;
};

}  // namespace posegraph
