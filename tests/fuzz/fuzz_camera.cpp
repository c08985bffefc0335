// libFuzzer: the camera file (the TOML front door, toml++, and the camera checks); an accepted
// camera must project without trouble.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "algo/vision/camera_model.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto c = posegraph::parse_camera(text, "fuzz.toml");
  if (!c.ok()) {
    if (c.error().rfind("fuzz.toml", 0) != 0) __builtin_trap();  // must name the file
    return 0;
  }
  auto again = posegraph::parse_camera(posegraph::format_camera(*c), "formatted.toml");
  if (!again.ok()) __builtin_trap();  // what we accept, we can write and read back
  const posegraph::Projector proj(*c);
  double x = 0, y = 0, depth = 0;
  if (proj.project(c->look_at, x, y, depth) && !(std::isfinite(x) && std::isfinite(y))) __builtin_trap();
  return 0;
}
