#include "daemon/modbus/listen.h"

#include <netdb.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <cerrno>
#include <cstring>
#include <utility>

#include "daemon/modbus/allow_list.h"

namespace posegraph::daemon {

Status listen_tcp(const std::string& bind, int port, hal::detail::UniqueFd& out, int& bound_port) {
  using Fd = hal::detail::UniqueFd;
  const std::string where = endpoint(bind, port);
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE | AI_NUMERICHOST | AI_NUMERICSERV;
  addrinfo* ai = nullptr;
  const std::string service = std::to_string(port);
  if (const int rc = ::getaddrinfo(bind.c_str(), service.c_str(), &hints, &ai); rc != 0 || !ai)
    return Error{"modbus: cannot bind " + where + ": \"" + bind +
                 "\" is not a numeric IPv4/IPv6 address (" + ::gai_strerror(rc) + ")"};
  Fd fd(::socket(ai->ai_family, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
  int err = fd.valid() ? 0 : errno;
  if (!err) {
    const int one = 1, zero = 0;
    ::setsockopt(fd.get(), SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    // "::" serves IPv4 clients too (as ::ffff:a.b.c.d), whatever the system default.
    if (ai->ai_family == AF_INET6)
      ::setsockopt(fd.get(), IPPROTO_IPV6, IPV6_V6ONLY, &zero, sizeof zero);
    if (::bind(fd.get(), ai->ai_addr, ai->ai_addrlen) != 0 || ::listen(fd.get(), 32) != 0)
      err = errno;
  }
  ::freeaddrinfo(ai);
  if (err) return Error{"modbus: cannot bind " + where + ": " + std::strerror(err)};

  sockaddr_storage ss{};
  socklen_t sl = sizeof ss;
  if (::getsockname(fd.get(), reinterpret_cast<sockaddr*>(&ss), &sl) != 0)
    return Error{"modbus: getsockname on " + where + ": " + std::strerror(errno)};
  bound_port = ss.ss_family == AF_INET6 ? ntohs(reinterpret_cast<sockaddr_in6&>(ss).sin6_port)
                                        : ntohs(reinterpret_cast<sockaddr_in&>(ss).sin_port);
  out = std::move(fd);
  return {};
}

}  // namespace posegraph::daemon
