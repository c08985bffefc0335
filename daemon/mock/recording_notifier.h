#pragma once
// A Notifier for tests (test-only: posegraph_daemon_mock): remembers every notification.
#include <mutex>
#include <string>
#include <vector>

#include "daemon/notify.h"

namespace posegraph::daemon {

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
