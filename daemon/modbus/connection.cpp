// One client's life: accept (allow list, free slot), read, frame, answer, time out, drop.
#include "daemon/modbus/server_impl.h"

namespace posegraph::daemon {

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
  if (slot == clients.end() && cfg.evict_idle_ms > 0) {
    // Full: evict the least recently active client, if it has been idle past the grace time.
    auto lru = std::min_element(clients.begin(), clients.end(), [](const Client& a, const Client& b) {
      return a.last_request < b.last_request;
    });
    const auto idle = std::chrono::duration_cast<std::chrono::milliseconds>(now - lru->last_request);
    if (idle.count() >= cfg.evict_idle_ms) {
      ++n_evicted;
      if (log_ok(LogLevel::Warn))
        log(LogLevel::Warn, "modbus", "evicted %s (no request for %lld ms) to make room for %s (max_clients %d)",
            lru->peer, static_cast<long long>(idle.count()), peer, cfg.max_clients);
      drop(*lru);
      slot = lru;
    }
  }
  if (slot == clients.end()) {
    ++n_refused;
    if (log_ok(LogLevel::Warn))
      log(LogLevel::Warn, "modbus", "refused %s: %d clients connected already (max_clients)", peer,
                 cfg.max_clients);
    return;
  }
  const int one = 1;
  ::setsockopt(conn.get(), IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);  // replies go out at once
  // Keepalive: a peer that vanished (power cut, reboot) is found within about a minute even
  // when the idle timeout is long and no other client needs the slot.
  const int idle_s = 30, interval_s = 10, probes = 3;
  ::setsockopt(conn.get(), SOL_SOCKET, SO_KEEPALIVE, &one, sizeof one);
  ::setsockopt(conn.get(), IPPROTO_TCP, TCP_KEEPIDLE, &idle_s, sizeof idle_s);
  ::setsockopt(conn.get(), IPPROTO_TCP, TCP_KEEPINTVL, &interval_s, sizeof interval_s);
  ::setsockopt(conn.get(), IPPROTO_TCP, TCP_KEEPCNT, &probes, sizeof probes);
  // A bounded send buffer: the kernel would otherwise grow it towards tcp_wmem's maximum
  // (4 MiB) for each of up to max_clients peers, and a client that sends requests without
  // reading the replies would be noticed only once megabytes had piled up. 16 KiB (the
  // kernel doubles it) holds over a hundred of the largest replies, far more than any client
  // that reads its answers has outstanding.
  ::setsockopt(conn.get(), SOL_SOCKET, SO_SNDBUF, &kClientSendBuffer, sizeof kClientSendBuffer);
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

}  // namespace posegraph::daemon
