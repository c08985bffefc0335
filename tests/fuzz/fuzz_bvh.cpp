// libFuzzer: the BVH reader over arbitrary text; whatever it accepts must format again.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "algo/mocap/bvh.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto m = posegraph::parse_bvh(text, "fuzz.bvh");
  if (m.ok() && m->frame_count() < 64) (void)posegraph::format_bvh(*m);
  return 0;
}
