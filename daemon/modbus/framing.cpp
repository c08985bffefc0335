#include "daemon/modbus/framing.h"

#include <modbus.h>

#include "daemon/modbus/registers.h"

namespace posegraph::daemon {

static_assert(kMaxAdu == MODBUS_TCP_MAX_ADU_LENGTH);

Framing frame_adu(const std::uint8_t* data, int len) {
  Framing f;
  if (len < kMbapSize) return f;
  f.protocol = be16(data + 2);
  f.length = be16(data + 4);
  if (f.protocol != 0 || f.length < kMinMbapLength || f.length > kMaxMbapLength) {
    f.kind = Framing::NotModbus;
    return f;
  }
  const int adu = 6 + f.length;
  if (len < adu) return f;
  f.function = data[7];
  f.size = adu;
  f.kind = f.function >= 0x80 ? Framing::NotARequest : Framing::Complete;
  return f;
}

bool unit_accepted(int unit, int unit_id) { return unit == unit_id || unit == 0 || unit == MODBUS_TCP_SLAVE; }

Request check_request(const std::uint8_t* adu, int n, const RequestRules& rules) {
  Request r;
  auto fail = [&](int code) {
    r.action = Request::Exception;
    r.exception = code;
    return r;
  };
  const int unit = adu[6], function = adu[7], pdu = n - kMbapSize;
  if (!unit_accepted(unit, rules.unit_id)) return fail(MODBUS_EXCEPTION_GATEWAY_TARGET);
  switch (function) {
    case MODBUS_FC_READ_HOLDING_REGISTERS:
    case MODBUS_FC_READ_INPUT_REGISTERS: {
      if (pdu != 5) return fail(MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE);
      r.address = be16(adu + 8), r.quantity = be16(adu + 10);
      if (r.quantity < 1 || r.quantity > MODBUS_MAX_READ_REGISTERS) return fail(MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE);
      const bool pose = r.address + r.quantity <= rules.pose_block_size;
      const bool ctl = function == MODBUS_FC_READ_HOLDING_REGISTERS && control_range(r.address, r.quantity);
      if (!pose && !ctl) return fail(MODBUS_EXCEPTION_ILLEGAL_DATA_ADDRESS);
      r.action = Request::Read;
      return r;
    }
    case MODBUS_FC_WRITE_SINGLE_REGISTER: {
      if (!rules.allow_writes) return fail(MODBUS_EXCEPTION_ILLEGAL_FUNCTION);
      if (pdu != 5) return fail(MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE);
      r.address = be16(adu + 8), r.quantity = 1;
      r.values = adu + 10;
      if (!control_range(r.address, 1)) return fail(MODBUS_EXCEPTION_ILLEGAL_DATA_ADDRESS);
      if (!control_value_valid(r.address, be16(r.values))) return fail(MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE);
      r.action = Request::WriteSingle;
      return r;
    }
    case MODBUS_FC_WRITE_MULTIPLE_REGISTERS: {
      if (!rules.allow_writes) return fail(MODBUS_EXCEPTION_ILLEGAL_FUNCTION);
      if (pdu < 6) return fail(MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE);
      r.address = be16(adu + 8), r.quantity = be16(adu + 10);
      const int bytes = adu[12];
      if (r.quantity < 1 || r.quantity > MODBUS_MAX_WRITE_REGISTERS || bytes != 2 * r.quantity || pdu != 6 + bytes)
        return fail(MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE);
      if (!control_range(r.address, r.quantity)) return fail(MODBUS_EXCEPTION_ILLEGAL_DATA_ADDRESS);
      r.values = adu + 13;
      for (int i = 0; i < r.quantity; ++i)
        if (!control_value_valid(r.address + i, be16(r.values + 2 * i))) return fail(MODBUS_EXCEPTION_ILLEGAL_DATA_VALUE);
      r.action = Request::WriteMultiple;
      return r;
    }
    default:
      return fail(MODBUS_EXCEPTION_ILLEGAL_FUNCTION);
  }
}

}  // namespace posegraph::daemon
