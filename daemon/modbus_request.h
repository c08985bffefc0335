#pragma once
// Modbus/TCP request checks as pure functions over bytes, so they can be tested and fuzzed
// without sockets: the framing of one ADU (MBAP header) and the verdict on one complete ADU.
// The server (modbus_server.cpp) answers exactly what these accept and nothing else.
#include <cstdint>

namespace posegraph::daemon {

inline constexpr int kMbapSize = 7;  // transaction, protocol, length, unit id
inline constexpr int kMaxAdu = 260;  // 7 + 253 PDU bytes (MODBUS_TCP_MAX_ADU_LENGTH)

// The length of the ADU that starts at p (n bytes buffered): > 0 the whole ADU's length, 0 more
// bytes needed, -1 not Modbus/TCP (close the connection; *why says what is wrong).
int modbus_adu_length(const std::uint8_t* p, int n, const char** why);

struct RequestRules {
  int unit_id = 1;        // also answered: 0 and 255
  bool allow_writes = false;
  int pose_block_size = 0;  // registers 0 .. size-1 (FC03 and FC04)
};

struct RequestVerdict {
  enum Kind { Read, WriteSingle, WriteMultiple, Exception } kind = Exception;
  int function = 0;
  int address = 0, quantity = 0;  // Read / Write*: the registers (quantity 1 for WriteSingle)
  int exception = 0;              // Exception: the Modbus exception code to reply with
};

// One complete ADU (n = modbus_adu_length(...) bytes). Writes are accepted only to the control
// block with valid values, reads only inside the pose block (or the control block for FC03).
RequestVerdict check_modbus_request(const std::uint8_t* adu, int n, const RequestRules& rules);

}  // namespace posegraph::daemon
