#pragma once
// systemd's notify protocol (READY=1, WATCHDOG=1, STATUS=...), behind a seam so tests can see
// what the daemon announced. Outside systemd (no NOTIFY_SOCKET) notifications are dropped.
#include <mutex>
#include <string>
#include <vector>

namespace posegraph::daemon {

class Notifier {
 public:
  virtual ~Notifier() = default;
  virtual void notify(const char* state) = 0;  // e.g. "READY=1\nSTATUS=streaming"
};

class SystemdNotifier final : public Notifier {
 public:
  void notify(const char* state) override;
};

class RecordingNotifier final : public Notifier {
 public:
  void notify(const char* state) override {
    std::lock_guard lock(mu_);
    messages_.emplace_back(state);
  }
  std::vector<std::string> messages() const {
    std::lock_guard lock(mu_);
    return messages_;
  }

 private:
  mutable std::mutex mu_;
  std::vector<std::string> messages_;
};

}  // namespace posegraph::daemon
