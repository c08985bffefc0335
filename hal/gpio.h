#pragma once
// GPIO role: the daemon's status output lines and one optional input. Lines are logical
// (active = asserted); the backend applies each line's active-low setting.
#include <cstdint>
#include <string>

namespace posegraph::hal {

enum class StatusLine : std::uint8_t { Ready, Tracking, Fault, Heartbeat };
inline constexpr int kStatusLineCount = 4;
const char* status_line_name(StatusLine l);

class Gpio {
 public:
  virtual ~Gpio() = default;
  // Requests the lines. Returns 0 or -errno; message() says which chip/line failed.
  virtual int open() = 0;
  virtual void close() = 0;
  virtual int set(StatusLine line, bool active) = 0;
  // The optional REACQUIRE input; false when none is configured.
  virtual bool has_input() const { return false; }
  // Current logical level of the input (true = active). 0 or -errno.
  virtual int read_input(bool& active) {
    active = false;
    return 0;
  }
  virtual std::string message() const = 0;
};

}  // namespace posegraph::hal
