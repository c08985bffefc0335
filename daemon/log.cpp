#include "log.h"

#include <unistd.h>

#include <algorithm>
#include <cstdarg>
#include <cstdio>
#include <cstring>

namespace posegraph::daemon {
namespace {
std::atomic<int> g_level{static_cast<int>(LogLevel::Info)};
const char* const kNames[] = {"debug", "info", "warn", "error"};
}  // namespace

void set_log_level(LogLevel level) { g_level = static_cast<int>(level); }
LogLevel log_level() { return static_cast<LogLevel>(g_level.load()); }

bool parse_log_level(const char* name, LogLevel& out) {
  for (int i = 0; i < 4; ++i)
    if (std::strcmp(name, kNames[i]) == 0) {
      out = static_cast<LogLevel>(i);
      return true;
    }
  return false;
}

void log(LogLevel level, const char* module, const char* fmt, ...) {
  if (static_cast<int>(level) < g_level.load(std::memory_order_relaxed)) return;
  char buf[1024];
  int n = std::snprintf(buf, sizeof buf, "posegraphd[%s] %s: ", module, kNames[static_cast<int>(level)]);
  if (n < 0) return;
  va_list ap;
  va_start(ap, fmt);
  const int m = std::vsnprintf(buf + n, sizeof buf - static_cast<std::size_t>(n) - 1, fmt, ap);
  va_end(ap);
  if (m > 0) n = std::min<int>(n + m, static_cast<int>(sizeof buf) - 2);
  buf[n++] = '\n';
  [[maybe_unused]] const ssize_t w = ::write(2, buf, static_cast<std::size_t>(n));
}

}  // namespace posegraph::daemon
