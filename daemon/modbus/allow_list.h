#pragma once
// Which client addresses may connect: IPv4/IPv6 addresses or CIDR networks ("192.168.1.0/24",
// "fd00::/8"). Empty = everyone. IPv4 clients reaching a "::" socket (::ffff:a.b.c.d) match
// IPv4 entries, and ::ffff:a.b.c.d/n entries (n >= 96) are IPv4 networks.
#include <sys/socket.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace posegraph::daemon {

// An address reduced to family + bytes; IPv4-mapped IPv6 addresses become IPv4.
struct IpAddr {
  int family = AF_UNSPEC;
  std::array<std::uint8_t, 16> bytes{};
  int bits() const { return family == AF_INET ? 32 : 128; }
};
IpAddr to_ip(const sockaddr_storage& ss);

struct Network {
  IpAddr addr;
  int prefix = 0;
};
// "a.b.c.d", "a.b.c.d/n", "x::y", "x::y/n". False for anything else.
bool parse_network(const std::string& text, Network& out);
bool contains(const Network& n, const IpAddr& a);

class AllowList {
 public:
  // Replaces the entries; on a bad entry returns false and names it in `bad`.
  bool set(const std::vector<std::string>& entries, std::string& bad);
  bool allows(const sockaddr_storage& peer) const;
  bool empty() const { return nets_.empty(); }

 private:
  std::vector<Network> nets_;
};

// "192.168.1.5:50212" or "[fd00::5]:50212", for the log.
void format_peer(const sockaddr_storage& ss, char* out, std::size_t size);
// "host:port", or "[host]:port" for IPv6.
std::string endpoint(const std::string& host, int port);

}  // namespace posegraph::daemon
