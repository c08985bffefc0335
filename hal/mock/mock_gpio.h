#pragma once
// A Gpio for tests: records every level change with the clock's time, keeps the current
// levels queryable, scripts the input, and injects open/set failures. Thread-safe: the
// daemon drives it while a test thread inspects and scripts it.
#include <array>
#include <cstdint>
#include <mutex>
#include <vector>

#include "hal/clock.h"
#include "hal/detail/status_message.h"
#include "hal/gpio.h"

namespace posegraph::hal {

struct GpioTransition {
  StatusLine line = StatusLine::Ready;
  bool value = false;  // logical level after the change
  std::uint64_t t_ns = 0;
  bool operator==(const GpioTransition&) const = default;
};

class MockGpio final : public Gpio {
 public:
  explicit MockGpio(const Clock& clock, bool has_input = false);

  // Gpio. open() drives every line inactive, as a real request does (recorded when a line
  // was active); set() on a closed Gpio returns -EBADF and changes nothing.
  int open() override;
  void close() override;
  int set(StatusLine line, bool active) override;
  bool has_input() const override;
  int read_input(bool& active) override;
  std::string message() const override;

  // Script.
  void fail_open(int err);  // later open() calls return -err (0 = succeed again)
  void fail_set(int err);   // later set() calls return -err and change nothing (0 = succeed)
  void set_has_input(bool has);
  void set_input(bool active);

  // Inspection.
  bool is_open() const;
  bool level(StatusLine line) const;
  std::vector<GpioTransition> transitions() const;  // every change since construction/clear
  void clear_transitions();
  int opens() const;  // successful open() calls

 private:
  const Clock& clock_;
  mutable std::mutex mu_;
  bool open_ = false;
  bool has_input_ = false;
  bool input_ = false;
  int fail_open_ = 0;
  int fail_set_ = 0;
  int opens_ = 0;
  std::array<bool, kStatusLineCount> levels_{};
  std::vector<GpioTransition> transitions_;
  detail::StatusMessage message_;
};

}  // namespace posegraph::hal
