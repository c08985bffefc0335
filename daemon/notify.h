#pragma once
// systemd's notify protocol (READY=1, WATCHDOG=1, STATUS=...), behind a seam so tests can see
// what the daemon announced (daemon/mock/recording_notifier.h, test-only). Outside systemd (no
// NOTIFY_SOCKET) notifications are dropped.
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

}  // namespace posegraph::daemon
