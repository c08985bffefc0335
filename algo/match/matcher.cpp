#include "algo/match/matcher.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>

#include "algo/match/dot_kernels.h"

namespace posegraph {

double ncc_reference(std::span<const float> a, std::span<const float> b) {
  const std::size_t n = std::min(a.size(), b.size());
  if (n == 0) return 0;
  double ma = 0, mb = 0;
  for (std::size_t i = 0; i < n; ++i) ma += a[i], mb += b[i];
  ma /= static_cast<double>(n), mb /= static_cast<double>(n);
  double sab = 0, saa = 0, sbb = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const double da = a[i] - ma, db = b[i] - mb;
    sab += da * db, saa += da * da, sbb += db * db;
  }
  return (saa > 0 && sbb > 0) ? sab / std::sqrt(saa * sbb) : 0.0;
}

std::uint32_t dot_u8_scalar(const std::uint8_t* a, const std::uint8_t* b, int n) noexcept {
  // 16-bit products summed in 32 bits: n * 255^2 < 2^32 for n < 66,000 pixels.
  std::uint32_t s = 0;
  for (int i = 0; i < n; ++i) s += static_cast<std::uint32_t>(a[i]) * b[i];
  return s;
}

std::uint64_t dot_u16_scalar(const std::uint16_t* a, const std::uint16_t* b, int n) noexcept {
  // Each product fits in 32 bits (65535^2 < 2^32); the sum is kept in 64.
  std::uint64_t s = 0;
  for (int k = 0; k < n; ++k) s += static_cast<std::uint32_t>(a[k]) * b[k];
  return s;
}

// ---- Kernel table and selection --------------------------------------------------------------

namespace {

bool always() noexcept {
  return true;
}

struct KernelEntry {
  MatcherKernel kernel;
  bool (*supported)() noexcept;
};

// Reference first, then in increasing order of preference.
constexpr KernelEntry kKernels[] = {
    {{"scalar", &dot_u8_scalar, &dot_u16_scalar, &dot_u16_scalar}, &always},
#if POSEGRAPH_KERNELS_X86
    {{"sse2", &kernels::dot_u8_sse2, &kernels::dot_u16_sse2, &kernels::dot_coarse_sse2}, &always},
    {{"avx2", &kernels::dot_u8_avx2, &kernels::dot_u16_avx2, &kernels::dot_coarse_avx2}, &kernels::cpu_has_avx2},
#endif
#if POSEGRAPH_KERNELS_NEON
    {{"neon", &kernels::dot_u8_neon, &kernels::dot_u16_neon, &kernels::dot_coarse_neon}, &kernels::cpu_has_neon},
#endif
#if POSEGRAPH_KERNELS_NEON_DOTPROD
    {{"neon_dotprod", &kernels::dot_u8_neon_dotprod, &kernels::dot_u16_neon, &kernels::dot_coarse_neon}, &always},
#endif
};

// What this CPU runs, probed once.
const std::vector<const MatcherKernel*>& usable_kernels() {
  static const std::vector<const MatcherKernel*> v = [] {
    std::vector<const MatcherKernel*> r;
    for (const KernelEntry& e : kKernels)
      if (e.supported()) r.push_back(&e.kernel);
    return r;
  }();
  return v;
}

const MatcherKernel* find_usable(std::string_view name) noexcept {
  for (const MatcherKernel* k : usable_kernels())
    if (name == k->name) return k;
  return nullptr;
}

std::atomic<const MatcherKernel*>& active_kernel() {
  static std::atomic<const MatcherKernel*> active{[] {
    if (const char* e = std::getenv("POSEGRAPH_MATCHER_KERNEL"); e && *e)
      if (const MatcherKernel* k = find_usable(e)) return k;
    return usable_kernels().back();
  }()};
  return active;
}

}  // namespace

std::vector<std::string_view> available_matcher_kernels() {
  std::vector<std::string_view> names;
  for (const MatcherKernel* k : usable_kernels()) names.emplace_back(k->name);
  return names;
}

const MatcherKernel* find_matcher_kernel(std::string_view name) noexcept {
  return find_usable(name);
}

const MatcherKernel& matcher_kernel() noexcept {
  return *active_kernel().load(std::memory_order_acquire);
}

const char* matcher_kernel_name() noexcept {
  return matcher_kernel().name;
}

bool set_matcher_kernel(std::string_view name) noexcept {
  const MatcherKernel* k = find_usable(name);
  if (!k) return false;
  active_kernel().store(k, std::memory_order_release);
  return true;
}

std::uint32_t dot_u8(const std::uint8_t* a, const std::uint8_t* b, int n) noexcept {
  return matcher_kernel().dot_u8(a, b, n);
}

// ---- Matcher ---------------------------------------------------------------------------------

Matcher::Matcher(const Graph& g) : Matcher(g, matcher_kernel()) {}

namespace {
// The frame's own coarse sums are 4x4 block sums of bytes, at most kCoarseMax; the nodes' are
// too when computed at load, but a version-2 file's stored sums could be anything.
bool coarse_sums_in_range(const Graph& g) noexcept {
  const std::uint16_t* c = g.node_count() > 0 ? g.coarse(0) : nullptr;
  const std::size_t n = static_cast<std::size_t>(g.node_count()) * static_cast<std::size_t>(g.coarse_count());
  std::uint16_t top = 0;
  for (std::size_t i = 0; i < n; ++i) top = std::max(top, c[i]);
  return top <= kCoarseMax;
}
// dot_coarse's x86 lanes (signed, two products a step) must not overflow between widenings.
static_assert(std::int64_t{kernels::kCoarseSteps} * 2 * kCoarseMax * kCoarseMax < (std::int64_t{1} << 31));
}  // namespace

Matcher::Matcher(const Graph& g, const MatcherKernel& kernel)
    : g_(g),
      k_(&kernel),
      coarse_in_range_(coarse_sums_in_range(g)),
      dot_coarse_(coarse_in_range_ ? kernel.dot_coarse : kernel.dot_u16),
      n_(g.canonical().pixels()),
      q_(static_cast<std::size_t>(g.image_stride()), 0),
      coarse_(static_cast<std::size_t>(g.coarse_count()), 0),
      bound_(static_cast<std::size_t>(g.node_count())) {}

void Matcher::set_input(std::span<const std::uint8_t> q) noexcept {
  std::copy_n(q.begin(), std::min<std::size_t>(q.size(), static_cast<std::size_t>(n_)), q_.begin());
  in_ = image_stats(q_.data(), g_.canonical(), coarse_.data());
}

// NCC = (n*Sab - Sa*Sb) / sqrt((n*Saa - Sa^2)(n*Sbb - Sb^2)). The numerator is exact in 64
// bits; the denominators are the integer square roots kept in NodeStats::norm. Q15 result,
// truncated towards zero: identical on every platform.
Score Matcher::finish(std::uint64_t sab, const NodeStats& b) const noexcept {
  const std::int64_t num = static_cast<std::int64_t>(n_) * static_cast<std::int64_t>(sab) -
                           static_cast<std::int64_t>(in_.sum) * static_cast<std::int64_t>(b.sum);
  const std::uint64_t den = static_cast<std::uint64_t>(in_.norm) * b.norm;
  if (den == 0) return 0;
  return static_cast<Score>((num * kScoreOne) / static_cast<std::int64_t>(den));
}

Score Matcher::score(int node) const noexcept {
  return finish(k_->dot_u8(q_.data(), g_.image(node), n_), g_.stats(node));
}

// Coarse-to-fine bound. Split both images into m-pixel blocks with sums A_k, B_k. Within a
// block, sum(a*b) = A_k*B_k/m + sum((a - mean_a)(b - mean_b)); summed over blocks, the second
// term is at most sqrt(Ra/m * Rb/m) by Cauchy-Schwarz, with Ra = m*Saa - sum A_k^2 (stored per
// node as NodeStats::residual). So Sab <= (sum_k A_k B_k + sqrt(Ra*Rb)) / m: an upper bound on
// the score from 1/16 of the work. Distance images are smooth, so the residuals are small and
// the bound is tight. Evaluated in double only to decide what to skip, with a margin of one
// score unit against rounding; the scores themselves stay integer.
double Matcher::upper_bound(int node) const noexcept {
  const NodeStats& b = g_.stats(node);
  if (in_.norm == 0 || b.norm == 0) return 0;
  const std::uint16_t* bc = g_.coarse(node);
  const std::uint64_t cd = dot_coarse_(coarse_.data(), bc, static_cast<int>(coarse_.size()));
  constexpr double m = kCoarseBlock * kCoarseBlock;
  const double sab = (static_cast<double>(cd) +
                      std::sqrt(static_cast<double>(in_.residual) * static_cast<double>(b.residual))) / m;
  const double num = n_ * sab - static_cast<double>(in_.sum) * static_cast<double>(b.sum);
  return num * kScoreOne / (static_cast<double>(in_.norm) * static_cast<double>(b.norm)) + 1.0;
}

int Matcher::score_candidates(std::span<const std::uint32_t> candidates, Score margin, std::span<Scored> out,
                              CascadeCounters* counters) noexcept {
  // Bounds first, then the candidate with the highest bound scored in full: the best so far
  // starts near the final best (the bounds are tight), so the in-order pass below rejects
  // nearly every candidate that cannot come within the margin. Rejecting against a score some
  // candidate really has is what the in-order cascade does too: the result is the same.
  const std::size_t nc = candidates.size();
  Score best = -kScoreOne - 1;
  int lead = -1;
  // The graph's images are far larger than the caches: ask for the next ones early.
  constexpr std::size_t kAhead = 4;
  const int coarse_bytes = static_cast<int>(coarse_.size() * sizeof(std::uint16_t));
  auto prefetch = [](const void* p, int bytes) {
    for (int o = 0; o < bytes; o += 64) __builtin_prefetch(static_cast<const char*>(p) + o);
  };
  if (nc > 1 && bound_.size() >= nc) {
    double top = 0;
    for (std::size_t i = 0; i < nc; ++i) {
      if (i + kAhead < nc) {
        const int ahead = static_cast<int>(candidates[i + kAhead]);
        prefetch(g_.coarse(ahead), coarse_bytes);
        prefetch(&g_.stats(ahead), static_cast<int>(sizeof(NodeStats)));
      }
      const double b = upper_bound(static_cast<int>(candidates[i]));
      bound_[i] = b;
      if (lead < 0 || b > top) top = b, lead = static_cast<int>(i);
    }
  }
  Score lead_score = 0;
  if (lead >= 0) best = lead_score = score(static_cast<int>(candidates[static_cast<std::size_t>(lead)]));
  int m = 0;
  std::uint64_t rejected = 0;
  std::size_t next = 0;  // candidates before this one have had their images asked for
  for (std::size_t i = 0; i < nc; ++i) {
    const std::uint32_t c = candidates[i];
    const int node = static_cast<int>(c);
    if (lead >= 0)
      for (next = std::max(next, i + 1); next < nc && next <= i + 2 * kAhead; ++next)
        if (bound_[next] >= static_cast<double>(best) - margin) prefetch(g_.image(static_cast<int>(candidates[next])), n_);
    Score s;
    if (static_cast<int>(i) == lead) {
      s = lead_score;
    } else {
      if ((m > 0 || lead >= 0) &&
          (lead >= 0 ? bound_[i] : upper_bound(node)) < static_cast<double>(best) - margin) {
        ++rejected;
        continue;
      }
      s = score(node);
    }
    best = std::max(best, s);
    out[static_cast<std::size_t>(m++)] = {c, s};
  }
  const int full = m;
  // Keep only those within the margin of the final best: order-independent result.
  int w = 0;
  for (int i = 0; i < m; ++i)
    if (out[static_cast<std::size_t>(i)].score >= best - margin) out[static_cast<std::size_t>(w++)] = out[static_cast<std::size_t>(i)];
  if (counters) {
    counters->candidates += candidates.size();
    counters->coarse_rejected += rejected;
    counters->full += static_cast<std::uint64_t>(full);
    counters->survivors += static_cast<std::uint64_t>(w);
  }
  return w;
}

}  // namespace posegraph
