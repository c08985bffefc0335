#pragma once
// Modbus/TCP server for the PLC: one thread, one poll() loop, non-blocking sockets, so a slow,
// silent or broken client can never hold up another one or the daemon. The register map is
// daemon/modbus/registers.h (docs/registers.md for PLC programmers).
//
// Every reply is built from ONE SnapshotStore::read() copy, so a reply is never torn. Framing
// (MBAP header) and request checks are in framing.h, the allow list in allow_list.h; libmodbus
// builds the replies. Defaults and ranges are the configuration's (limits.h).
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "algo/core/result.h"
#include "daemon/modbus/limits.h"
#include "daemon/modbus/registers.h"
#include "daemon/snapshot.h"

namespace posegraph::daemon {

struct ModbusServerConfig {
  std::string bind = modbus_limits::kBind;  // numeric IPv4/IPv6 address; "0.0.0.0" all IPv4,
                                            // "::" all IPv4 and IPv6
  int port = modbus_limits::kPort.def;      // 0 = any free port (see ModbusServer::port())
  // Requests for this unit id are answered, and also for 0 and 255 (0xFF), which many TCP
  // gateways and clients send; other ids get exception 0B.
  int unit_id = modbus_limits::kUnitId.def;
  // Client addresses allowed to connect: IPv4/IPv6 addresses or networks in CIDR notation
  // ("192.168.1.0/24", "fd00::/8"). Empty = everyone. IPv4 clients reaching a "::" socket
  // (::ffff:a.b.c.d) match IPv4 entries.
  std::vector<std::string> allow;
  // Further connections are accepted and closed at once.
  int max_clients = modbus_limits::kMaxClients.def;
  // ... unless one can evict: with every slot taken, a new (allowed) connection evicts the
  // least recently active client that has had no complete request for at least this long, so
  // a PLC that rebooted is not locked out by its own half-open connections. 0 = never evict.
  int evict_idle_ms = modbus_limits::kEvictIdleMs.def;
  // A client without a complete request for this long is closed.
  int idle_timeout_ms = modbus_limits::kIdleTimeoutMs.def;
  // A started request must be complete within this, else the client is closed.
  int frame_timeout_ms = modbus_limits::kFrameTimeoutMs.def;
  bool allow_writes = false;    // FC06/FC16 to the control block
  RegisterLayout layout;
};

class ModbusServer {
 public:
  struct Counters {
    std::uint64_t requests = 0;       // complete requests received (answered or not)
    std::uint64_t exceptions = 0;     // exception replies sent
    std::uint64_t refused = 0;        // connections refused: allow list or max_clients
    std::uint64_t evicted = 0;        // idle clients closed to make room for a new connection
    std::uint64_t timeouts = 0;       // clients closed for idleness
    std::uint64_t garbage = 0;        // clients closed for not speaking Modbus/TCP
    std::uint64_t accepted = 0;       // connections accepted into a client slot
    std::uint64_t send_failures = 0;  // replies that could not be sent at once: client closed
    int clients = 0;                  // connected now
  };

  // `store` and `control` must outlive the server.
  ModbusServer(ModbusServerConfig config, const SnapshotStore& store, ControlRequests& control);
  ~ModbusServer();
  ModbusServer(const ModbusServer&) = delete;
  ModbusServer& operator=(const ModbusServer&) = delete;

  // Checks the configuration, binds and listens. The error names the address, port and errno
  // text ("modbus: cannot bind 0.0.0.0:502: Permission denied").
  Status start();
  int port() const;  // the bound port once started (useful with port 0), else 0

  // One poll() iteration: accept, read, answer, close idle/broken clients. Returns within
  // timeout_ms (it never waits on a client). Call from one thread only (run() does).
  void poll_once(int timeout_ms);
  // poll_once(100) until `stop` is true. Give it its own thread.
  void run(const std::atomic<bool>& stop);

  Counters counters() const;  // any thread

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace posegraph::daemon
