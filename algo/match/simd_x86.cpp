// SSE2 and AVX2 dot-product kernels for the matcher (see dot_kernels.h). SSE2 is the x86-64
// baseline; the AVX2 functions carry target("avx2") so this file is compiled without -mavx2 and
// the binary still runs on CPUs without AVX2 (matcher.cpp only selects them after
// cpu_has_avx2()). Every kernel is exact integer arithmetic, bit-identical to the scalar one.
#include "algo/match/dot_kernels.h"

#if POSEGRAPH_KERNELS_X86

#include <immintrin.h>

namespace posegraph::kernels {

namespace {

// 8-bit products via the 16-bit multiply-add: split each 16-bit lane into its low byte (AND)
// and high byte (shift) instead of unpacking against zero, which keeps the work off the shuffle
// port. _mm_madd_epi16 adds two products of values in [0, 255]: at most 130,050, so the signed
// 32-bit lanes hold it, and summing in 32-bit lanes wraps exactly like the scalar uint32 sum.
inline __m128i madd_u8_sse2(__m128i va, __m128i vb) {
  const __m128i lo = _mm_set1_epi16(0x00ff);
  const __m128i even = _mm_madd_epi16(_mm_and_si128(va, lo), _mm_and_si128(vb, lo));
  const __m128i odd = _mm_madd_epi16(_mm_srli_epi16(va, 8), _mm_srli_epi16(vb, 8));
  return _mm_add_epi32(even, odd);
}

inline std::uint32_t hsum_epi32_sse2(__m128i v) {
  v = _mm_add_epi32(v, _mm_shuffle_epi32(v, _MM_SHUFFLE(1, 0, 3, 2)));
  v = _mm_add_epi32(v, _mm_shuffle_epi32(v, _MM_SHUFFLE(2, 3, 0, 1)));
  return static_cast<std::uint32_t>(_mm_cvtsi128_si32(v));
}

// Exact 16 x 16 -> 32-bit unsigned products (low and high halves), widened to 64 bits and
// added to two 64-bit lanes. Correct for any uint16 inputs.
inline __m128i madd_u16_u64_sse2(__m128i acc, __m128i va, __m128i vb) {
  const __m128i zero = _mm_setzero_si128();
  const __m128i pl = _mm_mullo_epi16(va, vb), ph = _mm_mulhi_epu16(va, vb);
  const __m128i p0 = _mm_unpacklo_epi16(pl, ph), p1 = _mm_unpackhi_epi16(pl, ph);
  acc = _mm_add_epi64(acc, _mm_unpacklo_epi32(p0, zero));
  acc = _mm_add_epi64(acc, _mm_unpackhi_epi32(p0, zero));
  acc = _mm_add_epi64(acc, _mm_unpacklo_epi32(p1, zero));
  return _mm_add_epi64(acc, _mm_unpackhi_epi32(p1, zero));
}

inline std::uint64_t hsum_epi64_sse2(__m128i v) {
  alignas(16) std::uint64_t t[2];
  _mm_store_si128(reinterpret_cast<__m128i*>(t), v);
  return t[0] + t[1];
}

inline __m128i load128(const void* p) {
  return _mm_loadu_si128(static_cast<const __m128i*>(p));
}

__attribute__((target("avx2"))) inline __m256i load256(const void* p) {
  return _mm256_loadu_si256(static_cast<const __m256i*>(p));
}

__attribute__((target("avx2"))) inline __m256i madd_u8_avx2(__m256i va, __m256i vb) {
  const __m256i lo = _mm256_set1_epi16(0x00ff);
  const __m256i even = _mm256_madd_epi16(_mm256_and_si256(va, lo), _mm256_and_si256(vb, lo));
  const __m256i odd = _mm256_madd_epi16(_mm256_srli_epi16(va, 8), _mm256_srli_epi16(vb, 8));
  return _mm256_add_epi32(even, odd);
}

}  // namespace

std::uint32_t dot_u8_sse2(const std::uint8_t* a, const std::uint8_t* b, int n) noexcept {
  __m128i acc0 = _mm_setzero_si128(), acc1 = _mm_setzero_si128();
  int i = 0;
  for (; i + 32 <= n; i += 32) {
    acc0 = _mm_add_epi32(acc0, madd_u8_sse2(load128(a + i), load128(b + i)));
    acc1 = _mm_add_epi32(acc1, madd_u8_sse2(load128(a + i + 16), load128(b + i + 16)));
  }
  if (i + 16 <= n) {
    acc0 = _mm_add_epi32(acc0, madd_u8_sse2(load128(a + i), load128(b + i)));
    i += 16;
  }
  std::uint32_t s = hsum_epi32_sse2(_mm_add_epi32(acc0, acc1));
  for (; i < n; ++i) s += static_cast<std::uint32_t>(a[i]) * b[i];
  return s;
}

std::uint64_t dot_u16_sse2(const std::uint16_t* a, const std::uint16_t* b, int n) noexcept {
  __m128i acc = _mm_setzero_si128();
  int i = 0;
  for (; i + 8 <= n; i += 8) acc = madd_u16_u64_sse2(acc, load128(a + i), load128(b + i));
  std::uint64_t s = hsum_epi64_sse2(acc);
  for (; i < n; ++i) s += static_cast<std::uint32_t>(a[i]) * b[i];
  return s;
}

// Coarse sums at most kCoarseMax (4080 < 2^15): pmaddwd's signed products are the unsigned ones
// and each 32-bit lane gains at most 2 x 4080^2 a step, so kCoarseSteps steps stay below 2^31
// (two such lanes added still fit 32 unsigned bits); after each block the lanes are widened into
// 64-bit sums (dot_kernels.h). The inner loop has one bound, so it compiles to a load, a
// multiply-add, an add and the loop step.
namespace {
inline __m128i widen_add_epi32(__m128i acc64, __m128i v) {
  const __m128i zero = _mm_setzero_si128();
  return _mm_add_epi64(acc64, _mm_add_epi64(_mm_unpacklo_epi32(v, zero), _mm_unpackhi_epi32(v, zero)));
}
}  // namespace

std::uint64_t dot_coarse_sse2(const std::uint16_t* a, const std::uint16_t* b, int n) noexcept {
  __m128i acc64 = _mm_setzero_si128();
  const int n8 = n & ~7;
  for (int i = 0; i < n8;) {
    const int end = n8 - i > 8 * kCoarseSteps ? i + 8 * kCoarseSteps : n8;
    __m128i acc = _mm_setzero_si128();
    for (; i < end; i += 8) acc = _mm_add_epi32(acc, _mm_madd_epi16(load128(a + i), load128(b + i)));
    acc64 = widen_add_epi32(acc64, acc);
  }
  std::uint64_t s = hsum_epi64_sse2(acc64);
  for (int i = n8; i < n; ++i) s += static_cast<std::uint32_t>(a[i]) * b[i];
  return s;
}

__attribute__((target("avx2"))) std::uint64_t dot_coarse_avx2(const std::uint16_t* a, const std::uint16_t* b,
                                                              int n) noexcept {
  __m128i acc64 = _mm_setzero_si128();
  const int n16 = n & ~15;
  for (int i = 0; i < n16;) {
    const int end = n16 - i > 16 * kCoarseSteps ? i + 16 * kCoarseSteps : n16;
    __m256i acc = _mm256_setzero_si256();
    for (; i < end; i += 16) acc = _mm256_add_epi32(acc, _mm256_madd_epi16(load256(a + i), load256(b + i)));
    acc64 = widen_add_epi32(acc64, _mm_add_epi32(_mm256_castsi256_si128(acc), _mm256_extracti128_si256(acc, 1)));
  }
  int i = n16;
  if (i + 8 <= n) {
    acc64 = widen_add_epi32(acc64, _mm_madd_epi16(load128(a + i), load128(b + i)));
    i += 8;
  }
  std::uint64_t s = hsum_epi64_sse2(acc64);
  for (; i < n; ++i) s += static_cast<std::uint32_t>(a[i]) * b[i];
  return s;
}

__attribute__((target("avx2"))) std::uint32_t dot_u8_avx2(const std::uint8_t* a,
                                                          const std::uint8_t* b, int n) noexcept {
  __m256i acc0 = _mm256_setzero_si256(), acc1 = _mm256_setzero_si256();
  int i = 0;
  for (; i + 64 <= n; i += 64) {
    acc0 = _mm256_add_epi32(acc0, madd_u8_avx2(load256(a + i), load256(b + i)));
    acc1 = _mm256_add_epi32(acc1, madd_u8_avx2(load256(a + i + 32), load256(b + i + 32)));
  }
  if (i + 32 <= n) {
    acc0 = _mm256_add_epi32(acc0, madd_u8_avx2(load256(a + i), load256(b + i)));
    i += 32;
  }
  const __m256i acc = _mm256_add_epi32(acc0, acc1);
  __m128i s4 = _mm_add_epi32(_mm256_castsi256_si128(acc), _mm256_extracti128_si256(acc, 1));
  if (i + 16 <= n) {
    s4 = _mm_add_epi32(s4, madd_u8_sse2(load128(a + i), load128(b + i)));
    i += 16;
  }
  std::uint32_t s = hsum_epi32_sse2(s4);
  for (; i < n; ++i) s += static_cast<std::uint32_t>(a[i]) * b[i];
  return s;
}

__attribute__((target("avx2"))) std::uint64_t dot_u16_avx2(const std::uint16_t* a,
                                                           const std::uint16_t* b, int n) noexcept {
  const __m256i zero = _mm256_setzero_si256();
  __m256i acc = zero;
  int i = 0;
  for (; i + 16 <= n; i += 16) {
    const __m256i va = load256(a + i), vb = load256(b + i);
    const __m256i pl = _mm256_mullo_epi16(va, vb), ph = _mm256_mulhi_epu16(va, vb);
    const __m256i p0 = _mm256_unpacklo_epi16(pl, ph), p1 = _mm256_unpackhi_epi16(pl, ph);
    acc = _mm256_add_epi64(acc, _mm256_unpacklo_epi32(p0, zero));
    acc = _mm256_add_epi64(acc, _mm256_unpackhi_epi32(p0, zero));
    acc = _mm256_add_epi64(acc, _mm256_unpacklo_epi32(p1, zero));
    acc = _mm256_add_epi64(acc, _mm256_unpackhi_epi32(p1, zero));
  }
  __m128i s2 = _mm_add_epi64(_mm256_castsi256_si128(acc), _mm256_extracti128_si256(acc, 1));
  if (i + 8 <= n) {
    s2 = madd_u16_u64_sse2(s2, load128(a + i), load128(b + i));
    i += 8;
  }
  std::uint64_t s = hsum_epi64_sse2(s2);
  for (; i < n; ++i) s += static_cast<std::uint32_t>(a[i]) * b[i];
  return s;
}

bool cpu_has_avx2() noexcept {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2");
}

}  // namespace posegraph::kernels

#endif  // POSEGRAPH_KERNELS_X86
