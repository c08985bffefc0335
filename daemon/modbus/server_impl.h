#pragma once
// Private to the Modbus server (server.cpp: start-up, the poll loop, the public API;
// connection.cpp: one client's life — accept, read, frame, answer, time out, drop). Per-client
// policy (who is refused or evicted when the slots are full) and counters live here.
#include <fcntl.h>
#include <modbus.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <utility>
#include <vector>

#include "daemon/modbus/allow_list.h"
#include "daemon/modbus/framing.h"
#include "daemon/modbus/listen.h"
#include "daemon/modbus/server.h"
#include "hal/detail/unique_fd.h"
#include "hal/log/log.h"
#include "hal/system/system_clock.h"

namespace posegraph::daemon {
namespace modbus_detail {

// Time points on the server's hal::Clock (its nanoseconds as a steady_clock time point: the
// system clock is CLOCK_MONOTONIC, steady_clock's epoch; a MockClock's epoch is its own).
using Clock = std::chrono::steady_clock;
using Fd = hal::detail::UniqueFd;

constexpr int kMaxAcceptsPerPoll = 64;
// SO_SNDBUF asked for each client's socket (connection.cpp says why).
constexpr int kClientSendBuffer = 16 * 1024;
// Per-connection messages: at most this many per window (LogLimiter).
constexpr int kPeerLogLines = 20;
constexpr std::uint64_t kPeerLogWindowNs = 10'000'000'000ull;

inline int ms_until(Clock::time_point deadline, Clock::time_point now) {
  if (deadline <= now) return 0;
  const auto us = std::chrono::duration_cast<std::chrono::microseconds>(deadline - now).count();
  return static_cast<int>(std::min<long long>((us + 999) / 1000, 1 << 30));
}

// Why a reply could not go out. libmodbus reports a partial send as EMBBADDATA.
inline const char* send_error(int e) {
  if (e == EAGAIN || e == EWOULDBLOCK || e == EMBBADDATA)
    return "client not reading, send buffer full";
  return modbus_strerror(e);
}

struct Client {
  Fd fd;
  std::array<std::uint8_t, kMaxAdu> buf{};  // at most one ADU: the header bounds its length
  int len = 0;
  Clock::time_point last_request;   // connect time, then the last complete request
  Clock::time_point partial_since;  // arrival of the incomplete request now in buf (len > 0)
  char peer[64] = "";
};

}  // namespace modbus_detail

using namespace modbus_detail;

struct ModbusServer::Impl {
  Impl(ModbusServerConfig c, const SnapshotStore& s, ControlRequests& ctl)
      : cfg(std::move(c)), store(s), control(ctl), clock(cfg.clock ? *cfg.clock : system_clock) {}
  ~Impl() {
    clients.clear();  // closes the client descriptors
    if (map) modbus_mapping_free(map);
    if (ctx) {
      modbus_set_socket(ctx, -1);
      modbus_free(ctx);  // does not close any socket
    }
  }

  Status start();
  void poll_once(int timeout_ms);

  void accept_pending(Clock::time_point now);
  void accept_one(Fd conn, const sockaddr_storage& ss, Clock::time_point now);
  void on_readable(Client& c, short revents, Clock::time_point now);
  void process(Client& c, Clock::time_point now);
  bool serve(Client& c, const std::uint8_t* adu, int n);
  bool reply(Client& c, const std::uint8_t* adu, int n);
  bool reply_exception(Client& c, const std::uint8_t* adu, int code);
  void fill_mapping();
  void expire(Clock::time_point now);
  void drop(Client& c);
  // Per-peer messages are rate limited; the check comes after the level filter, so lines below
  // the level neither print nor use up the allowance.
  bool log_ok(LogLevel level) { return log_enabled(level) && limiter.allow(clock.now_ns()); }
  Clock::time_point now() const {
    return Clock::time_point(std::chrono::nanoseconds(static_cast<std::int64_t>(clock.now_ns())));
  }

  ModbusServerConfig cfg;
  const SnapshotStore& store;
  ControlRequests& control;
  hal::SystemClock system_clock;
  const hal::Clock& clock;  // cfg.clock or system_clock

  AllowList allow;
  Fd listen_fd;
  Fd reserve_fd;  // spare descriptor: released to accept-and-close when out of descriptors
  std::atomic<int> bound_port{0};
  int block_size = 0;
  RequestRules rules;
  std::vector<Client> clients;  // max_clients slots, allocated by start()
  std::vector<pollfd> pfds;
  std::vector<int> pfd_slot;
  modbus_t* ctx = nullptr;  // TCP backend only: replies are sent on each client's socket
  modbus_mapping_t* map = nullptr;
  LogLimiter limiter{"modbus", kPeerLogLines, kPeerLogWindowNs};

  std::atomic<std::uint64_t> n_requests{0}, n_exceptions{0}, n_refused{0}, n_evicted{0}, n_timeouts{0},
      n_garbage{0}, n_accepted{0}, n_send_failures{0};
  std::atomic<int> n_clients{0};
};

}  // namespace posegraph::daemon
