// NEON dot-product kernels for the matcher (see dot_kernels.h): aarch64 always; 32-bit ARM either
// because the build targets NEON, or (Debian armhf, -mfpu=vfpv3-d16) compiled per function with
// GCC's target("fpu=neon") and selected only when the kernel reports HWCAP_NEON. Exact integer
// arithmetic throughout: the same bits as the scalar reference.
#include "algo/match/dot_kernels.h"

#if POSEGRAPH_KERNELS_NEON

#if POSEGRAPH_NEON_RUNTIME_CHECK
#include <sys/auxv.h>
// Everything from here to the pop is compiled for NEON, whatever -mfpu the build uses.
#pragma GCC push_options
#pragma GCC target("fpu=neon")
#endif

#include <arm_neon.h>

namespace posegraph::kernels {

namespace {

// u8 x u8 -> u16 products (at most 65,025, exact), pairwise added into the u32 lanes: wrapping
// sums, like the scalar uint32 sum.
inline uint32x4_t madd_u8(uint32x4_t acc, uint8x16_t va, uint8x16_t vb) {
  acc = vpadalq_u16(acc, vmull_u8(vget_low_u8(va), vget_low_u8(vb)));
  return vpadalq_u16(acc, vmull_u8(vget_high_u8(va), vget_high_u8(vb)));
}

inline std::uint32_t hsum_u32(uint32x4_t v) {
#if defined(__aarch64__)
  return vaddvq_u32(v);
#else
  const uint32x2_t h = vadd_u32(vget_low_u32(v), vget_high_u32(v));
  return vget_lane_u32(vpadd_u32(h, h), 0);
#endif
}

}  // namespace

std::uint32_t dot_u8_neon(const std::uint8_t* a, const std::uint8_t* b, int n) noexcept {
  uint32x4_t acc0 = vdupq_n_u32(0), acc1 = vdupq_n_u32(0);
  int i = 0;
  for (; i + 32 <= n; i += 32) {
    acc0 = madd_u8(acc0, vld1q_u8(a + i), vld1q_u8(b + i));
    acc1 = madd_u8(acc1, vld1q_u8(a + i + 16), vld1q_u8(b + i + 16));
  }
  if (i + 16 <= n) {
    acc0 = madd_u8(acc0, vld1q_u8(a + i), vld1q_u8(b + i));
    i += 16;
  }
  std::uint32_t s = hsum_u32(vaddq_u32(acc0, acc1));
  for (; i < n; ++i) s += static_cast<std::uint32_t>(a[i]) * b[i];
  return s;
}

// u16 x u16 -> u32 products (exact for any inputs), pairwise added into u64 lanes.
std::uint64_t dot_u16_neon(const std::uint16_t* a, const std::uint16_t* b, int n) noexcept {
  uint64x2_t acc = vdupq_n_u64(0);
  int i = 0;
  for (; i + 8 <= n; i += 8) {
    const uint16x8_t va = vld1q_u16(a + i), vb = vld1q_u16(b + i);
    acc = vpadalq_u32(acc, vmull_u16(vget_low_u16(va), vget_low_u16(vb)));
    acc = vpadalq_u32(acc, vmull_u16(vget_high_u16(va), vget_high_u16(vb)));
  }
  std::uint64_t s = vgetq_lane_u64(acc, 0) + vgetq_lane_u64(acc, 1);
  for (; i < n; ++i) s += static_cast<std::uint32_t>(a[i]) * b[i];
  return s;
}

// Coarse sums at most kCoarseMax (4080): widening multiply-accumulates into u32 lanes, the low
// and the high halves into separate accumulators (two independent chains). Each lane gains at
// most 4080^2 a step, so kCoarseSteps steps stay far below 2^32; after each block the lanes
// are added pairwise into u64 lanes. The inner loop has one bound.
std::uint64_t dot_coarse_neon(const std::uint16_t* a, const std::uint16_t* b, int n) noexcept {
  uint64x2_t acc64 = vdupq_n_u64(0);
  const int n8 = n & ~7;
  for (int i = 0; i < n8;) {
    const int end = n8 - i > 8 * kCoarseSteps ? i + 8 * kCoarseSteps : n8;
    uint32x4_t lo = vdupq_n_u32(0), hi = vdupq_n_u32(0);
    for (; i < end; i += 8) {
      const uint16x8_t va = vld1q_u16(a + i), vb = vld1q_u16(b + i);
      lo = vmlal_u16(lo, vget_low_u16(va), vget_low_u16(vb));
      hi = vmlal_u16(hi, vget_high_u16(va), vget_high_u16(vb));
    }
    acc64 = vpadalq_u32(vpadalq_u32(acc64, lo), hi);
  }
  std::uint64_t s = vgetq_lane_u64(acc64, 0) + vgetq_lane_u64(acc64, 1);
  for (int i = n8; i < n; ++i) s += static_cast<std::uint32_t>(a[i]) * b[i];
  return s;
}

#if POSEGRAPH_KERNELS_NEON_DOTPROD
// UDOT: each u32 lane adds four u8 x u8 products (wrapping, as above).
std::uint32_t dot_u8_neon_dotprod(const std::uint8_t* a, const std::uint8_t* b, int n) noexcept {
  uint32x4_t acc0 = vdupq_n_u32(0), acc1 = vdupq_n_u32(0);
  int i = 0;
  for (; i + 32 <= n; i += 32) {
    acc0 = vdotq_u32(acc0, vld1q_u8(a + i), vld1q_u8(b + i));
    acc1 = vdotq_u32(acc1, vld1q_u8(a + i + 16), vld1q_u8(b + i + 16));
  }
  if (i + 16 <= n) {
    acc0 = vdotq_u32(acc0, vld1q_u8(a + i), vld1q_u8(b + i));
    i += 16;
  }
  std::uint32_t s = vaddvq_u32(vaddq_u32(acc0, acc1));
  for (; i < n; ++i) s += static_cast<std::uint32_t>(a[i]) * b[i];
  return s;
}
#endif

}  // namespace posegraph::kernels

#if POSEGRAPH_NEON_RUNTIME_CHECK
#pragma GCC pop_options

#ifndef HWCAP_NEON
#ifdef HWCAP_ARM_NEON
#define HWCAP_NEON HWCAP_ARM_NEON
#else
#define HWCAP_NEON (1UL << 12)  // arch/arm/include/uapi/asm/hwcap.h
#endif
#endif

bool posegraph::kernels::cpu_has_neon() noexcept {
  return (getauxval(AT_HWCAP) & HWCAP_NEON) != 0;
}
#else
bool posegraph::kernels::cpu_has_neon() noexcept {
  return true;
}
#endif

#endif  // POSEGRAPH_KERNELS_NEON
