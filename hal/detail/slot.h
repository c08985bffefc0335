#pragma once
// Frame::slot carries a buffer index and the start() generation it belongs to, so a frame
// released after stop()/start() cannot return a buffer of the new session twice.
#include <cstdint>

namespace posegraph::hal::detail {

inline constexpr int kMaxSlots = 256;

inline int encode_slot(std::uint32_t generation, int index) {
  return static_cast<int>((generation & 0xFFFFFu) << 8) | (index & 0xFF);
}

// The buffer index of `slot` if it belongs to `generation` and is below `count`, else -1.
inline int decode_slot(int slot, std::uint32_t generation, int count) {
  if (slot < 0 || encode_slot(generation, 0) != (slot & ~0xFF)) return -1;
  const int index = slot & 0xFF;
  return index < count ? index : -1;
}

}  // namespace posegraph::hal::detail
