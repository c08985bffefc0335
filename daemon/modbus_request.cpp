#include "daemon/modbus_request.h"

#include <modbus.h>

#include "daemon/registers.h"

namespace posegraph::daemon {
namespace {

constexpr int kMinMbapLength = 2;             // unit id + function code
constexpr int kMaxMbapLength = kMaxAdu - 6;  // 254
static_assert(kMaxAdu == MODBUS_TCP_MAX_ADU_LENGTH);

int be16(const std::uint8_t* p) { return (p[0] << 8) | p[1]; }

RequestVerdict exception(int function, int code) {
  RequestVerdict v;
  v.function = function;
  v.exception = code;
  return v;
}

}  // namespace

int modbus_adu_length(const std::uint8_t* p, int n, const char** why) {
  if (n < kMbapSize) return 0;
  const int protocol = be16(p + 2), length = be16(p + 4);
  if (protocol != 0 || length < kMinMbapLength || length > kMaxMbapLength) {
    *why = "not Modbus/TCP";
    return -1;
  }
  if (n < 6 + length) return 0;
  if (p[7] >= 0x80) {  // exception codes are not requests; no valid reply exists
    *why = "function code is not a request";
    return -1;
  }
  return 6 + length;
}

RequestVerdict check_modbus_request(const std::uint8_t* adu, int n, const RequestRules& rules) {
  const int unit = adu[6], function = adu[7], pdu = n - kMbapSize;
  if (unit != rules.unit_id && unit != 0 && unit != MODBUS_TCP_SLAVE)
    return exception(function, MODBUS_EXCEPTION_GATEWAY_TARGET);
  RequestVerdict v;
  v.function = function;
  switch (function) {
    case MODBUS_FC_READ_HOLDING_REGISTERS:
    case MODBUS_FC_READ_INPUT_REGISTERS: {
      if (pdu != 5) return exception(function, MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE);
      const int address = be16(adu + 8), quantity = be16(adu + 10);
      if (quantity < 1 || quantity > MODBUS_MAX_READ_REGISTERS)
        return exception(function, MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE);
      const bool pose = address + quantity <= rules.pose_block_size;
      const bool ctl = function == MODBUS_FC_READ_HOLDING_REGISTERS && control_range(address, quantity);
      if (!pose && !ctl) return exception(function, MODBUS_EXCEPTION_ILLEGAL_DATA_ADDRESS);
      v.kind = RequestVerdict::Read, v.address = address, v.quantity = quantity;
      return v;
    }
    case MODBUS_FC_WRITE_SINGLE_REGISTER: {
      if (!rules.allow_writes) return exception(function, MODBUS_EXCEPTION_ILLEGAL_FUNCTION);
      if (pdu != 5) return exception(function, MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE);
      const int address = be16(adu + 8);
      if (!control_range(address, 1)) return exception(function, MODBUS_EXCEPTION_ILLEGAL_DATA_ADDRESS);
      if (!control_value_valid(address, static_cast<std::uint16_t>(be16(adu + 10))))
        return exception(function, MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE);
      v.kind = RequestVerdict::WriteSingle, v.address = address, v.quantity = 1;
      return v;
    }
    case MODBUS_FC_WRITE_MULTIPLE_REGISTERS: {
      if (!rules.allow_writes) return exception(function, MODBUS_EXCEPTION_ILLEGAL_FUNCTION);
      if (pdu < 6) return exception(function, MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE);
      const int address = be16(adu + 8), quantity = be16(adu + 10), bytes = adu[12];
      if (quantity < 1 || quantity > MODBUS_MAX_WRITE_REGISTERS || bytes != 2 * quantity || pdu != 6 + bytes)
        return exception(function, MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE);
      if (!control_range(address, quantity)) return exception(function, MODBUS_EXCEPTION_ILLEGAL_DATA_ADDRESS);
      for (int i = 0; i < quantity; ++i)
        if (!control_value_valid(address + i, static_cast<std::uint16_t>(be16(adu + 13 + 2 * i))))
          return exception(function, MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE);
      v.kind = RequestVerdict::WriteMultiple, v.address = address, v.quantity = quantity;
      return v;
    }
    default:
      return exception(function, MODBUS_EXCEPTION_ILLEGAL_FUNCTION);
  }
}

}  // namespace posegraph::daemon
