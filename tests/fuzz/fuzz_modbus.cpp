// libFuzzer: the Modbus/TCP framing and request checks as pure functions over one buffered
// ADU (daemon/modbus/framing.h), the checks the server answers by. The first byte picks the
// rules (writes allowed, block size); whatever is accepted must lie inside the blocks the
// server serves.
#include <cstddef>
#include <cstdint>

#include "daemon/modbus/framing.h"
#include "daemon/modbus/registers.h"

using namespace posegraph::daemon;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1 || size > 1 + kMaxAdu) return 0;
  RequestRules rules;
  rules.allow_writes = data[0] & 1;
  rules.pose_block_size = 8 + (data[0] >> 1) % 120;
  const std::uint8_t* adu = data + 1;
  const int n = static_cast<int>(size - 1);
  const Framing f = frame_adu(adu, n);
  if (f.kind != Framing::Complete) return 0;
  if (f.size > n || f.size < kMbapSize + 1) __builtin_trap();
  const Request r = check_request(adu, f.size, rules);
  switch (r.action) {
    case Request::Exception:
      if (r.exception < 1 || r.exception > 11) __builtin_trap();
      break;
    case Request::Read:
      if (r.quantity < 1 || !(r.address + r.quantity <= rules.pose_block_size || control_range(r.address, r.quantity)))
        __builtin_trap();
      break;
    case Request::WriteSingle:
    case Request::WriteMultiple:
      if (!rules.allow_writes || !control_range(r.address, r.quantity) || r.values == nullptr) __builtin_trap();
      for (int i = 0; i < r.quantity; ++i)
        if (r.values + 2 * i + 1 >= adu + f.size) __builtin_trap();  // values inside the ADU
      break;
  }
  return 0;
}
