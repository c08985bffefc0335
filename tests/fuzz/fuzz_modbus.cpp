// libFuzzer: the Modbus/TCP request checks as a pure function over one buffered ADU
// (daemon/modbus_request.h). The first byte picks the rules (writes allowed, block size);
// whatever is accepted must lie inside the blocks the server serves.
#include <cstddef>
#include <cstdint>

#include "daemon/modbus_request.h"
#include "daemon/registers.h"

using namespace posegraph::daemon;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1 || size > 1 + kMaxAdu) return 0;
  RequestRules rules;
  rules.allow_writes = data[0] & 1;
  rules.pose_block_size = 8 + (data[0] >> 1) % 120;
  const std::uint8_t* adu = data + 1;
  const int n = static_cast<int>(size - 1);
  const char* why = "";
  const int len = modbus_adu_length(adu, n, &why);
  if (len < 0 ? why[0] == 0 : len > n || (len > 0 && len < kMbapSize + 1)) __builtin_trap();
  if (len <= 0) return 0;
  const RequestVerdict v = check_modbus_request(adu, len, rules);
  switch (v.kind) {
    case RequestVerdict::Exception:
      if (v.exception < 1 || v.exception > 11) __builtin_trap();
      break;
    case RequestVerdict::Read:
      if (v.quantity < 1 || !(v.address + v.quantity <= rules.pose_block_size || control_range(v.address, v.quantity)))
        __builtin_trap();
      break;
    case RequestVerdict::WriteSingle:
    case RequestVerdict::WriteMultiple:
      if (!rules.allow_writes || !control_range(v.address, v.quantity)) __builtin_trap();
      break;
  }
  return 0;
}
