// Loopback Modbus helpers for the tests that run the real posegraphd (test_posegraphd and the
// libcamera suite): a free TCP port for the daemon, and a read of the pose block.
#ifndef POSEGRAPH_TESTS_LOOPBACK_H
#define POSEGRAPH_TESTS_LOOPBACK_H

#include <arpa/inet.h>
#include <modbus/modbus.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cstdint>

namespace posegraph::test {

// Bind port 0 and read the port back; the daemon binds it right after (SO_REUSEADDR).
inline int free_port() {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t len = sizeof a;
  ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len);
  ::close(s);
  return ntohs(a.sin_port);
}

// Reads the first n registers of the pose block; false while the daemon is not answering.
inline bool read_block(int port, std::uint16_t* regs, int n) {
  modbus_t* c = modbus_new_tcp("127.0.0.1", port);
  if (!c) return false;
  modbus_set_response_timeout(c, 1, 0);
  const bool ok = modbus_connect(c) == 0 && modbus_read_input_registers(c, 0, n, regs) == n;
  modbus_close(c);
  modbus_free(c);
  return ok;
}

}  // namespace posegraph::test
#endif
