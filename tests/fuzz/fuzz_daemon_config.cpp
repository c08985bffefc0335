// libFuzzer: posegraphd's configuration (the TOML front door, toml++, and the key checks).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "daemon/config.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto c = posegraph::daemon::parse_config(text, "/etc/posegraph/fuzz.toml");
  if (!c.ok() && c.error().rfind("/etc/posegraph/fuzz.toml", 0) != 0) __builtin_trap();  // must name the file
  return 0;
}
