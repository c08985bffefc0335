// libFuzzer: the graph loader on raw bytes (mostly stops at the checksum; see fuzz_graph_sealed).
#include "fuzz_graph_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  fuzz_graph_bytes(std::vector<std::uint8_t>(data, data + size));
  return 0;
}
