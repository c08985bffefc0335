#include "algo/track/appearance.h"

#include <algorithm>
#include <cstdlib>
#include <utility>

#include "algo/vision/colour.h"

#if defined(__SSE2__) && defined(__x86_64__)
#include <emmintrin.h>
#include <tmmintrin.h>
#elif defined(__aarch64__)
#include <arm_neon.h>
#endif

namespace posegraph {
namespace {
// The facing cue is the wrongly called head samples over at least this many: a node that shows
// only one or two head samples gives that much less evidence, not a full-weight guess.
constexpr int kFacingSamples = 8;

#if defined(__SSE2__) && defined(__x86_64__)
bool cpu_has_ssse3() noexcept {
  __builtin_cpu_init();
  return __builtin_cpu_supports("ssse3");
}
#endif
}  // namespace

AppearanceModel::AppearanceModel(const Graph& g, const AppearanceOptions& opt, std::span<const std::uint8_t> heading)
    : g_(g),
      heading_(heading),
      opt_(opt),
      gw_(g.canonical().width / kColourStep),
      gh_(g.canonical().height / kColourStep),
      samples_(gw_ * gh_),
      cost_(static_cast<std::size_t>(samples_) * kAppearanceClassCount),
      valid_(static_cast<std::size_t>(samples_)),
      skin_(static_cast<std::size_t>(samples_)),
      class_lut_(16, 0),
      hist_(static_cast<std::size_t>(kAppearanceClassCount) * 3 * 256, 0),
      frame_hist_(static_cast<std::size_t>(kAppearanceClassCount) * 3 * 256, 0),
      valid_index_(static_cast<std::size_t>(samples_)),
      cost_table_(static_cast<std::size_t>(samples_) * kAppearanceClassCount),
      facing_table_(static_cast<std::size_t>(samples_) * kAppearanceClassCount),
      padded_((samples_ + 15) / 16 * 16),
      block_cost_(static_cast<std::size_t>(padded_) * kAppearanceClassCount, 0),
      block_masks_(static_cast<std::size_t>(padded_) * 3, 0) {
  for (int l = 0; l < kPartLabelCount; ++l)
    class_lut_[static_cast<std::size_t>(l)] = static_cast<std::uint8_t>(appearance_class(static_cast<PartLabel>(l)));
  opt_.tolerance = std::max(1, opt_.tolerance);
  opt_.head_weight = std::max(0, opt_.head_weight);
  // learn()'s histogram bins settle at (samples a frame) x kHistOne x 2^rate_shift: keep that
  // below 2^32.
  opt_.rate_shift = std::clamp(opt_.rate_shift, 0, 16);
  while (opt_.rate_shift > 0 &&
         (static_cast<std::uint64_t>(samples_) * kHistOne << opt_.rate_shift) >= (std::uint64_t{1} << 32))
    --opt_.rate_shift;
#if defined(__SSE2__) && defined(__x86_64__)
  ssse3_ = cpu_has_ssse3();
#endif
  reset();
}

void AppearanceModel::reset() noexcept {
  frames_ = 0;
  cls_ = {};
  std::fill(hist_.begin(), hist_.end(), 0u);
}

void AppearanceModel::prepare(std::span<const std::uint8_t> samples) noexcept {
  valid_count_ = 0;
  if (samples.size() < static_cast<std::size_t>(4 * samples_)) {
    std::fill(valid_.begin(), valid_.end(), std::uint8_t{0});
    std::fill(block_masks_.begin(), block_masks_.end(), std::uint8_t{0});
    return;
  }
  // The face is skin: it is costed against the hands and forearms, whose colour is learned
  // whichever way the person faces (learn()), never from pixels only a heading calls face.
  std::array<const ClassStat*, kAppearanceClassCount> ref{};
  for (int c = 0; c < kAppearanceClassCount; ++c) ref[static_cast<std::size_t>(c)] = &cls_[static_cast<std::size_t>(c)];
  ref[static_cast<std::size_t>(AppearanceClass::Face)] = &cls_[static_cast<std::size_t>(AppearanceClass::Skin)];
  const ClassStat& hair = cls_[static_cast<std::size_t>(AppearanceClass::Hair)];
  const ClassStat& skin_ref = *ref[static_cast<std::size_t>(AppearanceClass::Face)];
  facing_ = opt_.facing_weight > 0 && hair.frames > 0 && skin_ref.frames > 0;
  for (int s = 0; s < samples_; ++s) {
    const std::uint8_t* x = samples.data() + 4 * s;
    valid_[static_cast<std::size_t>(s)] = x[3];
    std::uint8_t* cost = cost_.data() + static_cast<std::size_t>(s) * kAppearanceClassCount;
    cost[0] = 0;
    int best_class = 0, best_d = 0;
    for (int c = 1; c < kAppearanceClassCount; ++c) {
      const ClassStat& st = *ref[static_cast<std::size_t>(c)];
      if (st.frames == 0) {
        cost[c] = 128;  // never seen: neutral
        continue;
      }
      const int d = std::abs((x[0] << 8) - st.mean[0]) / 2 + std::abs((x[1] << 8) - st.mean[1]) +
                    std::abs((x[2] << 8) - st.mean[2]);
      if (best_class == 0 || d < best_d) best_class = c, best_d = d;
      cost[c] = static_cast<std::uint8_t>(std::min(255, (d * 255 / opt_.tolerance) >> 8));
    }
    // The facing cue calls a sample skin or hair only when that is the learned colour nearest to
    // it (a sample nearer the shirt or the trousers says nothing about which way the head faces).
    if (facing_) {
      const auto bc = static_cast<AppearanceClass>(best_class);
      skin_[static_cast<std::size_t>(s)] = bc == AppearanceClass::Face || bc == AppearanceClass::Skin ? 1
                                           : bc == AppearanceClass::Hair                            ? 0
                                                                                                    : 2;
    }
    // excess_cost: the evidence against a label is how much worse its class explains the sample
    // than the class that explains it best.
    if (opt_.excess_cost) {
      int best = 255;
      for (int c = 1; c < kAppearanceClassCount; ++c) best = std::min<int>(best, cost[c]);
      for (int c = 1; c < kAppearanceClassCount; ++c) cost[c] = static_cast<std::uint8_t>(cost[c] - best);
    }
  }
  // The terms penalty() adds for a covered sample under each class (class 0: no label, none).
  const int face_c = static_cast<int>(AppearanceClass::Face), hair_c = static_cast<int>(AppearanceClass::Hair);
  for (int s = 0; s < samples_; ++s) {
    if (!valid_[static_cast<std::size_t>(s)]) continue;
    const std::size_t row = static_cast<std::size_t>(valid_count_) * kAppearanceClassCount;
    valid_index_[static_cast<std::size_t>(valid_count_++)] = static_cast<std::uint32_t>(s);
    const std::uint8_t* cost = cost_.data() + static_cast<std::size_t>(s) * kAppearanceClassCount;
    cost_table_[row] = 0;
    facing_table_[row] = 0;
    for (int c = 1; c < kAppearanceClassCount; ++c) {
      const bool is_head = c == face_c || c == hair_c;
      const std::uint32_t w = static_cast<std::uint32_t>(is_head ? opt_.head_weight : 1);
      cost_table_[row + static_cast<std::size_t>(c)] = (std::uint64_t{w} << 32) | (w * cost[c]);
      // Only samples called skin or hair count (skin_ 2: nearest some other class).
      const bool called = is_head && skin_[static_cast<std::size_t>(s)] != 2;
      const bool wrong = called && skin_[static_cast<std::size_t>(s)] != (c == face_c);
      facing_table_[row + static_cast<std::size_t>(c)] = (called ? 1u : 0u) | (wrong ? std::uint64_t{1} << 32 : 0u);
    }
  }
  // The same terms by class and sample for penalty()'s vector form (zero where not covered):
  // costs, and 0xff masks of covered samples and of those called hair and called skin.
  const std::size_t pad = static_cast<std::size_t>(padded_);
  for (int s = 0; s < samples_; ++s) {
    const bool covered = valid_[static_cast<std::size_t>(s)] != 0;
    const std::uint8_t* cost = cost_.data() + static_cast<std::size_t>(s) * kAppearanceClassCount;
    for (int c = 1; c < kAppearanceClassCount; ++c)
      block_cost_[static_cast<std::size_t>(c) * pad + static_cast<std::size_t>(s)] = covered ? cost[c] : 0;
    const std::uint8_t skin = skin_[static_cast<std::size_t>(s)];
    block_masks_[static_cast<std::size_t>(s)] = covered ? 0xff : 0;
    block_masks_[pad + static_cast<std::size_t>(s)] = covered && skin == 0 ? 0xff : 0;
    block_masks_[2 * pad + static_cast<std::size_t>(s)] = covered && skin == 1 ? 0xff : 0;
  }
}

Score AppearanceModel::finish(std::uint64_t terms, std::uint64_t facing) const noexcept {
  const std::int32_t sum = static_cast<std::int32_t>(terms & 0xffffffffu), n = static_cast<std::int32_t>(terms >> 32);
  const std::int32_t head = static_cast<std::int32_t>(facing & 0xffffffffu), wrong = static_cast<std::int32_t>(facing >> 32);
  if (n == 0) return 0;
  const std::int64_t mean_q15 = static_cast<std::int64_t>(sum) * kScoreOne / (255 * n);
  // Head samples the node lacks below the floor count absent_head wrong each (only with the cue live).
  const std::int64_t missing = facing_ ? std::max(0, kFacingSamples - head) : 0;
  const std::int64_t facing_q15 =
      (static_cast<std::int64_t>(wrong) * kScoreOne + missing * opt_.absent_head) / std::max(head, kFacingSamples);
  return static_cast<Score>((mean_q15 * opt_.weight + facing_q15 * opt_.facing_weight) >> 15);
}

// The vector forms' sums as the per-sample tables pack them: weight x cost in the low word, the
// weights above (head samples count head_weight times); then finish().
Score AppearanceModel::finish_counts(std::uint64_t body, std::uint64_t head, std::uint64_t n_all,
                                     std::uint64_t n_head, std::uint64_t called, std::uint64_t wrong) const noexcept {
  const std::uint64_t w = static_cast<std::uint64_t>(opt_.head_weight);
  const std::uint64_t sum = body + w * head, n = n_all - n_head + w * n_head;
  return finish(sum + (n << 32), facing_ ? called + (wrong << 32) : 0);
}

#if (defined(__SSE2__) && defined(__x86_64__)) || defined(__aarch64__)
namespace {
constexpr bool every_label_has_a_class() {
  for (int l = 1; l < kPartLabelCount; ++l)
    if (appearance_class(static_cast<PartLabel>(l)) == AppearanceClass::None) return false;
  return true;
}
static_assert(every_label_has_a_class(), "penalty() counts the labels 1 to kPartLabelCount - 1 as classed");
}  // namespace
#endif

#if defined(__SSE2__) && defined(__x86_64__)
// 16 samples at a time, in two forms that differ only in how each sample's class and cost are
// found: SSE2 compares the labels with each label value; SSSE3 (chosen at run time where the CPU
// has it) looks the class up with one pshufb and compares with the seven classes. Both pick the
// class's cost into a head or a body vector (summed by psadbw), and the label masks count the
// covered, head, called-head and wrongly called samples (byte counters, folded into 64-bit sums
// every 128 blocks). The same integers as penalty_scalar(): the same sums, then finish().
namespace {
// Block blk's 16 labels, one a byte (the even sample in the low half of the node's byte).
inline __m128i block_labels(const std::uint8_t* parts, int blk, int bytes) noexcept {
  __m128i p;
  if (8 * blk + 8 <= bytes) {
    p = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(parts + 8 * blk));
  } else {  // the node's last bytes: no reading past them
    alignas(16) std::uint8_t tail[16] = {};
    std::copy(parts + 8 * blk, parts + bytes, tail);
    p = _mm_load_si128(reinterpret_cast<const __m128i*>(tail));
  }
  const __m128i nib = _mm_set1_epi8(0x0f);
  return _mm_unpacklo_epi8(_mm_and_si128(p, nib), _mm_and_si128(_mm_srli_epi16(p, 4), nib));
}

inline std::uint64_t total_epi64(__m128i v) noexcept {
  return static_cast<std::uint64_t>(_mm_cvtsi128_si64(v)) +
         static_cast<std::uint64_t>(_mm_cvtsi128_si64(_mm_unpackhi_epi64(v, v)));
}

// What the blocks add up, given each block's classed samples (any), face and hair masks and the
// costs picked for head and body samples.
struct BlockSums {
  __m128i zero = _mm_setzero_si128();
  __m128i body = zero, headc = zero;                            // psadbw sums of the costs
  __m128i n8 = zero, h8 = zero, called8 = zero, wrong8 = zero;  // byte counters
  std::uint64_t n_all = 0, n_head = 0, called = 0, wrong = 0;

  void fold(__m128i& c8, std::uint64_t& sum) noexcept {
    sum += total_epi64(_mm_sad_epu8(c8, zero));
    c8 = zero;
  }
  // masks: the model's block_masks_ at this block (covered, called hair, called skin, pad apart).
  void add(int blk, int blocks, const std::uint8_t* masks, std::size_t pad, bool facing, __m128i any, __m128i face,
           __m128i hair, __m128i sel_body, __m128i sel_head) noexcept {
    body = _mm_add_epi64(body, _mm_sad_epu8(sel_body, zero));
    headc = _mm_add_epi64(headc, _mm_sad_epu8(sel_head, zero));
    const __m128i covered = _mm_loadu_si128(reinterpret_cast<const __m128i*>(masks));
    const __m128i head = _mm_or_si128(face, hair);
    n8 = _mm_sub_epi8(n8, _mm_and_si128(any, covered));
    h8 = _mm_sub_epi8(h8, _mm_and_si128(head, covered));
    if (facing) {
      const __m128i ch = _mm_loadu_si128(reinterpret_cast<const __m128i*>(masks + pad));
      const __m128i cs = _mm_loadu_si128(reinterpret_cast<const __m128i*>(masks + 2 * pad));
      called8 = _mm_sub_epi8(called8, _mm_and_si128(head, _mm_or_si128(ch, cs)));
      wrong8 = _mm_sub_epi8(wrong8, _mm_or_si128(_mm_and_si128(face, ch), _mm_and_si128(hair, cs)));
    }
    if ((blk & 127) == 127 || blk + 1 == blocks) {
      fold(n8, n_all), fold(h8, n_head), fold(called8, called), fold(wrong8, wrong);
    }
  }
};
}  // namespace

const char* AppearanceModel::penalty_form() noexcept {
  static const bool ssse3 = cpu_has_ssse3();
  return ssse3 ? "ssse3" : "sse2";
}

Score AppearanceModel::penalty(int node) const noexcept { return ssse3_ ? penalty_ssse3(node) : penalty_sse2(node); }

Score AppearanceModel::penalty_sse2(int node) const noexcept {
  const std::uint8_t* parts = g_.parts(node);
  if (!parts) return 0;
  const std::size_t pad = static_cast<std::size_t>(padded_);
  const int blocks = padded_ / 16, bytes = g_.parts_stride();
  const __m128i zero = _mm_setzero_si128();
  BlockSums sums;
  for (int blk = 0; blk < blocks; ++blk) {
    const __m128i labels = block_labels(parts, blk, bytes);
    const std::size_t at = static_cast<std::size_t>(16 * blk);
    // Labels with a class: 1 to kPartLabelCount - 1.
    const __m128i any = _mm_andnot_si128(_mm_cmpeq_epi8(labels, zero),
                                         _mm_cmplt_epi8(labels, _mm_set1_epi8(static_cast<char>(kPartLabelCount))));
    __m128i sel_body = zero, sel_head = zero, face = zero, hair = zero;
    [&]<std::size_t... L>(std::index_sequence<L...>) {
      auto one = [&]<int label>(std::integral_constant<int, label>) {
        constexpr AppearanceClass c = appearance_class(static_cast<PartLabel>(label));
        if constexpr (c != AppearanceClass::None) {
          const __m128i eq = _mm_cmpeq_epi8(labels, _mm_set1_epi8(static_cast<char>(label)));
          const __m128i cost = _mm_and_si128(eq, _mm_loadu_si128(reinterpret_cast<const __m128i*>(
                                                      block_cost_.data() + static_cast<std::size_t>(c) * pad + at)));
          if constexpr (c == AppearanceClass::Face) face = _mm_or_si128(face, eq);
          if constexpr (c == AppearanceClass::Hair) hair = _mm_or_si128(hair, eq);
          if constexpr (c == AppearanceClass::Face || c == AppearanceClass::Hair) sel_head = _mm_or_si128(sel_head, cost);
          else sel_body = _mm_or_si128(sel_body, cost);
        }
      };
      (one(std::integral_constant<int, static_cast<int>(L)>{}), ...);
    }(std::make_index_sequence<kPartLabelCount>{});
    sums.add(blk, blocks, block_masks_.data() + at, pad, facing_, any, face, hair, sel_body, sel_head);
  }
  return finish_counts(total_epi64(sums.body), total_epi64(sums.headc), sums.n_all, sums.n_head, sums.called,
                       sums.wrong);
}

__attribute__((target("ssse3"))) Score AppearanceModel::penalty_ssse3(int node) const noexcept {
  const std::uint8_t* parts = g_.parts(node);
  if (!parts) return 0;
  const std::size_t pad = static_cast<std::size_t>(padded_);
  const int blocks = padded_ / 16, bytes = g_.parts_stride();
  const __m128i zero = _mm_setzero_si128();
  const __m128i lut = _mm_loadu_si128(reinterpret_cast<const __m128i*>(class_lut_.data()));
  BlockSums sums;
  for (int blk = 0; blk < blocks; ++blk) {
    // Labels are 0..15, so pshufb's index is the label itself.
    const __m128i cls = _mm_shuffle_epi8(lut, block_labels(parts, blk, bytes));
    const std::size_t at = static_cast<std::size_t>(16 * blk);
    __m128i sel_body = zero, sel_head = zero, face = zero, hair = zero;
    [&]<std::size_t... C>(std::index_sequence<C...>) {
      auto one = [&]<int c>(std::integral_constant<int, c>) {
        if constexpr (c != 0) {
          const __m128i eq = _mm_cmpeq_epi8(cls, _mm_set1_epi8(static_cast<char>(c)));
          const __m128i cost = _mm_and_si128(eq, _mm_loadu_si128(reinterpret_cast<const __m128i*>(
                                                      block_cost_.data() + static_cast<std::size_t>(c) * pad + at)));
          constexpr auto k = static_cast<AppearanceClass>(c);
          if constexpr (k == AppearanceClass::Face) face = eq;
          if constexpr (k == AppearanceClass::Hair) hair = eq;
          if constexpr (k == AppearanceClass::Face || k == AppearanceClass::Hair) sel_head = _mm_or_si128(sel_head, cost);
          else sel_body = _mm_or_si128(sel_body, cost);
        }
      };
      (one(std::integral_constant<int, static_cast<int>(C)>{}), ...);
    }(std::make_index_sequence<kAppearanceClassCount>{});
    const __m128i any = _mm_xor_si128(_mm_cmpeq_epi8(cls, zero), _mm_set1_epi8(-1));
    sums.add(blk, blocks, block_masks_.data() + at, pad, facing_, any, face, hair, sel_body, sel_head);
  }
  return finish_counts(total_epi64(sums.body), total_epi64(sums.headc), sums.n_all, sums.n_head, sums.called,
                       sums.wrong);
}
#elif defined(__aarch64__)
// NEON, 16 samples at a time: one table look-up gives each label's class, two more (over the
// block's costs by class) each sample's cost, the head and body costs are added pairwise into 16-bit lanes,
// and byte counters count the covered, head, called-head and wrongly called samples (both
// folded every 128 blocks: 128 x 2 x 255 and 128 fit). The same integers as penalty_scalar():
// the same sums, then finish().
const char* AppearanceModel::penalty_form() noexcept { return "neon"; }

Score AppearanceModel::penalty(int node) const noexcept {
  const std::uint8_t* parts = g_.parts(node);
  if (!parts) return 0;
  const std::size_t pad = static_cast<std::size_t>(padded_);
  const int blocks = padded_ / 16, bytes = g_.parts_stride();
  static_assert(kAppearanceClassCount == 8, "penalty() looks the costs up in two tables of four classes");
  const uint8x16_t lut = vld1q_u8(class_lut_.data()), zero = vdupq_n_u8(0);
  static constexpr std::uint8_t kLanes[16] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15};
  const uint8x16_t lane = vld1q_u8(kLanes);
  const uint8x16_t face_c = vdupq_n_u8(static_cast<std::uint8_t>(AppearanceClass::Face));
  const uint8x16_t hair_c = vdupq_n_u8(static_cast<std::uint8_t>(AppearanceClass::Hair));
  uint16x8_t body16 = vdupq_n_u16(0), head16 = vdupq_n_u16(0);  // pairwise sums of the costs
  uint8x16_t n8 = zero, h8 = zero, called8 = zero, wrong8 = zero;  // byte counters (0xff = -1)
  std::uint64_t body = 0, headc = 0, n_all = 0, n_head = 0, called = 0, wrong = 0;
  for (int blk = 0; blk < blocks; ++blk) {
    uint8x8_t p;
    if (8 * blk + 8 <= bytes) {
      p = vld1_u8(parts + 8 * blk);
    } else {  // the node's last bytes: no reading past them
      std::uint8_t tail[8] = {};
      std::copy(parts + 8 * blk, parts + bytes, tail);
      p = vld1_u8(tail);
    }
    // The even sample in the low half of the byte.
    const uint8x8_t lo = vand_u8(p, vdup_n_u8(0x0f)), hi = vshr_n_u8(p, 4);
    const uint8x16_t cls = vqtbl1q_u8(lut, vcombine_u8(vzip1_u8(lo, hi), vzip2_u8(lo, hi)));
    const std::size_t at = static_cast<std::size_t>(16 * blk);
    // Each sample's cost under its class: the block's eight class rows are two 64-byte tables,
    // looked up at class x 16 + lane (an index past a table gives 0; class 0 costs nothing).
    const std::uint8_t* bc = block_cost_.data() + at;
    const uint8x16x4_t rows0 = {{zero, vld1q_u8(bc + pad), vld1q_u8(bc + 2 * pad), vld1q_u8(bc + 3 * pad)}};
    const uint8x16x4_t rows4 = {{vld1q_u8(bc + 4 * pad), vld1q_u8(bc + 5 * pad), vld1q_u8(bc + 6 * pad), vld1q_u8(bc + 7 * pad)}};
    const uint8x16_t idx = vorrq_u8(vshlq_n_u8(cls, 4), lane);
    const uint8x16_t cost = vorrq_u8(vqtbl4q_u8(rows0, idx), vqtbl4q_u8(rows4, vsubq_u8(idx, vdupq_n_u8(64))));
    const uint8x16_t face = vceqq_u8(cls, face_c), hair = vceqq_u8(cls, hair_c), head = vorrq_u8(face, hair);
    head16 = vpadalq_u8(head16, vandq_u8(cost, head));
    body16 = vpadalq_u8(body16, vbicq_u8(cost, head));
    const uint8x16_t covered = vld1q_u8(block_masks_.data() + at);
    n8 = vsubq_u8(n8, vandq_u8(vtstq_u8(cls, cls), covered));
    h8 = vsubq_u8(h8, vandq_u8(head, covered));
    if (facing_) {
      const uint8x16_t ch = vld1q_u8(block_masks_.data() + pad + at), cs = vld1q_u8(block_masks_.data() + 2 * pad + at);
      called8 = vsubq_u8(called8, vandq_u8(head, vorrq_u8(ch, cs)));
      wrong8 = vsubq_u8(wrong8, vorrq_u8(vandq_u8(face, ch), vandq_u8(hair, cs)));
    }
    if ((blk & 127) == 127 || blk + 1 == blocks) {
      body += vaddlvq_u16(body16), headc += vaddlvq_u16(head16);
      n_all += vaddlvq_u8(n8), n_head += vaddlvq_u8(h8), called += vaddlvq_u8(called8), wrong += vaddlvq_u8(wrong8);
      body16 = head16 = vdupq_n_u16(0);
      n8 = h8 = called8 = wrong8 = zero;
    }
  }
  return finish_counts(body, headc, n_all, n_head, called, wrong);
}
#else
const char* AppearanceModel::penalty_form() noexcept { return "scalar"; }

Score AppearanceModel::penalty(int node) const noexcept { return penalty_scalar(node); }
#endif

Score AppearanceModel::penalty_scalar(int node) const noexcept {
  const std::uint8_t* parts = g_.parts(node);
  if (!parts) return 0;
  // Per covered sample, the node's label there picks the prepared terms of its class (labels
  // 4 bits a sample, the even sample in the low half of the byte).
  std::uint64_t terms = 0;
  std::uint64_t facing = 0;
  const std::uint32_t* index = valid_index_.data();
  const std::uint64_t* cost = cost_table_.data();
  for (int k = 0; k < valid_count_; ++k, cost += kAppearanceClassCount) {
    const std::uint32_t s = index[k];
    const int label = (parts[s >> 1] >> ((s & 1) << 2)) & 15;
    terms += cost[class_lut_[static_cast<std::size_t>(label)]];
  }
  if (facing_) {
    const std::uint64_t* f = facing_table_.data();
    for (int k = 0; k < valid_count_; ++k, f += kAppearanceClassCount) {
      const std::uint32_t s = index[k];
      facing += f[class_lut_[static_cast<std::size_t>((parts[s >> 1] >> ((s & 1) << 2)) & 15)]];
    }
  }
  return finish(terms, facing);
}

void AppearanceModel::learn(int node, std::span<const std::uint8_t> samples) noexcept {
  if (!g_.has_parts() || samples.size() < static_cast<std::size_t>(4 * samples_)) return;
  const std::uint8_t* a = g_.parts(node);
  const int twin = static_cast<int>(g_.mirror_twin(node));
  const std::uint8_t* b = g_.parts(twin);
  // Hair is learned only where a posture and its twin facing the other way both show hair (the
  // top of the head); a twin that does not face the other way cannot tell which it is.
  const bool opposite = !heading_.empty() && HeadingCost::flipped(heading_[static_cast<std::size_t>(node)],
                                                                  heading_[static_cast<std::size_t>(twin)]);
  std::fill(frame_hist_.begin(), frame_hist_.end(), std::uint16_t{0});
  std::array<std::int32_t, kAppearanceClassCount> count{};
  for (int s = 0; s < samples_; ++s) {
    const std::uint8_t* x = samples.data() + 4 * s;
    if (!x[3]) continue;
    const int sh = s & 1 ? 4 : 0;
    const int ca = class_lut_[static_cast<std::size_t>((a[s / 2] >> sh) & 15)];
    const int cb = class_lut_[static_cast<std::size_t>((b[s / 2] >> sh) & 15)];
    if (ca == 0 || ca != cb || ca == static_cast<int>(AppearanceClass::Face)) continue;
    if (ca == static_cast<int>(AppearanceClass::Hair) && !opposite) continue;
    for (int k = 0; k < 3; ++k) ++frame_hist_[(static_cast<std::size_t>(3 * ca + k) << 8) + x[k]];
    ++count[static_cast<std::size_t>(ca)];
  }
  // Per class seen in the frame: the older samples forgotten (after the warm-up), the frame's
  // added, and the mean set to each channel's median.
  for (int c = 1; c < kAppearanceClassCount; ++c) {
    if (count[static_cast<std::size_t>(c)] == 0) continue;
    ClassStat& st = cls_[static_cast<std::size_t>(c)];
    for (int k = 0; k < 3; ++k) {
      const std::size_t base = static_cast<std::size_t>(3 * c + k) << 8;
      std::uint32_t* h = hist_.data() + base;
      const std::uint16_t* f = frame_hist_.data() + base;
      std::uint64_t total = 0;
      for (int v = 0; v < 256; ++v) {
        if (st.frames >= opt_.warmup) h[v] -= h[v] >> opt_.rate_shift;
        h[v] += kHistOne * f[v];
        total += h[v];
      }
      int level = 0;
      for (std::uint64_t below = 0; level < 255; ++level) {
        below += h[level];
        if (2 * below > total) break;
      }
      st.mean[k] = level << 8;
    }
    ++st.frames;
  }
  ++frames_;
}

}  // namespace posegraph
