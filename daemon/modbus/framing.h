#pragma once
// Modbus/TCP framing and request checks, apart from any socket: where one ADU ends in a
// client's byte stream (the MBAP header), and whether a complete request is one the server
// answers normally or with which exception. Every check is made here so that libmodbus's
// modbus_reply() only ever gets requests it answers normally.
//
// Function codes: 03 read holding registers (pose block at 0.., control block at 1000..1003),
// 04 read input registers (pose block), 06/16 write single/multiple registers (control block
// only, and only with writes allowed). Exceptions: 01 ILLEGAL FUNCTION for any other function
// and for 06/16 while writes are not allowed; 02 ILLEGAL DATA ADDRESS for addresses outside
// the blocks; 03 ILLEGAL DATA VALUE for a bad quantity, a malformed PDU or a control value
// other than 0/1; 0B GATEWAY TARGET FAILED TO RESPOND for a unit id that is not ours.
#include <cstdint>

namespace posegraph::daemon {

inline constexpr int kMbapSize = 7;      // transaction, protocol, length, unit id
inline constexpr int kMaxAdu = 260;      // MODBUS_TCP_MAX_ADU_LENGTH: 7 + 253 PDU bytes
inline constexpr int kMinMbapLength = 2;  // unit id + function code
inline constexpr int kMaxMbapLength = kMaxAdu - 6;  // 254

inline std::uint16_t be16(const std::uint8_t* p) { return static_cast<std::uint16_t>((p[0] << 8) | p[1]); }

// The first ADU in `data[0 .. len)`.
struct Framing {
  enum Kind : std::uint8_t {
    NeedMore,     // header or body incomplete
    Complete,     // an ADU of `size` bytes
    NotModbus,    // protocol id not 0 or a length out of range: close the client
    NotARequest,  // function code >= 0x80 (an exception reply): close the client
  };
  Kind kind = NeedMore;
  int size = 0;                // Complete: ADU bytes
  int protocol = 0, length = 0;  // from the header, for the log
  int function = 0;
};
Framing frame_adu(const std::uint8_t* data, int len);

// What the server is asked to do with one complete request.
struct RequestRules {
  int unit_id = 1;         // also answered: 0 and 255
  int pose_block_size = 0;  // registers from address 0
  bool allow_writes = false;
};
struct Request {
  enum Action : std::uint8_t { Exception, Read, WriteSingle, WriteMultiple };
  Action action = Exception;
  int exception = 0;  // Exception: the Modbus exception code
  int address = 0, quantity = 0;
  const std::uint8_t* values = nullptr;  // writes: `quantity` big-endian registers
};
Request check_request(const std::uint8_t* adu, int n, const RequestRules& rules);
bool unit_accepted(int unit, int unit_id);

}  // namespace posegraph::daemon
