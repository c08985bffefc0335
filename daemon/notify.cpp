#include "notify.h"

#include <systemd/sd-daemon.h>

namespace posegraph::daemon {

void SystemdNotifier::notify(const char* state) { sd_notify(0, state); }

}  // namespace posegraph::daemon
