#include "daemon/modbus/server.h"

#include <fcntl.h>
#include <modbus.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <utility>

#include "daemon/modbus/allow_list.h"
#include "daemon/modbus/framing.h"
#include "daemon/modbus/listen.h"
#include "hal/detail/unique_fd.h"
#include "hal/log/log.h"

namespace posegraph::daemon {
namespace {

using Clock = std::chrono::steady_clock;
using Fd = hal::detail::UniqueFd;

constexpr int kMaxAcceptsPerPoll = 64;
// Per-connection messages: at most this many per window (LogLimiter).
constexpr int kPeerLogLines = 20;
constexpr std::uint64_t kPeerLogWindowNs = 10'000'000'000ull;

std::uint64_t ns_of(Clock::time_point t) {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count());
}

int ms_until(Clock::time_point deadline, Clock::time_point now) {
  if (deadline <= now) return 0;
  const auto us = std::chrono::duration_cast<std::chrono::microseconds>(deadline - now).count();
  return static_cast<int>(std::min<long long>((us + 999) / 1000, 1 << 30));
}

// Why a reply could not go out. libmodbus reports a partial send as EMBBADDATA.
const char* send_error(int e) {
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

}  // namespace

// ---- the server ------------------------------------------------------------------------------

struct ModbusServer::Impl {
  Impl(ModbusServerConfig c, const SnapshotStore& s, ControlRequests& ctl)
      : cfg(std::move(c)), store(s), control(ctl) {}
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
  bool log_ok(LogLevel level) { return log_enabled(level) && limiter.allow(ns_of(Clock::now())); }

  ModbusServerConfig cfg;
  const SnapshotStore& store;
  ControlRequests& control;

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

  std::atomic<std::uint64_t> n_requests{0}, n_exceptions{0}, n_refused{0}, n_timeouts{0},
      n_garbage{0}, n_accepted{0}, n_send_failures{0};
  std::atomic<int> n_clients{0};
};

Status ModbusServer::Impl::start() {
  if (listen_fd.valid()) return Error{"modbus: already started"};
  // The ranges are the configuration's (limits.h); port 0 (any free port) is for tests.
  auto out_of = [](const char* what, int v, const IntLimit& l) {
    return Error{std::string("modbus: ") + what + " " + std::to_string(v) + " is not " + std::to_string(l.lo) +
                 ".." + std::to_string(l.hi)};
  };
  namespace ml = modbus_limits;
  if (cfg.port != 0 && !ml::kPort.contains(cfg.port)) return out_of("port", cfg.port, ml::kPort);
  if (!ml::kUnitId.contains(cfg.unit_id)) return out_of("unit id", cfg.unit_id, ml::kUnitId);
  if (!ml::kMaxClients.contains(cfg.max_clients)) return out_of("max_clients", cfg.max_clients, ml::kMaxClients);
  if (!ml::kIdleTimeoutMs.contains(cfg.idle_timeout_ms))
    return out_of("idle_timeout_ms (a vanished PLC holds its slot)", cfg.idle_timeout_ms, ml::kIdleTimeoutMs);
  if (!ml::kFrameTimeoutMs.contains(cfg.frame_timeout_ms))
    return out_of("frame_timeout_ms", cfg.frame_timeout_ms, ml::kFrameTimeoutMs);
  if (!layout_valid(cfg.layout))
    return Error{"modbus: " + std::to_string(cfg.layout.joint_count) + " joints; at most " +
                 std::to_string(kMaxJoints)};
  if (std::string bad; !allow.set(cfg.allow, bad))
    return Error{"modbus: allow entry \"" + bad + "\" is not an IPv4/IPv6 address or network (a.b.c.d[/n], x::y[/n])"};
  block_size = pose_block_size(cfg.layout);
  rules = RequestRules{cfg.unit_id, block_size, cfg.allow_writes};

  if (!ctx) ctx = modbus_new_tcp("127.0.0.1", MODBUS_TCP_DEFAULT_PORT);
  if (!ctx)
    return Error{std::string("modbus: cannot create a libmodbus context: ") +
                 modbus_strerror(errno)};
  modbus_set_error_recovery(ctx, MODBUS_ERROR_RECOVERY_NONE);
  // Requests are checked before modbus_reply() sees them, so its exception paths (which sleep
  // for the response timeout and flush the socket) are never taken; keep them harmless anyway.
  modbus_set_response_timeout(ctx, 0, 1);
  if (!map)
    map = modbus_mapping_new_start_address(0, 0, 0, 0, 0, reg::kControlBase + reg::kControlCount, 0,
                                           block_size);
  if (!map)
    return Error{std::string("modbus: cannot allocate the register map: ") +
                 modbus_strerror(errno)};

  Fd fd;
  int port = 0;
  if (Status st = listen_tcp(cfg.bind, cfg.port, fd, port); !st) return st;
  bound_port = port;
  reserve_fd.reset(::open("/dev/null", O_RDONLY | O_CLOEXEC));

  clients.clear();
  clients.resize(static_cast<std::size_t>(cfg.max_clients));
  pfds.assign(clients.size() + 1, pollfd{});
  pfd_slot.assign(clients.size() + 1, -1);
  listen_fd = std::move(fd);
  std::string allowed = cfg.allow.empty() ? "everyone" : "";
  for (const std::string& a : cfg.allow) allowed += (allowed.empty() ? "" : ",") + a;
  log(LogLevel::Info, "modbus",
             "listening on %s (unit id %d, up to %d clients, idle timeout %d ms, writes %s, "
             "pose block 0..%d%s, allow %s)",
             endpoint(cfg.bind, bound_port).c_str(), cfg.unit_id, cfg.max_clients,
             cfg.idle_timeout_ms, cfg.allow_writes ? "allowed" : "refused", block_size - 1,
             cfg.layout.floats ? " with floats" : "", allowed.c_str());
  return {};
}

void ModbusServer::Impl::poll_once(int timeout_ms) {
  timeout_ms = std::max(timeout_ms, 0);
  if (!listen_fd.valid()) {  // not started: behave like an idle loop, do not spin
    ::poll(nullptr, 0, timeout_ms);
    return;
  }
  const Clock::time_point now = Clock::now();
  int wait = timeout_ms;
  nfds_t n = 0;
  pfds[n] = pollfd{listen_fd.get(), POLLIN, 0};
  pfd_slot[n++] = -1;
  for (std::size_t i = 0; i < clients.size(); ++i) {
    Client& c = clients[i];
    if (!c.fd.valid()) continue;
    pfds[n] = pollfd{c.fd.get(), POLLIN, 0};
    pfd_slot[n++] = static_cast<int>(i);
    Clock::time_point deadline = c.last_request + std::chrono::milliseconds(cfg.idle_timeout_ms);
    if (c.len > 0)
      deadline =
          std::min(deadline, c.partial_since + std::chrono::milliseconds(cfg.frame_timeout_ms));
    wait = std::min(wait, ms_until(deadline, now));
  }
  const int rc = ::poll(pfds.data(), n, wait);
  if (rc < 0 && errno != EINTR && log_ok(LogLevel::Warn))
    log(LogLevel::Warn, "modbus", "poll: %s", std::strerror(errno));
  if (rc > 0) {
    const Clock::time_point t = Clock::now();
    for (nfds_t k = 1; k < n; ++k)
      if (pfds[k].revents != 0)
        on_readable(clients[static_cast<std::size_t>(pfd_slot[k])], pfds[k].revents, t);
    // After the clients, so no slot freed or filled here is one polled above.
    if (pfds[0].revents & POLLIN) accept_pending(t);
  }
  expire(Clock::now());
}

void ModbusServer::Impl::accept_pending(Clock::time_point now) {
  for (int i = 0; i < kMaxAcceptsPerPoll; ++i) {
    sockaddr_storage ss{};
    socklen_t sl = sizeof ss;
    const int fd = ::accept4(listen_fd.get(), reinterpret_cast<sockaddr*>(&ss), &sl,
                             SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd >= 0) {
      accept_one(Fd(fd), ss, now);
      continue;
    }
    const int e = errno;
    if (e == EAGAIN || e == EWOULDBLOCK) return;
    if (e == EINTR || e == ECONNABORTED || e == EPROTO) continue;
    if ((e == EMFILE || e == ENFILE) && reserve_fd.valid()) {
      // Out of descriptors: the pending connection would make poll() spin. Use the spare one
      // to take it off the queue and close it.
      reserve_fd.reset();
      Fd shed(::accept4(listen_fd.get(), nullptr, nullptr, SOCK_CLOEXEC));
      reserve_fd.reset(::open("/dev/null", O_RDONLY | O_CLOEXEC));
      if (shed.valid()) ++n_refused;
      if (log_ok(LogLevel::Warn)) log(LogLevel::Warn, "modbus", "out of file descriptors: connection refused");
      return;
    }
    if (log_ok(LogLevel::Warn)) log(LogLevel::Warn, "modbus", "accept: %s", std::strerror(e));
    return;
  }
}

void ModbusServer::Impl::accept_one(Fd conn, const sockaddr_storage& ss, Clock::time_point now) {
  char peer[64];
  format_peer(ss, peer, sizeof peer);
  if (!allow.allows(ss)) {
    ++n_refused;
    if (log_ok(LogLevel::Warn)) log(LogLevel::Warn, "modbus", "refused %s: not in the allow list", peer);
    return;  // conn closes
  }
  auto slot =
      std::find_if(clients.begin(), clients.end(), [](const Client& c) { return !c.fd.valid(); });
  if (slot == clients.end()) {
    ++n_refused;
    if (log_ok(LogLevel::Warn))
      log(LogLevel::Warn, "modbus", "refused %s: %d clients connected already (max_clients)", peer,
                 cfg.max_clients);
    return;
  }
  const int one = 1;
  ::setsockopt(conn.get(), IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);  // replies go out at once
  slot->fd = std::move(conn);
  slot->len = 0;
  slot->last_request = now;
  slot->partial_since = now;
  std::snprintf(slot->peer, sizeof slot->peer, "%s", peer);
  ++n_accepted;
  const int count = ++n_clients;
  if (log_ok(LogLevel::Info)) log(LogLevel::Info, "modbus", "%s connected (%d of %d)", peer, count, cfg.max_clients);
}

void ModbusServer::Impl::on_readable(Client& c, short revents, Clock::time_point now) {
  if (!c.fd.valid()) return;
  if (revents & POLLNVAL) {
    drop(c);
    return;
  }
  // process() leaves at most an incomplete ADU, which is shorter than the buffer.
  const std::size_t room = c.buf.size() - static_cast<std::size_t>(c.len);
  const ssize_t r = ::recv(c.fd.get(), c.buf.data() + c.len, room, 0);
  if (r == 0) {
    if (log_ok(LogLevel::Info)) log(LogLevel::Info, "modbus", "%s closed the connection", c.peer);
    drop(c);
    return;
  }
  if (r < 0) {
    const int e = errno;
    if (e == EAGAIN || e == EWOULDBLOCK || e == EINTR) return;
    if (log_ok(LogLevel::Warn))
      log(LogLevel::Warn, "modbus", "%s: receive failed (%s), closing", c.peer, std::strerror(e));
    drop(c);
    return;
  }
  if (c.len == 0) c.partial_since = now;
  c.len += static_cast<int>(r);
  process(c, now);
}

// Answers every complete ADU in the buffer, in order (pipelined requests are fine).
void ModbusServer::Impl::process(Client& c, Clock::time_point now) {
  int off = 0;
  for (;;) {
    const std::uint8_t* h = c.buf.data() + off;
    const Framing f = frame_adu(h, c.len - off);
    if (f.kind == Framing::NeedMore) break;
    if (f.kind == Framing::NotModbus) {
      ++n_garbage;
      if (log_ok(LogLevel::Warn))
        log(LogLevel::Warn, "modbus", "%s: not Modbus/TCP (protocol id %d, length %d), closing", c.peer, f.protocol,
            f.length);
      drop(c);
      return;
    }
    if (f.kind == Framing::NotARequest) {  // exception codes are not requests; no valid reply exists
      ++n_garbage;
      if (log_ok(LogLevel::Warn))
        log(LogLevel::Warn, "modbus", "%s: function code 0x%02X is not a request, closing", c.peer, f.function);
      drop(c);
      return;
    }
    const int adu = f.size;
    if (!serve(c, h, adu)) return;  // dropped
    c.last_request = now;
    off += adu;
  }
  if (off > 0) {
    c.len -= off;
    std::memmove(c.buf.data(), c.buf.data() + off, static_cast<std::size_t>(c.len));
    c.partial_since = now;
  }
}

// One complete ADU, checked by check_request() (framing.h) so that modbus_reply() only ever
// gets requests it answers normally. Returns false when the client was dropped.
bool ModbusServer::Impl::serve(Client& c, const std::uint8_t* adu, int n) {
  ++n_requests;
  const Request r = check_request(adu, n, rules);
  switch (r.action) {
    case Request::Exception:
      return reply_exception(c, adu, r.exception);
    case Request::Read:
      fill_mapping();
      break;
    case Request::WriteSingle:
    case Request::WriteMultiple:
      for (int i = 0; i < r.quantity; ++i) apply_control_write(r.address + i, be16(r.values + 2 * i), control);
      break;
  }
  return reply(c, adu, n);
}

// One snapshot copy per request: the whole reply comes from it.
void ModbusServer::Impl::fill_mapping() {
  const PoseSnapshot s = store.read();
  const std::size_t size = static_cast<std::size_t>(block_size);
  encode_pose_block(s, cfg.layout, control.output_enabled.load(),
                    std::span<std::uint16_t>(map->tab_input_registers, size));
  std::copy_n(map->tab_input_registers, size, map->tab_registers);
  encode_control_block(control,
                       std::span<std::uint16_t>(map->tab_registers + reg::kControlBase,
                                                static_cast<std::size_t>(reg::kControlCount)));
}

bool ModbusServer::Impl::reply(Client& c, const std::uint8_t* adu, int n) {
  modbus_set_socket(ctx, c.fd.get());
  const int rc = modbus_reply(ctx, adu, n, map);
  const int e = errno;
  modbus_set_socket(ctx, -1);
  if (rc >= 0) return true;
  ++n_send_failures;
  if (log_ok(LogLevel::Warn)) log(LogLevel::Warn, "modbus", "%s: reply not sent (%s), closing", c.peer, send_error(e));
  drop(c);
  return false;
}

bool ModbusServer::Impl::reply_exception(Client& c, const std::uint8_t* adu, int code) {
  ++n_exceptions;
  modbus_set_socket(ctx, c.fd.get());
  const int rc = modbus_reply_exception(ctx, adu, static_cast<unsigned>(code));
  const int e = errno;
  modbus_set_socket(ctx, -1);
  if (rc >= 0) return true;
  ++n_send_failures;
  if (log_ok(LogLevel::Warn))
    log(LogLevel::Warn, "modbus", "%s: exception reply not sent (%s), closing", c.peer, send_error(e));
  drop(c);
  return false;
}

void ModbusServer::Impl::expire(Clock::time_point now) {
  for (Client& c : clients) {
    if (!c.fd.valid()) continue;
    if (c.len > 0 && now - c.partial_since >= std::chrono::milliseconds(cfg.frame_timeout_ms)) {
      ++n_garbage;
      if (log_ok(LogLevel::Warn))
        log(LogLevel::Warn, "modbus", "%s: request incomplete for %d ms (%d bytes), closing", c.peer,
                   cfg.frame_timeout_ms, c.len);
      drop(c);
    } else if (now - c.last_request >= std::chrono::milliseconds(cfg.idle_timeout_ms)) {
      ++n_timeouts;
      if (log_ok(LogLevel::Warn))
        log(LogLevel::Warn, "modbus", "%s: no request for %d ms, closing", c.peer, cfg.idle_timeout_ms);
      drop(c);
    }
  }
}

void ModbusServer::Impl::drop(Client& c) {
  if (!c.fd.valid()) return;
  c.fd.reset();
  c.len = 0;
  --n_clients;
}

// ---- public API ------------------------------------------------------------------------------

ModbusServer::ModbusServer(ModbusServerConfig config, const SnapshotStore& store,
                           ControlRequests& control)
    : impl_(std::make_unique<Impl>(std::move(config), store, control)) {}

ModbusServer::~ModbusServer() = default;

Status ModbusServer::start() {
  return impl_->start();
}

int ModbusServer::port() const {
  return impl_->bound_port.load();
}

void ModbusServer::poll_once(int timeout_ms) {
  impl_->poll_once(timeout_ms);
}

void ModbusServer::run(const std::atomic<bool>& stop) {
  while (!stop.load()) impl_->poll_once(100);
}

ModbusServer::Counters ModbusServer::counters() const {
  Counters c;
  c.requests = impl_->n_requests.load();
  c.exceptions = impl_->n_exceptions.load();
  c.refused = impl_->n_refused.load();
  c.timeouts = impl_->n_timeouts.load();
  c.garbage = impl_->n_garbage.load();
  c.accepted = impl_->n_accepted.load();
  c.send_failures = impl_->n_send_failures.load();
  c.clients = impl_->n_clients.load();
  return c;
}

}  // namespace posegraph::daemon
