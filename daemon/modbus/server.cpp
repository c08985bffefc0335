#include "daemon/modbus/server_impl.h"

namespace posegraph::daemon {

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
  if (!ml::kEvictIdleMs.contains(cfg.evict_idle_ms))
    return out_of("evict_idle_ms (0 = never evict)", cfg.evict_idle_ms, ml::kEvictIdleMs);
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
  c.evicted = impl_->n_evicted.load();
  c.timeouts = impl_->n_timeouts.load();
  c.garbage = impl_->n_garbage.load();
  c.accepted = impl_->n_accepted.load();
  c.send_failures = impl_->n_send_failures.load();
  c.clients = impl_->n_clients.load();
  return c;
}

}  // namespace posegraph::daemon
