#include "daemon/modbus_server.h"

#include "daemon/modbus_request.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <modbus.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <utility>

namespace posegraph::daemon {
namespace {

using Clock = std::chrono::steady_clock;

// ---- logging ---------------------------------------------------------------------------------

enum class Level { Info, Warn, Error };

// The module's only way to log: one line per call, "posegraphd[modbus] warn: ...", to stderr
// (journald keeps it). Formats into a stack buffer: no allocation.
[[gnu::format(printf, 2, 3)]] void modbus_log(Level level, const char* fmt, ...) {
  char msg[400];
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  const char* name = level == Level::Info ? "info" : level == Level::Warn ? "warn" : "error";
  char line[480];
  const int n = std::snprintf(line, sizeof line, "posegraphd[modbus] %s: %s\n", name, msg);
  if (n > 0) {
    const std::size_t len = std::min(static_cast<std::size_t>(n), sizeof line - 1);
    [[maybe_unused]] const ssize_t w = ::write(STDERR_FILENO, line, len);
  }
}

// Per-connection messages are rate limited: a port scanner or a client reconnecting in a loop
// must not flood the journal over months.
class LogLimiter {
 public:
  bool allow(Clock::time_point now) {
    if (now - window_ >= kWindow) {
      if (suppressed_ > 0)
        modbus_log(
            Level::Warn, "%d connection messages suppressed in the last %d s", suppressed_,
            static_cast<int>(std::chrono::duration_cast<std::chrono::seconds>(kWindow).count()));
      window_ = now;
      lines_ = 0;
      suppressed_ = 0;
    }
    if (lines_ < kLines) {
      ++lines_;
      return true;
    }
    ++suppressed_;
    return false;
  }

 private:
  static constexpr auto kWindow = std::chrono::seconds(10);
  static constexpr int kLines = 20;
  Clock::time_point window_{};
  int lines_ = 0;
  int suppressed_ = 0;
};

// ---- descriptors and addresses ---------------------------------------------------------------

class Fd {
 public:
  Fd() = default;
  explicit Fd(int fd) : fd_(fd) {}
  ~Fd() { reset(); }
  Fd(Fd&& o) noexcept : fd_(std::exchange(o.fd_, -1)) {}
  Fd& operator=(Fd&& o) noexcept {
    if (this != &o) reset(std::exchange(o.fd_, -1));
    return *this;
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  int get() const { return fd_; }
  bool valid() const { return fd_ >= 0; }
  void reset(int fd = -1) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = fd;
  }

 private:
  int fd_ = -1;
};

// An address reduced to family + bytes; IPv4-mapped IPv6 addresses become IPv4.
struct IpAddr {
  int family = AF_UNSPEC;
  std::array<std::uint8_t, 16> bytes{};
  int bits() const { return family == AF_INET ? 32 : 128; }
};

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

struct Network {
  IpAddr addr;
  int prefix = 0;
};

// "a.b.c.d", "a.b.c.d/n", "x::y", "x::y/n". ::ffff:a.b.c.d/n (n >= 96) becomes IPv4.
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

// "192.168.1.5:50212" or "[fd00::5]:50212", for the log.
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

// ---- protocol constants ----------------------------------------------------------------------

constexpr int kMaxAcceptsPerPoll = 64;

std::uint16_t be16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>((p[0] << 8) | p[1]);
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
  bool log_ok() { return limiter.allow(Clock::now()); }

  ModbusServerConfig cfg;
  const SnapshotStore& store;
  ControlRequests& control;

  std::vector<Network> allow;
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
  LogLimiter limiter;

  std::atomic<std::uint64_t> n_requests{0}, n_exceptions{0}, n_refused{0}, n_evicted{0}, n_timeouts{0},
      n_garbage{0}, n_accepted{0}, n_send_failures{0};
  std::atomic<int> n_clients{0};
};

Status ModbusServer::Impl::start() {
  if (listen_fd.valid()) return Error{"modbus: already started"};
  const std::string where = endpoint(cfg.bind, cfg.port);
  if (cfg.port < 0 || cfg.port > 65535)
    return Error{"modbus: port " + std::to_string(cfg.port) + " is not 0..65535"};
  if (cfg.unit_id < 0 || cfg.unit_id > 255)
    return Error{"modbus: unit id " + std::to_string(cfg.unit_id) + " is not 0..255"};
  if (cfg.max_clients < 1 || cfg.max_clients > 1024)
    return Error{"modbus: max_clients " + std::to_string(cfg.max_clients) + " is not 1..1024"};
  if (cfg.evict_idle_ms < 0) return Error{"modbus: evict_idle_ms must not be negative (0 = never evict)"};
  if (cfg.idle_timeout_ms < 1)
    return Error{"modbus: idle_timeout_ms must be positive (a vanished PLC holds its slot)"};
  if (cfg.frame_timeout_ms < 1) return Error{"modbus: frame_timeout_ms must be positive"};
  if (!layout_valid(cfg.layout))
    return Error{"modbus: " + std::to_string(cfg.layout.joint_count) + " joints; at most " +
                 std::to_string(kMaxJoints)};
  allow.clear();
  for (const std::string& a : cfg.allow) {
    Network n;
    if (!parse_network(a, n))
      return Error{"modbus: allow entry \"" + a +
                   "\" is not an IPv4/IPv6 address or network (a.b.c.d[/n], x::y[/n])"};
    allow.push_back(n);
  }
  block_size = pose_block_size(cfg.layout);
  rules = RequestRules{cfg.unit_id, cfg.allow_writes, block_size};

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

  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_PASSIVE | AI_NUMERICHOST | AI_NUMERICSERV;
  addrinfo* ai = nullptr;
  const std::string service = std::to_string(cfg.port);
  if (const int rc = ::getaddrinfo(cfg.bind.c_str(), service.c_str(), &hints, &ai); rc != 0 || !ai)
    return Error{"modbus: cannot bind " + where + ": \"" + cfg.bind +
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
  reserve_fd.reset(::open("/dev/null", O_RDONLY | O_CLOEXEC));

  clients.clear();
  clients.resize(static_cast<std::size_t>(cfg.max_clients));
  pfds.assign(clients.size() + 1, pollfd{});
  pfd_slot.assign(clients.size() + 1, -1);
  listen_fd = std::move(fd);
  std::string allowed = cfg.allow.empty() ? "everyone" : "";
  for (const std::string& a : cfg.allow) allowed += (allowed.empty() ? "" : ",") + a;
  modbus_log(Level::Info,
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
  if (rc < 0 && errno != EINTR && log_ok())
    modbus_log(Level::Warn, "poll: %s", std::strerror(errno));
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
      if (log_ok()) modbus_log(Level::Warn, "out of file descriptors: connection refused");
      return;
    }
    if (log_ok()) modbus_log(Level::Warn, "accept: %s", std::strerror(e));
    return;
  }
}

void ModbusServer::Impl::accept_one(Fd conn, const sockaddr_storage& ss, Clock::time_point now) {
  char peer[64];
  format_peer(ss, peer, sizeof peer);
  if (!allow.empty()) {
    const IpAddr a = to_ip(ss);
    if (std::none_of(allow.begin(), allow.end(),
                     [&](const Network& net) { return contains(net, a); })) {
      ++n_refused;
      if (log_ok()) modbus_log(Level::Warn, "refused %s: not in the allow list", peer);
      return;  // conn closes
    }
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
      if (log_ok())
        modbus_log(Level::Warn, "evicted %s (no request for %lld ms) to make room for %s (max_clients %d)",
                   lru->peer, static_cast<long long>(idle.count()), peer, cfg.max_clients);
      drop(*lru);
      slot = lru;
    }
  }
  if (slot == clients.end()) {
    ++n_refused;
    if (log_ok())
      modbus_log(Level::Warn, "refused %s: %d clients connected already (max_clients)", peer,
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
  slot->fd = std::move(conn);
  slot->len = 0;
  slot->last_request = now;
  slot->partial_since = now;
  std::snprintf(slot->peer, sizeof slot->peer, "%s", peer);
  ++n_accepted;
  const int count = ++n_clients;
  if (log_ok()) modbus_log(Level::Info, "%s connected (%d of %d)", peer, count, cfg.max_clients);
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
    if (log_ok()) modbus_log(Level::Info, "%s closed the connection", c.peer);
    drop(c);
    return;
  }
  if (r < 0) {
    const int e = errno;
    if (e == EAGAIN || e == EWOULDBLOCK || e == EINTR) return;
    if (log_ok())
      modbus_log(Level::Warn, "%s: receive failed (%s), closing", c.peer, std::strerror(e));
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
  while (c.len - off >= kMbapSize) {
    const std::uint8_t* h = c.buf.data() + off;
    const char* why = "";
    const int adu = modbus_adu_length(h, c.len - off, &why);
    if (adu < 0) {
      ++n_garbage;
      if (log_ok())
        modbus_log(Level::Warn, "%s: %s (protocol id %d, length %d, function 0x%02X), closing", c.peer, why,
                   be16(h + 2), be16(h + 4), c.len - off > 7 ? h[7] : 0);
      drop(c);
      return;
    }
    if (adu == 0) break;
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

// One complete ADU. Every check is made here so that modbus_reply() only ever gets requests it
// answers normally. Returns false when the client was dropped.
bool ModbusServer::Impl::serve(Client& c, const std::uint8_t* adu, int n) {
  ++n_requests;
  const RequestVerdict v = check_modbus_request(adu, n, rules);
  switch (v.kind) {
    case RequestVerdict::Exception:
      return reply_exception(c, adu, v.exception);
    case RequestVerdict::Read:
      fill_mapping();
      return reply(c, adu, n);
    case RequestVerdict::WriteSingle:
      apply_control_write(v.address, be16(adu + 10), control);
      return reply(c, adu, n);
    case RequestVerdict::WriteMultiple:
      for (int i = 0; i < v.quantity; ++i) apply_control_write(v.address + i, be16(adu + 13 + 2 * i), control);
      return reply(c, adu, n);
  }
  return false;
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
  if (log_ok()) modbus_log(Level::Warn, "%s: reply not sent (%s), closing", c.peer, send_error(e));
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
  if (log_ok())
    modbus_log(Level::Warn, "%s: exception reply not sent (%s), closing", c.peer, send_error(e));
  drop(c);
  return false;
}

void ModbusServer::Impl::expire(Clock::time_point now) {
  for (Client& c : clients) {
    if (!c.fd.valid()) continue;
    if (c.len > 0 && now - c.partial_since >= std::chrono::milliseconds(cfg.frame_timeout_ms)) {
      ++n_garbage;
      if (log_ok())
        modbus_log(Level::Warn, "%s: request incomplete for %d ms (%d bytes), closing", c.peer,
                   cfg.frame_timeout_ms, c.len);
      drop(c);
    } else if (now - c.last_request >= std::chrono::milliseconds(cfg.idle_timeout_ms)) {
      ++n_timeouts;
      if (log_ok())
        modbus_log(Level::Warn, "%s: no request for %d ms, closing", c.peer, cfg.idle_timeout_ms);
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
  c.evicted = impl_->n_evicted.load();
  c.timeouts = impl_->n_timeouts.load();
  c.garbage = impl_->n_garbage.load();
  c.accepted = impl_->n_accepted.load();
  c.send_failures = impl_->n_send_failures.load();
  c.clients = impl_->n_clients.load();
  return c;
}

}  // namespace posegraph::daemon
