#include "algo/track/path.h"

#include <algorithm>
#include <limits>

namespace posegraph {

namespace {
// A state no path reaches. Half the type's range, so that subtracting a turn cost from it
// cannot overflow and stays at or below it.
constexpr std::int64_t kUnreachable = std::numeric_limits<std::int64_t>::min() / 2;
// The kept loop's keys: a predecessor's total times kPosSpan, plus (kPosSpan - 1 - its position
// in the state's step list). The largest key is then the largest total, the first of equal
// totals, whatever order the keys are compared in. A window of at most kMaxKeyedFrames frames
// keeps every reachable total (scores and turn costs are 32-bit) within +-2^48, so the keys
// stay within +-2^61; an unreachable predecessor's key is below kKeyFloor.
constexpr int kPosBits = 12;
constexpr std::int64_t kPosSpan = std::int64_t{1} << kPosBits;
constexpr int kMaxKeyedFrames = 1 << 16;
constexpr std::int64_t kKeyUnreachable = -(std::int64_t{1} << 62);
constexpr std::int64_t kKeyFloor = -(std::int64_t{1} << 61);
}

AdjacencyView adjacency_of(const Graph& g) { return {g.adjacency_offsets(), g.adjacency()}; }

PathSelector::PathSelector(int node_count, int max_frames, int max_states, std::size_t max_transitions)
    : n_(node_count),
      max_frames_(max_frames),
      max_states_(max_states),
      f_(static_cast<std::size_t>(max_frames) * max_states),
      back_(static_cast<std::size_t>(max_frames) * max_states),
      slot_(static_cast<std::size_t>(node_count), -1),
      max_steps_(max_transitions) {
  if (max_steps_ == 0 || max_frames <= 0 || max_frames > kMaxKeyedFrames) {
    max_steps_ = 0;
    return;
  }
  key_.resize(2 * static_cast<std::size_t>(max_states));
  steps_.resize(static_cast<std::size_t>(max_frames));
  first_.resize(static_cast<std::size_t>(max_frames) * (static_cast<std::size_t>(max_states) + 1));
  // Not zero-filled: only the steps of the frames actually seen become resident.
  step_ = std::make_unique_for_overwrite<std::uint32_t[]>(static_cast<std::size_t>(max_frames) * max_steps_);
}

// Which states of `prev` each state of `cur` may come from: staying first, then the
// neighbours by ascending node id. The first of equal values is then the one the direct loop's
// tie rule picks (staying, then the lower node id), so the kept loop needs no tie test.
bool PathSelector::make_steps(const AdjacencyView& g, std::span<const Scored> prev, std::span<const Scored> cur,
                              const HeadingCost& turn, bool turns, int entry) noexcept {
  std::uint32_t* first = first_.data() + static_cast<std::size_t>(entry) * (static_cast<std::size_t>(max_states_) + 1);
  std::uint32_t* step = step_.get() + static_cast<std::size_t>(entry) * max_steps_;
  for (std::size_t i = 0; i < prev.size(); ++i) slot_[prev[i].node] = static_cast<std::int32_t>(i);
  std::size_t m = 0;
  bool fits = true;
  for (std::size_t i = 0; i < cur.size() && fits; ++i) {
    first[i] = static_cast<std::uint32_t>(m);
    const std::uint32_t v = cur[i].node;
    if (const std::int32_t s = slot_[v]; s >= 0) {
      if (m == max_steps_) fits = false;
      else step[m++] = 2 * static_cast<std::uint32_t>(s);
    }
    const std::size_t moves = m;
    for (std::uint32_t u : g.neighbours(static_cast<int>(v))) {
      const std::int32_t s = slot_[u];
      if (s < 0) continue;
      if (m == max_steps_) {
        fits = false;
        break;
      }
      const bool flip = turns && HeadingCost::flipped(turn.heading[u], turn.heading[v]);
      // Insertion by node id (the lists are short, and usually sorted already).
      const std::uint32_t e = 2 * static_cast<std::uint32_t>(s) + (flip ? 1u : 0u);
      std::size_t j = m++;
      for (; j > moves && prev[step[j - 1] >> 1].node > u; --j) step[j] = step[j - 1];
      step[j] = e;
    }
    if (m - first[i] > static_cast<std::size_t>(kPosSpan)) fits = false;  // positions must fit the key
  }
  first[cur.size()] = static_cast<std::uint32_t>(m);
  for (std::size_t i = 0; i < prev.size(); ++i) slot_[prev[i].node] = -1;
  return fits;
}

PathResult PathSelector::best_path(const AdjacencyView& g, int start,
                                   std::span<const std::span<const Scored>> frames,
                                   std::span<std::uint32_t> path_out, const HeadingCost& turn,
                                   std::span<const std::int64_t> ids) noexcept {
  PathResult res;
  const bool turns = turn.active() && static_cast<int>(turn.heading.size()) >= n_;
  auto step_cost = [&](std::uint32_t a, std::uint32_t b) -> std::int64_t {
    return turns && HeadingCost::flipped(turn.heading[a], turn.heading[b]) ? turn.cost : 0;
  };
  const int nf = static_cast<int>(frames.size());
  if (nf == 0 || nf > max_frames_) return res;
  for (int k = 0; k < nf; ++k)
    if (frames[k].empty() || static_cast<int>(frames[k].size()) > max_states_) return res;

  auto F = [&](int k) { return f_.data() + static_cast<std::size_t>(k) * max_states_; };
  auto B = [&](int k) { return back_.data() + static_cast<std::size_t>(k) * max_states_; };

  // Frame 0: reachable when in the closed neighbourhood of start.
  {
    const auto st = frames[0];
    std::int64_t* f = F(0);
    std::int32_t* b = B(0);
    bool any = false;
    if (start >= 0 && start < n_) {
      slot_[static_cast<std::size_t>(start)] = 0;  // mark start and its neighbours
      for (std::uint32_t u : g.neighbours(start)) slot_[u] = 0;
    }
    for (std::size_t i = 0; i < st.size(); ++i) {
      const bool reach = start < 0 || (start < n_ && slot_[st[i].node] == 0);
      f[i] = reach ? st[i].score - (start >= 0 ? step_cost(static_cast<std::uint32_t>(start), st[i].node) : 0)
                   : kUnreachable;
      b[i] = -1;
      any = any || reach;
    }
    if (start >= 0 && start < n_) {
      slot_[static_cast<std::size_t>(start)] = -1;
      for (std::uint32_t u : g.neighbours(start)) slot_[u] = -1;
    }
    if (!any) {
      for (std::size_t i = 0; i < st.size(); ++i) f[i] = st[i].score;
      ++res.restarts;
    }
  }
  for (int k = 1; k < nf; ++k) {
    const auto prev = frames[k - 1];
    const auto cur = frames[k];
    const std::int64_t* fp = F(k - 1);
    std::int64_t* f = F(k);
    std::int32_t* b = B(k);
    bool any = false;
    // The steps between these two frames, kept from an earlier call or worked out now.
    const Steps* cached = nullptr;
    int entry = 0;
    if (step_ && static_cast<int>(ids.size()) == nf && ids[k] >= 0) {
      entry = static_cast<int>(ids[k] % max_frames_);
      Steps& e = steps_[static_cast<std::size_t>(entry)];
      if (!(e.valid && e.from == ids[k - 1] && e.to == ids[k] && e.turns == turns)) {
        e.valid = make_steps(g, prev, cur, turn, turns, entry);
        e.from = ids[k - 1], e.to = ids[k], e.turns = turns;
      }
      if (e.valid) cached = &e;
    }
    if (cached) {
      const std::uint32_t* first = first_.data() + static_cast<std::size_t>(entry) * (static_cast<std::size_t>(max_states_) + 1);
      const std::uint32_t* step = step_.get() + static_cast<std::size_t>(entry) * max_steps_;
      // Each predecessor's key, without and with the turn cost (step entry 2s + turns).
      std::int64_t* key = key_.data();
      for (std::size_t s = 0; s < prev.size(); ++s) {
        const bool reach = fp[s] != kUnreachable;
        key[2 * s] = reach ? fp[s] * kPosSpan : kKeyUnreachable;
        key[2 * s + 1] = reach ? (fp[s] - turn.cost) * kPosSpan : kKeyUnreachable;
      }
      for (std::size_t i = 0; i < cur.size(); ++i) {
        const std::uint32_t lo = first[i], hi = first[i + 1];
        // max over e of key - e (position e - lo): order-free, so four independent maxima.
        constexpr std::int64_t kNone = std::numeric_limits<std::int64_t>::min();
        std::int64_t m0 = kNone, m1 = kNone, m2 = kNone, m3 = kNone;
        std::uint32_t e = lo;
        for (; e + 4 <= hi; e += 4) {
          m0 = std::max(m0, key[step[e]] - static_cast<std::int64_t>(e));
          m1 = std::max(m1, key[step[e + 1]] - static_cast<std::int64_t>(e + 1));
          m2 = std::max(m2, key[step[e + 2]] - static_cast<std::int64_t>(e + 2));
          m3 = std::max(m3, key[step[e + 3]] - static_cast<std::int64_t>(e + 3));
        }
        for (; e < hi; ++e) m0 = std::max(m0, key[step[e]] - static_cast<std::int64_t>(e));
        const std::int64_t best = std::max(std::max(m0, m1), std::max(m2, m3));
        std::int32_t arg = -1;
        if (lo < hi && best + (kPosSpan - 1 + lo) >= kKeyFloor) {
          const std::int64_t top = best + (kPosSpan - 1 + lo);
          arg = static_cast<std::int32_t>(step[lo + static_cast<std::uint32_t>(kPosSpan - 1 - (top & (kPosSpan - 1)))] >> 1);
          f[i] = (top >> kPosBits) + cur[i].score;
        } else {
          f[i] = kUnreachable;
        }
        b[i] = arg;
        any = any || arg >= 0;
      }
    } else {
    for (std::size_t i = 0; i < prev.size(); ++i) slot_[prev[i].node] = static_cast<std::int32_t>(i);
    for (std::size_t i = 0; i < cur.size(); ++i) {
      const std::uint32_t v = cur[i].node;
      std::int64_t best = kUnreachable;
      std::int32_t arg = -1;
      std::uint32_t arg_node = 0;
      // Staying first: it wins ties.
      if (const std::int32_t s = slot_[v]; s >= 0 && fp[s] != kUnreachable) best = fp[s], arg = s, arg_node = v;
      for (std::uint32_t u : g.neighbours(static_cast<int>(v))) {
        const std::int32_t s = slot_[u];
        if (s < 0 || fp[s] == kUnreachable) continue;
        const std::int64_t val = fp[s] - step_cost(u, v);
        if (val > best || (val == best && arg_node != v && u < arg_node)) best = val, arg = s, arg_node = u;
      }
      f[i] = arg >= 0 ? best + cur[i].score : kUnreachable;
      b[i] = arg;
      any = any || arg >= 0;
    }
    for (std::size_t i = 0; i < prev.size(); ++i) slot_[prev[i].node] = -1;
    }
    if (!any) {  // nothing reachable: restart here
      for (std::size_t i = 0; i < cur.size(); ++i) f[i] = cur[i].score, b[i] = -1;
      ++res.restarts;
    }
  }
  // Best end state (ties: lower node id), then backtrack.
  const auto last = frames[nf - 1];
  const std::int64_t* fl = F(nf - 1);
  int best_i = -1;
  for (std::size_t i = 0; i < last.size(); ++i) {
    if (fl[i] == kUnreachable) continue;
    if (best_i < 0 || fl[i] > fl[best_i] || (fl[i] == fl[best_i] && last[i].node < last[static_cast<std::size_t>(best_i)].node))
      best_i = static_cast<int>(i);
  }
  last_ = {fl, last.size()};
  if (best_i < 0) return res;
  res.total = fl[best_i];
  int s = best_i;
  for (int k = nf - 1; k >= 0; --k) {
    path_out[static_cast<std::size_t>(k)] = frames[k][static_cast<std::size_t>(s)].node;
    const int p = B(k)[s];
    if (k > 0 && p < 0) {
      // A restart at frame k: earlier frames take their own best path ending anywhere.
      int bi = -1;
      const std::int64_t* fpk = F(k - 1);
      for (std::size_t i = 0; i < frames[k - 1].size(); ++i)
        if (fpk[i] != kUnreachable && (bi < 0 || fpk[i] > fpk[bi])) bi = static_cast<int>(i);
      s = bi < 0 ? 0 : bi;
    } else {
      s = p;
    }
  }
  res.valid = true;
  return res;
}

namespace {
// v is u itself or one of its neighbours (u < 0: anything goes).
bool in_closed_neighbourhood(const AdjacencyView& g, int u, int v) {
  return u < 0 || g.adjacent_or_same(static_cast<std::uint32_t>(u), static_cast<std::uint32_t>(v));
}

std::int64_t turn_cost(const HeadingCost& t, int a, int b) {
  if (!t.active() || a < 0 || a == b) return 0;
  return HeadingCost::flipped(t.heading[static_cast<std::size_t>(a)], t.heading[static_cast<std::size_t>(b)]) ? t.cost : 0;
}

void brute(const AdjacencyView& g, std::span<const std::span<const Scored>> frames, const HeadingCost& t, int k,
           int prev, std::int64_t acc, std::int64_t& best) {
  if (k == static_cast<int>(frames.size())) {
    best = std::max(best, acc);
    return;
  }
  for (const Scored& s : frames[k]) {
    const int v = static_cast<int>(s.node);
    if (in_closed_neighbourhood(g, prev, v)) brute(g, frames, t, k + 1, v, acc + s.score - turn_cost(t, prev, v), best);
  }
}
}  // namespace

std::int64_t brute_force_best_total(const AdjacencyView& g, int start,
                                    std::span<const std::span<const Scored>> frames, const HeadingCost& turn) {
  std::int64_t best = std::numeric_limits<std::int64_t>::min();
  if (frames.empty()) return best;
  // The first frame must be in the closed neighbourhood of start: same rule as a step.
  for (const Scored& s : frames[0])
    if (in_closed_neighbourhood(g, start, static_cast<int>(s.node)))
      brute(g, frames, turn, 1, static_cast<int>(s.node), s.score - turn_cost(turn, start, static_cast<int>(s.node)), best);
  return best;
}

}  // namespace posegraph
