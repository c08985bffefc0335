#pragma once
// The Modbus server's defaults and ranges, in one place: posegraphd.toml's [modbus] table
// (daemon/config.cpp) and ModbusServerConfig (server.h) both take them from here, so the
// daemon and the server can never disagree about them.
namespace posegraph::daemon {

struct IntLimit {
  int def, lo, hi;
  constexpr bool contains(int v) const { return v >= lo && v <= hi; }
};

namespace modbus_limits {
inline constexpr const char* kBind = "0.0.0.0";  // numeric IPv4/IPv6; "::" = IPv4 and IPv6
inline constexpr IntLimit kPort{502, 1, 65535};  // the server also takes 0: any free port (tests)
inline constexpr IntLimit kUnitId{1, 0, 255};
inline constexpr IntLimit kMaxClients{16, 1, 256};
inline constexpr IntLimit kIdleTimeoutMs{60000, 100, 86400000};
inline constexpr IntLimit kEvictIdleMs{5000, 0, 86400000};  // 0 = never evict
inline constexpr IntLimit kFrameTimeoutMs{1000, 1, 60000};  // server only, not configurable
}  // namespace modbus_limits

}  // namespace posegraph::daemon
