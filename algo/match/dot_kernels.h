#pragma once
// Internal to the matcher: the integer dot-product kernels behind Matcher, one set per
// instruction set, each defined in its own translation unit (simd_x86.cpp, simd_arm.cpp) and
// collected into the run-time table in matcher.cpp. All of them compute exactly what the scalar
// reference computes (integer sums, wrapping the same way), so every path gives the same bits.
//
//   dot_u8:  sum a[i] * b[i] over uint8, in uint32 (exact for n < 66,000)
//   dot_u16: sum a[i] * b[i] over uint16, each product in uint32, summed in uint64 (the coarse
//            level: 4x4 block sums, at most 4080, but every kernel is exact for any uint16)
//   dot_coarse: the same sum for values at most kCoarseMax (4080) only: int16 multiply-adds
//            (SSE2/AVX2 pmaddwd, NEON vmlal) into 32-bit lanes, widened to 64 bits every
//            kCoarseSteps steps (64 x 2 x 4080^2 < 2^31, checked in matcher.cpp), so exact for any n
//
// Which kernels exist is decided here from the compiler's predefined macros, so that every
// translation unit agrees:
//   x86-64 / x86 with SSE2: sse2 (baseline), avx2 (compiled with a target attribute, used only
//     where __builtin_cpu_supports("avx2") says so);
//   aarch64: neon (always), neon_dotprod (when built with __ARM_FEATURE_DOTPROD);
//   32-bit ARM: neon when the compiler targets NEON (__ARM_NEON); otherwise, with GCC and a
//     hard-float ABI, neon compiled with target("fpu=neon") and used only where
//     getauxval(AT_HWCAP) reports NEON; otherwise none (scalar only).
#include <cstdint>

#if defined(__x86_64__) || (defined(__i386__) && defined(__SSE2__))
#define POSEGRAPH_KERNELS_X86 1
#else
#define POSEGRAPH_KERNELS_X86 0
#endif

#if defined(__aarch64__)
#define POSEGRAPH_KERNELS_NEON 1  // NEON is part of the base architecture
#define POSEGRAPH_NEON_RUNTIME_CHECK 0
#elif defined(__arm__) && defined(__ARM_NEON)
#define POSEGRAPH_KERNELS_NEON 1  // the whole build targets NEON (e.g. -mfpu=neon)
#define POSEGRAPH_NEON_RUNTIME_CHECK 0
#elif defined(__arm__) && defined(__linux__) && defined(__GNUC__) && !defined(__clang__) && \
    defined(__ARM_PCS_VFP) && __GNUC__ >= 8
// Debian armhf: -mfpu=vfpv3-d16 by default. GCC can still compile NEON code per function with
// target("fpu=neon") (arm_neon.h supports that since GCC 8); choose it at run time.
#define POSEGRAPH_KERNELS_NEON 1
#define POSEGRAPH_NEON_RUNTIME_CHECK 1
#else
#define POSEGRAPH_KERNELS_NEON 0
#define POSEGRAPH_NEON_RUNTIME_CHECK 0
#endif

#if defined(__aarch64__) && defined(__ARM_FEATURE_DOTPROD)
#define POSEGRAPH_KERNELS_NEON_DOTPROD 1
#else
#define POSEGRAPH_KERNELS_NEON_DOTPROD 0
#endif

namespace posegraph::kernels {

// dot_coarse's vector steps between widenings of its 32-bit lanes (see above).
inline constexpr int kCoarseSteps = 64;

// The portable references are posegraph::dot_u8_scalar and dot_u16_scalar (matcher.h).

#if POSEGRAPH_KERNELS_X86
std::uint32_t dot_u8_sse2(const std::uint8_t* a, const std::uint8_t* b, int n) noexcept;
std::uint64_t dot_u16_sse2(const std::uint16_t* a, const std::uint16_t* b, int n) noexcept;
std::uint64_t dot_coarse_sse2(const std::uint16_t* a, const std::uint16_t* b, int n) noexcept;
std::uint32_t dot_u8_avx2(const std::uint8_t* a, const std::uint8_t* b, int n) noexcept;
std::uint64_t dot_u16_avx2(const std::uint16_t* a, const std::uint16_t* b, int n) noexcept;
std::uint64_t dot_coarse_avx2(const std::uint16_t* a, const std::uint16_t* b, int n) noexcept;
bool cpu_has_avx2() noexcept;
#endif

#if POSEGRAPH_KERNELS_NEON
std::uint32_t dot_u8_neon(const std::uint8_t* a, const std::uint8_t* b, int n) noexcept;
std::uint64_t dot_u16_neon(const std::uint16_t* a, const std::uint16_t* b, int n) noexcept;
std::uint64_t dot_coarse_neon(const std::uint16_t* a, const std::uint16_t* b, int n) noexcept;
bool cpu_has_neon() noexcept;  // true unless POSEGRAPH_NEON_RUNTIME_CHECK and the CPU lacks it
#endif

#if POSEGRAPH_KERNELS_NEON_DOTPROD
std::uint32_t dot_u8_neon_dotprod(const std::uint8_t* a, const std::uint8_t* b, int n) noexcept;
#endif

}  // namespace posegraph::kernels
