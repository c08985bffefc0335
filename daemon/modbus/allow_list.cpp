#include "daemon/modbus/allow_list.h"

#include <arpa/inet.h>
#include <netinet/in.h>

#include <algorithm>
#include <cstdio>
#include <cstring>

namespace posegraph::daemon {

IpAddr to_ip(const sockaddr_storage& ss) {
  IpAddr a;
  if (ss.ss_family == AF_INET) {
    const auto& in = reinterpret_cast<const sockaddr_in&>(ss);
    a.family = AF_INET;
    std::memcpy(a.bytes.data(), &in.sin_addr, 4);
  } else if (ss.ss_family == AF_INET6) {
    const auto& in6 = reinterpret_cast<const sockaddr_in6&>(ss);
    if (IN6_IS_ADDR_V4MAPPED(&in6.sin6_addr)) {
      a.family = AF_INET;
      std::memcpy(a.bytes.data(), in6.sin6_addr.s6_addr + 12, 4);
    } else {
      a.family = AF_INET6;
      std::memcpy(a.bytes.data(), in6.sin6_addr.s6_addr, 16);
    }
  }
  return a;
}

bool parse_network(const std::string& text, Network& out) {
  const std::size_t slash = text.find('/');
  const std::string host = text.substr(0, slash);
  Network n;
  if (::inet_pton(AF_INET, host.c_str(), n.addr.bytes.data()) == 1) {
    n.addr.family = AF_INET;
  } else if (::inet_pton(AF_INET6, host.c_str(), n.addr.bytes.data()) == 1) {
    n.addr.family = AF_INET6;
  } else {
    return false;
  }
  n.prefix = n.addr.bits();
  if (slash != std::string::npos) {
    const std::string p = text.substr(slash + 1);
    if (p.empty() || p.size() > 3 ||
        !std::all_of(p.begin(), p.end(), [](char ch) { return ch >= '0' && ch <= '9'; }))
      return false;
    n.prefix = std::stoi(p);
    if (n.prefix > n.addr.bits()) return false;
  }
  in6_addr a6;
  std::memcpy(&a6, n.addr.bytes.data(), 16);
  if (n.addr.family == AF_INET6 && IN6_IS_ADDR_V4MAPPED(&a6) && n.prefix >= 96) {
    n.addr.family = AF_INET;
    std::memmove(n.addr.bytes.data(), n.addr.bytes.data() + 12, 4);
    std::fill(n.addr.bytes.begin() + 4, n.addr.bytes.end(), std::uint8_t{0});
    n.prefix -= 96;
  }
  out = n;
  return true;
}

bool contains(const Network& n, const IpAddr& a) {
  if (n.addr.family != a.family) return false;
  const int full = n.prefix / 8, rest = n.prefix % 8;
  if (std::memcmp(n.addr.bytes.data(), a.bytes.data(), static_cast<std::size_t>(full)) != 0)
    return false;
  if (rest == 0) return true;
  const auto mask = static_cast<std::uint8_t>(0xFFu << (8 - rest));
  const std::size_t i = static_cast<std::size_t>(full);
  return (n.addr.bytes[i] & mask) == (a.bytes[i] & mask);
}

void format_peer(const sockaddr_storage& ss, char* out, std::size_t size) {
  const IpAddr a = to_ip(ss);
  int port = 0;
  if (ss.ss_family == AF_INET) port = ntohs(reinterpret_cast<const sockaddr_in&>(ss).sin_port);
  if (ss.ss_family == AF_INET6) port = ntohs(reinterpret_cast<const sockaddr_in6&>(ss).sin6_port);
  char host[INET6_ADDRSTRLEN] = "?";
  if (a.family != AF_UNSPEC) ::inet_ntop(a.family, a.bytes.data(), host, sizeof host);
  std::snprintf(out, size, a.family == AF_INET6 ? "[%s]:%d" : "%s:%d", host, port);
}

std::string endpoint(const std::string& host, int port) {
  const bool v6 = host.find(':') != std::string::npos;
  return (v6 ? "[" + host + "]" : host) + ":" + std::to_string(port);
}

bool AllowList::set(const std::vector<std::string>& entries, std::string& bad) {
  nets_.clear();
  for (const std::string& e : entries) {
    Network n;
    if (!parse_network(e, n)) {
      bad = e;
      nets_.clear();
      return false;
    }
    nets_.push_back(n);
  }
  return true;
}

bool AllowList::allows(const sockaddr_storage& peer) const {
  if (nets_.empty()) return true;
  const IpAddr a = to_ip(peer);
  return std::any_of(nets_.begin(), nets_.end(), [&](const Network& net) { return contains(net, a); });
}

}  // namespace posegraph::daemon
