#include "hal/log/log.h"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace posegraph {
namespace {
std::atomic<int> g_level{static_cast<int>(LogLevel::Info)};
std::atomic<bool> g_prefixes{false};
std::atomic<int> g_fd{STDERR_FILENO};
const char* const kNames[] = {"debug", "info", "warn", "error"};
constexpr int kPriorities[] = {7, 6, 4, 3};  // LOG_DEBUG, LOG_INFO, LOG_WARNING, LOG_ERR

int index_of(LogLevel level) { return std::clamp(static_cast<int>(level), 0, 3); }
}  // namespace

void set_log_level(LogLevel level) { g_level = static_cast<int>(level); }
LogLevel log_level() { return static_cast<LogLevel>(g_level.load()); }
bool log_enabled(LogLevel level) { return static_cast<int>(level) >= g_level.load(std::memory_order_relaxed); }
const char* log_level_name(LogLevel level) { return kNames[index_of(level)]; }
int journal_priority(LogLevel level) { return kPriorities[index_of(level)]; }

bool parse_log_level(const char* name, LogLevel& out) {
  for (int i = 0; i < 4; ++i)
    if (std::strcmp(name, kNames[i]) == 0) {
      out = static_cast<LogLevel>(i);
      return true;
    }
  return false;
}

void set_journal_prefixes(bool on) { g_prefixes = on; }
bool journal_prefixes() { return g_prefixes.load(); }
void set_log_fd(int fd) { g_fd = fd; }

bool stderr_is_journal() {
  const char* js = std::getenv("JOURNAL_STREAM");
  if (!js) return false;
  unsigned long long dev = 0, ino = 0;
  if (std::sscanf(js, "%llu:%llu", &dev, &ino) != 2) return false;
  struct stat st {};
  if (::fstat(STDERR_FILENO, &st) != 0) return false;
  return static_cast<unsigned long long>(st.st_dev) == dev && static_cast<unsigned long long>(st.st_ino) == ino;
}

void use_journal_prefixes_if_journal() { set_journal_prefixes(stderr_is_journal()); }

void log(LogLevel level, const char* module, const char* fmt, ...) {
  if (!log_enabled(level)) return;
  char buf[1024];
  int n = 0;
  if (g_prefixes.load(std::memory_order_relaxed))
    n = std::snprintf(buf, sizeof buf, "<%d>", journal_priority(level));
  n += std::snprintf(buf + n, sizeof buf - static_cast<std::size_t>(n), "posegraphd[%s] %s: ", module,
                     log_level_name(level));
  if (n < 0 || n >= static_cast<int>(sizeof buf) - 2) return;
  va_list ap;
  va_start(ap, fmt);
  const int m = std::vsnprintf(buf + n, sizeof buf - static_cast<std::size_t>(n) - 1, fmt, ap);
  va_end(ap);
  if (m > 0) n = std::min<int>(n + m, static_cast<int>(sizeof buf) - 2);
  buf[n++] = '\n';
  [[maybe_unused]] const ssize_t w = ::write(g_fd.load(std::memory_order_relaxed), buf, static_cast<std::size_t>(n));
}

bool LogLimiter::allow(std::uint64_t now_ns) {
  if (!started_ || now_ns - window_start_ >= window_ns_) {
    if (suppressed_ > 0)
      log(LogLevel::Warn, module_, "%d messages suppressed in the last %llu s", suppressed_,
          static_cast<unsigned long long>(window_ns_ / 1'000'000'000ull));
    started_ = true;
    window_start_ = now_ns;
    lines_ = 0;
    suppressed_ = 0;
  }
  if (lines_ < lines_max_) {
    ++lines_;
    return true;
  }
  ++suppressed_;
  ++suppressed_total_;
  return false;
}

}  // namespace posegraph
