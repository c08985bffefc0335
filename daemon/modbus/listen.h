#pragma once
// The server's listening socket: non-blocking TCP on a numeric IPv4/IPv6 address ("0.0.0.0"
// all IPv4, "::" IPv4 and IPv6 alike). Errors name the endpoint and the reason
// ("modbus: cannot bind 0.0.0.0:502: Permission denied").
#include <string>

#include "algo/core/result.h"
#include "hal/detail/unique_fd.h"

namespace posegraph::daemon {

// Port 0 binds any free port; `bound_port` is the one bound.
Status listen_tcp(const std::string& bind, int port, hal::detail::UniqueFd& out, int& bound_port);

}  // namespace posegraph::daemon
