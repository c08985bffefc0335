#include "status_lines.h"

#include "snapshot.h"

namespace posegraph::daemon {

void StatusLines::set(hal::StatusLine l, bool v) {
  const int i = static_cast<int>(l);
  if (known_[i] && level_[i] == v) return;
  if (gpio_.set(l, v) == 0) known_[i] = true, level_[i] = v;
}

void StatusLines::begin() {
  known_.fill(false);
  for (int i = 0; i < hal::kStatusLineCount; ++i) set(static_cast<hal::StatusLine>(i), false);
  last_toggle_ns_ = clock_.now_ns();
}

void StatusLines::update(std::uint16_t status, bool processing) {
  set(hal::StatusLine::Fault, (status & kStatusFault) != 0);
  set(hal::StatusLine::Ready, (status & kStatusReady) != 0 && !(status & kStatusFault));
  set(hal::StatusLine::Tracking, (status & kStatusTracking) != 0);
  const std::uint64_t now = clock_.now_ns();
  if (processing) {
    if (now - last_toggle_ns_ >= 500'000'000ull) {
      set(hal::StatusLine::Heartbeat, !level_[static_cast<int>(hal::StatusLine::Heartbeat)]);
      last_toggle_ns_ = now;
    }
  } else {
    set(hal::StatusLine::Heartbeat, false);
    last_toggle_ns_ = now;
  }
}

void StatusLines::safe_state() {
  set(hal::StatusLine::Ready, false);
  set(hal::StatusLine::Tracking, false);
  set(hal::StatusLine::Heartbeat, false);
  set(hal::StatusLine::Fault, true);
}

}  // namespace posegraph::daemon
