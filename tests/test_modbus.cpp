// The Modbus/TCP server against real libmodbus clients and raw sockets: decoding the published
// snapshot, exceptions, writes, unit ids, the allow list, max_clients, idle/garbage/slow clients
// and many clients at once. Servers bind 127.0.0.1 port 0 (a free port), so tests can run in
// parallel. Every client wait is bounded (kTimeoutMs); no assertion depends on speed.
#include "daemon/modbus/server.h"
#include "daemon/modbus/framing.h"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <modbus.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>
#include "hal/mock/mock_clock.h"
#include "test_support.h"

using namespace posegraph::daemon;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using Bytes = std::vector<std::uint8_t>;

using posegraph::test::eventually;

namespace {

constexpr int kTimeoutMs = 3000;

// A server on its own thread, as the daemon runs it.
class Harness {
 public:
  explicit Harness(ModbusServerConfig cfg) {
    cfg.port = 0;
    server_ = std::make_unique<ModbusServer>(std::move(cfg), store, control);
    const posegraph::Status st = server_->start();
    ok = st.ok();
    error = st.error();
    if (ok) thread_ = std::thread([this] { server_->run(stop_); });
  }
  ~Harness() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }
  int port() const { return server_->port(); }
  ModbusServer::Counters counters() const { return server_->counters(); }

  SnapshotStore store;
  ControlRequests control;
  bool ok = false;
  std::string error;

 private:
  std::unique_ptr<ModbusServer> server_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

ModbusServerConfig make_config(int joints, bool floats) {
  ModbusServerConfig cfg;
  cfg.bind = "127.0.0.1";  // the default is the configuration's, all interfaces
  cfg.layout.joint_count = joints;
  cfg.layout.floats = floats;
  cfg.idle_timeout_ms = 10000;
  return cfg;
}

// A libmodbus client with bounded waits.
class MbClient {
 public:
  explicit MbClient(int port, const char* host = "127.0.0.1") {
    ctx_ = host[0] == ':' ? modbus_new_tcp_pi(host, std::to_string(port).c_str())
                          : modbus_new_tcp(host, port);
    if (!ctx_) return;
    modbus_set_response_timeout(ctx_, 2, 0);
    modbus_set_slave(ctx_, 1);
    connected_ = modbus_connect(ctx_) == 0;
  }
  ~MbClient() {
    if (ctx_) {
      modbus_close(ctx_);
      modbus_free(ctx_);
    }
  }
  MbClient(const MbClient&) = delete;
  MbClient& operator=(const MbClient&) = delete;
  modbus_t* get() const { return ctx_; }
  bool connected() const { return connected_; }

  // The registers, or empty with `err` set to the failure's errno.
  std::vector<std::uint16_t> read(bool input, int address, int count) {
    std::vector<std::uint16_t> r(static_cast<std::size_t>(count));
    const int rc = input ? modbus_read_input_registers(ctx_, address, count, r.data())
                         : modbus_read_registers(ctx_, address, count, r.data());
    if (rc == count) return r;
    err = errno;
    return {};
  }
  // Raw request [unit, function, data...] through libmodbus; returns the reply ADU.
  Bytes raw(const Bytes& req) {
    if (modbus_send_raw_request(ctx_, req.data(), static_cast<int>(req.size())) < 0) return {};
    Bytes rsp(MODBUS_TCP_MAX_ADU_LENGTH);
    const int n = modbus_receive_confirmation(ctx_, rsp.data());
    if (n < 0) return {};
    rsp.resize(static_cast<std::size_t>(n));
    return rsp;
  }

  int err = 0;

 private:
  modbus_t* ctx_ = nullptr;
  bool connected_ = false;
};

// A plain TCP client for what libmodbus will not send: garbage, pipelining, odd unit ids.
class RawClient {
 public:
  explicit RawClient(int port, int rcvbuf = 0) {
    fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd_ < 0) return;
    if (rcvbuf > 0) ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    ::inet_pton(AF_INET, "127.0.0.1", &a.sin_addr);
    connected_ = ::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  }
  ~RawClient() {
    if (fd_ >= 0) ::close(fd_);
  }
  RawClient(const RawClient&) = delete;
  RawClient& operator=(const RawClient&) = delete;
  bool connected() const { return connected_; }
  int fd() const { return fd_; }

  bool send(const Bytes& b) {
    std::size_t off = 0;
    while (off < b.size()) {
      const ssize_t w = ::send(fd_, b.data() + off, b.size() - off, MSG_NOSIGNAL);
      if (w <= 0) return false;
      off += static_cast<std::size_t>(w);
    }
    return true;
  }
  bool send(const std::string& s) { return send(Bytes(s.begin(), s.end())); }

  // One reply ADU (by its MBAP length), or empty on timeout or close.
  Bytes read_adu(int timeout_ms = kTimeoutMs) {
    Bytes h(7);
    if (!read_exact(h.data(), 7, timeout_ms)) return {};
    const int len = (h[4] << 8) | h[5];
    if (len < 2) return {};
    h.resize(static_cast<std::size_t>(6 + len));
    if (!read_exact(h.data() + 7, static_cast<std::size_t>(len - 1), timeout_ms)) return {};
    return h;
  }

  // True once the server closes the connection (end of file or reset) within the timeout.
  bool closed_by_server(int timeout_ms = kTimeoutMs) {
    const auto end = Clock::now() + std::chrono::milliseconds(timeout_ms);
    std::uint8_t sink[512];
    while (Clock::now() < end) {
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, 20) <= 0) continue;
      const ssize_t r = ::recv(fd_, sink, sizeof sink, 0);
      if (r == 0 || (r < 0 && errno != EAGAIN && errno != EINTR)) return true;
    }
    return false;
  }

 private:
  bool read_exact(std::uint8_t* p, std::size_t n, int timeout_ms) {
    const auto end = Clock::now() + std::chrono::milliseconds(timeout_ms);
    std::size_t got = 0;
    while (got < n) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now());
      if (left.count() <= 0) return false;
      pollfd pf{fd_, POLLIN, 0};
      if (::poll(&pf, 1, static_cast<int>(left.count())) <= 0) continue;
      const ssize_t r = ::recv(fd_, p + got, n - got, 0);
      if (r <= 0) return false;
      got += static_cast<std::size_t>(r);
    }
    return true;
  }

  int fd_ = -1;
  bool connected_ = false;
};

Bytes adu(int tid, int unit, const Bytes& pdu) {
  const std::size_t len = pdu.size() + 1;
  Bytes b{static_cast<std::uint8_t>(tid >> 8),
          static_cast<std::uint8_t>(tid & 0xFF),
          0,
          0,
          static_cast<std::uint8_t>(len >> 8),
          static_cast<std::uint8_t>(len & 0xFF),
          static_cast<std::uint8_t>(unit)};
  b.insert(b.end(), pdu.begin(), pdu.end());
  return b;
}

Bytes pdu4(int function, int a, int b) {
  return {static_cast<std::uint8_t>(function), static_cast<std::uint8_t>(a >> 8),
          static_cast<std::uint8_t>(a & 0xFF), static_cast<std::uint8_t>(b >> 8),
          static_cast<std::uint8_t>(b & 0xFF)};
}

std::uint32_t be32(const std::vector<std::uint16_t>& r, int at) {
  return (std::uint32_t{r[static_cast<std::size_t>(at)]} << 16) |
         r[static_cast<std::size_t>(at) + 1];
}

std::int16_t s16(std::uint16_t v) {
  return static_cast<std::int16_t>(v);
}

float f32_high_first(const std::vector<std::uint16_t>& r, int at) {
  const std::uint32_t bits = be32(r, at);
  float f;
  std::memcpy(&f, &bits, sizeof f);
  return f;
}


}  // namespace

TEST(ModbusServer, StartErrorsNameTheAddressAndTheReason) {
  SnapshotStore store;
  ControlRequests control;
  ModbusServerConfig cfg;
  cfg.bind = "127.0.0.1";
  cfg.port = 0;
  ModbusServer first(cfg, store, control);
  ASSERT_TRUE(first.start().ok());
  const int port = first.port();
  EXPECT_GT(port, 0);
  EXPECT_FALSE(first.start().ok());  // already started

  cfg.port = port;
  ModbusServer second(cfg, store, control);
  const posegraph::Status s = second.start();
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().find("127.0.0.1:" + std::to_string(port)), std::string::npos) << s.error();
  EXPECT_NE(s.error().find(std::strerror(EADDRINUSE)), std::string::npos) << s.error();

  auto start_error = [&](const std::function<void(ModbusServerConfig&)>& edit) {
    ModbusServerConfig c;
    c.bind = "127.0.0.1";
    c.port = 0;
    edit(c);
    ModbusServer m(c, store, control);
    const posegraph::Status st = m.start();
    return st.ok() ? std::string() : st.error();
  };
  EXPECT_NE(start_error([](auto& c) { c.bind = "plc.local"; }).find("plc.local"),
            std::string::npos);
  EXPECT_NE(start_error([](auto& c) { c.allow = {"10.0.0.0/33"}; }).find("10.0.0.0/33"),
            std::string::npos);
  EXPECT_NE(start_error([](auto& c) { c.allow = {"192.168.1.x"}; }).find("192.168.1.x"),
            std::string::npos);
  EXPECT_NE(start_error([](auto& c) { c.layout.joint_count = 33; }), "");
  EXPECT_NE(start_error([](auto& c) { c.idle_timeout_ms = 0; }), "");
  EXPECT_NE(start_error([](auto& c) { c.unit_id = 300; }), "");
  EXPECT_NE(start_error([](auto& c) { c.max_clients = 0; }), "");
  EXPECT_EQ(start_error([](auto& c) {
              c.allow = {"10.0.0.0/8", "fd00::/8", "::ffff:192.168.0.1"};
            }),
            "");
}

TEST(ModbusServer, InputRegistersCarryThePublishedSnapshot) {
  const ModbusServerConfig cfg = make_config(3, true);
  Harness h(cfg);
  ASSERT_TRUE(h.ok) << h.error;
  PoseSnapshot s;
  s.status = kStatusOnline | kStatusReady | kStatusTracking;
  s.error = ErrorCode::BadFrames;
  s.sequence = 0x00020003u;
  s.timestamp_ms = 123456789u;
  s.node = 70000u;
  s.confidence = 9321;
  s.latency_us = 2500u;
  s.dropped = 7u;
  s.joint_count = 3;
  const float angles[9] = {10.5f, -45.25f, 90.0f, 180.0f, -0.5f, 0.01f, 1.0f, 2.0f, 3.0f};
  const int centi[9] = {1050, -4525, 9000, 18000, -50, 1, 100, 200, 300};
  for (int i = 0; i < 9; ++i) s.angles_deg[static_cast<std::size_t>(i)] = angles[i];
  h.store.publish(s);

  MbClient c(h.port());
  ASSERT_TRUE(c.connected());
  const int n = pose_block_size(cfg.layout);
  ASSERT_EQ(n, 45);
  const auto r = c.read(true, 0, n);
  ASSERT_EQ(r.size(), 45u) << modbus_strerror(c.err);
  EXPECT_EQ(r[0], kStatusOnline | kStatusReady | kStatusTracking | kStatusOutputEnabled);
  EXPECT_EQ(r[1], 4);
  EXPECT_EQ(be32(r, 2), 0x00020003u);
  EXPECT_EQ(be32(r, 4), 123456789u);
  EXPECT_EQ(be32(r, 6), 70000u);
  EXPECT_EQ(r[8], 9321);
  EXPECT_EQ(be32(r, 9), 2500u);
  EXPECT_EQ(be32(r, 11), 7u);
  EXPECT_EQ(r[13], 3);
  EXPECT_EQ(r[14], kLayoutFloats);
  EXPECT_EQ(r[15], 0);
  for (int i = 0; i < 9; ++i) {
    EXPECT_EQ(s16(r[static_cast<std::size_t>(16 + i)]), centi[i]) << "angle " << i;
    EXPECT_FLOAT_EQ(f32_high_first(r, 25 + 2 * i), angles[i]) << "float angle " << i;
  }
  EXPECT_EQ(be32(r, 43), 0x00020003u);

  // The same block in two requests, as a PLC limited to short reads would do it.
  auto a = c.read(true, 0, 20);
  const auto b = c.read(true, 20, n - 20);
  a.insert(a.end(), b.begin(), b.end());
  EXPECT_EQ(a, r);
}

TEST(ModbusServer, HoldingRegistersMirrorInputRegistersAndHoldTheControlBlock) {
  const ModbusServerConfig cfg = make_config(2, false);
  Harness h(cfg);
  ASSERT_TRUE(h.ok) << h.error;
  PoseSnapshot s;
  s.status = kStatusOnline;
  s.sequence = 41;
  s.node = 5;
  s.joint_count = 2;
  for (int i = 0; i < 6; ++i)
    s.angles_deg[static_cast<std::size_t>(i)] = 10.0f * static_cast<float>(i + 1);
  h.store.publish(s);
  MbClient c(h.port());
  ASSERT_TRUE(c.connected());
  const int n = pose_block_size(cfg.layout);
  const auto in = c.read(true, 0, n);
  const auto hold = c.read(false, 0, n);
  ASSERT_EQ(in.size(), static_cast<std::size_t>(n));
  EXPECT_EQ(hold, in);
  EXPECT_EQ(in[18], 3000);
  EXPECT_EQ(c.read(false, 1000, 4), (std::vector<std::uint16_t>{0, 0, 1, 0}));
  h.control.output_enabled = false;
  EXPECT_EQ(c.read(false, 1002, 1), (std::vector<std::uint16_t>{0}));
  EXPECT_EQ(c.read(false, 16, 1), (std::vector<std::uint16_t>{0}));  // angles off
}

TEST(ModbusServer, ExceptionsForUnsupportedFunctionsAddressesAndQuantities) {
  const ModbusServerConfig cfg = make_config(3, false);
  Harness h(cfg);
  ASSERT_TRUE(h.ok) << h.error;
  const int n = pose_block_size(cfg.layout);
  MbClient c(h.port());
  ASSERT_TRUE(c.connected());

  struct Case {
    Bytes req;  // unit, function, data
    int code;
  };
  const std::vector<Case> cases = {
      {{1, 0x01, 0, 0, 0, 1}, MODBUS_EXCEPTION_ILLEGAL_FUNCTION},        // read coils
      {{1, 0x02, 0, 0, 0, 1}, MODBUS_EXCEPTION_ILLEGAL_FUNCTION},        // discrete inputs
      {{1, 0x05, 0, 0, 0xFF, 0}, MODBUS_EXCEPTION_ILLEGAL_FUNCTION},     // write coil
      {{1, 0x2B, 0x0E, 0x01, 0x00}, MODBUS_EXCEPTION_ILLEGAL_FUNCTION},  // device id
      {{1, 0x11}, MODBUS_EXCEPTION_ILLEGAL_FUNCTION},                    // report server id
      {{1, 0x17, 0, 0, 0, 1, 3, 232, 0, 1, 2, 0, 0}, MODBUS_EXCEPTION_ILLEGAL_FUNCTION},
      {{1, 0x04, 0, 0, 0, 0}, MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE},     // quantity 0
      {{1, 0x03, 0, 0, 0, 126}, MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE},   // quantity 126
      {{1, 0x03, 0, 0, 0}, MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE},        // PDU too short
      {{1, 0x04, 0, 0, 0, 1, 0}, MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE},  // PDU too long
  };
  for (const Case& k : cases) {
    const Bytes rsp = c.raw(k.req);
    ASSERT_EQ(rsp.size(), 9u) << "function 0x" << std::hex << int{k.req[1]};
    EXPECT_EQ(rsp[7], k.req[1] | 0x80);
    EXPECT_EQ(rsp[8], k.code) << "function 0x" << std::hex << int{k.req[1]};
  }

  // Addresses outside the blocks, through the ordinary client calls.
  struct Read {
    bool input;
    int address, count;
  };
  for (const Read& rd :
       {Read{true, n - 1, 2}, Read{true, n, 1}, Read{true, 1000, 1}, Read{false, n - 2, 3},
        Read{false, 500, 1}, Read{false, 999, 2}, Read{false, 1003, 2}, Read{false, 1004, 1}}) {
    EXPECT_TRUE(c.read(rd.input, rd.address, rd.count).empty()) << rd.address;
    EXPECT_EQ(c.err, EMBXILADD) << rd.address << ": " << modbus_strerror(c.err);
  }
  // The connection is still good and the counters saw every exception.
  EXPECT_EQ(c.read(true, 0, n).size(), static_cast<std::size_t>(n));
  EXPECT_EQ(c.read(false, 1000, 4).size(), 4u);
  const auto cn = h.counters();
  EXPECT_EQ(cn.exceptions, cases.size() + 8);
  EXPECT_EQ(cn.requests, cases.size() + 8 + 2);
  EXPECT_EQ(cn.garbage, 0u);
}

// Modbus/TCP allows several requests in flight; an exception must not flush the ones after it
// (libmodbus's own exception path flushes the socket). More than one buffer's worth is sent, so
// some requests are still in the kernel when the first exception is answered.
TEST(ModbusServer, PipelinedRequestsAreAllAnsweredInOrder) {
  const ModbusServerConfig cfg = make_config(3, false);
  Harness h(cfg);
  ASSERT_TRUE(h.ok) << h.error;
  const int n = pose_block_size(cfg.layout);
  RawClient r(h.port());
  ASSERT_TRUE(r.connected());
  std::vector<Bytes> reqs = {adu(0, 1, pdu4(0x04, 0, 0)), adu(1, 1, pdu4(0x01, 0, 1)),
                             adu(2, 1, pdu4(0x03, 1000, 4))};
  for (int i = 3; i < 60; ++i) reqs.push_back(adu(i, 1, pdu4(i % 2 ? 0x04 : 0x03, 0, n)));
  Bytes all;
  for (const Bytes& b : reqs) all.insert(all.end(), b.begin(), b.end());
  ASSERT_GT(all.size(), 2u * MODBUS_TCP_MAX_ADU_LENGTH);
  ASSERT_TRUE(r.send(all));
  const Bytes a0 = r.read_adu(), a1 = r.read_adu(), a2 = r.read_adu();
  ASSERT_EQ(a0.size(), 9u);
  EXPECT_EQ(a0[1], 0);
  EXPECT_EQ(a0[7], 0x84);
  EXPECT_EQ(a0[8], MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE);
  ASSERT_EQ(a1.size(), 9u);
  EXPECT_EQ(a1[1], 1);
  EXPECT_EQ(a1[7], 0x81);
  ASSERT_EQ(a2.size(), 9u + 8u);
  EXPECT_EQ(a2[1], 2);
  EXPECT_EQ(a2[14], 1);  // output enable (register 1002), low byte
  for (int i = 3; i < 60; ++i) {
    const Bytes a = r.read_adu();
    ASSERT_EQ(a.size(), static_cast<std::size_t>(9 + 2 * n)) << "reply " << i;
    EXPECT_EQ(a[1], i);
    EXPECT_EQ(a[7], i % 2 ? 0x04 : 0x03);
  }
}

TEST(ModbusServer, WritesAreRefusedUnlessAllowed) {
  Harness h(make_config(2, false));
  ASSERT_TRUE(h.ok) << h.error;
  MbClient c(h.port());
  ASSERT_TRUE(c.connected());
  EXPECT_EQ(modbus_write_register(c.get(), 1002, 0), -1);
  EXPECT_EQ(errno, EMBXILFUN);
  const std::uint16_t v[4] = {1, 1, 0, 0};
  EXPECT_EQ(modbus_write_registers(c.get(), 1000, 4, v), -1);
  EXPECT_EQ(errno, EMBXILFUN);
  EXPECT_EQ(modbus_write_register(c.get(), 0, 1), -1);
  EXPECT_EQ(errno, EMBXILFUN);
  EXPECT_TRUE(h.control.output_enabled.load());
  EXPECT_FALSE(h.control.reacquire.load());
  EXPECT_FALSE(h.control.reset_counters.load());
  EXPECT_EQ(h.counters().exceptions, 3u);
}

TEST(ModbusServer, WritesToTheControlBlockWhenAllowed) {
  ModbusServerConfig cfg = make_config(2, false);
  cfg.allow_writes = true;
  Harness h(cfg);
  ASSERT_TRUE(h.ok) << h.error;
  const int n = pose_block_size(cfg.layout);
  PoseSnapshot s;
  s.status = kStatusOnline | kStatusTracking;
  s.joint_count = 2;
  for (float& a : s.angles_deg) a = 12.0f;
  h.store.publish(s);
  MbClient c(h.port());
  ASSERT_TRUE(c.connected());
  modbus_t* m = c.get();

  // Output enable off: angles read 0 and the status bit is clear.
  EXPECT_EQ(modbus_write_register(m, 1002, 0), 1);
  EXPECT_FALSE(h.control.output_enabled.load());
  EXPECT_EQ(c.read(false, 1000, 4), (std::vector<std::uint16_t>{0, 0, 0, 0}));
  auto r = c.read(true, 0, n);
  ASSERT_EQ(r.size(), static_cast<std::size_t>(n));
  EXPECT_EQ(r[0], kStatusOnline | kStatusTracking);
  for (int i = 16; i < 22; ++i) EXPECT_EQ(r[static_cast<std::size_t>(i)], 0);

  // Triggers.
  EXPECT_EQ(modbus_write_register(m, 1000, 1), 1);
  EXPECT_TRUE(h.control.reacquire.load());
  EXPECT_EQ(c.read(false, 1000, 1), (std::vector<std::uint16_t>{0}));  // reads 0
  EXPECT_EQ(modbus_write_register(m, 1001, 1), 1);
  EXPECT_TRUE(h.control.reset_counters.load());
  EXPECT_EQ(modbus_write_register(m, 1003, 1), 1);  // learn plate (was reserved: refused)
  EXPECT_TRUE(h.control.learn_plate.load());
  EXPECT_EQ(c.read(false, 1003, 1), (std::vector<std::uint16_t>{0}));  // a trigger: reads 0

  // Bad values and addresses change nothing.
  EXPECT_EQ(modbus_write_register(m, 1002, 2), -1);
  EXPECT_EQ(errno, EMBXILVAL);
  EXPECT_EQ(modbus_write_register(m, 1003, 2), -1);
  EXPECT_EQ(errno, EMBXILVAL);
  for (int address : {0, 16, 999, 1004}) {
    EXPECT_EQ(modbus_write_register(m, address, 1), -1) << address;
    EXPECT_EQ(errno, EMBXILADD) << address;
  }
  EXPECT_FALSE(h.control.output_enabled.load());

  // FC16 over the whole block: all or nothing.
  h.control.reacquire = false;
  const std::uint16_t bad[4] = {1, 0, 7, 0};
  EXPECT_EQ(modbus_write_registers(m, 1000, 4, bad), -1);
  EXPECT_EQ(errno, EMBXILVAL);
  EXPECT_FALSE(h.control.reacquire.load());
  const std::uint16_t spill[3] = {1, 0, 0};
  EXPECT_EQ(modbus_write_registers(m, 1002, 3, spill), -1);
  EXPECT_EQ(errno, EMBXILADD);
  const std::uint16_t good[4] = {1, 0, 1, 0};
  EXPECT_EQ(modbus_write_registers(m, 1000, 4, good), 4);
  EXPECT_TRUE(h.control.reacquire.load());
  EXPECT_TRUE(h.control.output_enabled.load());
  r = c.read(true, 0, n);
  ASSERT_EQ(r.size(), static_cast<std::size_t>(n));
  EXPECT_EQ(r[16], 1200);
  EXPECT_NE(r[0] & kStatusOutputEnabled, 0);
  EXPECT_EQ(h.counters().exceptions, 8u);
}

TEST(ModbusServer, AnswersItsUnitIdAnd0And255OnlyOthersGetGatewayException) {
  ModbusServerConfig cfg = make_config(1, false);
  cfg.unit_id = 7;
  Harness h(cfg);
  ASSERT_TRUE(h.ok) << h.error;
  RawClient r(h.port());
  ASSERT_TRUE(r.connected());
  int tid = 100;
  for (int unit : {7, 0, 255}) {
    ASSERT_TRUE(r.send(adu(++tid, unit, pdu4(0x04, 0, 2))));
    const Bytes a = r.read_adu();
    ASSERT_EQ(a.size(), 9u + 4u) << "unit " << unit;
    EXPECT_EQ(a[1], tid & 0xFF);
    EXPECT_EQ(a[6], unit);  // the unit id is echoed
    EXPECT_EQ(a[7], 0x04);
  }
  for (int unit : {1, 8, 247}) {
    ASSERT_TRUE(r.send(adu(++tid, unit, pdu4(0x04, 0, 2))));
    const Bytes a = r.read_adu();
    ASSERT_EQ(a.size(), 9u) << "unit " << unit;
    EXPECT_EQ(a[6], unit);
    EXPECT_EQ(a[7], 0x84);
    EXPECT_EQ(a[8], MODBUS_EXCEPTION_GATEWAY_TARGET);
  }
}

TEST(ModbusServer, AllowListRefusesClientsNotOnIt) {
  ModbusServerConfig cfg = make_config(1, false);
  cfg.allow = {"10.9.9.9"};
  Harness h(cfg);
  ASSERT_TRUE(h.ok) << h.error;
  {
    MbClient c(h.port());  // TCP connects (the kernel accepts), then the server closes it
    EXPECT_TRUE(c.read(true, 0, 1).empty());
  }
  RawClient r(h.port());
  ASSERT_TRUE(r.connected());
  EXPECT_TRUE(r.closed_by_server());
  EXPECT_TRUE(eventually([&] { return h.counters().refused == 2; }));
  EXPECT_EQ(h.counters().accepted, 0u);
  EXPECT_EQ(h.counters().requests, 0u);

  cfg.allow = {"10.9.9.9", "127.0.0.0/8"};
  Harness ok(cfg);
  ASSERT_TRUE(ok.ok) << ok.error;
  MbClient c(ok.port());
  ASSERT_TRUE(c.connected());
  EXPECT_EQ(c.read(true, 0, 1).size(), 1u);
  EXPECT_EQ(ok.counters().refused, 0u);
}

TEST(ModbusServer, DualStackSocketMatchesIpv4ClientsAgainstIpv4Entries) {
  ModbusServerConfig cfg = make_config(1, false);
  cfg.bind = "::";
  cfg.allow = {"127.0.0.1"};
  Harness h(cfg);
  if (!h.ok) GTEST_SKIP() << "no IPv6 here: " << h.error;
  {
    MbClient c(h.port());  // 127.0.0.1 arrives as ::ffff:127.0.0.1
    ASSERT_TRUE(c.connected());
    EXPECT_EQ(c.read(true, 0, 1).size(), 1u);
  }
  cfg.allow = {"::1"};
  Harness v6(cfg);
  ASSERT_TRUE(v6.ok) << v6.error;
  RawClient r(v6.port());
  ASSERT_TRUE(r.connected());
  EXPECT_TRUE(r.closed_by_server());
  EXPECT_TRUE(eventually([&] { return v6.counters().refused == 1; }));
  MbClient c6(v6.port(), "::1");
  if (c6.connected()) {
    EXPECT_EQ(c6.read(true, 0, 1).size(), 1u);  // ::1 is allowed
  }
}

TEST(ModbusServer, SeventeenthConnectionIsRefused) {
  const ModbusServerConfig cfg = make_config(1, false);  // max_clients 16
  ASSERT_EQ(cfg.max_clients, 16);
  Harness h(cfg);
  ASSERT_TRUE(h.ok) << h.error;
  std::vector<std::unique_ptr<RawClient>> clients;
  for (int i = 0; i < 16; ++i) {
    clients.push_back(std::make_unique<RawClient>(h.port()));
    ASSERT_TRUE(clients.back()->send(adu(i, 1, pdu4(0x04, 0, 1))));
    ASSERT_EQ(clients.back()->read_adu().size(), 11u) << "client " << i;
  }
  RawClient extra(h.port());
  ASSERT_TRUE(extra.connected());
  EXPECT_TRUE(extra.closed_by_server());
  EXPECT_EQ(h.counters().refused, 1u);
  EXPECT_EQ(h.counters().clients, 16);
  // The first sixteen are unaffected; a freed slot is usable again.
  ASSERT_TRUE(clients[15]->send(adu(99, 1, pdu4(0x04, 0, 1))));
  EXPECT_EQ(clients[15]->read_adu().size(), 11u);
  clients[0].reset();
  EXPECT_TRUE(eventually([&] { return h.counters().clients == 15; }));
  RawClient again(h.port());
  ASSERT_TRUE(again.send(adu(1, 1, pdu4(0x04, 0, 1))));
  EXPECT_EQ(again.read_adu().size(), 11u);
}

// Issue 10, case 6: a PLC that rebooted left a silent half-open connection; with the server
// full, the replacement poller evicts it (idle past evict_idle_ms) instead of being refused,
// and the fifteen active pollers are untouched. An active client is never evicted.
TEST(ModbusServer, FullServerEvictsTheIdleClientForANewPoller) {
  ModbusServerConfig cfg = make_config(1, false);
  ASSERT_EQ(cfg.max_clients, 16);
  cfg.idle_timeout_ms = 60000;  // the silent one would hold its slot this long
  cfg.evict_idle_ms = 1500;
  Harness h(cfg);
  ASSERT_TRUE(h.ok) << h.error;
  const auto t0 = std::chrono::steady_clock::now();
  RawClient silent(h.port());
  ASSERT_TRUE(silent.connected());
  ASSERT_TRUE(eventually([&] { return h.counters().clients == 1; }));
  std::vector<std::unique_ptr<MbClient>> pollers;
  for (int i = 0; i < 15; ++i) {
    pollers.push_back(std::make_unique<MbClient>(h.port()));
    ASSERT_TRUE(pollers.back()->connected()) << i;
  }
  auto poll_all = [&] {
    for (auto& p : pollers)
      if (p->read(true, 0, 4).size() != 4) return false;
    return true;
  };
  ASSERT_TRUE(poll_all());
  ASSERT_EQ(h.counters().clients, 16);
  // Within the grace time nobody is evicted: the newcomer is refused (checked only if this
  // machine got here within the grace time).
  int refused = 0;
  if (std::chrono::steady_clock::now() - t0 < std::chrono::milliseconds(cfg.evict_idle_ms / 2)) {
    RawClient early(h.port());
    EXPECT_TRUE(early.closed_by_server());
    EXPECT_EQ(h.counters().evicted, 0u);
    EXPECT_EQ(h.counters().refused, 1u);
    refused = 1;
  }
  // Keep the fifteen polling past the grace time; the silent one is now the idle one.
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(2 * cfg.evict_idle_ms);
  while (std::chrono::steady_clock::now() < until) {
    ASSERT_TRUE(poll_all());
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  MbClient replacement(h.port());
  ASSERT_TRUE(replacement.connected());
  EXPECT_EQ(replacement.read(true, 0, 4).size(), 4u) << modbus_strerror(replacement.err);
  EXPECT_TRUE(silent.closed_by_server());
  EXPECT_TRUE(poll_all());
  const auto cn = h.counters();
  EXPECT_EQ(cn.evicted, 1u);
  EXPECT_EQ(cn.clients, 16);
  EXPECT_EQ(cn.refused, static_cast<std::uint64_t>(refused));
  // All sixteen are active now: one more is refused, nobody evicted.
  RawClient extra(h.port());
  EXPECT_TRUE(extra.closed_by_server());
  EXPECT_EQ(h.counters().evicted, 1u);
  EXPECT_TRUE(poll_all());
  EXPECT_EQ(replacement.read(true, 0, 4).size(), 4u);
}

TEST(ModbusServer, ClientSocketsHaveKeepalive) {
  const ModbusServerConfig cfg = make_config(1, false);
  Harness h(cfg);
  ASSERT_TRUE(h.ok) << h.error;
  RawClient c(h.port());
  ASSERT_TRUE(c.send(adu(1, 1, pdu4(0x04, 0, 1))));
  ASSERT_EQ(c.read_adu().size(), 11u);
  // The server's end of the connection: find it among our own descriptors by peer address.
  sockaddr_in mine{};
  socklen_t ml = sizeof mine;
  ASSERT_EQ(::getsockname(c.fd(), reinterpret_cast<sockaddr*>(&mine), &ml), 0);
  int found = 0;
  for (int fd = 3; fd < 1024; ++fd) {
    sockaddr_in peer{};
    socklen_t pl = sizeof peer;
    if (::getpeername(fd, reinterpret_cast<sockaddr*>(&peer), &pl) != 0 || peer.sin_port != mine.sin_port ||
        fd == c.fd())
      continue;
    int on = 0, idle = 0;
    socklen_t l = sizeof on;
    ASSERT_EQ(::getsockopt(fd, SOL_SOCKET, SO_KEEPALIVE, &on, &l), 0);
    l = sizeof idle;
    ASSERT_EQ(::getsockopt(fd, IPPROTO_TCP, TCP_KEEPIDLE, &idle, &l), 0);
    EXPECT_EQ(on, 1);
    EXPECT_GT(idle, 0);
    EXPECT_LE(idle, 60);
    ++found;
  }
  EXPECT_EQ(found, 1);
}

TEST(ModbusServer, IdleAndIncompleteClientsAreClosed) {
  ModbusServerConfig cfg = make_config(1, false);
  cfg.idle_timeout_ms = 300;
  cfg.frame_timeout_ms = 200;
  Harness h(cfg);
  ASSERT_TRUE(h.ok) << h.error;
  RawClient silent(h.port());
  RawClient partial(h.port());
  ASSERT_TRUE(partial.send(Bytes{0, 1, 0, 0, 0, 6, 1, 0x04}));  // header, then nothing
  EXPECT_TRUE(partial.closed_by_server());
  EXPECT_TRUE(silent.closed_by_server());
  EXPECT_TRUE(eventually([&] { return h.counters().clients == 0; }));
  const auto cn = h.counters();
  EXPECT_EQ(cn.timeouts, 1u);
  EXPECT_EQ(cn.garbage, 1u);
  EXPECT_EQ(cn.requests, 0u);
}

// The idle timeout is on the configured clock (the daemon's): a MockClock moved past it closes
// the silent client at once, and real time passing does not close anyone.
TEST(ModbusServer, IdleTimeoutRunsOnTheConfiguredClock) {
  posegraph::hal::MockClock clock(1'000'000'000);
  ModbusServerConfig cfg = make_config(1, false);
  cfg.idle_timeout_ms = 60000;
  cfg.clock = &clock;
  Harness h(cfg);
  ASSERT_TRUE(h.ok) << h.error;
  RawClient silent(h.port());
  MbClient poller(h.port());
  ASSERT_TRUE(poller.connected());
  ASSERT_TRUE(eventually([&] { return h.counters().clients == 2; }));
  clock.advance(std::chrono::seconds(59));
  // Two round trips: the server has expired its clients at the new time at least once since.
  ASSERT_EQ(poller.read(true, 0, 1).size(), 1u);
  ASSERT_EQ(poller.read(true, 0, 1).size(), 1u);
  EXPECT_EQ(h.counters().clients, 2);
  EXPECT_EQ(h.counters().timeouts, 0u);
  clock.advance(std::chrono::seconds(2));  // the silent one is 61 s idle, the poller 2 s
  EXPECT_TRUE(silent.closed_by_server());
  EXPECT_TRUE(eventually([&] { return h.counters().clients == 1; }));
  EXPECT_EQ(h.counters().timeouts, 1u);
  EXPECT_EQ(poller.read(true, 0, 1).size(), 1u);
}

TEST(ModbusServer, ProtocolViolationsCloseOnlyThatClient) {
  Harness h(make_config(1, false));
  ASSERT_TRUE(h.ok) << h.error;
  MbClient good(h.port());
  ASSERT_TRUE(good.connected());
  const std::vector<Bytes> bad = {
      Bytes{'G', 'E', 'T', ' ', '/', ' ', 'H', 'T', 'T', 'P', '/', '1', '.', '1', '\r', '\n'},
      Bytes{0, 1, 0, 0, 0x01, 0x2C, 1, 4, 0, 0, 0, 1},  // length 300
      Bytes{0, 1, 0, 0, 0, 1, 1},                       // length 1: no function code
      adu(1, 1, {0x84, 0, 0, 0, 1}),                    // an exception code as a function
  };
  for (const Bytes& b : bad) {
    RawClient r(h.port());
    ASSERT_TRUE(r.send(b));
    EXPECT_TRUE(r.closed_by_server());
    EXPECT_EQ(good.read(true, 0, 1).size(), 1u);
  }
  EXPECT_EQ(h.counters().garbage, bad.size());
}

// A client that sends but never reads fills its socket buffers; the server drops it instead
// of waiting.
TEST(ModbusServer, ClientThatDoesNotReadIsDropped) {
  const ModbusServerConfig cfg = make_config(16, true);  // 162 registers: 125-register reads
  Harness h(cfg);
  ASSERT_TRUE(h.ok) << h.error;
  RawClient hog(h.port(), 4096);
  ASSERT_TRUE(hog.connected());
  Bytes burst;
  for (int i = 0; i < 20; ++i) {
    const Bytes b = adu(i, 1, pdu4(0x03, 0, 125));
    burst.insert(burst.end(), b.begin(), b.end());
  }
  // Requests only, never a read. A partial send is continued where it stopped, so the server
  // only ever sees whole, valid requests and has no reason but the replies to drop us.
  std::size_t off = 0, sent = 0;
  int send_errno = 0;
  const auto end = Clock::now() + 30s;
  while (Clock::now() < end && h.counters().send_failures == 0) {
    pollfd p{hog.fd(), POLLOUT, 0};
    if (::poll(&p, 1, 50) <= 0) continue;
    const ssize_t w =
        ::send(hog.fd(), burst.data() + off, burst.size() - off, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (w < 0 && errno == EAGAIN) continue;
    if (w < 0) {
      send_errno = errno;
      break;  // closed by the server
    }
    sent += static_cast<std::size_t>(w);
    off = (off + static_cast<std::size_t>(w)) % burst.size();
  }
  int sndbuf = 0;
  socklen_t len = sizeof sndbuf;
  ::getsockopt(hog.fd(), SOL_SOCKET, SO_SNDBUF, &sndbuf, &len);
  EXPECT_TRUE(eventually([&] { return h.counters().send_failures == 1; }))
      << sent << " bytes of requests sent (last error " << std::strerror(send_errno) << "), "
      << h.counters().garbage << " garbage, client SO_SNDBUF " << sndbuf;
  EXPECT_EQ(h.counters().garbage, 0u);
  // The server's send buffer is bounded (16 KiB asked, 32 KiB granted), so a few hundred
  // 259-byte replies fill it; the kernel's autotuned 4 MiB would take some 16 000.
  EXPECT_LT(h.counters().requests, 1000u);
  EXPECT_TRUE(eventually([&] { return h.counters().clients == 0; }));
  MbClient other(h.port());
  ASSERT_TRUE(other.connected());
  EXPECT_EQ(other.read(true, 0, 125).size(), 125u);
}

// Requests with a valid MBAP header and random contents: every one gets a well-formed answer
// (reply or exception) and the connection survives.
TEST(ModbusServer, RandomFramedRequestsAreAllAnswered) {
  ModbusServerConfig cfg = make_config(2, true);
  cfg.allow_writes = true;
  Harness h(cfg);
  ASSERT_TRUE(h.ok) << h.error;
  RawClient r(h.port());
  ASSERT_TRUE(r.connected());
  std::mt19937 rng(20240601);
  const int functions[] = {1, 2, 3, 3, 4, 4, 5, 6, 6, 15, 16, 16, 17, 22, 23, 43, 0};
  const int addresses[] = {0, 1, 15, 16, 40, 41, 42, 500, 999, 1000, 1001, 1002, 1003, 1004, 65535};
  const int kRequests = 3000;
  for (int i = 0; i < kRequests; ++i) {
    int fc = functions[rng() % std::size(functions)];
    if (fc == 0) fc = static_cast<int>(rng() % 128);
    Bytes pdu;
    if (rng() % 4 == 0) {  // random body
      pdu.push_back(static_cast<std::uint8_t>(fc));
      for (unsigned k = rng() % 16; k > 0; --k) pdu.push_back(static_cast<std::uint8_t>(rng()));
    } else {  // plausible body
      const int address = addresses[rng() % std::size(addresses)];
      const int quantity = static_cast<int>(rng() % 130);
      pdu = pdu4(fc, address, quantity);
      if (fc == 16 || fc == 15) {
        pdu.push_back(static_cast<std::uint8_t>(rng() % 3 ? 2 * quantity : rng()));
        for (int k = 0; k < std::min(quantity, 100); ++k) {
          pdu.push_back(0);
          pdu.push_back(static_cast<std::uint8_t>(rng() % 3));
        }
      }
    }
    if (pdu.size() > 253) pdu.resize(253);
    const int unit = rng() % 8 == 0 ? static_cast<int>(rng() % 256) : 1;
    ASSERT_TRUE(r.send(adu(i, unit, pdu)));
    const Bytes a = r.read_adu();
    ASSERT_GE(a.size(), 9u) << "request " << i << " function " << fc;
    EXPECT_EQ((a[0] << 8) | a[1], i & 0xFFFF);
    EXPECT_EQ(a[6], unit);
    EXPECT_TRUE(a[7] == fc || a[7] == (fc | 0x80)) << "request " << i << " function " << fc;
  }
  const auto cn = h.counters();
  EXPECT_EQ(cn.requests, static_cast<std::uint64_t>(kRequests));
  EXPECT_EQ(cn.garbage, 0u);
  EXPECT_EQ(cn.clients, 1);
}

// The acceptance scenario: sixteen PLC-like clients at ~100 Hz while one extra client stays
// silent and two send garbage. Every good client keeps getting consistent answers.
TEST(ModbusServer, SixteenPollingClientsUnaffectedBySilentAndGarbageClients) {
  ModbusServerConfig cfg = make_config(4, true);
  cfg.max_clients = 19;
  cfg.idle_timeout_ms = 1000;
  cfg.frame_timeout_ms = 1000;
  Harness h(cfg);
  ASSERT_TRUE(h.ok) << h.error;
  const int n = pose_block_size(cfg.layout);
  const int floats_at = float_angles_address(cfg.layout);

  RawClient silent(h.port());
  RawClient http(h.port());
  RawClient badlen(h.port());
  ASSERT_TRUE(silent.connected() && http.connected() && badlen.connected());

  std::atomic<bool> done{false};
  // Frame k: sequence k, node 3k, angle i = k % 100 + i degrees. Frame 0 is there before any
  // client connects, so every reply must satisfy these relations.
  auto frame = [](std::uint32_t k) {
    PoseSnapshot s;
    s.status = kStatusOnline | kStatusTracking;
    s.joint_count = 4;
    s.sequence = k;
    s.node = k * 3u;
    for (int i = 0; i < 12; ++i)
      s.angles_deg[static_cast<std::size_t>(i)] =
          static_cast<float>(k % 100 + static_cast<unsigned>(i));
    return s;
  };
  h.store.publish(frame(0));
  std::thread publisher([&] {
    for (std::uint32_t k = 1; !done; ++k) {
      h.store.publish(frame(k));
      std::this_thread::sleep_for(1ms);
    }
  });

  struct Tally {
    int ok = 0, failed = 0, torn = 0, last_errno = 0;
  };
  std::vector<Tally> tally(16);
  std::vector<std::thread> pollers;
  const auto end = Clock::now() + 3s;
  for (std::size_t i = 0; i < tally.size(); ++i)
    pollers.emplace_back([&, i] {
      Tally& t = tally[i];
      MbClient c(h.port());
      if (!c.connected()) {
        t.failed = 1;
        return;
      }
      std::vector<std::uint16_t> r(static_cast<std::size_t>(n));
      auto next = Clock::now();
      for (int k = 0; Clock::now() < end; ++k) {
        const int rc = k % 2 ? modbus_read_registers(c.get(), 0, n, r.data())
                             : modbus_read_input_registers(c.get(), 0, n, r.data());
        if (rc != n) {
          ++t.failed;
          t.last_errno = errno;
        } else {
          const std::uint32_t seq = be32(r, 2);
          const int base = static_cast<int>(seq % 100);
          const bool consistent =
              seq == be32(r, n - 2) && be32(r, 6) == seq * 3u && s16(r[16]) == base * 100 &&
              s16(r[27]) == (base + 11) * 100 &&
              f32_high_first(r, floats_at + 22) == static_cast<float>(base + 11);
          ++(consistent ? t.ok : t.torn);
        }
        next += 10ms;
        std::this_thread::sleep_until(next);
      }
    });

  const bool http_sent = http.send(std::string("GET / HTTP/1.1\r\nHost: plc\r\n\r\n"));
  const bool badlen_sent = badlen.send(Bytes{0, 1, 0, 0, 0x01, 0x2C, 1, 4, 0, 0, 0, 1});
  const bool http_closed = http.closed_by_server();
  const bool badlen_closed = badlen.closed_by_server();
  const bool silent_closed = silent.closed_by_server();
  for (std::thread& t : pollers) t.join();
  done = true;
  publisher.join();

  EXPECT_TRUE(http_sent && badlen_sent);
  EXPECT_TRUE(http_closed);
  EXPECT_TRUE(badlen_closed);
  EXPECT_TRUE(silent_closed);
  int total = 0, fewest = 1 << 30, most = 0;
  for (std::size_t i = 0; i < tally.size(); ++i) {
    fewest = std::min(fewest, tally[i].ok);
    most = std::max(most, tally[i].ok);
    EXPECT_GE(tally[i].ok, 100) << "client " << i;
    EXPECT_EQ(tally[i].failed, 0) << "client " << i << ": " << modbus_strerror(tally[i].last_errno);
    EXPECT_EQ(tally[i].torn, 0) << "client " << i;
    total += tally[i].ok;
  }
  std::printf("consistent answers per client: %d..%d\n", fewest, most);
  EXPECT_TRUE(eventually([&] { return h.counters().clients == 0; }));
  const auto cn = h.counters();
  EXPECT_EQ(cn.garbage, 2u);
  EXPECT_EQ(cn.timeouts, 1u);
  EXPECT_EQ(cn.exceptions, 0u);
  EXPECT_EQ(cn.refused, 0u);
  EXPECT_EQ(cn.accepted, 19u);
  EXPECT_EQ(cn.send_failures, 0u);
  EXPECT_GE(cn.requests, static_cast<std::uint64_t>(total));
}

// The framing and request checks the server answers by, as pure functions (also fuzzed:
// tests/fuzz/fuzz_modbus.cpp).
TEST(ModbusFraming, FramingAndVerdictsWithoutSockets) {
  const Bytes read = adu(7, 1, pdu4(0x04, 2, 3));
  for (int n = 0; n < static_cast<int>(read.size()); ++n) EXPECT_EQ(frame_adu(read.data(), n).kind, Framing::NeedMore) << n;
  Framing f = frame_adu(read.data(), static_cast<int>(read.size()));
  ASSERT_EQ(f.kind, Framing::Complete);
  EXPECT_EQ(f.size, 12);
  Bytes bad = read;
  bad[2] = 1;  // protocol id
  EXPECT_EQ(frame_adu(bad.data(), static_cast<int>(bad.size())).kind, Framing::NotModbus);
  bad = read;
  bad[7] = 0x84;  // an exception code is not a request
  EXPECT_EQ(frame_adu(bad.data(), static_cast<int>(bad.size())).kind, Framing::NotARequest);
  RequestRules rules;
  rules.pose_block_size = 10;
  Request v = check_request(read.data(), 12, rules);
  EXPECT_EQ(v.action, Request::Read);
  EXPECT_EQ(v.address, 2);
  EXPECT_EQ(v.quantity, 3);
  v = check_request(adu(1, 1, pdu4(0x04, 8, 3)).data(), 12, rules);  // past the block
  EXPECT_EQ(v.action, Request::Exception);
  EXPECT_EQ(v.exception, 2);
  v = check_request(adu(1, 9, pdu4(0x04, 0, 1)).data(), 12, rules);  // not our unit
  EXPECT_EQ(v.exception, 0x0B);
  const Bytes write = adu(1, 1, pdu4(0x06, reg::kControlBase, 1));
  EXPECT_EQ(check_request(write.data(), 12, rules).exception, 1);  // writes not allowed
  rules.allow_writes = true;
  v = check_request(write.data(), 12, rules);
  EXPECT_EQ(v.action, Request::WriteSingle);
  EXPECT_EQ(v.address, reg::kControlBase);
}
