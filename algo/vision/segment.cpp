#include "algo/vision/segment.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#if defined(__SSE2__)
#include <emmintrin.h>
#if defined(__x86_64__)
#include <tmmintrin.h>
#endif
#elif defined(__aarch64__)
#include <arm_neon.h>
#endif

#include "algo/vision/plate.h"

// Pipeline (all on preallocated buffers):
//  1. block planes: mean luma and chroma of one 2x2 block in every 4x4-pixel cell (YUV420/NV12
//     chroma as it comes; BGR averaged, then BT.601 limited range);
//  2. screen model from a sample of those blocks (border rows and columns weighted up): the
//     dominant chroma cluster gives the screen's hue direction k and its saturation s =
//     (chroma . k) / (Y - 16);
//  3. per block: sure background (hue within max_hue_deg of k, saturation >= sure_bg * s, and
//     chroma along k within screen_noise sigma of the screen's own, sigma its measured noise),
//     sure person (saturation < sure_fg * s, or hue far off), uncertain between; with a clean
//     plate the plate's verdict (shadow-tolerant: darker with the expected chroma is still
//     background) overrides the key wherever the key is not sure background. Coarse to fine:
//     the cells' sample blocks first; a cell that is sure and agrees with its eight neighbours
//     takes that class for all its blocks, only the others are made and classified in full
//     (most of a frame is uniform screen or uniform person, so most of it is read once at a
//     quarter of the blocks);
//  4. 3x3 majority with uncertain = 1/2 (the neighbours decide), run-based connected components
//     (8-connected person, 4-connected holes), the person's component chosen by continuity with
//     the tracked box and by size, small holes filled;
//  5. edge refinement: sure blocks inside the kept component are filled, uncertain ones and
//     blocks on its edge are decided per pixel (full-resolution luma; in BGR full-resolution
//     colour); an uncertain pixel between a sure-background and a sure-person block is taken
//     as a mixture of the two (an edge, motion blur) and cut at half; with mix_person so is a
//     sure-person pixel whose colour lies on that line, and sure-person blocks on a chroma ramp
//     towards the screen (a blurred narrow gap) are decided per pixel instead of filled.
// The legacy key (G - max(R, B), largest component, full resolution) stays for comparison.
//
// Legacy YUV frames (I420, NV12): the same test on RGB reconstructed with BT.601 limited-range
// coefficients. G - R and G - B depend on chroma only:
//   d = min(-0.391u - 2.409v, -2.409u - 0.813v)        (u = U - 128, v = V - 128)
// decides the min_green part, and the ratio part becomes a luma ceiling: background iff
// Y <= y_max(U, V) (a 64 Ki-entry table built in the constructor).

namespace posegraph {
namespace {

constexpr std::uint64_t kOnes = 0x0101010101010101ULL;

inline std::uint64_t load8(const std::uint8_t* p) {
  std::uint64_t v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void store8(std::uint8_t* p, std::uint64_t v) {
  std::memcpy(p, &v, sizeof v);
}
// No byte of v is zero.
inline bool has_no_zero(std::uint64_t v) {
  return ((v - kOnes) & ~v & (kOnes << 7)) == 0;
}

// BT.601 limited range: R = 1.164 (Y - 16) + 1.596 v, G = 1.164 (Y - 16) - 0.391 u - 0.813 v,
// B = 1.164 (Y - 16) + 2.018 u, with u = U - 128, v = V - 128.
struct ChromaKey {
  ChromaKey(double ratio, int min_green)
      : inv_ratio(ratio > 0 ? static_cast<float>(1.0 / ratio) : 0.0f),
        min_d(static_cast<float>(min_green)),
        no_ratio(!(ratio > 0)) {}
  // Largest luma at which chroma (u, v) is still background; -1 when it never is.
  float ceiling(float u, float v) const {
    const float d = std::min(-0.391f * u - 2.409f * v, -2.409f * u - 0.813f * v);  // G - max(R, B)
    if (d < min_d) return -1.0f;
    if (no_ratio) return 255.0f;
    // d >= ratio * (G + 1)  <=>  1.164 (Y - 16) <= d / ratio - 1 + 0.391 u + 0.813 v
    return (d * inv_ratio - 1.0f + 0.391f * u + 0.813f * v) * (1.0f / 1.164f) + 16.0f;
  }
  float inv_ratio, min_d;
  bool no_ratio;
};

inline std::int32_t find(std::int32_t* parent, std::int32_t i) {
  while (parent[i] != i) {
    parent[i] = parent[parent[i]];
    i = parent[i];
  }
  return i;
}
inline void unite(std::int32_t* parent, std::int32_t a, std::int32_t b) {
  a = find(parent, a);
  b = find(parent, b);
  if (a < b)
    parent[b] = a;
  else if (b < a)
    parent[a] = b;
}

constexpr int kHistBins = 32;

// Zeroes mask m inside box b (all of it when b is not inside m; nothing when b is empty): what a
// Silhouette's mask holds outside its box is zero already.
void clear_box(Image8& m, const Rect& b) noexcept {
  if (b.empty()) return;
  if (b.x < 0 || b.y < 0 || b.x + b.width > m.width || b.y + b.height > m.height) {
    std::memset(m.data.data(), 0, m.data.size());
    return;
  }
  for (int y = b.y; y < b.y + b.height; ++y) std::memset(m.row(y) + b.x, 0, static_cast<std::size_t>(b.width));
}

// Mean luma and chroma (BT.601 limited range) of n BGR (IB = 0) or RGB (IB = 2) 2x2 blocks
// whose left pixels are K blocks apart in rows p0 and p1: the four pixels added (4x the mean;
// the coefficients absorb it). Plain loops over contiguous output: they vectorise.
template <int IB, int K>
void bgr_blocks(const std::uint8_t* p0, const std::uint8_t* p1, int n, std::uint8_t* oy, std::uint8_t* ou,
                std::uint8_t* ov) noexcept {
  for (int i = 0; i < n; ++i) {
    const std::uint8_t* a = p0 + 6 * K * i;
    const std::uint8_t* c = p1 + 6 * K * i;
    const std::int32_t b = a[IB] + a[IB + 3] + c[IB] + c[IB + 3];
    const std::int32_t g = a[1] + a[4] + c[1] + c[4];
    const std::int32_t r = a[2 - IB] + a[5 - IB] + c[2 - IB] + c[5 - IB];
    oy[i] = static_cast<std::uint8_t>(16 + ((66 * r + 129 * g + 25 * b + 512) >> 10));
    ou[i] = static_cast<std::uint8_t>(128 + ((-38 * r - 74 * g + 112 * b + 512) >> 10));
    ov[i] = static_cast<std::uint8_t>(128 + ((112 * r - 94 * g - 18 * b + 512) >> 10));
  }
}

// The same for YUV420 (CS = 1) or NV12 (CS = 2, v = u + 1): mean luma, chroma as it comes.
template <int CS, int K>
void yuv_blocks(const std::uint8_t* l0, const std::uint8_t* l1, const std::uint8_t* u, const std::uint8_t* v, int n,
                std::uint8_t* oy, std::uint8_t* ou, std::uint8_t* ov) noexcept {
  for (int i = 0; i < n; ++i) {
    const int x = 2 * K * i;
    oy[i] = static_cast<std::uint8_t>((l0[x] + l0[x + 1] + l1[x] + l1[x + 1] + 2) >> 2);
    ou[i] = u[CS * K * i], ov[i] = v[CS * K * i];
  }
}

}  // namespace

// Segmenter::key_class() of n samples, branch-free.
void key_classes_scalar(const KeyConsts& k, const std::uint8_t* ry, const std::uint8_t* ru, const std::uint8_t* rv,
                        int n, std::uint8_t* o) noexcept {
  const std::int32_t ku = k.ku, kv = k.kv, tb = k.tb, tf = k.tf, t1 = k.t1, t2 = k.t2, ma = k.ma, yu = k.yu, yp = k.yp;
  const std::int32_t ts = k.ts, tn = k.tn;
  for (int i = 0; i < n; ++i) {
    const std::int32_t y = ry[i], cu = ru[i] - 128, cv = rv[i] - 128;
    const std::int32_t along = ku * cu + kv * cv;
    const std::int32_t pr = kv * cu - ku * cv;
    const std::int32_t perp = pr < 0 ? -pr : pr;
    const std::int32_t yb = y - 16 > 12 ? y - 16 : 12;
    const std::int32_t person = (along < tf * yb) | (perp * 256 > t2 * along + (6 << 16)) | (y > yp);
    const std::int32_t screen = (along >= tb * yb) & (along >= ts * yb - tn) & (along >= ma) &
                                (perp * 256 <= t1 * along + (3 << 16)) & (y <= yu);
    o[i] = static_cast<std::uint8_t>(1 + person - (screen & (person ^ 1)));
  }
}

#if defined(__SSE2__)
namespace {
// Low 32 bits of the lane products a * b (SSE2 has no 32-bit multiply): exact where the scalar
// product fits in 32 bits, which the key's terms do.
inline __m128i mul32(__m128i a, __m128i b) {
  const __m128i even = _mm_mul_epu32(a, b);
  const __m128i odd = _mm_mul_epu32(_mm_srli_epi64(a, 32), _mm_srli_epi64(b, 32));
  return _mm_unpacklo_epi32(_mm_shuffle_epi32(even, _MM_SHUFFLE(0, 0, 2, 0)), _mm_shuffle_epi32(odd, _MM_SHUFFLE(0, 0, 2, 0)));
}
bool fits16(std::int32_t v) { return v >= -32768 && v <= 32767; }
}  // namespace

// Sixteen samples per step: chroma terms by pmaddwd on (u, v) pairs, the luma products by
// pmaddwd on (yb, 0) pairs (constants of 16 bits; others take the scalar form), the chroma
// products by mul32. The same integers as key_classes_scalar().
void key_classes(const KeyConsts& k, const std::uint8_t* ry, const std::uint8_t* ru, const std::uint8_t* rv, int n,
                 std::uint8_t* o) noexcept {
  if (!fits16(k.ku) || !fits16(-k.ku) || !fits16(k.kv) || !fits16(k.tf) || !fits16(k.tb) || !fits16(k.ts) || !fits16(k.yu) ||
      !fits16(k.yp))
    return key_classes_scalar(k, ry, ru, rv, n, o);
  const __m128i zero = _mm_setzero_si128(), c128 = _mm_set1_epi16(128), c16 = _mm_set1_epi16(16),
                c12 = _mm_set1_epi16(12), one = _mm_set1_epi32(1);
  const __m128i kal = _mm_set1_epi32(static_cast<std::int32_t>((static_cast<std::uint32_t>(k.kv) << 16) | (k.ku & 0xffff)));
  const __m128i kpr = _mm_set1_epi32(static_cast<std::int32_t>((static_cast<std::uint32_t>(-k.ku) << 16) | (k.kv & 0xffff)));
  const __m128i tf = _mm_set1_epi32(k.tf & 0xffff), tb = _mm_set1_epi32(k.tb & 0xffff), ts = _mm_set1_epi32(k.ts & 0xffff);
  const __m128i t1 = _mm_set1_epi32(k.t1), t2 = _mm_set1_epi32(k.t2), ma = _mm_set1_epi32(k.ma), tn = _mm_set1_epi32(k.tn);
  const __m128i c6 = _mm_set1_epi32(6 << 16), c3 = _mm_set1_epi32(3 << 16);
  const __m128i yu = _mm_set1_epi16(static_cast<std::int16_t>(k.yu)), yp = _mm_set1_epi16(static_cast<std::int16_t>(k.yp));
  // Sixteen at a time; a tail (short spans are common: the cells around the person's edge) goes
  // through a zero-padded copy.
  std::uint8_t ty[16] = {}, tu[16] = {}, tv[16] = {}, to[16];
  for (int i = 0; i < n; i += 16) {
    const bool part = n - i < 16;
    if (part) {
      std::memcpy(ty, ry + i, n - i), std::memcpy(tu, ru + i, n - i), std::memcpy(tv, rv + i, n - i);
    }
    const __m128i y8 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(part ? ty : ry + i));
    const __m128i u8 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(part ? tu : ru + i));
    const __m128i v8 = _mm_loadu_si128(reinterpret_cast<const __m128i*>(part ? tv : rv + i));
    __m128i cls16[2];
    for (int h = 0; h < 2; ++h) {
      const __m128i y = h ? _mm_unpackhi_epi8(y8, zero) : _mm_unpacklo_epi8(y8, zero);
      const __m128i cu = _mm_sub_epi16(h ? _mm_unpackhi_epi8(u8, zero) : _mm_unpacklo_epi8(u8, zero), c128);
      const __m128i cv = _mm_sub_epi16(h ? _mm_unpackhi_epi8(v8, zero) : _mm_unpacklo_epi8(v8, zero), c128);
      const __m128i yb = _mm_max_epi16(_mm_sub_epi16(y, c16), c12);
      // 16-bit masks of the luma tests, widened below.
      const __m128i yhi_p = _mm_cmpgt_epi16(y, yp), yhi_u = _mm_cmpgt_epi16(y, yu);
      __m128i cls32[2];
      for (int q = 0; q < 2; ++q) {
        const __m128i uv = q ? _mm_unpackhi_epi16(cu, cv) : _mm_unpacklo_epi16(cu, cv);
        const __m128i yb32 = q ? _mm_unpackhi_epi16(yb, zero) : _mm_unpacklo_epi16(yb, zero);
        const __m128i mp = q ? _mm_unpackhi_epi16(yhi_p, yhi_p) : _mm_unpacklo_epi16(yhi_p, yhi_p);
        const __m128i mu = q ? _mm_unpackhi_epi16(yhi_u, yhi_u) : _mm_unpacklo_epi16(yhi_u, yhi_u);
        const __m128i along = _mm_madd_epi16(uv, kal);
        const __m128i pr = _mm_madd_epi16(uv, kpr);
        const __m128i sg = _mm_srai_epi32(pr, 31);
        const __m128i perp256 = _mm_slli_epi32(_mm_sub_epi32(_mm_xor_si128(pr, sg), sg), 8);
        const __m128i person = _mm_or_si128(
            _mm_or_si128(_mm_cmplt_epi32(along, _mm_madd_epi16(yb32, tf)),
                         _mm_cmpgt_epi32(perp256, _mm_add_epi32(mul32(t2, along), c6))),
            mp);
        const __m128i not_screen = _mm_or_si128(
            _mm_or_si128(_mm_or_si128(_mm_cmplt_epi32(along, _mm_madd_epi16(yb32, tb)),
                                      _mm_cmplt_epi32(along, _mm_sub_epi32(_mm_madd_epi16(yb32, ts), tn))),
                         _mm_or_si128(_mm_cmplt_epi32(along, ma),
                                      _mm_cmpgt_epi32(perp256, _mm_add_epi32(mul32(t1, along), c3)))),
            mu);
        // 1 + person - (screen & !person), with masks of -1: 1 - P + (S & ~P) = 1 - P - (~N & ~P)
        cls32[q] = _mm_add_epi32(_mm_sub_epi32(one, person), _mm_andnot_si128(_mm_or_si128(not_screen, person), _mm_set1_epi32(-1)));
      }
      cls16[h] = _mm_packs_epi32(cls32[0], cls32[1]);
    }
    _mm_storeu_si128(reinterpret_cast<__m128i*>(part ? to : o + i), _mm_packus_epi16(cls16[0], cls16[1]));
    if (part) std::memcpy(o + i, to, n - i);
  }
}
const char* key_classes_form() noexcept { return "sse2"; }
#else
void key_classes(const KeyConsts& k, const std::uint8_t* ry, const std::uint8_t* ru, const std::uint8_t* rv, int n,
                 std::uint8_t* o) noexcept {
  key_classes_scalar(k, ry, ru, rv, n, o);
}
const char* key_classes_form() noexcept { return "scalar"; }
#endif

int nearest_of_nine_scalar(const std::int16_t* y, const std::int16_t* near, int yy) noexcept {
  int best = 1 << 30, bn = 0;
  for (int i = 0; i < 9; ++i) {
    const int d = std::abs(y[i] - yy) + near[i];
    if (d < best) best = d, bn = i;
  }
  return bn;
}

// Entries 0..7 in one register as keys (d << 4 | i): their minimum is the least d, the first on
// ties (keys < 2^13, so signed 16-bit lanes hold them); entry 8 is compared after them.
#if defined(__SSE2__)
int nearest_of_nine(const std::int16_t* y, const std::int16_t* near, int yy) noexcept {
  const __m128i v = _mm_loadu_si128(reinterpret_cast<const __m128i*>(y));
  const __m128i q = _mm_set1_epi16(static_cast<std::int16_t>(yy));
  const __m128i d = _mm_add_epi16(_mm_max_epi16(_mm_sub_epi16(v, q), _mm_sub_epi16(q, v)),
                                  _mm_loadu_si128(reinterpret_cast<const __m128i*>(near)));
  __m128i key = _mm_or_si128(_mm_slli_epi16(d, 4), _mm_setr_epi16(0, 1, 2, 3, 4, 5, 6, 7));
  key = _mm_min_epi16(key, _mm_shuffle_epi32(key, _MM_SHUFFLE(1, 0, 3, 2)));
  key = _mm_min_epi16(key, _mm_shuffle_epi32(key, _MM_SHUFFLE(2, 3, 0, 1)));
  key = _mm_min_epi16(key, _mm_shufflelo_epi16(key, _MM_SHUFFLE(2, 3, 0, 1)));
  const int k8 = ((std::abs(y[8] - yy) + near[8]) << 4) | 8;
  return std::min(_mm_cvtsi128_si32(key) & 0xffff, k8) & 15;
}
const char* nearest_of_nine_form() noexcept { return "sse2"; }
#elif defined(__aarch64__)
int nearest_of_nine(const std::int16_t* y, const std::int16_t* near, int yy) noexcept {
  static constexpr std::int16_t kLane[8] = {0, 1, 2, 3, 4, 5, 6, 7};
  const int16x8_t d = vaddq_s16(vabdq_s16(vld1q_s16(y), vdupq_n_s16(static_cast<std::int16_t>(yy))), vld1q_s16(near));
  const int16x8_t key = vorrq_s16(vshlq_n_s16(d, 4), vld1q_s16(kLane));
  const int k8 = ((std::abs(y[8] - yy) + near[8]) << 4) | 8;
  return std::min(static_cast<int>(vminvq_s16(key)), k8) & 15;
}
const char* nearest_of_nine_form() noexcept { return "neon"; }
#else
int nearest_of_nine(const std::int16_t* y, const std::int16_t* near, int yy) noexcept {
  return nearest_of_nine_scalar(y, near, yy);
}
const char* nearest_of_nine_form() noexcept { return "scalar"; }
#endif

void bgr_block_means_scalar(const std::uint8_t* p0, const std::uint8_t* p1, int n, int k, bool rgb, std::uint8_t* oy,
                            std::uint8_t* ou, std::uint8_t* ov) noexcept {
  switch (k) {
    case 1: return rgb ? bgr_blocks<2, 1>(p0, p1, n, oy, ou, ov) : bgr_blocks<0, 1>(p0, p1, n, oy, ou, ov);
    case 2: return rgb ? bgr_blocks<2, 2>(p0, p1, n, oy, ou, ov) : bgr_blocks<0, 2>(p0, p1, n, oy, ou, ov);
    case 8: return rgb ? bgr_blocks<2, 8>(p0, p1, n, oy, ou, ov) : bgr_blocks<0, 8>(p0, p1, n, oy, ou, ov);
    default: break;
  }
  const int ib = rgb ? 2 : 0;
  for (int i = 0; i < n; ++i) {
    const std::uint8_t* a = p0 + static_cast<std::size_t>(6) * k * i;
    const std::uint8_t* c = p1 + static_cast<std::size_t>(6) * k * i;
    const std::int32_t b = a[ib] + a[ib + 3] + c[ib] + c[ib + 3];
    const std::int32_t g = a[1] + a[4] + c[1] + c[4];
    const std::int32_t r = a[2 - ib] + a[5 - ib] + c[2 - ib] + c[5 - ib];
    oy[i] = static_cast<std::uint8_t>(16 + ((66 * r + 129 * g + 25 * b + 512) >> 10));
    ou[i] = static_cast<std::uint8_t>(128 + ((-38 * r - 74 * g + 112 * b + 512) >> 10));
    ov[i] = static_cast<std::uint8_t>(128 + ((112 * r - 94 * g - 18 * b + 512) >> 10));
  }
}

namespace {
// Where byte d of gather register q comes from, for 8 blocks (48 K bytes) of one row: the block,
// the pixel (0 left, 1 right) and the colour byte (0..2) it holds. Every register holds
// (left, right) pairs, which one pairwise add makes into the pair's sum. K = 1: register q is
// colour q of blocks 0..7. K = 2: registers 0 and 1 are colours 0 (low half) and 1 (high half)
// of blocks 0..3 and 4..7, register 2 colour 2 of blocks 0..7.
struct GatherByte {
  int block, pixel, colour;
};
constexpr GatherByte gather_byte(int K, int q, int d) {
  if (K == 1 || q == 2) return {d >> 1, d & 1, K == 1 ? q : 2};
  return {4 * q + ((d & 7) >> 1), d & 1, d >> 3};
}
// The source byte of gather_byte() in the row: 6 K block + 3 pixel + colour.
constexpr int gather_source(int K, int q, int d) {
  const GatherByte g = gather_byte(K, q, d);
  return 6 * K * g.block + 3 * g.pixel + g.colour;
}
// The vector forms' output: 8 blocks' (luma, chroma) from t to block i, or the n - i left when
// fewer (then false: the span is done).
inline bool put8(const std::uint8_t (&t)[3][16], int i, int n, std::uint8_t* oy, std::uint8_t* ou, std::uint8_t* ov) {
  if (n - i >= 8) {
    std::memcpy(oy + i, t[0], 8), std::memcpy(ou + i, t[1], 8), std::memcpy(ov + i, t[2], 8);
    return true;
  }
  std::memcpy(oy + i, t[0], n - i), std::memcpy(ou + i, t[1], n - i), std::memcpy(ov + i, t[2], n - i);
  return false;
}
}  // namespace

#if defined(__SSE2__) && defined(__x86_64__)
namespace {
bool cpu_has_ssse3() noexcept {
  __builtin_cpu_init();
  return __builtin_cpu_supports("ssse3");
}
const bool kSsse3 = cpu_has_ssse3();

// pshufb masks: gather register q from source register s (bytes 16 s .. 16 s + 15 of the 48 K
// bytes), -128 where the byte comes from another source register.
template <int K>
struct GatherMasks {
  alignas(16) std::int8_t m[3][3 * K][16];
  bool used[3][3 * K];  // gather register q takes something from source register s
  constexpr GatherMasks() : m{}, used{} {
    for (int q = 0; q < 3; ++q)
      for (int s = 0; s < 3 * K; ++s)
        for (int d = 0; d < 16; ++d) {
          const int src = gather_source(K, q, d);
          m[q][s][d] = static_cast<std::int8_t>(src >> 4 == s ? src & 15 : -128);
          used[q][s] = used[q][s] || src >> 4 == s;
        }
  }
};
template <int K>
constexpr GatherMasks<K> kGather{};

// Pair sums (16-bit) of the three gather registers of one row's 8 blocks.
template <int K>
__attribute__((target("ssse3"))) inline void gather_row(const std::uint8_t* p, __m128i out[3]) noexcept {
  constexpr const GatherMasks<K>& gm = kGather<K>;
  __m128i src[3 * K];
  for (int s = 0; s < 3 * K; ++s) src[s] = _mm_loadu_si128(reinterpret_cast<const __m128i*>(p + 16 * s));
  const __m128i ones = _mm_set1_epi8(1);
  for (int q = 0; q < 3; ++q) {
    __m128i acc = _mm_setzero_si128();
    for (int s = 0; s < 3 * K; ++s)
      if (gm.used[q][s])
        acc = _mm_or_si128(acc, _mm_shuffle_epi8(src[s], _mm_load_si128(reinterpret_cast<const __m128i*>(gm.m[q][s]))));
    out[q] = _mm_maddubs_epi16(acc, ones);
  }
}

// One component of 8 blocks: (rg . (cr, cg) + b8 . (cb, c1)) >> 10 in 16-bit lanes, where b8
// pairs b with 8 (c1 = (512 + offset x 1024) / 8 adds the rounding and the offset).
__attribute__((target("ssse3"))) inline __m128i component(__m128i rg_lo, __m128i rg_hi, __m128i b8_lo, __m128i b8_hi,
                                                          __m128i crg, __m128i cb1) noexcept {
  const __m128i lo = _mm_srai_epi32(_mm_add_epi32(_mm_madd_epi16(rg_lo, crg), _mm_madd_epi16(b8_lo, cb1)), 10);
  const __m128i hi = _mm_srai_epi32(_mm_add_epi32(_mm_madd_epi16(rg_hi, crg), _mm_madd_epi16(b8_hi, cb1)), 10);
  return _mm_packs_epi32(lo, hi);
}

inline __m128i pair16(int lo, int hi) {
  return _mm_set1_epi32(static_cast<std::int32_t>((static_cast<std::uint32_t>(hi) << 16) | (lo & 0xffff)));
}

// Eight blocks at a time wherever their 48 K bytes are within avail: both rows gathered into
// colour pair sums (pshufb, pmaddubsw), the rows added, then each component by pmaddwd on (r, g)
// and (b, 8) pairs: the scalar form's integers. Eight blocks are written (through a copy when
// fewer are left); the blocks beyond avail take the scalar form.
template <int K>
__attribute__((target("ssse3"))) void bgr_block_means_ssse3(const std::uint8_t* p0, const std::uint8_t* p1,
                                                            std::size_t avail, int n, bool rgb, std::uint8_t* oy,
                                                            std::uint8_t* ou, std::uint8_t* ov) noexcept {
  const __m128i y_rg = pair16(66, 129), y_b = pair16(25, (512 + 16 * 1024) / 8);
  const __m128i u_rg = pair16(-38, -74), u_b = pair16(112, (512 + 128 * 1024) / 8);
  const __m128i v_rg = pair16(112, -94), v_b = pair16(-18, (512 + 128 * 1024) / 8);
  const __m128i eight = _mm_set1_epi16(8);
  constexpr std::size_t kStep = 48 * K;
  int i = 0;
  for (; i < n && static_cast<std::size_t>(i) * 6 * K + kStep <= avail; i += 8) {
    __m128i a[3], c[3];
    gather_row<K>(p0 + static_cast<std::size_t>(i) * 6 * K, a);
    gather_row<K>(p1 + static_cast<std::size_t>(i) * 6 * K, c);
    __m128i col[3];
    if constexpr (K == 1) {
      for (int q = 0; q < 3; ++q) col[q] = _mm_add_epi16(a[q], c[q]);
    } else {
      const __m128i lo = _mm_add_epi16(a[0], c[0]), hi = _mm_add_epi16(a[1], c[1]);
      col[0] = _mm_unpacklo_epi64(lo, hi), col[1] = _mm_unpackhi_epi64(lo, hi), col[2] = _mm_add_epi16(a[2], c[2]);
    }
    const __m128i b = rgb ? col[2] : col[0], g = col[1], r = rgb ? col[0] : col[2];
    const __m128i rg_lo = _mm_unpacklo_epi16(r, g), rg_hi = _mm_unpackhi_epi16(r, g);
    const __m128i b8_lo = _mm_unpacklo_epi16(b, eight), b8_hi = _mm_unpackhi_epi16(b, eight);
    const __m128i y = component(rg_lo, rg_hi, b8_lo, b8_hi, y_rg, y_b);
    const __m128i u = component(rg_lo, rg_hi, b8_lo, b8_hi, u_rg, u_b);
    const __m128i v = component(rg_lo, rg_hi, b8_lo, b8_hi, v_rg, v_b);
    alignas(16) std::uint8_t t[3][16];
    _mm_storel_epi64(reinterpret_cast<__m128i*>(t[0]), _mm_packus_epi16(y, y));
    _mm_storel_epi64(reinterpret_cast<__m128i*>(t[1]), _mm_packus_epi16(u, u));
    _mm_storel_epi64(reinterpret_cast<__m128i*>(t[2]), _mm_packus_epi16(v, v));
    if (!put8(t, i, n, oy, ou, ov)) return;
  }
  if (i < n) {
    const std::size_t at = static_cast<std::size_t>(i) * 6 * K;
    bgr_block_means_scalar(p0 + at, p1 + at, n - i, K, rgb, oy + i, ou + i, ov + i);
  }
}
}  // namespace

void bgr_block_means(const std::uint8_t* p0, const std::uint8_t* p1, std::size_t avail, int n, int k, bool rgb,
                     std::uint8_t* oy, std::uint8_t* ou, std::uint8_t* ov) noexcept {
  if (kSsse3 && k == 1) return bgr_block_means_ssse3<1>(p0, p1, avail, n, rgb, oy, ou, ov);
  if (kSsse3 && k == 2) return bgr_block_means_ssse3<2>(p0, p1, avail, n, rgb, oy, ou, ov);
  bgr_block_means_scalar(p0, p1, n, k, rgb, oy, ou, ov);
}
const char* bgr_block_means_form() noexcept { return kSsse3 ? "ssse3" : "scalar"; }
#elif defined(__aarch64__)
namespace {
// Eight blocks at a time wherever their 48 K bytes are within avail: vld3 splits the colours,
// pairwise adds (vpaddl, vpadal) make the blocks' sums (K = 2: the even pairs, vuzp1), then
// each component by widening multiply-adds in 32 bits: the scalar form's integers.
template <int K>
void bgr_block_means_neon(const std::uint8_t* p0, const std::uint8_t* p1, std::size_t avail, int n, bool rgb,
                          std::uint8_t* oy, std::uint8_t* ou, std::uint8_t* ov) noexcept {
  constexpr std::size_t kStep = 48 * K;
  auto component = [](uint16x8_t r, uint16x8_t g, uint16x8_t b, std::int16_t cr, std::int16_t cg, std::int16_t cb,
                      std::int32_t add) {
    const int16x8_t sr = vreinterpretq_s16_u16(r), sg = vreinterpretq_s16_u16(g), sb = vreinterpretq_s16_u16(b);
    int32x4_t lo = vdupq_n_s32(add), hi = vdupq_n_s32(add);
    lo = vmlal_n_s16(lo, vget_low_s16(sr), cr), hi = vmlal_n_s16(hi, vget_high_s16(sr), cr);
    lo = vmlal_n_s16(lo, vget_low_s16(sg), cg), hi = vmlal_n_s16(hi, vget_high_s16(sg), cg);
    lo = vmlal_n_s16(lo, vget_low_s16(sb), cb), hi = vmlal_n_s16(hi, vget_high_s16(sb), cb);
    return vqmovun_s16(vcombine_s16(vshrn_n_s32(lo, 10), vshrn_n_s32(hi, 10)));
  };
  int i = 0;
  for (; i < n && static_cast<std::size_t>(i) * 6 * K + kStep <= avail; i += 8) {
    const std::uint8_t* a = p0 + static_cast<std::size_t>(i) * 6 * K;
    const std::uint8_t* c = p1 + static_cast<std::size_t>(i) * 6 * K;
    uint16x8_t col[3];
    if constexpr (K == 1) {
      const uint8x16x3_t x = vld3q_u8(a), z = vld3q_u8(c);
      for (int q = 0; q < 3; ++q) col[q] = vpadalq_u8(vpaddlq_u8(x.val[q]), z.val[q]);
    } else {
      const uint8x16x3_t x0 = vld3q_u8(a), z0 = vld3q_u8(c), x1 = vld3q_u8(a + 48), z1 = vld3q_u8(c + 48);
      for (int q = 0; q < 3; ++q)
        col[q] = vuzp1q_u16(vpadalq_u8(vpaddlq_u8(x0.val[q]), z0.val[q]), vpadalq_u8(vpaddlq_u8(x1.val[q]), z1.val[q]));
    }
    const uint16x8_t b = rgb ? col[2] : col[0], g = col[1], r = rgb ? col[0] : col[2];
    const uint8x8_t y = component(r, g, b, 66, 129, 25, 512 + 16 * 1024);
    const uint8x8_t u = component(r, g, b, -38, -74, 112, 512 + 128 * 1024);
    const uint8x8_t v = component(r, g, b, 112, -94, -18, 512 + 128 * 1024);
    std::uint8_t t[3][16];
    vst1_u8(t[0], y), vst1_u8(t[1], u), vst1_u8(t[2], v);
    if (!put8(t, i, n, oy, ou, ov)) return;
  }
  if (i < n) {
    const std::size_t at = static_cast<std::size_t>(i) * 6 * K;
    bgr_block_means_scalar(p0 + at, p1 + at, n - i, K, rgb, oy + i, ou + i, ov + i);
  }
}
}  // namespace

void bgr_block_means(const std::uint8_t* p0, const std::uint8_t* p1, std::size_t avail, int n, int k, bool rgb,
                     std::uint8_t* oy, std::uint8_t* ou, std::uint8_t* ov) noexcept {
  if (k == 1) return bgr_block_means_neon<1>(p0, p1, avail, n, rgb, oy, ou, ov);
  if (k == 2) return bgr_block_means_neon<2>(p0, p1, avail, n, rgb, oy, ou, ov);
  bgr_block_means_scalar(p0, p1, n, k, rgb, oy, ou, ov);
}
const char* bgr_block_means_form() noexcept { return "neon"; }
#else
void bgr_block_means(const std::uint8_t* p0, const std::uint8_t* p1, std::size_t /*avail*/, int n, int k, bool rgb,
                     std::uint8_t* oy, std::uint8_t* ou, std::uint8_t* ov) noexcept {
  bgr_block_means_scalar(p0, p1, n, k, rgb, oy, ou, ov);
}
const char* bgr_block_means_form() noexcept { return "scalar"; }
#endif

const char* segment_status_name(SegmentStatus s) {
  switch (s) {
    case SegmentStatus::Person: return "person";
    case SegmentStatus::NoPerson: return "no person";
    case SegmentStatus::BadFrame: return "bad frame";
    case SegmentStatus::WrongFrame: return "wrong frame size or format";
  }
  return "?";
}

const char* plate_state_name(PlateState s) {
  switch (s) {
    case PlateState::None: return "none";
    case PlateState::InUse: return "in use";
    case PlateState::Invalid: return "invalid";
    case PlateState::Stale: return "stale";
  }
  return "?";
}

template <class Fn>
inline void Segmenter::for_each_screen_sample(Fn&& fn) const noexcept {
  for (int by = 0; by < ch_; by += 2) {
    const bool edge_row = by < 4 || by >= ch_ - 4;
    for (int bx = 0; bx < cw_;) {
      const bool edge = edge_row || bx < 4 || bx >= cw_ - 4;
      if (edge || by % 8 == 0) fn(bx, by, edge);
      bx += edge ? 2 : 8;
    }
  }
}

Segmenter::Segmenter(int width, int height, const SegmentOptions& opt)
    : w_(std::max(width, 0)), h_(std::max(height, 0)), opt_(opt) {
  if (w_ == 0 || h_ == 0) w_ = h_ = 0;
  cw_ = (w_ + 1) / 2, ch_ = (h_ + 1) / 2;
  stride_ = ((w_ + 2 + 7) / 8) * 8 + 8;
  const std::size_t cells = static_cast<std::size_t>(h_ + 2) * stride_;
  fg_.assign(cells, 0);
  tmp_.assign(cells, 0);
  const std::size_t max_runs = static_cast<std::size_t>(h_) * ((w_ + 1) / 2) + 1;
  const std::size_t max_gaps = max_runs + h_;
  runs_.resize(max_runs);
  gaps_.resize(max_gaps);
  parent_.resize(max_gaps);
  area_.resize(max_gaps);
  boxes_.resize(max_gaps);
  border_.resize(max_gaps);
  const std::size_t blocks = static_cast<std::size_t>(cw_) * ch_;
  by_.resize(blocks);
  rowsum_.resize(static_cast<std::size_t>(3 * w_ + 8));
  bu_.resize(blocks);
  bv_.resize(blocks);
  terms_.assign(blocks, 0);
  if (opt_.mix_person) along_.assign(blocks, 0);
  ignore_.assign(blocks, 0);
  const std::size_t ncx = static_cast<std::size_t>((cw_ + 1) / 2), ncy = static_cast<std::size_t>((ch_ + 1) / 2);
  cell_.resize(ncx * ncy + 1);
  coarse_.resize((ncy + 2) * (ncx + 2) + 2 * (ncy + 2) * ncx + 1);
  sy_.resize(ncx * ncy + 1), su_.resize(ncx * ncy + 1), sv_.resize(ncx * ncy + 1), sc_.resize(ncx * ncy + 1);
  for (int py = 0; py < 256; ++py) recip_[py] = (std::uint64_t{1} << 32) / static_cast<std::uint64_t>(std::max(py - 16, 4)) + 1;
  // The watch: the cells estimate_screen() samples (the same loop), as runs per cell row.
  for_each_screen_sample([&](int bx, int by, bool) {
    const std::int32_t cx = bx / 2, cy = by / 2;
    WatchRun* last = watch_.empty() || watch_.back().y != cy ? nullptr : &watch_.back();
    if (last && last->x1 == last->x0 && cx - last->x1 <= 4)  // a second cell sets the step
      last->step = cx - last->x1;
    if (last && cx - last->x1 == last->step)
      last->x1 = cx;
    else
      watch_.push_back(WatchRun{cy, cx, cx, 1});
  });
  hist_.resize(kHistBins * kHistBins);
  samples_.resize(3 * blocks);
  cluster_along_.resize(blocks);
  cluster_y_.resize(blocks);
  y_max_.resize(blocks);
  uv_ceiling_.resize(65536);
  const ChromaKey ck(opt_.green_ratio, opt_.min_green);
  for (int u = 0; u < 256; ++u)
    for (int v = 0; v < 256; ++v) {
      const float lim = ck.ceiling(static_cast<float>(u - 128), static_cast<float>(v - 128));
      uv_ceiling_[(u << 8) | v] = static_cast<std::int16_t>(
          lim >= 255.0f ? 255 : (lim < 0.0f ? -1 : static_cast<int>(lim)));
    }
  for (int g = 0; g < 256; ++g) {
    const double need = std::ceil(std::max(opt_.green_ratio, 0.0) * (g + 1));
    const int t = std::max(opt_.min_green, static_cast<int>(std::min(need, 1024.0)));
    green_max_[g] = static_cast<std::int16_t>(std::max(g - t, -1));
  }
}

bool Segmenter::set_plate(const CleanPlate* plate) noexcept {
  plate_ = nullptr;
  if (!plate) {
    plate_state_ = PlateState::None;
    return true;
  }
  if (plate->empty() || plate->width() != w_ || plate->height() != h_) {
    plate_state_ = PlateState::Invalid;
    return false;
  }
  plate_ = plate;
  plate_state_ = PlateState::InUse;
  return true;
}

bool Segmenter::set_ignore(const Image8& mask) {
  if (mask.width != w_ || mask.height != h_ || mask.channels != 1) return false;
  have_ignore_ = false;
  for (int by = 0; by < ch_; ++by)
    for (int bx = 0; bx < cw_; ++bx) {
      const int x = 2 * bx, y = 2 * by;
      const int x1 = std::min(x + 1, w_ - 1), y1 = std::min(y + 1, h_ - 1);
      const bool ig = mask.row(y)[x] || mask.row(y)[x1] || mask.row(y1)[x] || mask.row(y1)[x1];
      ignore_[static_cast<std::size_t>(by) * cw_ + bx] = ig;
      have_ignore_ |= ig;
    }
  return true;
}

// Legacy key. Writes the 0/1 key (1 = person candidate) into rows 1..h, columns 1..w of `key` and
// replicates the border ring.
void Segmenter::legacy_key(const FrameView& f, std::uint8_t* key) noexcept {
  const int w = w_, h = h_, s = stride_;
  const std::int16_t* gm = green_max_;
  if (f.format == PixelFormat::BGR24 || f.format == PixelFormat::RGB24) {
    const int ib = f.format == PixelFormat::BGR24 ? 0 : 2, ir = 2 - ib;
    for (int y = 0; y < h; ++y) {
      const std::uint8_t* p = f.planes[0] + static_cast<std::size_t>(y) * f.strides[0];
      std::uint8_t* o = key + static_cast<std::size_t>(y + 1) * s + 1;
      for (int x = 0; x < w; ++x, p += 3) {
        const int m = gm[p[1]];
        o[x] = static_cast<std::uint8_t>((p[ib] > m) | (p[ir] > m));
      }
    }
  } else {
    const bool nv12 = f.format == PixelFormat::NV12;
    const int cw = (w + 1) / 2, ch = (h + 1) / 2;
    const int step = nv12 ? 2 : 1;
    const std::int16_t* lut = uv_ceiling_.data();
    // Luma ceiling of every chroma sample.
    std::int16_t* ym = y_max_.data();
    for (int by = 0; by < ch; ++by) {
      const std::uint8_t* u = f.planes[1] + static_cast<std::size_t>(by) * f.strides[1];
      const std::uint8_t* v =
          nv12 ? u + 1 : f.planes[2] + static_cast<std::size_t>(by) * f.strides[2];
      std::int16_t* o = ym + static_cast<std::size_t>(by) * cw;
      for (int bx = 0; bx < cw; ++bx) o[bx] = lut[(u[bx * step] << 8) | v[bx * step]];
    }
    // Pixels. Chroma is taken as co-sited with the even pixels (OpenCV's BGR2YUV_I420 samples
    // the top-left pixel of each 2x2 block). A pixel whose luma is on the same side of the
    // ceilings of all (up to four) samples around it is decided at once; on edges it takes
    // the chroma of the neighbouring sample whose co-sited pixel is closest in luma, so the
    // full-resolution luma edge places the boundary instead of the half-resolution chroma.
    for (int by = 0; by < ch; ++by) {
      const int by1 = std::min(by + 1, ch - 1);
      const std::int16_t* m0 = ym + static_cast<std::size_t>(by) * cw;
      const std::int16_t* m1 = ym + static_cast<std::size_t>(by1) * cw;
      const int y0 = 2 * by, y1 = std::min(y0 + 1, h - 1);
      const std::uint8_t* l0 = f.planes[0] + static_cast<std::size_t>(y0) * f.strides[0];
      const std::uint8_t* l1 = f.planes[0] + static_cast<std::size_t>(y1) * f.strides[0];
      const std::uint8_t* l2 = f.planes[0] + static_cast<std::size_t>(2 * by1) * f.strides[0];
      std::uint8_t* o0 = key + static_cast<std::size_t>(y0 + 1) * s + 1;
      std::uint8_t* o1 = key + static_cast<std::size_t>(y1 + 1) * s + 1;
      for (int bx = 0; bx < cw; ++bx) {
        const int bx1 = std::min(bx + 1, cw - 1);
        const int x0 = 2 * bx, x1 = std::min(x0 + 1, w - 1), x2 = 2 * bx1;
        const int a = m0[bx], b = m0[bx1], c = m1[bx], d = m1[bx1];
        const int lo = std::min(std::min(a, b), std::min(c, d));
        const int hi = std::max(std::max(a, b), std::max(c, d));
        const int p00 = l0[x0], p10 = l0[x1], p01 = l1[x0], p11 = l1[x1];
        o0[x0] = static_cast<std::uint8_t>(p00 > a);
        if (p10 <= lo && p01 <= lo && p11 <= lo) {
          o0[x1] = o1[x0] = o1[x1] = 0;
          continue;
        }
        if (p10 > hi && p01 > hi && p11 > hi) {
          o0[x1] = o1[x0] = o1[x1] = 1;
          continue;
        }
        // Luma of the co-sited pixels of samples (bx1, by), (bx, by1), (bx1, by1).
        const int qb = l0[x2], qc = l2[x0], qd = l2[x2];
        auto nearest = [](int v, int ya, int ma, int yb, int mb) {
          return std::abs(v - ya) <= std::abs(v - yb) ? ma : mb;
        };
        o0[x1] = static_cast<std::uint8_t>(p10 > nearest(p10, p00, a, qb, b));
        o1[x0] = static_cast<std::uint8_t>(p01 > nearest(p01, p00, a, qc, c));
        const int m_ab = nearest(p11, p00, a, qb, b),
                  y_ab = std::abs(p11 - p00) <= std::abs(p11 - qb) ? p00 : qb;
        const int m_cd = nearest(p11, qc, c, qd, d),
                  y_cd = std::abs(p11 - qc) <= std::abs(p11 - qd) ? qc : qd;
        o1[x1] = static_cast<std::uint8_t>(p11 > nearest(p11, y_ab, m_ab, y_cd, m_cd));
      }
    }
  }
  for (int y = 1; y <= h; ++y) {
    std::uint8_t* r = key + static_cast<std::size_t>(y) * s;
    r[0] = r[1];
    r[w + 1] = r[w];
  }
  std::memcpy(key, key + s, s);
  std::memcpy(key + static_cast<std::size_t>(h + 1) * s, key + static_cast<std::size_t>(h) * s, s);
}

// Mean luma and chroma of the 2x2 blocks bx0, bx0 + step, ... <= bx1 of block row by.
void Segmenter::block_span(const FrameView& f, int by, int bx0, int bx1, int step) noexcept {
  const int w = w_, h = h_, cw = cw_;
  const int y0 = 2 * by, y1 = std::min(y0 + 1, h - 1);
  std::uint8_t* oy = by_.data() + static_cast<std::size_t>(by) * cw;
  std::uint8_t* ou = bu_.data() + static_cast<std::size_t>(by) * cw;
  std::uint8_t* ov = bv_.data() + static_cast<std::size_t>(by) * cw;
  const bool rgb = f.format == PixelFormat::BGR24 || f.format == PixelFormat::RGB24;
  if (step == 1 && bx0 < w / 2) {  // the blocks with two pixel columns: a loop that vectorises
    const int n = std::min(bx1 + 1, w / 2) - bx0;
    const std::uint8_t* p0 = f.planes[0] + static_cast<std::size_t>(y0) * f.strides[0];
    const std::uint8_t* p1 = f.planes[0] + static_cast<std::size_t>(y1) * f.strides[0];
    if (rgb) {
      bgr_block_means(p0 + 6 * bx0, p1 + 6 * bx0, static_cast<std::size_t>(3 * w - 6 * bx0), n, 1,
                      f.format == PixelFormat::RGB24, oy + bx0, ou + bx0, ov + bx0);
    } else {
      const std::uint8_t* u = f.planes[1] + static_cast<std::size_t>(by) * f.strides[1];
      if (f.format == PixelFormat::NV12)
        yuv_blocks<2, 1>(p0 + 2 * bx0, p1 + 2 * bx0, u + 2 * bx0, u + 2 * bx0 + 1, n, oy + bx0, ou + bx0, ov + bx0);
      else
        yuv_blocks<1, 1>(p0 + 2 * bx0, p1 + 2 * bx0, u + bx0,
                         f.planes[2] + static_cast<std::size_t>(by) * f.strides[2] + bx0, n, oy + bx0, ou + bx0,
                         ov + bx0);
    }
    bx0 += n;
    if (bx0 > bx1) return;
  }
  if (rgb) {
    const int ib = f.format == PixelFormat::BGR24 ? 0 : 2, ir = 2 - ib;
    const std::uint8_t* p0 = f.planes[0] + static_cast<std::size_t>(y0) * f.strides[0];
    const std::uint8_t* p1 = f.planes[0] + static_cast<std::size_t>(y1) * f.strides[0];
    // Two passes the vectoriser handles: the two rows added (over the span), then each
    // block's pair of pixels added and converted (4x the mean; the coefficients absorb it).
    std::uint16_t* rs = rowsum_.data();
    const int i0 = 6 * bx0, i1 = std::min(6 * bx1 + 6, 3 * w);
    for (int i = i0; i < i1; ++i) rs[i] = static_cast<std::uint16_t>(p0[i] + p1[i]);
    if ((w & 1) && i1 == 3 * w) {  // odd width: the last column counted twice
      for (int c = 0; c < 3; ++c) rs[i1 + c] = rs[i1 - 3 + c];
    }
    for (int bx = bx0; bx <= bx1; bx += step) {
      const std::uint16_t* a = rs + 6 * bx;
      const std::int32_t b = a[ib] + a[ib + 3], g = a[1] + a[4], r = a[ir] + a[ir + 3];
      oy[bx] = static_cast<std::uint8_t>(16 + ((66 * r + 129 * g + 25 * b + 512) >> 10));
      ou[bx] = static_cast<std::uint8_t>(128 + ((-38 * r - 74 * g + 112 * b + 512) >> 10));
      ov[bx] = static_cast<std::uint8_t>(128 + ((112 * r - 94 * g - 18 * b + 512) >> 10));
    }
  } else {
    const bool nv12 = f.format == PixelFormat::NV12;
    const std::uint8_t* l0 = f.planes[0] + static_cast<std::size_t>(y0) * f.strides[0];
    const std::uint8_t* l1 = f.planes[0] + static_cast<std::size_t>(y1) * f.strides[0];
    const std::uint8_t* u = f.planes[1] + static_cast<std::size_t>(by) * f.strides[1];
    const std::uint8_t* v = nv12 ? u + 1 : f.planes[2] + static_cast<std::size_t>(by) * f.strides[2];
    const int full = w / 2, cs = nv12 ? 2 : 1;
    for (int bx = bx0; bx <= bx1; bx += step) {
      if (bx < full)
        oy[bx] = static_cast<std::uint8_t>((l0[2 * bx] + l0[2 * bx + 1] + l1[2 * bx] + l1[2 * bx + 1] + 2) >> 2);
      else
        oy[bx] = static_cast<std::uint8_t>((l0[2 * bx] + l1[2 * bx] + 1) >> 1);
      ou[bx] = u[cs * bx], ov[bx] = v[cs * bx];
    }
  }
}

// The spans of cells of region r, row by row, and with `watch` the watched cells outside it:
// fn(cy, cx0, cx1, step) for cells cx0, cx0 + step, ... <= cx1.
template <class Fn>
void Segmenter::spans(const CellRect& r, bool watch, Fn&& fn) const noexcept {
  const int ncy = (ch_ + 1) / 2;
  const std::size_t nw = watch ? watch_.size() : 0;
  std::size_t k = 0;
  for (int cy = 0; cy < ncy; ++cy) {
    const bool in = cy >= r.y0 && cy <= r.y1;
    if (in) fn(cy, r.x0, r.x1, 1);
    for (; k < nw && watch_[k].y == cy; ++k) {
      const int a = watch_[k].x0, b = watch_[k].x1, st = watch_[k].step;
      if (!in) {
        fn(cy, a, b, st);
        continue;
      }
      if (a < r.x0) fn(cy, a, a + (std::min(b, r.x0 - 1) - a) / st * st, st);
      const int c = a + std::max(0, (r.x1 + 1 - a + st - 1) / st) * st;  // first cell right of r
      if (c <= b) fn(cy, c, b, st);
    }
  }
}

namespace {
constexpr int kChunk = 64;  // strided watch cells are gathered into contiguous chunks of this size
}

// The coarse sample of cells cx0, cx0 + step, ... <= cx1 of cell row cy (block (2 cx, 2 cy)) into
// sy_, su_, sv_ (contiguous, so that making and classifying them vectorises) and into the block
// planes. Step 1 (regions) or 4 (the watch).
void Segmenter::sample_span(const FrameView& f, int cy, int cx0, int cx1, int step) noexcept {
  const int w = w_, h = h_, cw = cw_, ncx = (cw_ + 1) / 2;
  const int nfull = std::min(ncx, (w / 2 + 1) / 2);  // cells whose sample has two pixel columns
  const int by = 2 * cy, y0 = 2 * by, y1 = std::min(y0 + 1, h - 1);
  const std::size_t c0 = static_cast<std::size_t>(cy) * ncx, row = static_cast<std::size_t>(by) * cw;
  std::uint8_t* sy = sy_.data() + c0;
  std::uint8_t* su = su_.data() + c0;
  std::uint8_t* sv = sv_.data() + c0;
  std::uint8_t* oy = by_.data() + row;
  std::uint8_t* ou = bu_.data() + row;
  std::uint8_t* ov = bv_.data() + row;
  const std::uint8_t* p0 = f.planes[0] + static_cast<std::size_t>(y0) * f.strides[0];
  const std::uint8_t* p1 = f.planes[0] + static_cast<std::size_t>(y1) * f.strides[0];
  if (step == 4) {
    for (int a = cx0; a <= cx1 && a < nfull;) {
      const int n = std::min({kChunk, (cx1 - a) / 4 + 1, (nfull - 1 - a) / 4 + 1});
      std::uint8_t ty[kChunk], tu[kChunk], tv[kChunk];
      switch (f.format) {
        case PixelFormat::BGR24: bgr_blocks<0, 8>(p0 + 12 * a, p1 + 12 * a, n, ty, tu, tv); break;
        case PixelFormat::RGB24: bgr_blocks<2, 8>(p0 + 12 * a, p1 + 12 * a, n, ty, tu, tv); break;
        case PixelFormat::NV12: {
          const std::uint8_t* u = f.planes[1] + static_cast<std::size_t>(by) * f.strides[1] + 4 * a;
          yuv_blocks<2, 8>(p0 + 4 * a, p1 + 4 * a, u, u + 1, n, ty, tu, tv);
          break;
        }
        default:
          yuv_blocks<1, 8>(p0 + 4 * a, p1 + 4 * a, f.planes[1] + static_cast<std::size_t>(by) * f.strides[1] + 2 * a,
                           f.planes[2] + static_cast<std::size_t>(by) * f.strides[2] + 2 * a, n, ty, tu, tv);
          break;
      }
      for (int i = 0; i < n; ++i) {
        const int cx = a + 4 * i;
        sy[cx] = oy[2 * cx] = ty[i], su[cx] = ou[2 * cx] = tu[i], sv[cx] = ov[2 * cx] = tv[i];
      }
      a += 4 * n;
    }
    for (int cx = cx0 + (std::max(nfull - cx0, 0) + 3) / 4 * 4; cx <= cx1; cx += 4) sample_span(f, cy, cx, cx, 1);
    return;
  }
  if (step != 1) {  // other steps (other frame sizes' watch): cell by cell
    for (int cx = cx0; cx <= cx1; cx += step) sample_span(f, cy, cx, cx, 1);
    return;
  }
  const int n = std::min(cx1 + 1, nfull) - cx0;
  if (n > 0) {
    const int a = cx0;
    switch (f.format) {
      case PixelFormat::BGR24:
      case PixelFormat::RGB24:
        bgr_block_means(p0 + 12 * a, p1 + 12 * a, static_cast<std::size_t>(3 * w - 12 * a), n, 2,
                        f.format == PixelFormat::RGB24, sy + a, su + a, sv + a);
        break;
      case PixelFormat::NV12: {
        const std::uint8_t* u = f.planes[1] + static_cast<std::size_t>(by) * f.strides[1] + 4 * a;
        yuv_blocks<2, 2>(p0 + 4 * a, p1 + 4 * a, u, u + 1, n, sy + a, su + a, sv + a);
        break;
      }
      default:
        yuv_blocks<1, 2>(p0 + 4 * a, p1 + 4 * a, f.planes[1] + static_cast<std::size_t>(by) * f.strides[1] + 2 * a,
                         f.planes[2] + static_cast<std::size_t>(by) * f.strides[2] + 2 * a, n, sy + a, su + a, sv + a);
        break;
    }
  }
  for (int cx = cx0; cx < cx0 + n; ++cx) oy[2 * cx] = sy[cx], ou[2 * cx] = su[cx], ov[2 * cx] = sv[cx];
  for (int cx = std::max(cx0, nfull); cx <= cx1; ++cx) {  // odd width: the last column's single pixels
    block_span(f, by, 2 * cx, 2 * cx, 1);
    sy[cx] = oy[2 * cx], su[cx] = ou[2 * cx], sv[cx] = ov[2 * cx];
  }
}

// The coarse samples of region r (and with `watch` of the watched cells outside it).
void Segmenter::coarse_samples(const FrameView& f, const CellRect& r, bool watch) noexcept {
  spans(r, watch, [&](int cy, int cx0, int cx1, int step) { sample_span(f, cy, cx0, cx1, step); });
}

// The screen: the dominant chroma cluster of a sample of blocks (every 2nd block in the four
// block rows/columns along the frame's border, counted three times; every 8th elsewhere),
// ignoring near-grey, black and saturated samples (no usable keying screen looks like that).
void Segmenter::estimate_screen() noexcept {
  screen_ = {};
  const int cw = cw_;
  std::int16_t* s = samples_.data();
  int ns = 0;
  std::fill(hist_.begin(), hist_.end(), 0);
  long ysum = 0;
  int dark = 0, bright = 0, total = 0;
  for_each_screen_sample([&](int bx, int by, bool edge) {
    const std::size_t j = static_cast<std::size_t>(by) * cw + bx;
    const int y = by_[j], u = bu_[j], v = bv_[j];
    ++total;
    ysum += y;
    dark += y < 28;
    bright += y > 240;
    const int chroma = std::abs(u - 128) + std::abs(v - 128);
    // Keying screens are green or blue: Cr below neutral. Skin, red, orange, magenta and
    // grey never are, however much of the frame they fill.
    if (y >= 24 && y <= 240 && chroma >= 8 && v <= 124) {
      const int weight = edge ? 3 : 1;
      hist_[(u >> 3) * kHistBins + (v >> 3)] = static_cast<std::uint16_t>(hist_[(u >> 3) * kHistBins + (v >> 3)] + weight);
      s[3 * ns] = static_cast<std::int16_t>(u), s[3 * ns + 1] = static_cast<std::int16_t>(v),
      s[3 * ns + 2] = static_cast<std::int16_t>(y);
      ++ns;
    }
  });
  frame_y_ = total ? static_cast<int>(ysum / total) : 0;
  dark_share_ = total ? static_cast<double>(dark) / total : 1.0;
  bright_share_ = total ? static_cast<double>(bright) / total : 0.0;
  if (ns < 16) return;
  // The bin whose 3x3 sum (bins outside the histogram count 0) is largest, the first in row
  // order on ties: sums of three along each row, then of three of those down each column.
  int best = -1, best_sum = 0, all = 0;
  std::int32_t row3[kHistBins * kHistBins];
  for (int i = 0; i < kHistBins; ++i) {
    const std::uint16_t* h = hist_.data() + i * kHistBins;
    std::int32_t* r = row3 + i * kHistBins;
    r[0] = h[0] + h[1], r[kHistBins - 1] = h[kHistBins - 2] + h[kHistBins - 1];
    for (int j = 1; j < kHistBins - 1; ++j) r[j] = h[j - 1] + h[j] + h[j + 1];
    for (int j = 0; j < kHistBins; ++j) all += h[j];
  }
  for (int i = 0; i < kHistBins; ++i) {
    const std::int32_t* r = row3 + i * kHistBins;
    for (int j = 0; j < kHistBins; ++j) {
      const int sum = r[j] + (i > 0 ? r[j - kHistBins] : 0) + (i < kHistBins - 1 ? r[j + kHistBins] : 0);
      if (sum > best_sum) best_sum = sum, best = i * kHistBins + j;
    }
  }
  if (best < 0 || all == 0) return;
  const int bu = best / kHistBins, bv = best % kHistBins;
  long su = 0, sv = 0, sy = 0;
  int n = 0;
  for (int i = 0; i < ns; ++i) {
    const int u = s[3 * i], v = s[3 * i + 1];
    if (std::abs((u >> 3) - bu) > 1 || std::abs((v >> 3) - bv) > 1) continue;
    su += u, sv += v, sy += s[3 * i + 2], ++n;
  }
  if (n < 8) return;
  const double mu = static_cast<double>(su) / n - 128, mv = static_cast<double>(sv) / n - 128;
  const double len = std::hypot(mu, mv);
  if (len < 6) return;
  const double ku = mu / len, kv = mv / len;
  // Saturation: median over the cluster's hue (any brightness: shadows and folds included).
  // The cluster's samples (chroma along k, luma) are kept for the passes below.
  std::uint16_t* sat_hist = hist_.data();  // reused: 256 bins of 1/128
  std::fill(sat_hist, sat_hist + 256, 0);
  double* cl_along = cluster_along_.data();
  std::int16_t* cl_y = cluster_y_.data();
  int ncl = 0;
  for (int i = 0; i < ns; ++i) {
    const double u = s[3 * i] - 128, v = s[3 * i + 1] - 128;
    const double along = u * ku + v * kv, perp = std::abs(u * kv - v * ku);
    if (along <= 0 || perp > 0.5 * along) continue;
    const double sat = along / std::max(s[3 * i + 2] - 16, 8);
    ++sat_hist[std::min(255, static_cast<int>(sat * 128))];
    cl_along[ncl] = along, cl_y[ncl] = s[3 * i + 2];
    ++ncl;
  }
  int acc = 0, med = 0;
  for (; med < 256; ++med)
    if ((acc += sat_hist[med]) * 2 >= ncl) break;
  // The screen's brighter end (90th percentile of the luma of the samples with the screen's
  // hue and at least sure_bg of its saturation, at any brightness): a screen-hued pixel much
  // brighter than any of the screen is light clothing with spill on it. Hue and saturation,
  // not the chroma cluster: chroma scales with the light, so a screen whose lower half is lit
  // at a third makes two clusters, and the darker one must not set the screen's bright end.
  // The screen's own chroma noise: the robust spread (1.4826 x the median absolute deviation)
  // of those samples' chroma along k about s (Y - 16), at least one code value. Sensor noise
  // is about constant in chroma, so in saturation it grows as the light falls: a fixed
  // fraction of s cannot be both loose enough in a shadow and tight enough where it is lit.
  // Both histograms in one pass over the cluster.
  std::uint16_t* res_hist = hist_.data() + 256;  // |residual| in quarter code values
  std::fill(sat_hist, sat_hist + 512, 0);
  const double sat_bg = opt_.sure_bg * (med + 0.5) / 128.0;
  const double sat_med = (med + 0.5) / 128.0;
  int nbright = 0;
  for (int i = 0; i < ncl; ++i) {
    const double along = cl_along[i];
    const double yb = std::max(cl_y[i] - 16, 8);
    if (along < sat_bg * yb) continue;
    ++sat_hist[cl_y[i]];
    ++res_hist[std::min(255, static_cast<int>(std::abs(along - sat_med * yb) * 4))];
    ++nbright;
  }
  int ytop = 255;
  acc = 0;
  for (int y = 0; y < 256; ++y)
    if ((acc += sat_hist[y]) * 10 >= nbright * 9) {
      ytop = y;
      break;
    }
  acc = 0;
  int mad = 0;
  for (; mad < 255; ++mad)
    if ((acc += res_hist[mad]) * 2 >= nbright) break;
  const double sigma = std::max(1.0, 1.4826 * (mad + 0.5) / 4);
  y_unsure_ = 16 + static_cast<int>(std::lround((ytop - 16) * opt_.spill_unsure));
  y_person_ = 16 + static_cast<int>(std::lround((ytop - 16) * opt_.spill_person));
  screen_.u = static_cast<int>(std::lround(mu + 128));
  screen_.v = static_cast<int>(std::lround(mv + 128));
  screen_.y = static_cast<int>(sy / n);
  screen_.saturation = (med + 0.5) / 128.0;
  screen_.coverage = static_cast<double>(best_sum) / all;
  screen_.valid = screen_.saturation >= 0.12;
  ku_ = static_cast<std::int32_t>(std::lround(ku * 256));
  kv_ = static_cast<std::int32_t>(std::lround(kv * 256));
  thr_bg_ = static_cast<std::int32_t>(std::lround(opt_.sure_bg * screen_.saturation * 256));
  thr_fg_ = static_cast<std::int32_t>(std::lround(opt_.sure_fg * screen_.saturation * 256));
  thr_s_ = opt_.screen_noise > 0 ? static_cast<std::int32_t>(std::lround(screen_.saturation * 256)) : 0;
  noise_ = static_cast<std::int32_t>(std::lround(opt_.screen_noise * sigma * 256));
  screen_.noise = sigma;
  flat_span_ = static_cast<std::int32_t>(std::lround(kFlatSigmas * sigma * 256));
  const double t = std::tan(std::clamp(opt_.max_hue_deg, 1.0, 80.0) * 3.14159265358979 / 180);
  tan_ = static_cast<std::int32_t>(std::lround(t * 256));
  tan2_ = static_cast<std::int32_t>(std::lround(std::min(t * 2, 20.0) * 256));
  min_along_ = static_cast<std::int32_t>(std::lround(std::max(3.0, 0.15 * len) * 256));
}

// The live screen against the plate's at the same places: over the screen model's samples that
// the live key calls sure screen, the medians of the chroma offset (live - plate) and of the
// luma gain that brings the live frame to the plate's exposure. Not the two screen models'
// colours: where the screen is lit unevenly (half of it by its own lights) it makes two chroma
// clusters, and which one wins the estimate depends on what the person covers. False (nothing
// set) when fewer than 16 samples match.
bool Segmenter::match_plate() noexcept {
  std::uint16_t hu[256] = {}, hv[256] = {}, hg[256] = {};  // offset + 128; gain in 1/64
  const std::uint8_t* py = plate_->block_y();
  const std::uint8_t* pu = plate_->u_mean();
  const std::uint8_t* pv = plate_->v_mean();
  int n = 0;
  for_each_screen_sample([&](int bx, int by, bool) {  // estimate_screen()'s samples
    const std::size_t j = static_cast<std::size_t>(by) * cw_ + bx;
    const int y = by_[j], u = bu_[j], v = bv_[j];
    if (key_class(y, u, v) == 0 && py[j] > 20 && y > 20) {
      ++hu[std::clamp(u - pu[j] + 128, 0, 255)], ++hv[std::clamp(v - pv[j] + 128, 0, 255)];
      ++hg[std::clamp(((py[j] - 16) * 64 + (y - 16) / 2) / (y - 16), 0, 255)];
      ++n;
    }
  });
  if (n < 16) return false;
  auto median = [n](const std::uint16_t* h) {
    int acc = 0, i = 0;
    for (; i < 255; ++i)
      if ((acc += h[i]) * 2 >= n) break;
    return i;
  };
  plate_du_ = median(hu) - 128, plate_dv_ = median(hv) - 128;
  plate_gain_ = std::clamp(median(hg) * 4, 128, 512);
  return true;
}

// Key class of one sample: 0 sure background, 1 uncertain, 2 sure person.
inline int Segmenter::key_class(int y, int u, int v) const noexcept {
  const std::int32_t cu = u - 128, cv = v - 128;
  const std::int32_t along = ku_ * cu + kv_ * cv;            // x 256
  const std::int32_t perp = std::abs(kv_ * cu - ku_ * cv);   // x 256
  const std::int32_t yb = std::max(y - 16, 12);
  if (along < thr_fg_ * yb || perp * 256 > tan2_ * along + (6 << 16) || y > y_person_) return 2;
  if (along >= bg_limit(yb) && along >= min_along_ && perp * 256 <= tan_ * along + (3 << 16) && y <= y_unsure_)
    return 0;
  return 1;
}

// For an uncertain pixel: does it lean to the screen (saturation above the midpoint of the
// two hysteresis thresholds)? Places the edge of blurred or mixed pixels near half coverage.
inline bool Segmenter::key_leans_screen(int y, int u, int v) const noexcept {
  const std::int32_t cu = u - 128, cv = v - 128;
  const std::int32_t along = ku_ * cu + kv_ * cv;
  const std::int32_t perp = std::abs(kv_ * cu - ku_ * cv);
  const std::int32_t yb = std::max(y - 16, 12);
  return along >= lean_limit(yb) && perp * 256 <= tan2_ * along && y <= y_unsure_;
}

// Plate class of one sample given the plate's luma and block chroma: background when the
// chroma is what the plate has at this brightness (shadows: darker, chroma shrinks with luma).
inline int Segmenter::plate_class(int y, int u, int v, int py, int pu, int pv, int spread) const noexcept {
  const std::int32_t yl = ((y - 16) * plate_gain_) >> 8;  // live luma in plate exposure
  // x 256; (n * recip_[py]) >> 32 is n / pl exactly for n < 2^18 (here n < 2^17).
  const std::int32_t r = static_cast<std::int32_t>((static_cast<std::uint64_t>(std::max(yl, 0) << 8) * recip_[py]) >> 32);
  const std::int32_t eu = ((pu - 128) * r) >> 8, ev = ((pv - 128) * r) >> 8;
  const std::int32_t du = u - plate_du_ - 128 - eu, dv = v - plate_dv_ - 128 - ev;
  const std::int32_t dc = std::abs(du) + std::abs(dv);
  if (r > 384 || r < 32 || dc > 4 * spread + 16) return 2;
  if (r <= 300 && r >= 64 && dc <= 2 * spread + 6) return 0;
  return 1;
}

// The plate's verdict over the key's classes o[0..n) of samples y, u, v (blocks bx0, bx0 + step,
// ... of block row `row`); counts for the stale check. The plate says where the empty scene is
// (an uncertain block the plate sees as background is background); that a block is not the
// empty scene does not make an uncertain block sure person: a mixture of the screen and the
// person (an edge, motion blur) is not the empty scene either, and is decided per pixel.
void Segmenter::plate_span(const std::uint8_t* y, const std::uint8_t* u, const std::uint8_t* v, std::size_t row,
                           int bx0, int step, int n, std::uint8_t* o, long& key_bg, long& disagree) const noexcept {
  const std::uint8_t* py = plate_->block_y() + row + bx0;
  const std::uint8_t* pu = plate_->u_mean() + row + bx0;
  const std::uint8_t* pv = plate_->v_mean() + row + bx0;
  const std::uint8_t* ps = plate_->c_spread() + row + bx0;
  for (int i = 0; i < n; ++i) {
    const int k = o[i], j = step * i;
    const int p = plate_class(y[i], u[i], v[i], py[j], pu[j], pv[j], ps[j]);
    key_bg += k == 0;
    disagree += k == 0 && p == 2;
    o[i] = static_cast<std::uint8_t>(k == 0 ? 0 : (p == 1 || (p == 2 && k == 1) ? k : p));
  }
}

// Classes (0 sure background, 1 uncertain, 2 sure person: key, then plate, then ignore) of the
// blocks bx0..bx1 of block row by into tmp_.
void Segmenter::classify_span(int by, int bx0, int bx1, bool plate) noexcept {
  const std::size_t row = static_cast<std::size_t>(by) * cw_;
  const int n = bx1 - bx0 + 1;
  const std::uint8_t* ry = by_.data() + row + bx0;
  const std::uint8_t* ru = bu_.data() + row + bx0;
  const std::uint8_t* rv = bv_.data() + row + bx0;
  std::uint8_t* o = tmp_.data() + static_cast<std::size_t>(by + 1) * stride_ + 1 + bx0;
  if (screen_.valid)
    key_classes(KeyConsts{ku_, kv_, thr_bg_, thr_fg_, tan_, tan2_, min_along_, y_unsure_, y_person_, thr_s_, noise_}, ry, ru, rv, n, o);
  else
    std::memset(o, 1, n);  // no screen: only a plate can decide
  long unused = 0;
  if (plate) plate_span(ry, ru, rv, row, bx0, 1, n, o, unused, unused);
  if (have_ignore_) {
    const std::uint8_t* ig = ignore_.data() + row + bx0;
    for (int i = 0; i < n; ++i)
      if (ig[i]) o[i] = 0;
  }
}

// The classes of the samples of cells cx0, cx0 + step, ... <= cx1 of cell row cy into sc_ and
// tmp_ (block (2 cx, 2 cy)); counts for the stale check.
void Segmenter::classify_coarse_span(int cy, int cx0, int cx1, int step, bool plate, long& key_bg,
                                     long& disagree) noexcept {
  const int ncx = (cw_ + 1) / 2;
  const std::size_t c0 = static_cast<std::size_t>(cy) * ncx, row = static_cast<std::size_t>(2 * cy) * cw_;
  std::uint8_t* o = tmp_.data() + static_cast<std::size_t>(2 * cy + 1) * stride_ + 1;
  const std::uint8_t* ig = ignore_.data() + row;
  const KeyConsts kc{ku_, kv_, thr_bg_, thr_fg_, tan_, tan2_, min_along_, y_unsure_, y_person_, thr_s_, noise_};
  if (step != 1) {  // gathered into contiguous chunks
    for (int a = cx0; a <= cx1;) {
      const int n = std::min(kChunk, (cx1 - a) / step + 1);
      std::uint8_t ty[kChunk], tu[kChunk], tv[kChunk], tc[kChunk];
      for (int i = 0; i < n; ++i) {
        const std::size_t j = c0 + a + step * i;
        ty[i] = sy_[j], tu[i] = su_[j], tv[i] = sv_[j];
      }
      if (screen_.valid)
        key_classes(kc, ty, tu, tv, n, tc);
      else
        std::memset(tc, 1, n);
      if (plate) plate_span(ty, tu, tv, row, 2 * a, 2 * step, n, tc, key_bg, disagree);
      for (int i = 0; i < n; ++i) {
        const int cx = a + step * i;
        const std::uint8_t c = have_ignore_ && ig[2 * cx] ? 0 : tc[i];
        sc_[c0 + cx] = c, o[2 * cx] = c;
      }
      a += step * n;
    }
    return;
  }
  const int n = cx1 - cx0 + 1;
  const std::uint8_t* sy = sy_.data() + c0 + cx0;
  const std::uint8_t* su = su_.data() + c0 + cx0;
  const std::uint8_t* sv = sv_.data() + c0 + cx0;
  std::uint8_t* c = sc_.data() + c0 + cx0;
  if (screen_.valid)
    key_classes(kc, sy, su, sv, n, c);
  else
    std::memset(c, 1, n);
  if (plate) plate_span(sy, su, sv, row, 2 * cx0, 2, n, c, key_bg, disagree);
  if (have_ignore_) {
    for (int i = 0; i < n; ++i)
      if (ig[2 * (cx0 + i)]) c[i] = 0;
  }
  for (int i = 0; i < n; ++i) o[2 * (cx0 + i)] = c[i];
}

// The classes of the cells' samples of region r (and the watched cells outside it).
void Segmenter::classify_coarse(bool plate, long& key_bg, long& disagree, const CellRect& r, bool watch) noexcept {
  spans(r, watch, [&](int cy, int cx0, int cx1, int step) {
    classify_coarse_span(cy, cx0, cx1, step, plate, key_bg, disagree);
  });
}

// The first region: the previous person's box (and the hint box) with a margin for motion;
// the whole frame when there is none or it would be most of the frame.
Segmenter::CellRect Segmenter::region() const noexcept {
  const CellRect full = full_region();
  if (!opt_.roi || last_box_.empty()) return full;
  int x0 = last_box_.x, y0 = last_box_.y, x1 = last_box_.x + last_box_.width, y1 = last_box_.y + last_box_.height;
  if (!hint_.empty())
    x0 = std::min(x0, hint_.x), y0 = std::min(y0, hint_.y), x1 = std::max(x1, hint_.x + hint_.width),
    y1 = std::max(y1, hint_.y + hint_.height);
  const int m = 24 + std::max(x1 - x0, y1 - y0) / 16;
  const CellRect r{std::clamp((x0 - m) / 4, 0, full.x1), std::clamp((y0 - m) / 4, 0, full.y1),
                   std::clamp((x1 + m) / 4, 0, full.x1), std::clamp((y1 + m) / 4, 0, full.y1)};
  const long area = static_cast<long>(r.x1 - r.x0 + 1) * (r.y1 - r.y0 + 1);
  return area * 10 > 7L * (full.x1 + 1) * (full.y1 + 1) ? full : r;
}

// Region r grown over every watched cell outside it that is sure person (a new arrival, a second
// person, the person outside the margin), with the watch's spacing around it. Uncertain cells
// alone (shadows, folds, the screen's dark edges) join the person only next to it, which the
// region's edge check (edge_hits()) sees.
Segmenter::CellRect Segmenter::watch_hits(const CellRect& r) const noexcept {
  const CellRect full = full_region();
  const int ncx = full.x1 + 1;
  CellRect g = r;
  for (const WatchRun& k : watch_)
    for (int cx = k.x0; cx <= k.x1; cx += k.step) {
      if (k.y >= r.y0 && k.y <= r.y1 && cx >= r.x0 && cx <= r.x1) continue;
      if (sc_[static_cast<std::size_t>(k.y) * ncx + cx] != 2) continue;
      g.x0 = std::min(g.x0, std::max(cx - 4, 0)), g.x1 = std::max(g.x1, std::min(cx + 4, full.x1));
      g.y0 = std::min(g.y0, std::max(k.y - 4, 0)), g.y1 = std::max(g.y1, std::min(k.y + 4, full.y1));
    }
  return g;
}

// Region r grown on every side (not the frame's border) that a component of the nr runs comes
// within kMixReach + 2 blocks of: the component may go on outside it, and refine() reads the
// blocks up to kMixReach beyond its edge blocks (mix_ends()).
Segmenter::CellRect Segmenter::edge_hits(const CellRect& r, std::int32_t nr) const noexcept {
  const CellRect full = full_region();
  const int bx0 = 2 * r.x0, by0 = 2 * r.y0, bx1 = std::min(2 * r.x1 + 1, cw_ - 1), by1 = std::min(2 * r.y1 + 1, ch_ - 1);
  constexpr int kBand = kMixReach + 2;
  bool left = false, right = false, top = false, bottom = false;
  for (std::int32_t k = 0; k < nr; ++k) {
    const Run& q = runs_[k];
    left |= q.x0 < bx0 + kBand, right |= q.x1 > bx1 - kBand, top |= q.y < by0 + kBand, bottom |= q.y > by1 - kBand;
  }
  constexpr int kGrow = 16;  // cells (64 pixels)
  CellRect g = r;
  if (left && r.x0 > 0) g.x0 = std::max(r.x0 - kGrow, 0);
  if (right && r.x1 < full.x1) g.x1 = std::min(r.x1 + kGrow, full.x1);
  if (top && r.y0 > 0) g.y0 = std::max(r.y0 - kGrow, 0);
  if (bottom && r.y1 < full.y1) g.y1 = std::min(r.y1 + kGrow, full.y1);
  return g;
}

// The coarse samples and classes of the cells of g (which contains r) outside r.
void Segmenter::extend(const FrameView& f, const CellRect& r, const CellRect& g, bool plate) noexcept {
  long unused = 0;
  auto span = [&](int cy, int cx0, int cx1) {
    if (cx0 > cx1) return;
    sample_span(f, cy, cx0, cx1, 1);
    classify_coarse_span(cy, cx0, cx1, 1, plate, unused, unused);
  };
  for (int cy = g.y0; cy <= g.y1; ++cy) {
    if (cy < r.y0 || cy > r.y1) {
      span(cy, g.x0, g.x1);
    } else {
      span(cy, g.x0, r.x0 - 1);
      span(cy, r.x1 + 1, g.x1);
    }
  }
}

// Classes of the blocks of region r into tmp_ with a border ring (replicated at the frame's
// border, background elsewhere: the region's margin is), coarse to fine: the cells' sample
// blocks (classify_coarse(), block (2 cx, 2 cy)) first; a cell that is sure background or sure
// person with all eight neighbouring cells the same is filled with that class; only the others
// (the person's edge, uncertain regions) get all of their blocks made and classified.
void Segmenter::classify_blocks(const FrameView& f, const CellRect& r, bool plate) noexcept {
  const int cw = cw_, ch = ch_, s = stride_;
  const int ncx = (cw + 1) / 2, ncy = (ch + 1) / 2;
  const int rw = r.x1 - r.x0 + 1, rh = r.y1 - r.y0 + 1;
  // Uniform cells: the 3x3 minimum and maximum of the coarse classes agree (and are not 1),
  // on a copy of the coarse grid with a border ring, rows then columns.
  std::uint8_t* g = tmp_.data();
  const int ps = rw + 2;
  std::uint8_t* cg = coarse_.data();  // (rh + 2) x ps
  for (int cy = r.y0; cy <= r.y1; ++cy) {
    const std::uint8_t* src = g + static_cast<std::size_t>(2 * cy + 1) * s + 1;
    std::uint8_t* d = cg + static_cast<std::size_t>(cy - r.y0 + 1) * ps + 1;
    for (int i = 0; i < rw; ++i) d[i] = src[2 * (r.x0 + i)];
    d[-1] = r.x0 == 0 ? d[0] : 0;
    d[rw] = r.x1 == ncx - 1 ? d[rw - 1] : 0;
  }
  if (r.y0 == 0)
    std::memcpy(cg, cg + ps, ps);
  else
    std::memset(cg, 0, ps);
  if (r.y1 == ncy - 1)
    std::memcpy(cg + static_cast<std::size_t>(rh + 1) * ps, cg + static_cast<std::size_t>(rh) * ps, ps);
  else
    std::memset(cg + static_cast<std::size_t>(rh + 1) * ps, 0, ps);
  std::uint8_t* hmin = coarse_.data() + static_cast<std::size_t>(rh + 2) * ps;  // (rh + 2) x rw
  std::uint8_t* hmax = hmin + static_cast<std::size_t>(rh + 2) * rw;
  for (int cy = 0; cy < rh + 2; ++cy) {
    const std::uint8_t* q = cg + static_cast<std::size_t>(cy) * ps;
    std::uint8_t* lo = hmin + static_cast<std::size_t>(cy) * rw;
    std::uint8_t* hi = hmax + static_cast<std::size_t>(cy) * rw;
    for (int i = 0; i < rw; ++i) {
      lo[i] = std::min(std::min(q[i], q[i + 1]), q[i + 2]);
      hi[i] = std::max(std::max(q[i], q[i + 1]), q[i + 2]);
    }
  }
  std::uint8_t* uni = cell_.data();  // 0: refine; else class + 1
  for (int cy = 0; cy < rh; ++cy) {
    const std::uint8_t* l0 = hmin + static_cast<std::size_t>(cy) * rw;
    const std::uint8_t* h0 = hmax + static_cast<std::size_t>(cy) * rw;
    std::uint8_t* u = uni + static_cast<std::size_t>(r.y0 + cy) * ncx + r.x0;
    for (int i = 0; i < rw; ++i) {
      const int lo = std::min(std::min(l0[i], l0[i + rw]), l0[i + 2 * rw]);
      const int hi = std::max(std::max(h0[i], h0[i + rw]), h0[i + 2 * rw]);
      u[i] = static_cast<std::uint8_t>(lo == hi && lo != 1 ? lo + 1 : 0);
    }
  }
  const int bx0 = 2 * r.x0, bx1 = std::min(2 * r.x1 + 1, cw - 1);
  for (int cy = r.y0; cy <= r.y1; ++cy) {
    const std::uint8_t* ur = uni + static_cast<std::size_t>(cy) * ncx;
    const int by0 = 2 * cy, by1 = std::min(by0 + 1, ch - 1);
    // Every cell's class into both of its block rows (the uniform ones keep it; pixel_class()
    // reads the sample's planes), then the others made and classified in full. With an odd
    // width the last cell writes one block into the border ring, which is set again below.
    std::uint8_t* o0 = g + static_cast<std::size_t>(by0 + 1) * s + 1;
    std::uint8_t* o1 = g + static_cast<std::size_t>(by1 + 1) * s + 1;
    for (int cx = r.x0; cx <= r.x1; ++cx) {
      const std::uint8_t c = static_cast<std::uint8_t>(ur[cx] ? ur[cx] - 1 : 0);
      o0[2 * cx] = o0[2 * cx + 1] = c;
    }
    if (by1 != by0) std::memcpy(o1 + bx0, o0 + bx0, static_cast<std::size_t>(2 * rw));
    for (int cx = r.x0; cx <= r.x1;) {
      while (cx + 8 <= r.x1 + 1 && has_no_zero(load8(ur + cx))) cx += 8;
      while (cx <= r.x1 && ur[cx]) ++cx;
      if (cx > r.x1) break;
      int cx1 = cx;
      while (cx1 + 1 <= r.x1 && !ur[cx1 + 1]) ++cx1;
      const int sx0 = 2 * cx, sx1 = std::min(2 * cx1 + 1, cw - 1);
      for (int by = by0; by <= by1; ++by) {
        block_span(f, by, sx0, sx1, 1);
        classify_span(by, sx0, sx1, plate);
      }
      cx = cx1 + 1;
    }
    if (have_ignore_) {  // idempotent on the blocks classify_span() made
      for (int by = by0; by <= by1; ++by) {
        std::uint8_t* o = g + static_cast<std::size_t>(by + 1) * s + 1;
        const std::uint8_t* ig = ignore_.data() + static_cast<std::size_t>(by) * cw;
        for (int bx = bx0; bx <= bx1; ++bx) o[bx] = ig[bx] ? 0 : o[bx];
      }
    }
  }
  const int by0 = 2 * r.y0, by1 = std::min(2 * r.y1 + 1, ch - 1);
  for (int y = by0 + 1; y <= by1 + 1; ++y) {
    std::uint8_t* q = g + static_cast<std::size_t>(y) * s;
    q[bx0] = bx0 == 0 ? q[1] : 0;
    q[bx1 + 2] = bx1 == cw - 1 ? q[cw] : 0;
    if (bx1 == cw - 1) std::memset(q + cw + 2, 0, s - cw - 2);
  }
  const std::size_t n = static_cast<std::size_t>(bx1 - bx0 + 3);
  std::uint8_t* top = g + static_cast<std::size_t>(by0) * s + bx0;
  std::uint8_t* bottom = g + static_cast<std::size_t>(by1 + 2) * s + bx0;
  if (by0 == 0)
    std::memcpy(top, top + s, n);
  else
    std::memset(top, 0, n);
  if (by1 == ch - 1)
    std::memcpy(bottom, bottom - s, n);
  else
    std::memset(bottom, 0, n);
}

// 3x3 sum >= threshold from `in` into 0/1 `out`, eight cells per step (per-byte sums <= 18).
void Segmenter::majority(const std::uint8_t* in, std::uint8_t* out, int x0, int y0, int x1, int y1,
                         int threshold) noexcept {
  const int s = stride_;
  const std::uint64_t add = kOnes * static_cast<std::uint64_t>(128 - threshold);
  for (int y = y0 + 1; y <= y1; ++y) {
    const std::uint8_t* a = in + static_cast<std::size_t>(y - 1) * s;
    const std::uint8_t* b = a + s;
    const std::uint8_t* c = b + s;
    std::uint8_t* o = out + static_cast<std::size_t>(y) * s + 1;
    for (int x = x0; x < x1; x += 8) {
      const std::uint64_t sum = load8(a + x) + load8(a + x + 1) + load8(a + x + 2) + load8(b + x) +
                                load8(b + x + 1) + load8(b + x + 2) + load8(c + x) +
                                load8(c + x + 1) + load8(c + x + 2);
      store8(o + x, ((sum + add) >> 7) & kOnes);
    }
  }
}

// Foreground runs of a 0/1 grid, united with overlapping (8-connected) runs of the previous
// row; then the root, area and box of every component.
std::int32_t Segmenter::label(const std::uint8_t* grid, int gx0, int gy0, int gw, int gh) noexcept {
  const int s = stride_;
  Run* runs = runs_.data();
  std::int32_t* parent = parent_.data();
  std::int32_t nr = 0, prev_begin = 0, prev_end = 0;
  for (int y = gy0; y < gh; ++y) {
    const std::uint8_t* r = grid + static_cast<std::size_t>(y + 1) * s + 1;
    const std::int32_t cur_begin = nr;
    int x = gx0;
    while (x < gw) {
      while (x + 8 <= gw && load8(r + x) == 0) x += 8;
      while (x < gw && !r[x]) ++x;
      if (x >= gw) break;
      const int x0 = x;
      while (x + 8 <= gw && load8(r + x) == kOnes) x += 8;
      while (x < gw && r[x]) ++x;
      runs[nr] = Run{x0, x - 1, y};
      parent[nr] = nr;
      ++nr;
    }
    std::int32_t i = prev_begin, j = cur_begin;
    while (i < prev_end && j < nr) {
      if (runs[i].x1 + 1 < runs[j].x0) {
        ++i;
      } else if (runs[j].x1 + 1 < runs[i].x0) {
        ++j;
      } else {
        unite(parent, i, j);
        if (runs[i].x1 < runs[j].x1)
          ++i;
        else
          ++j;
      }
    }
    prev_begin = cur_begin;
    prev_end = nr;
  }
  std::int32_t* area = area_.data();
  Box* boxes = boxes_.data();
  for (std::int32_t i = 0; i < nr; ++i) {
    const std::int32_t root = find(parent, i);
    parent[i] = root;
    if (root == i) area[i] = 0, boxes[i] = Box{runs[i].x0, runs[i].y, runs[i].x1, runs[i].y};
    area[root] += runs[i].x1 - runs[i].x0 + 1;
    Box& b = boxes[root];
    b.x0 = std::min(b.x0, runs[i].x0), b.x1 = std::max(b.x1, runs[i].x1), b.y1 = runs[i].y;
  }
  return nr;
}

// The person's component. Legacy: the largest. Otherwise among those of at least
// min_person_pixels: the one that continues the tracked box (share of its box inside the hint
// box, and of the hint box it covers), then the larger one.
std::int32_t Segmenter::choose(std::int32_t nr, int scale) noexcept {
  const std::int32_t* area = area_.data();
  const std::int32_t* parent = parent_.data();
  const Rect hint = !hint_.empty() ? hint_ : last_box_;
  std::int32_t best = -1;
  double best_score = -1;
  for (std::int32_t i = 0; i < nr; ++i) {
    if (parent[i] != i) continue;
    double score = area[i];
    if (!opt_.legacy && !hint.empty()) {
      const Box& b = boxes_[i];
      const double x0 = std::max<double>(b.x0 * scale, hint.x), x1 = std::min<double>((b.x1 + 1) * scale, hint.x + hint.width);
      const double y0 = std::max<double>(b.y0 * scale, hint.y), y1 = std::min<double>((b.y1 + 1) * scale, hint.y + hint.height);
      const double inter = x1 > x0 && y1 > y0 ? (x1 - x0) * (y1 - y0) : 0.0;
      const double own = static_cast<double>(b.x1 - b.x0 + 1) * (b.y1 - b.y0 + 1) * scale * scale;
      const double hint_area = static_cast<double>(hint.width) * hint.height;
      score *= 0.2 + inter / own + inter / hint_area;
    }
    if (score > best_score) best_score = score, best = i;
  }
  return best;
}

// Compacts the runs of component `best` (still in row order) and returns their count.
std::int32_t Segmenter::keep(std::int32_t nr, std::int32_t best, Box& box) noexcept {
  Run* runs = runs_.data();
  std::int32_t nk = 0;
  for (std::int32_t i = 0; i < nr; ++i)
    if (parent_[i] == best) runs[nk++] = runs[i];
  box = boxes_[best];
  return nk;
}

// Background gaps inside the box (every box row holds a kept run: the component is connected),
// 4-connected between rows; parent_, area_ and border_ then describe each gap's hole.
std::int32_t Segmenter::holes(std::int32_t nk, const Box& box, int /*max_hole*/) noexcept {
  Run* runs = runs_.data();
  Run* gaps = gaps_.data();
  std::int32_t* parent = parent_.data();
  std::uint8_t* border = border_.data();
  std::int32_t ng = 0, prev_begin = 0, prev_end = 0;
  for (std::int32_t k = 0; k < nk;) {
    const int y = runs[k].y;
    const bool edge_row = y == box.y0 || y == box.y1;
    const std::int32_t cur_begin = ng;
    int start = box.x0;
    for (; k < nk && runs[k].y == y; ++k) {
      if (runs[k].x0 > start) {
        gaps[ng] = Run{start, runs[k].x0 - 1, y};
        border[ng] = edge_row || start == box.x0;
        parent[ng] = ng;
        ++ng;
      }
      start = runs[k].x1 + 1;
    }
    if (start <= box.x1) {
      gaps[ng] = Run{start, box.x1, y};
      border[ng] = 1;
      parent[ng] = ng;
      ++ng;
    }
    std::int32_t i = prev_begin, j = cur_begin;
    while (i < prev_end && j < ng) {
      if (gaps[i].x1 < gaps[j].x0) {
        ++i;
      } else if (gaps[j].x1 < gaps[i].x0) {
        ++j;
      } else {
        unite(parent, i, j);
        if (gaps[i].x1 < gaps[j].x1)
          ++i;
        else
          ++j;
      }
    }
    prev_begin = cur_begin;
    prev_end = ng;
  }
  std::int32_t* area = area_.data();
  std::fill(area, area + ng, 0);
  for (std::int32_t g = 0; g < ng; ++g) {
    const std::int32_t root = find(parent, g);
    parent[g] = root;
    area[root] += gaps[g].x1 - gaps[g].x0 + 1;
    border[root] = static_cast<std::uint8_t>(border[root] | border[g]);
  }
  return ng;
}

// The blocks around block (bx, by) (itself included, row by row) with their planes' index and
// mean luma: what pixel_class() chooses the chroma of an edge pixel from.
// The chroma terms depend on the planes only, so each block's are made once per frame (terms_)
// although up to nine edge blocks read them.
void Segmenter::neighbours(int bx, int by, Neighbours& nb) noexcept {
  nb.n = 0;
  const std::uint64_t stamp = static_cast<std::uint64_t>(stamp_) << 32;
  auto put = [&](int i, int nx, int ny) {
    const std::size_t j = plane_index(nx, ny);
    nb.j[i] = j, nb.y[i] = by_[j], nb.pos[i] = static_cast<std::uint8_t>(3 * (ny - by + 1) + nx - bx + 1);
    std::uint64_t t = terms_[j];
    if ((t & ~std::uint64_t{0xffffffff}) != stamp) {
      const std::int32_t cu = bu_[j] - 128, cv = bv_[j] - 128;
      const std::int32_t along = ku_ * cu + kv_ * cv, perp = std::abs(kv_ * cu - ku_ * cv);
      const std::int32_t hue = (perp * 256 > tan2_ * along + (6 << 16)) |
                               (along >= min_along_ && perp * 256 <= tan_ * along + (3 << 16)) << 1 |
                               (perp * 256 <= tan2_ * along) << 2;
      t = stamp | static_cast<std::uint32_t>(along * 8 + hue);
      terms_[j] = t;
    }
    const std::int32_t packed = static_cast<std::int32_t>(static_cast<std::uint32_t>(t));
    nb.along[i] = packed >> 3;  // |along| < 2^16
    nb.hue[i] = static_cast<std::uint8_t>(packed & 7);
  };
  if (bx > 0 && by > 0 && bx < cw_ - 1 && by < ch_ - 1) {  // all nine: no bounds tests, the same order
    if (nb.made_by == by && nb.made_bx == bx - 1) {  // the left block's columns 1, 2 are columns 0, 1 here
      for (int i = 0; i < 9; i += 3) {
        for (int c = 0; c < 2; ++c)
          nb.j[i + c] = nb.j[i + c + 1], nb.y[i + c] = nb.y[i + c + 1], nb.along[i + c] = nb.along[i + c + 1],
                   nb.hue[i + c] = nb.hue[i + c + 1];
        put(i + 2, bx + 1, by + i / 3 - 1);
      }
    } else {
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) put(3 * dy + dx + 4, bx + dx, by + dy);
    }
    nb.n = 9;
    nb.made_bx = bx, nb.made_by = by;
  } else {
    nb.made_bx = nb.made_by = -2;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int nx = bx + dx, ny = by + dy;
        if (nx < 0 || ny < 0 || nx >= cw_ || ny >= ch_) continue;
        put(nb.n++, nx, ny);
      }
  }
}

// Neighbours::flat for block nb (its entries made first if need be); a flat block has no
// mixture (mix_ends() is not needed).
void Segmenter::flat_test(Neighbours& nb) noexcept {
  if (nb.n < 0) neighbours(nb.bx, nb.by, nb);
  nb.flat_done = true;
  std::int32_t lo = nb.along[0], hi = nb.along[0], ylo = nb.y[0], yhi = nb.y[0];
  for (int i = 1; i < nb.n; ++i)
    lo = std::min(lo, nb.along[i]), hi = std::max(hi, nb.along[i]), ylo = std::min<std::int32_t>(ylo, nb.y[i]), yhi = std::max<std::int32_t>(yhi, nb.y[i]);
  nb.flat = hi - lo <= flat_span_ && (yhi - ylo) * 256 <= flat_span_;
  if (nb.flat) nb.mix = false, nb.mix_done = true;
}

// The mixture's ends for block nb (Neighbours::mix). The screen's end is the nearest
// sure-background block; the person's end the sure-person block farthest in colour from it in
// the opposite direction (blocks nearer the edge may themselves be mixed: a blurred thin limb).
void Segmenter::mix_ends(Neighbours& nb) const noexcept {
  nb.mix_done = true;
  const int bx = nb.bx, by = nb.by;
  // Beyond kMixReach only inside refine()'s blocks (the person's box), which the region holds,
  // and without mix_person only for a gap block (gap_mix).
  const int reach = opt_.mix_person || opt_.gap_mix ? std::max<int>(kMixReach, opt_.mix_reach) : kMixReach;
  // Per direction (+x, -x, +y, -y): the last step k inside the frame, and inside the window
  // beyond kMixReach (the block is in the window), and the step between the blocks' classes.
  const int last[4] = {std::min({reach, cw_ - 1 - bx, std::max(kMixReach, win_x1_ - bx)}),
                       std::min({reach, bx, std::max(kMixReach, bx - win_x0_)}),
                       std::min({reach, ch_ - 1 - by, std::max(kMixReach, win_y1_ - by)}),
                       std::min({reach, by, std::max(kMixReach, by - win_y0_)})};
  const std::ptrdiff_t step[4] = {1, -1, stride_, -static_cast<std::ptrdiff_t>(stride_)};
  const std::uint8_t* self = tmp_.data() + static_cast<std::size_t>(by + 1) * stride_ + 1 + bx;
  int db = reach + 1, dir = 0, dmax = -1;
  for (int i = 0; i < 4; ++i) {
    const int kn = std::min(last[i], db - 1);
    const std::uint8_t* q = self;
    for (int k = 1; k <= kn; ++k)
      if (*(q += step[i]) == 0) {
        db = k, dir = i;
        break;
      }
  }
  nb.mix = false;
  if (db > reach) return;
  const bool far = db > kMixReach;
  if (far && !opt_.mix_person && !gap_block(bx, by)) return;
  static constexpr int kDir[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
  const std::size_t jb = plane_index(bx + db * kDir[dir][0], by + db * kDir[dir][1]);
  nb.b[0] = by_[jb], nb.b[1] = bu_[jb], nb.b[2] = bv_[jb];
  std::size_t jf = 0;
  {  // away from the screen
    const int o = dir ^ 1, dx = kDir[o][0], dy = kDir[o][1];
    const std::uint8_t* q = self;
    const int lo = far || opt_.mix_person ? last[o] : std::min(last[o], kMixReach);
    for (int k = 1; k <= lo; ++k) {
      const int c = *(q += step[o]);
      if (c == 0) break;
      if (c != 2) continue;
      const std::size_t j = plane_index(bx + k * dx, by + k * dy);
      const int ey = by_[j] - nb.b[0], eu = bu_[j] - nb.b[1], ev = bv_[j] - nb.b[2];
      const int dist = ey * ey + eu * eu + ev * ev;
      if (dist > dmax) dmax = dist, jf = j;
    }
  }
  nb.mix = dmax >= 0;
  if (nb.mix) nb.f[0] = by_[jf], nb.f[1] = bu_[jf], nb.f[2] = bv_[jf];
}

// Is block (bx, by) more screen-like (chroma along the screen's direction) than a block two or
// four blocks away along its row or column, by more than four sigma of the screen's own noise?
// Then it is on a mixture's ramp (an edge or a narrow gap, blurred) and is decided per pixel,
// even inside the silhouette.
bool Segmenter::mixed_block(int bx, int by) const noexcept {
  const std::int32_t* row = along_.data() + static_cast<std::size_t>(by) * cw_;
  const std::int32_t a = row[bx] - std::max(noise_, std::int32_t{4 << 8});
  const std::ptrdiff_t s = cw_;
  for (int r = 2; r <= 4; r += 2) {
    if (bx - r >= 0 && row[bx - r] < a) return true;
    if (bx + r < cw_ && row[bx + r] < a) return true;
    if (by - r >= 0 && row[bx - r * s] < a) return true;
    if (by + r < ch_ && row[bx + r * s] < a) return true;
  }
  return false;
}

// The chroma along the screen's direction of block (bx, by)'s planes.
std::int32_t Segmenter::along_at(int bx, int by) const noexcept {
  const std::size_t j = plane_index(bx, by);
  return ku_ * (bu_[j] - 128) + kv_ * (bv_[j] - 128);
}

// Is block (bx, by) on a chroma ramp towards the screen: more screen-like than a block two or
// four blocks away along its row or column by more than four sigma of the screen's noise (an
// edge, blurred)? mixed_block()'s test (there over along_, made for the whole box), from the
// planes for the few blocks that ask (Neighbours::ramp).
bool Segmenter::ramp_block(int bx, int by) const noexcept {
  const std::int32_t a = along_at(bx, by) - std::max(noise_, std::int32_t{4 << 8});
  for (int r = 2; r <= 4; r += 2)
    if ((bx - r >= 0 && along_at(bx - r, by) < a) || (bx + r < cw_ && along_at(bx + r, by) < a) ||
        (by - r >= 0 && along_at(bx, by - r) < a) || (by + r < ch_ && along_at(bx, by + r) < a))
      return true;
  return false;
}

// Is block (bx, by) a narrow gap (between the legs, beside an arm), blurred: more screen-like,
// by the same margin, than a block 2, 4 or 6 (kGapReach) blocks away on both sides of its row
// or of its column?
bool Segmenter::gap_block(int bx, int by) const noexcept {
  const std::int32_t a = along_at(bx, by) - std::max(noise_, std::int32_t{4 << 8});
  bool l = false, r = false, u = false, d = false;
  for (int k = 2; k <= kGapReach; k += 2) {
    l = l || (bx - k >= 0 && along_at(bx - k, by) < a);
    r = r || (bx + k < cw_ && along_at(bx + k, by) < a);
    if (l && r) return true;
  }
  for (int k = 2; k <= kGapReach; k += 2) {
    u = u || (by - k >= 0 && along_at(bx, by - k) < a);
    d = d || (by + k < ch_ && along_at(bx, by + k) < a);
    if (u && d) return true;
  }
  return false;
}

// along_ (the chroma along the screen's direction of each block's planes) over blocks
// [bx0, bx1] x [by0, by1] and four blocks around them, what mixed_block() reads.
void Segmenter::make_along(int bx0, int by0, int bx1, int by1) noexcept {
  const int x0 = std::max(bx0 - 4, 0), x1 = std::min(bx1 + 4, cw_ - 1);
  const int y0 = std::max(by0 - 4, 0), y1 = std::min(by1 + 4, ch_ - 1);
  for (int y = y0; y <= y1; ++y) {
    std::int32_t* o = along_.data() + static_cast<std::size_t>(y) * cw_;
    for (int x = x0; x <= x1; ++x) {
      const std::size_t j = plane_index(x, y);
      o[x] = ku_ * (bu_[j] - 128) + kv_ * (bv_[j] - 128);
    }
  }
}

// Full-resolution class of one pixel of block nb: its own colour (BGR) or its own luma with its
// block's chroma (YUV), against the key and the plate.
int Segmenter::pixel_class(const FrameView& f, int x, int y, Neighbours& nb) noexcept {
  const std::size_t bi = nb.bi, bo = nb.bo;
  int yy, uu, vv;
  if (f.format == PixelFormat::BGR24 || f.format == PixelFormat::RGB24) {
    const std::uint8_t* p = f.planes[0] + static_cast<std::size_t>(y) * f.strides[0] + 3 * x;
    const int ib = f.format == PixelFormat::BGR24 ? 0 : 2;
    bgr_to_ycbcr(p[ib], p[1], p[2 - ib], yy, uu, vv);
  } else {
    yy = f.planes[0][static_cast<std::size_t>(y) * f.strides[0] + x];
    uu = bu_[bi], vv = bv_[bi];
  }
  if (have_ignore_ && ignore_[bo]) return 0;
  const bool yuv = !(f.format == PixelFormat::BGR24 || f.format == PixelFormat::RGB24);
  int k = 1;
  bool lean = false;
  std::int32_t along_k = 0;  // the chroma along the screen the key's class came from (when chosen)
  bool chosen = false;
  if (screen_.valid) {
    if (!yuv) {
      k = key_class(yy, uu, vv);
      lean = k == 1 && key_leans_screen(yy, uu, vv);
    }
    if (yuv || k == 1) {
      // On an edge a block's chroma mixes both sides (YUV; in BGR, chroma-subsampled sources
      // such as JPEG): the pixel takes the chroma of the block around it (its own or a
      // neighbour) whose mean luma is nearest its own, so the full-resolution luma edge
      // places the boundary (right for chroma averaged over the block, as ISPs make it).
      if (nb.n < 0) neighbours(nb.bx, nb.by, nb);  // on first use in the block
      // The distance term (|2 (bx + dx) - x| + |2 (by + dy) - y|) / 2 of the neighbour at (dx, dy)
      // for the pixel's place (x, y) in its block.
      static constexpr auto kNear = [] {
        std::array<std::array<std::int16_t, 9>, 4> t{};
        for (int p = 0; p < 4; ++p)
          for (int q = 0; q < 9; ++q) {
            const int ex = 2 * (q % 3 - 1) - (p & 1), ey = 2 * (q / 3 - 1) - (p >> 1);
            t[p][q] = static_cast<std::int16_t>(((ex < 0 ? -ex : ex) + (ey < 0 ? -ey : ey)) / 2);
          }
        return t;
      }();
      const std::int16_t* near = kNear[static_cast<std::size_t>(((y - 2 * nb.by) << 1) | (x - 2 * nb.bx))].data();
      int bn = -1;
      if (nb.n == 9) {  // away from the frame's border: entry i is at place i
        bn = nearest_of_nine(nb.y, near, yy);
      } else {
        int best = 1 << 30;
        for (int i = 0; i < nb.n; ++i) {
          const int d = std::abs(nb.y[i] - yy) + near[nb.pos[i]];
          if (d < best) best = d, bn = i;
        }
      }
      const std::size_t bj = bn < 0 ? bi : nb.j[bn];
      if (yuv) uu = bu_[bj], vv = bv_[bj];
      chosen = true;
      if (bn < 0) {
        k = key_class(yy, bu_[bj], bv_[bj]);
        lean = k == 1 && key_leans_screen(yy, bu_[bj], bv_[bj]);
        along_k = ku_ * (bu_[bj] - 128) + kv_ * (bv_[bj] - 128);
      } else {  // key_class() and key_leans_screen() from the neighbour's chroma terms
        const std::int32_t along = nb.along[bn], yb = std::max(yy - 16, 12);
        const int hue = nb.hue[bn];
        if (along < thr_fg_ * yb || (hue & 1) || yy > y_person_)
          k = 2;
        else if (along >= bg_limit(yb) && (hue & 2) && yy <= y_unsure_)
          k = 0;
        else
          k = 1;
        lean = k == 1 && along >= lean_limit(yb) && (hue & 4) && yy <= y_unsure_;
        along_k = along;
      }
    }
  }
  // gap_mix: a sure-person pixel whose chroma leans to the screen's side, on a ramp towards it.
  bool fringe = k == 2 && opt_.mix_person;
  if (k == 2 && !opt_.mix_person && opt_.gap_mix) {
    if (!chosen) along_k = ku_ * (uu - 128) + kv_ * (vv - 128);
    if (along_k >= 0) {
      if (nb.ramp < 0) nb.ramp = ramp_block(nb.bx, nb.by);
      fringe = nb.ramp;
    }
  }
  if ((k == 1 || fringe) && !nb.flat_done) flat_test(nb);
  if (k == 1 && nb.flat) lean = false;  // not a mixture: the key's uncertain class stands
  const bool mixable = (k == 1 || fringe) && !nb.flat;
  if (mixable && !nb.mix_done) mix_ends(nb);
  if (mixable && nb.mix) {
    // A mixture (an edge, motion blur) of the screen and the person beside it: its colour's
    // share along the line from the one to the other decides, cut at half. A sure-person pixel
    // (mix_person, gap_mix's fringe) is such a mixture only when its colour is on that line
    // (within the noise): another part of the person (skin beside a sleeve) keeps the key's class.
    const int fy = nb.f[0] - nb.b[0], fu = nb.f[1] - nb.b[1], fv = nb.f[2] - nb.b[2];
    const int cy = yy - nb.b[0], cu = uu - nb.b[1], cv = vv - nb.b[2];
    const int dot = cy * fy + cu * fu + cv * fv, dd = fy * fy + fu * fu + fv * fv;
    // distance^2 from the line x |d|^2 = |c|^2 |d|^2 - dot^2
    const std::int64_t off = static_cast<std::int64_t>(cy * cy + cu * cu + cv * cv) * dd - static_cast<std::int64_t>(dot) * dot;
    if (!(opt_.mix_person || k == 2) || off <= line_r2_ * dd) lean = 2 * dot < dd;
  }
  if (lean) k = 0;  // at full resolution uncertain pixels are cut at the midpoint
  if (!plate_ || plate_state_ != PlateState::InUse || k == 0 || (k == 1 && nb.mix)) return k;
  const int p = plate_class(yy, uu, vv, plate_->y_mean()[static_cast<std::size_t>(y) * w_ + x],
                            plate_->u_mean()[bo], plate_->v_mean()[bo], plate_->c_spread()[bo]);
  return p == 1 ? k : p;
}

// Marks the kept blocks (runs and filled holes) in fg_, then writes the mask: blocks whose
// eight neighbours are kept too are filled, blocks on the edge (kept or next to a kept one)
// are decided per pixel: person unless sure background or uncertain leaning to the screen
// (hysteresis: uncertain pixels join the person only next to it).
void Segmenter::refine(const FrameView& f, std::int32_t nk, std::int32_t ng, int max_hole, Silhouette& out) noexcept {
  const int s = stride_;
  std::uint8_t* km = fg_.data();
  int bx0 = cw_, bx1 = -1, by0 = ch_, by1 = -1;
  for (std::int32_t k = 0; k < nk; ++k)
    bx0 = std::min(bx0, runs_[k].x0), bx1 = std::max(bx1, runs_[k].x1), by0 = std::min(by0, runs_[k].y),
    by1 = std::max(by1, runs_[k].y);
  bx0 = std::max(bx0 - 1, 0), by0 = std::max(by0 - 1, 0);
  bx1 = std::min(bx1 + 1, cw_ - 1), by1 = std::min(by1 + 1, ch_ - 1);
  // Only the rows read below (by0 - 1 .. by1 + 1, padded) are cleared.
  std::memset(km + static_cast<std::size_t>(by0) * s, 0, static_cast<std::size_t>(by1 - by0 + 3) * s);
  for (std::int32_t k = 0; k < nk; ++k)
    std::memset(km + static_cast<std::size_t>(runs_[k].y + 1) * s + 1 + runs_[k].x0, 1, runs_[k].x1 - runs_[k].x0 + 1);
  for (std::int32_t g = 0; g < ng; ++g) {
    const std::int32_t root = parent_[g];
    if (border_[root] || area_[root] > max_hole) continue;
    std::memset(km + static_cast<std::size_t>(gaps_[g].y + 1) * s + 1 + gaps_[g].x0, 2, gaps_[g].x1 - gaps_[g].x0 + 1);
  }
  if (++stamp_ == 0) {  // every 2^32 frames: no term is of this frame
    std::fill(terms_.begin(), terms_.end(), 0);
    stamp_ = 1;
  }
  win_x0_ = bx0, win_y0_ = by0, win_x1_ = bx1, win_y1_ = by1;
  {  // a mixture's colour is on its line within 4 sigma of the pixel noise in each of Y, U, V
    const double sp = 4 * 2 * std::max(screen_.noise, 1.0);  // pixel noise: twice a block mean's
    line_r2_ = static_cast<std::int64_t>(std::ceil(3 * sp * sp));
  }
  std::uint8_t* m = out.mask.data.data();
  const std::uint8_t* cls = tmp_.data();  // the blocks' classes (classify_blocks())
  const int w = w_, h = h_;
  int area = 0, px0 = w, px1 = -1, py0 = h, py1 = -1;
  const bool fill8 = !have_ignore_;
  if (opt_.mix_person) make_along(bx0, by0, bx1, by1);
  auto mixed8 = [&](int bx, int by) {  // any of blocks bx .. bx + 7 mixed_block()
    for (int i = 0; i < 8; ++i)
      if (mixed_block(bx + i, by)) return true;
    return false;
  };
  auto kept8 = [](const std::uint8_t* q) {  // q[-1 .. 8] all kept (non-zero)
    return has_no_zero(load8(q - 1)) && has_no_zero(load8(q)) && has_no_zero(load8(q + 1));
  };
  Neighbours nb;
  for (int by = by0; by <= by1; ++by) {
    const std::uint8_t* r0 = km + static_cast<std::size_t>(by) * s;  // row above (padded)
    const std::uint8_t* r1 = r0 + s;
    const std::uint8_t* r2 = r1 + s;
    const int y0 = 2 * by, y1 = std::min(y0 + 1, h - 1);
    for (int bx = bx0; bx <= bx1; ++bx) {
      const int c = bx + 1;
      // Eight blocks at once where none of them nor a neighbour is kept (columns c - 1 .. c + 8).
      if (bx + 7 <= bx1 && (load8(r0 + c - 1) | load8(r0 + c + 1) | load8(r1 + c - 1) | load8(r1 + c + 1) |
                            load8(r2 + c - 1) | load8(r2 + c + 1)) == 0) {
        bx += 7;
        continue;
      }
      // Eight inner blocks at once (what the per-block test below fills unseen): kept, with all their
      // neighbours kept, and sure person.
      if (fill8 && bx + 7 <= bx1 && 2 * bx + 16 <= w && y0 + 1 < h &&
          load8(cls + static_cast<std::size_t>(by + 1) * s + 1 + bx) == 2 * kOnes &&
          kept8(r0 + c) && kept8(r1 + c) && kept8(r2 + c) && !(opt_.mix_person && mixed8(bx, by))) {
        std::memset(m + static_cast<std::size_t>(y0) * w + 2 * bx, 255, 16);
        std::memset(m + static_cast<std::size_t>(y0 + 1) * w + 2 * bx, 255, 16);
        area += 32;
        px0 = std::min(px0, 2 * bx), px1 = std::max(px1, 2 * bx + 15), py0 = std::min(py0, y0), py1 = std::max(py1, y0 + 1);
        bx += 7;
        continue;
      }
      const int self = r1[c];  // 1 kept run, 2 filled hole (3: kept run of sure background, set below)
      const int n = (r0[c - 1] != 0) + (r0[c] != 0) + (r0[c + 1] != 0) + (r1[c - 1] != 0) + (r1[c + 1] != 0) +
                    (r2[c - 1] != 0) + (r2[c] != 0) + (r2[c + 1] != 0);
      if (!self && n == 0) continue;
      const int x0 = 2 * bx, x1 = std::min(x0 + 1, w - 1);
      // Filled without a look at its pixels: a kept block inside the component that is sure
      // person or a filled hole. Uncertain blocks (a blurred band) are decided per pixel
      // wherever they are, and so are sure-background blocks the 3x3 majority kept: a gap of a
      // block or two between the person and something beside them (a chair a few pixels
      // away) is screen, not a bridge.
      const int cb = cls[static_cast<std::size_t>(by + 1) * s + 1 + bx];
      const bool inner = self && n == 8 && (cb == 2 || (cb == 0 && self == 2)) && !(cb == 2 && opt_.mix_person && mixed_block(bx, by));
      if (self == 1 && cb == 0) km[static_cast<std::size_t>(by + 1) * s + c] = 3;  // for connected()'s hole fill
      if (have_ignore_ && ignore_[static_cast<std::size_t>(by) * cw_ + bx]) continue;  // never the person
      if (!inner) {  // neighbours() on the first pixel that needs them (BGR: an uncertain one)
        nb.bx = bx, nb.by = by, nb.n = -1, nb.bi = plane_index(bx, by), nb.bo = static_cast<std::size_t>(by) * cw_ + bx;
        nb.mix_done = nb.flat_done = false;  // flat_test(), then mix_ends(), on the first pixel that needs them
        nb.ramp = -1;
      }
      bool any = false;
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x) {
          if (!inner && pixel_class(f, x, y, nb) == 0) continue;
          m[static_cast<std::size_t>(y) * w + x] = 255;
          ++area;
          any = true;
          if (y1 == y0 && x1 == x0) break;
        }
      if (any) {
        px0 = std::min(px0, x0), px1 = std::max(px1, x1), py0 = std::min(py0, y0), py1 = std::max(py1, y1);
      }
    }
  }
  if (area) area = connected(m, px0, py0, px1, py1);
  out.area = area;
  out.box = area ? Rect{px0, py0, px1 - px0 + 1, py1 - py0 + 1} : Rect{};
  if (area) {  // the block box can be a pixel wider than the mask: tighten it
    auto col_empty = [&](int x) {
      for (int y = out.box.y; y < out.box.y + out.box.height; ++y)
        if (m[static_cast<std::size_t>(y) * w + x]) return false;
      return true;
    };
    auto row_empty = [&](int y) {
      const std::uint8_t* r = m + static_cast<std::size_t>(y) * w + out.box.x;
      for (int x = 0; x < out.box.width; ++x)
        if (r[x]) return false;
      return true;
    };
    while (out.box.width > 1 && col_empty(out.box.x)) ++out.box.x, --out.box.width;
    while (out.box.width > 1 && col_empty(out.box.x + out.box.width - 1)) --out.box.width;
    while (out.box.height > 1 && row_empty(out.box.y)) ++out.box.y, --out.box.height;
    while (out.box.height > 1 && row_empty(out.box.y + out.box.height - 1)) --out.box.height;
  }
}

// The person is one piece at full resolution: the blocks' components (2x2 blocks, after the 3x3
// majority) join what a few pixels of screen separate (a chair beside the leg). Of the refined
// mask inside [x0, x1] x [y0, y1], only its largest 8-connected piece is kept, and its holes of
// at most max_hole_pixels are filled at this resolution too, where the blocks were a filled hole
// or kept screen (the majority shrinks a hole's corners, which are then decided per pixel); the
// box is narrowed to the piece. Returns its area. Uses tmp_ and the label buffers, which refine() is done with (not
// fg_, the kept blocks).
int Segmenter::connected(std::uint8_t* m, int& x0, int& y0, int& x1, int& y1) noexcept {
  const int s = stride_, w = w_;
  std::uint8_t* g = tmp_.data();
  for (int y = y0; y <= y1; ++y) {
    const std::uint8_t* r = m + static_cast<std::size_t>(y) * w;
    std::uint8_t* o = g + static_cast<std::size_t>(y + 1) * s + 1;
    int x = x0;
    for (; x + 8 <= x1 + 1; x += 8) store8(o + x, load8(r + x) & kOnes);  // 0/255 to 0/1
    for (; x <= x1; ++x) o[x] = r[x] & 1;
  }
  const std::int32_t nr = label(g, x0, y0, x1 + 1, y1 + 1);
  std::int32_t best = -1;
  int pieces = 0;
  for (std::int32_t i = 0; i < nr; ++i)
    if (parent_[i] == i) {
      ++pieces;
      if (best < 0 || area_[i] > area_[best]) best = i;
    }
  if (best < 0) return 0;
  if (pieces > 1)
    for (std::int32_t i = 0; i < nr; ++i)
      if (parent_[i] != best)
        std::memset(m + static_cast<std::size_t>(runs_[i].y) * w + runs_[i].x0, 0, runs_[i].x1 - runs_[i].x0 + 1);
  const int area = area_[best];
  Box b;
  const std::int32_t nk = keep(nr, best, b);
  const std::int32_t ng = holes(nk, b, opt_.max_hole_pixels);
  x0 = b.x0, y0 = b.y0, x1 = b.x1, y1 = b.y1;
  return area + fill_holes(m, ng, opt_.max_hole_pixels, fg_.data());
}

// Fills the full-resolution holes() of at most max_hole pixels into mask m; returns their area.
// With blocks (refine()'s marks in fg_), only the pixels of the blocks that were filled unseen
// before the per-pixel look at sure-background blocks: filled holes (2) and sure-background blocks
// the 3x3 majority kept (3), such as a hole's corners. (Filling every hole of the kept blocks
// also closes the screen between the legs and a prop: measured worse, see the branch's note.)
int Segmenter::fill_holes(std::uint8_t* m, std::int32_t ng, int max_hole, const std::uint8_t* blocks) noexcept {
  int filled = 0;
  for (std::int32_t g = 0; g < ng; ++g) {
    const std::int32_t root = parent_[g];
    if (border_[root] || area_[root] > max_hole) continue;
    const Run& q = gaps_[g];
    std::uint8_t* r = m + static_cast<std::size_t>(q.y) * w_;
    if (!blocks) {
      std::memset(r + q.x0, 255, q.x1 - q.x0 + 1);
      filled += q.x1 - q.x0 + 1;
      continue;
    }
    const std::uint8_t* b = blocks + static_cast<std::size_t>(q.y / 2 + 1) * stride_ + 1;
    for (int x = q.x0; x <= q.x1; ++x)
      if (b[x / 2] >= 2) r[x] = 255, ++filled;
  }
  return filled;
}

bool Segmenter::segment(const FrameView& f, Silhouette& out) noexcept {
  const bool mask_ok = out.mask.width == w_ && out.mask.height == h_ && out.mask.channels == 1 &&
                       out.mask.data.size() == static_cast<std::size_t>(w_) * h_;
  if (mask_ok && w_ > 0) clear_box(out.mask, out.box);  // zero outside out.box (Silhouette's contract)
  out.box = {};
  out.area = 0;
  out.status = SegmentStatus::WrongFrame;

  // Frame checks.
  if (w_ == 0 || f.width != w_ || f.height != h_ || !f.planes[0]) return false;
  const int cw = (w_ + 1) / 2;
  switch (f.format) {
    case PixelFormat::BGR24:
    case PixelFormat::RGB24:
      if (f.strides[0] < 3 * w_) return false;
      break;
    case PixelFormat::YUV420:
      if (f.strides[0] < w_ || !f.planes[1] || !f.planes[2] || f.strides[1] < cw ||
          f.strides[2] < cw)
        return false;
      break;
    case PixelFormat::NV12:
      if (f.strides[0] < w_ || !f.planes[1] || f.strides[1] < 2 * cw) return false;
      break;
    default:
      return false;
  }
  if (!mask_ok) {
    try {
      out.mask = Image8(w_, h_, 1, 0);  // first use of this Silhouette only
    } catch (...) {
      return false;
    }
  }
  out.status = SegmentStatus::NoPerson;

  if (opt_.legacy) {
    legacy_key(f, opt_.denoise ? tmp_.data() : fg_.data());
    if (opt_.denoise) majority(tmp_.data(), fg_.data(), 0, 0, w_, h_, 5);
    const std::int32_t nr = label(fg_.data(), 0, 0, w_, h_);
    if (nr == 0) return false;
    const std::int32_t best = choose(nr, 1);
    if (area_[best] < opt_.min_person_pixels || area_[best] <= 0) return false;
    const int kept_area = area_[best];
    Box b;
    const std::int32_t nk = keep(nr, best, b);
    const std::int32_t ng = holes(nk, b, opt_.max_hole_pixels);
    std::uint8_t* m = out.mask.data.data();
    for (std::int32_t k = 0; k < nk; ++k)
      std::memset(m + static_cast<std::size_t>(runs_[k].y) * w_ + runs_[k].x0, 255, runs_[k].x1 - runs_[k].x0 + 1);
    const int filled = fill_holes(m, ng, opt_.max_hole_pixels, nullptr);
    out.box = Rect{b.x0, b.y0, b.x1 - b.x0 + 1, b.y1 - b.y0 + 1};
    out.area = kept_area + filled;
    out.status = SegmentStatus::Person;
    return true;
  }

  CellRect roi = region();
  const bool watch = !(roi == full_region());
  coarse_samples(f, roi, watch);
  estimate_screen();
  if (plate_state_ == PlateState::Stale) plate_state_ = PlateState::InUse;  // re-checked per frame
  if (plate_ && plate_state_ == PlateState::InUse) {
    // Follow white balance and exposure: the live screen against the plate's.
    const ScreenModel& ps = plate_->screen();
    if (screen_.valid && ps.valid) {
      if (!match_plate()) {
        plate_du_ = screen_.u - ps.u, plate_dv_ = screen_.v - ps.v;
        plate_gain_ = std::clamp((std::max(ps.y - 16, 4) << 8) / std::max(screen_.y - 16, 4), 128, 512);
      }
      // More than a white-balance or exposure change: another screen colour or lighting.
      if (std::abs(plate_du_) + std::abs(plate_dv_) > 24 || plate_gain_ < 160 || plate_gain_ > 420)
        plate_state_ = PlateState::Stale;
    } else {
      plate_du_ = plate_dv_ = 0, plate_gain_ = 256;
    }
  }
  // Bad exposure: nearly all black or saturated. No screen and no plate: nothing to key on.
  const bool plate_used = plate_ && plate_state_ == PlateState::InUse;
  if (dark_share_ > 0.9 || bright_share_ > 0.5 || (!screen_.valid && !plate_used)) {
    out.status = SegmentStatus::BadFrame;
    last_box_ = {};
    return false;
  }
  bool plate = plate_used;
  long key_bg = 0, disagree = 0, unused = 0;
  classify_coarse(plate, key_bg, disagree, roi, watch);
  // Stale plate: much of what the key sees as screen, the plate says is not (the camera
  // moved, the lights changed). Reported; this frame is classified again without it.
  if (plate && key_bg > 16 && disagree * 5 > key_bg) {
    plate_state_ = PlateState::Stale;
    plate = false;
    classify_coarse(false, unused, unused, roi, watch);
  }
  if (watch) {
    const CellRect g = watch_hits(roi);
    if (!(g == roi)) extend(f, roi, g, plate), roi = g;
  }
  std::int32_t nr = 0;
  for (int pass = 0;; ++pass) {
    classify_blocks(f, roi, plate);
    const int bx0 = 2 * roi.x0, by0 = 2 * roi.y0, bx1 = std::min(2 * roi.x1 + 2, cw_), by1 = std::min(2 * roi.y1 + 2, ch_);
    if (opt_.denoise)
      majority(tmp_.data(), fg_.data(), bx0, by0, bx1, by1, 9);
    else
      for (std::size_t i = 0; i < fg_.size(); ++i) fg_[i] = tmp_[i] != 0;
    nr = label(fg_.data(), bx0, by0, bx1, by1);
    if (roi == full_region()) break;
    const CellRect g = pass < 3 ? edge_hits(roi, nr) : full_region();
    if (g == roi) break;
    extend(f, roi, g, plate);
    roi = g;
  }
  const int min_blocks = std::max(1, opt_.min_person_pixels / 4);
  std::int32_t best = nr ? choose(nr, 2) : -1;
  if (best < 0 || area_[best] < min_blocks / 2) {
    last_box_ = {};
    return false;
  }
  Box b;
  const std::int32_t nk = keep(nr, best, b);
  const int max_hole = opt_.max_hole_pixels / 4;
  const std::int32_t ng = holes(nk, b, max_hole);
  refine(f, nk, ng, max_hole, out);
  if (out.area < opt_.min_person_pixels || out.area <= 0) {
    clear_box(out.mask, out.box);
    out.area = 0, out.box = {};
    last_box_ = {};
    return false;
  }
  // A person filling the frame or touching every border cannot be matched.
  const Rect& r = out.box;
  const bool all_borders = r.x == 0 && r.y == 0 && r.x + r.width == w_ && r.y + r.height == h_;
  if (all_borders || out.area * 10 > 6 * w_ * h_) {
    clear_box(out.mask, out.box);
    out.area = 0, out.box = {};
    out.status = SegmentStatus::BadFrame;
    last_box_ = {};
    return false;
  }
  out.status = SegmentStatus::Person;
  last_box_ = out.box;
  return true;
}

Rect mask_bounds(const Image8& mask) {
  int x0 = mask.width, y0 = mask.height, x1 = -1, y1 = -1;
  for (int y = 0; y < mask.height; ++y) {
    const std::uint8_t* r = mask.row(y);
    for (int x = 0; x < mask.width; ++x)
      if (r[x]) x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
  }
  if (x1 < 0) return {};
  return {x0, y0, x1 - x0 + 1, y1 - y0 + 1};
}

double mask_iou(const Image8& a, const Image8& b) {
  long inter = 0, uni = 0;
  const std::size_t n = std::min(a.data.size(), b.data.size());
  for (std::size_t i = 0; i < n; ++i) {
    const bool x = a.data[i] != 0, y = b.data[i] != 0;
    inter += x && y;
    uni += x || y;
  }
  return uni ? static_cast<double>(inter) / static_cast<double>(uni) : 1.0;
}

}  // namespace posegraph
