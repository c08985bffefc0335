#include "hal/mock/mock_gpio.h"

#include <cerrno>
#include <cstring>

namespace posegraph::hal {

MockGpio::MockGpio(const Clock& clock, bool has_input) : clock_(clock), has_input_(has_input) {
  transitions_.reserve(1024);
}

int MockGpio::open() {
  std::lock_guard lock(mu_);
  if (fail_open_ != 0) {
    open_ = false;
    message_.set("mock gpio: open: %s", std::strerror(fail_open_));
    return -fail_open_;
  }
  open_ = true;
  // A fresh request drives every output inactive; a line left active by an earlier session
  // really changes, so record it.
  const std::uint64_t now = clock_.now_ns();
  for (std::size_t i = 0; i < levels_.size(); ++i) {
    if (levels_[i]) transitions_.push_back({static_cast<StatusLine>(i), false, now});
    levels_[i] = false;
  }
  ++opens_;
  message_.clear();
  return 0;
}

void MockGpio::close() {
  std::lock_guard lock(mu_);
  open_ = false;
}

int MockGpio::set(StatusLine line, bool active) {
  const auto i = static_cast<std::size_t>(line);
  if (i >= levels_.size()) return -EINVAL;
  std::lock_guard lock(mu_);
  if (!open_) {
    message_.set("mock gpio: %s: not open", status_line_name(line));
    return -EBADF;
  }
  if (fail_set_ != 0) {
    message_.set("mock gpio: %s: %s", status_line_name(line), std::strerror(fail_set_));
    return -fail_set_;
  }
  if (levels_[i] != active) {
    levels_[i] = active;
    transitions_.push_back({line, active, clock_.now_ns()});
  }
  return 0;
}

bool MockGpio::has_input() const {
  std::lock_guard lock(mu_);
  return has_input_;
}

int MockGpio::read_input(bool& active) {
  std::lock_guard lock(mu_);
  active = false;
  if (!has_input_) return 0;
  if (!open_) {
    message_.set("mock gpio: input: not open");
    return -EBADF;
  }
  active = input_;
  return 0;
}

std::string MockGpio::message() const {
  return message_.get();
}

void MockGpio::fail_open(int err) {
  std::lock_guard lock(mu_);
  fail_open_ = err < 0 ? -err : err;
}

void MockGpio::fail_set(int err) {
  std::lock_guard lock(mu_);
  fail_set_ = err < 0 ? -err : err;
}

void MockGpio::set_has_input(bool has) {
  std::lock_guard lock(mu_);
  has_input_ = has;
}

void MockGpio::set_input(bool active) {
  std::lock_guard lock(mu_);
  input_ = active;
}

bool MockGpio::is_open() const {
  std::lock_guard lock(mu_);
  return open_;
}

bool MockGpio::level(StatusLine line) const {
  const auto i = static_cast<std::size_t>(line);
  std::lock_guard lock(mu_);
  return i < levels_.size() && levels_[i];
}

std::vector<GpioTransition> MockGpio::transitions() const {
  std::lock_guard lock(mu_);
  return transitions_;
}

void MockGpio::clear_transitions() {
  std::lock_guard lock(mu_);
  transitions_.clear();
}

int MockGpio::opens() const {
  std::lock_guard lock(mu_);
  return opens_;
}

}  // namespace posegraph::hal
