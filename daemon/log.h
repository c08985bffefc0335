#pragma once
// Logging to stderr (journald keeps it) with a level and a module tag:
//   posegraphd[camera] warn: no frame for 1000 ms
// One write() per line so lines from different threads never interleave. Never allocates.
#include <atomic>

namespace posegraph::daemon {

enum class LogLevel : int { Debug = 0, Info = 1, Warn = 2, Error = 3 };

void set_log_level(LogLevel level);
LogLevel log_level();
bool parse_log_level(const char* name, LogLevel& out);

[[gnu::format(printf, 3, 4)]] void log(LogLevel level, const char* module, const char* fmt, ...);

}  // namespace posegraph::daemon
