// libFuzzer: the graph loader with the header's size and checksum recomputed for every input,
// so mutations reach the section table, META, SKELETON, CAMERA and the adjacency checks.
#include "fuzz_graph_common.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<std::uint8_t> bytes(data, data + size);
  posegraph::seal_graph_bytes(bytes);
  fuzz_graph_bytes(std::move(bytes));
  return 0;
}
