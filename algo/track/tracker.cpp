#include "algo/track/tracker.h"

#include <algorithm>
#include <bit>
#include <cmath>

#include "algo/mocap/joints.h"
#include "algo/vision/colour.h"

namespace posegraph {

const char* track_status_name(TrackStatus s) {
  switch (s) {
    case TrackStatus::Tracking: return "tracking";
    case TrackStatus::Lost: return "lost";
    case TrackStatus::Searching: return "searching";
    case TrackStatus::NoPerson: return "no_person";
  }
  return "?";
}

Tracker::Tracker(const Graph& g, const TrackerOptions& opt)
    : g_(g),
      opt_(opt),
      adj_(adjacency_of(g)),
      n_(g.node_count()),
      lag_(opt.mode == TrackMode::Global ? 0 : std::max(0, opt.lag)),
      matcher_(g),
      selector_(g.node_count(), std::max(0, opt.lag) + 1, g.node_count(),
                static_cast<std::size_t>(g.node_count()) + g.adjacency().size()),
      heading_(static_cast<std::size_t>(n_)),
      app_(g, opt.appearance, heading_),
      ring_(static_cast<std::size_t>(lag_ + 1)),
      cand_(static_cast<std::size_t>(n_)),
      seeds_(static_cast<std::size_t>(n_)),
      frontier_(static_cast<std::size_t>(n_)),
      next_frontier_(static_cast<std::size_t>(n_)),
      mark_(static_cast<std::size_t>(n_), 0),
      cand_bits_((static_cast<std::size_t>(n_) + 63) / 64, 0),
      views_(static_cast<std::size_t>(lag_ + 1)),
      view_ids_(static_cast<std::size_t>(lag_ + 1)),
      path_(static_cast<std::size_t>(lag_ + 1)),
      ends_(static_cast<std::size_t>(n_)) {
  const std::vector<int> major = major_joints(g.skeleton());
  for (int v = 0; v < n_; ++v) heading_[static_cast<std::size_t>(v)] = posture_heading_256(g.skeleton(), major, g.positions(v));
  for (Slot& s : ring_) {
    s.states.resize(static_cast<std::size_t>(n_));
    s.ncc.resize(static_cast<std::size_t>(n_));
    s.colours.resize(static_cast<std::size_t>(4 * colour_sample_count(g.canonical())));
  }
  reset(opt.start_node);
}

void Tracker::reset(int node) noexcept {
  committed_ = (node >= 0 && node < n_) ? node : static_cast<int>(g_.meta().tpose_node);
  head_ = filled_ = 0;
  low_run_ = research_left_ = no_person_run_ = 0;
  free_start_ = false;
  heading_open_ = opt_.open_heading && opt_.twins && app_.on() && g_.has_parts();
  app_.reset();
  seeds_[0] = static_cast<std::uint32_t>(committed_);
  ends_[0] = {0, static_cast<std::uint32_t>(committed_)};
  seed_count_ = 1;
  past_.fill(Past{});
}

// Candidates: the nodes within `hops` edges of the seeds (the previous frame's best path
// ends, and the committed node). Written to cand_ in ascending node order (deterministic).
void Tracker::candidates_for_new_frame(bool all) noexcept {
  cand_count_ = 0;
  if (all || opt_.mode != TrackMode::Trimmed) {
    for (int i = 0; i < n_; ++i) cand_[static_cast<std::size_t>(i)] = static_cast<std::uint32_t>(i);
    cand_count_ = n_;
    return;
  }
  if (++stamp_ == 0) std::fill(mark_.begin(), mark_.end(), 0), stamp_ = 1;
  int nf = 0;
  auto add = [&](std::uint32_t v) {
    if (mark_[v] == stamp_) return;
    mark_[v] = stamp_;
    cand_bits_[v >> 6] |= std::uint64_t{1} << (v & 63);
    ++cand_count_;
    frontier_[static_cast<std::size_t>(nf++)] = v;
  };
  add(static_cast<std::uint32_t>(committed_));
  for (int i = 0; i < seed_count_; ++i) add(seeds_[static_cast<std::size_t>(i)]);
  if (opt_.twins) {
    // Which way the person faces is not known from the silhouette: the twins of every
    // hypothesis are candidates too (and their neighbourhoods, below).
    const int base = nf;
    for (int i = 0; i < base; ++i) {
      const int v = static_cast<int>(frontier_[static_cast<std::size_t>(i)]);
      add(g_.heading_twin(v));
      add(g_.mirror_twin(v));
    }
  }
  int begin = 0;
  for (int h = 0; h < opt_.hops; ++h) {
    const int end = nf;
    for (int i = begin; i < end; ++i)
      for (std::uint32_t u : adj_.neighbours(static_cast<int>(frontier_[static_cast<std::size_t>(i)]))) add(u);
    begin = end;
  }
  // Ascending node order from the bit set (no sort), clearing it for the next frame.
  int k = 0;
  for (std::size_t w = 0; w < cand_bits_.size(); ++w)
    for (std::uint64_t b = cand_bits_[w]; b; b &= b - 1)
      cand_[static_cast<std::size_t>(k++)] = static_cast<std::uint32_t>(64 * w) + static_cast<std::uint32_t>(std::countr_zero(b));
  std::fill(cand_bits_.begin(), cand_bits_.end(), std::uint64_t{0});
}

bool Tracker::push(std::span<const std::uint8_t> q, TrackOutput& out, std::span<const std::uint8_t> colours) noexcept {
  ++counters_.frames;
  if (filled_ == lag_ + 1) {  // cannot happen: commit() pops before the window overflows
    head_ = (head_ + 1) % (lag_ + 1), --filled_;
  }
  Slot& s = ring_[static_cast<std::size_t>((head_ + filled_) % (lag_ + 1))];
  s.frame = next_frame_++;
  s.person = !q.empty();
  s.searching = research_left_ > 0;
  if (s.person && no_person_run_ >= opt_.lost_frames && opt_.mode != TrackMode::Global) {
    // Someone (re)entered after a gap: they need not be where the last pose left off.
    ++counters_.researches;
    request_research();
    s.searching = true;
  }
  no_person_run_ = s.person ? 0 : no_person_run_ + 1;
  if (s.person) {
    matcher_.set_input(q);
    candidates_for_new_frame(research_left_ > 0);
    const Score margin = opt_.mode == TrackMode::Trimmed ? opt_.margin : 2 * kScoreOne;
    s.count = matcher_.score_candidates({cand_.data(), static_cast<std::size_t>(cand_count_)}, margin,
                                        s.states, &counters_.cascade);
    for (int i = 0; i < s.count; ++i) s.ncc[static_cast<std::size_t>(i)] = s.states[static_cast<std::size_t>(i)].score;
    s.has_colours = colours.size() == s.colours.size();
    s.penalised = false;
    if (s.has_colours) {
      std::copy(colours.begin(), colours.end(), s.colours.begin());
      // Learn from the newest frame's best match when it is confident (only heading-independent
      // pixels are learned, so a wrong heading here teaches nothing wrong).
      int best = -1;
      for (int i = 0; i < s.count; ++i)
        if (best < 0 || s.ncc[static_cast<std::size_t>(i)] > s.ncc[static_cast<std::size_t>(best)]) best = i;
      if (best >= 0 && s.ncc[static_cast<std::size_t>(best)] >= opt_.lost_score && !s.searching)
        app_.learn(static_cast<int>(s.states[static_cast<std::size_t>(best)].node), colours);
      // Frames already in the window when the model becomes ready are scored now.
      if (app_.ready())
        for (int k = 0; k <= filled_; ++k) {
          Slot& w = k == filled_ ? s : slot(k);
          if (!w.has_colours || w.penalised) continue;
          app_.prepare(w.colours);
          for (int i = 0; i < w.count; ++i) {
            Scored& st = w.states[static_cast<std::size_t>(i)];
            st.score = w.ncc[static_cast<std::size_t>(i)] - app_.penalty(static_cast<int>(st.node));
          }
          w.penalised = true;
        }
    }
    if (research_left_ > 0) --research_left_;
  } else {
    // No person: the previous frame's states (or the committed node) carry over at a neutral
    // score, so the path holds its pose through the gap.
    const Slot* prev = filled_ > 0 ? &slot(filled_ - 1) : nullptr;
    if (prev && prev->count > 0) {
      s.count = prev->count;
      for (int i = 0; i < prev->count; ++i) s.states[static_cast<std::size_t>(i)] = {prev->states[static_cast<std::size_t>(i)].node, 0};
    } else {
      s.states[0] = {static_cast<std::uint32_t>(committed_), 0};
      s.count = 1;
    }
    std::fill(s.ncc.begin(), s.ncc.begin() + s.count, 0);
    s.has_colours = s.penalised = false;
  }
  ++filled_;
  if (filled_ < lag_ + 1) {
    // Seeds for the next frame: this frame's best states (no full window yet).
    for (int i = 0; i < s.count; ++i) {
      const Scored& st = s.states[static_cast<std::size_t>(i)];
      ends_[static_cast<std::size_t>(i)] = {st.score, st.node};
    }
    keep_best_seeds(s.count);
    return false;
  }
  return commit(out);
}

// The `hypotheses` best of ends_[0, k) (value, then lower node id) become the seeds.
void Tracker::keep_best_seeds(int k) noexcept {
  const int top = std::min(k, opt_.hypotheses);
  std::partial_sort(ends_.begin(), ends_.begin() + top, ends_.begin() + k, [](const auto& a, const auto& b) {
    return a.first != b.first ? a.first > b.first : a.second < b.second;
  });
  for (int i = 0; i < top; ++i) seeds_[static_cast<std::size_t>(i)] = ends_[static_cast<std::size_t>(i)].second;
  seed_count_ = top;
}

bool Tracker::flush(TrackOutput& out) noexcept {
  if (filled_ == 0) return false;
  return commit(out);
}

// A frame's candidate blend: the best-scoring states of slot s facing ref's way (ties: lower
// node id), at most opt_.blend of them, those within the window of the best, each weighing its
// score minus (best - window); the window is blend_window, or blend_widen * (1 - best) when that
// is more; ref alone when blending is off or there is no person.
void Tracker::choose_blend(const Slot& s, std::uint32_t ref, FrameBlend& fb) const noexcept {
  fb.count = 1;
  fb.node[0] = ref;
  fb.weight[0] = kScoreOne;
  const int k = std::clamp(opt_.blend, 1, kMaxBlend);
  if (k == 1 || !s.person || s.count == 0) return;
  const std::uint8_t h = heading_[ref];
  std::array<Scored, kMaxBlend> top{};
  int n = 0;
  auto before = [](const Scored& a, const Scored& b) { return a.score != b.score ? a.score > b.score : a.node < b.node; };
  for (int i = 0; i < s.count; ++i) {
    const Scored& st = s.states[static_cast<std::size_t>(i)];
    if (HeadingCost::flipped(heading_[st.node], h)) continue;
    if (n == k && !before(st, top[static_cast<std::size_t>(k - 1)])) continue;
    int j = n < k ? n++ : k - 1;
    for (; j > 0 && before(st, top[static_cast<std::size_t>(j - 1)]); --j) top[static_cast<std::size_t>(j)] = top[static_cast<std::size_t>(j - 1)];
    top[static_cast<std::size_t>(j)] = st;
  }
  if (n == 0) return;
  Score window = std::max<Score>(opt_.blend_window, 1);
  if (opt_.blend_widen > 0)
    window = std::max(window, static_cast<Score>(static_cast<std::int64_t>(opt_.blend_widen) *
                                                 std::max<Score>(kScoreOne - top[0].score, 0) / kScoreOne));
  const Score low = top[0].score - window;
  fb.count = 0;
  for (int j = 0; j < n && top[static_cast<std::size_t>(j)].score > low; ++j) {
    fb.node[static_cast<std::size_t>(j)] = top[static_cast<std::size_t>(j)].node;
    fb.weight[static_cast<std::size_t>(j)] = top[static_cast<std::size_t>(j)].score - low;
    ++fb.count;
  }
}

// The output blend of the committed frame (out.frame, out.node; `now` its candidate blend), with
// `future` frames of the tentative path (path_[1 ..]) after it: TrackerOptions::temporal.
void Tracker::temporal_blend(const FrameBlend& now, int future, TrackOutput& out) noexcept {
  const int k = std::min({std::max(opt_.temporal, 0), lag_, kMaxTemporal});
  constexpr int kCap = kMaxBlend * (2 * kMaxTemporal + 1);
  std::array<std::uint32_t, kCap> node{};
  std::array<double, kCap> weight{};
  int n = 0;
  auto add = [&](const FrameBlend& fb, double kern) {
    double sum = 0;
    for (int j = 0; j < fb.count; ++j) sum += std::max<Score>(fb.weight[static_cast<std::size_t>(j)], 0);
    if (!(sum > 0)) return;
    for (int j = 0; j < fb.count; ++j) {
      const std::uint32_t v = fb.node[static_cast<std::size_t>(j)];
      const double w = kern * std::max<Score>(fb.weight[static_cast<std::size_t>(j)], 0) / sum;
      int i = 0;
      while (i < n && node[static_cast<std::size_t>(i)] != v) ++i;
      if (i == n) node[static_cast<std::size_t>(n)] = v, weight[static_cast<std::size_t>(n)] = 0, ++n;
      weight[static_cast<std::size_t>(i)] += w;
    }
  };
  // Frame t + d weighs (k + 1 - |d|) / (k + 1).
  auto kernel = [k](int d) { return static_cast<double>(k + 1 - d) / (k + 1); };
  const std::uint8_t h = heading_[out.node];
  const Past& prev = past_[static_cast<std::size_t>((out.frame + kMaxTemporal - 1) % kMaxTemporal)];
  const bool continues = !out.jumped && prev.frame == out.frame - 1 && adj_.adjacent_or_same(prev.node, out.node);
  if (k == 0) {
    out.blend_count = now.count;
    for (int j = 0; j < now.count; ++j)
      out.blend_node[static_cast<std::size_t>(j)] = now.node[static_cast<std::size_t>(j)],
      out.blend_weight[static_cast<std::size_t>(j)] = now.weight[static_cast<std::size_t>(j)];
  } else {
    add(now, 1.0);
    FrameBlend fb;
    for (int d = 1; d <= std::min(k, future); ++d) {
      const std::uint32_t v = path_[static_cast<std::size_t>(d)];
      if (!adj_.adjacent_or_same(path_[static_cast<std::size_t>(d - 1)], v) || HeadingCost::flipped(heading_[v], h)) break;
      if (opt_.temporal_candidates) {
        choose_blend(slot(d), v, fb);
      } else {
        fb.count = 1, fb.node[0] = v, fb.weight[0] = kScoreOne;
      }
      add(fb, kernel(d));
    }
    bool chain = continues;
    for (int d = 1; d <= k && chain; ++d) {
      const Past& p = past_[static_cast<std::size_t>((out.frame - d + kMaxTemporal) % kMaxTemporal)];
      if (p.frame != out.frame - d || HeadingCost::flipped(heading_[p.node], h)) break;
      if (opt_.temporal_candidates) {
        add(p.blend, kernel(d));
      } else {
        fb.count = 1, fb.node[0] = p.node, fb.weight[0] = kScoreOne;
        add(fb, kernel(d));
      }
      chain = p.continues;
    }
    // The heaviest first (ties: lower node id), at most kMaxOutputBlend.
    std::array<int, kCap> order{};
    for (int i = 0; i < n; ++i) order[static_cast<std::size_t>(i)] = i;
    const int keep = std::min(n, kMaxOutputBlend);
    std::partial_sort(order.begin(), order.begin() + keep, order.begin() + n, [&](int a, int b) {
      const double wa = weight[static_cast<std::size_t>(a)], wb = weight[static_cast<std::size_t>(b)];
      return wa != wb ? wa > wb : node[static_cast<std::size_t>(a)] < node[static_cast<std::size_t>(b)];
    });
    out.blend_count = keep;
    for (int i = 0; i < keep; ++i) {
      const std::size_t o = static_cast<std::size_t>(order[static_cast<std::size_t>(i)]);
      out.blend_node[static_cast<std::size_t>(i)] = node[o];
      out.blend_weight[static_cast<std::size_t>(i)] = std::max<Score>(1, static_cast<Score>(std::lround(weight[o] * kScoreOne)));
    }
  }
  Past& self = past_[static_cast<std::size_t>(out.frame % kMaxTemporal)];
  self.frame = out.frame;
  self.node = out.node;
  self.continues = continues;
  self.blend = now;
}

namespace {
// The rotation nearest m (its polar factor, by Newton's iteration X <- (X + X^-T) / 2, which
// converges quadratically from any matrix with a positive determinant); false when m is nearly
// singular or a reflection (the blended rotations spread too widely to have a mean).
bool nearest_rotation(Mat3& m) noexcept {
  for (int it = 0; it < 30; ++it) {
    const auto& a = m.m;
    Mat3 cof;  // the cofactor matrix: X^-T = cof / det
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        cof.m[i][j] = a[(i + 1) % 3][(j + 1) % 3] * a[(i + 2) % 3][(j + 2) % 3] -
                      a[(i + 1) % 3][(j + 2) % 3] * a[(i + 2) % 3][(j + 1) % 3];
    const double det = a[0][0] * cof.m[0][0] + a[0][1] * cof.m[0][1] + a[0][2] * cof.m[0][2];
    if (!(det > 1e-6)) return false;
    double change = 0;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        const double next = 0.5 * (a[i][j] + cof.m[i][j] / det);
        change = std::max(change, std::fabs(next - a[i][j]));
        m.m[i][j] = next;
      }
    if (change < 1e-12) return true;
  }
  return true;
}

}  // namespace

void blend_channels(const Graph& g, const TrackOutput& o, std::span<float> out) noexcept {
  const Skeleton& sk = g.skeleton();
  const int nb = std::clamp(o.blend_count, 0, kMaxOutputBlend);
  const std::uint32_t first = nb > 0 ? o.blend_node[0] : o.node;
  const auto base = g.channels(static_cast<int>(first));
  const std::size_t nc = std::min(out.size(), base.size());
  double wsum = 0;
  std::array<double, kMaxOutputBlend> w{};
  for (int j = 0; j < nb; ++j) wsum += w[static_cast<std::size_t>(j)] = std::max<Score>(o.blend_weight[static_cast<std::size_t>(j)], 0);
  for (std::size_t c = 0; c < nc; ++c) out[c] = base[c];
  if (nb <= 1 || wsum <= 0) return;
  auto ch = [&](int j, std::size_t c) -> double { return g.channels(static_cast<int>(o.blend_node[static_cast<std::size_t>(j)]))[c]; };
  for (const Joint& jt : sk.joints) {
    // Rotations: three channels about three different axes are blended as rotations (the
    // nearest rotation to the mean of the rotation matrices, back to angles), so two spellings
    // of one rotation blend to it.
    std::array<int, 3> ax{}, rc{};
    int nr = 0;
    bool fits = true;
    for (std::size_t q = 0; q < jt.channels.size(); ++q) {
      const std::size_t c = static_cast<std::size_t>(jt.first_channel) + q;
      if (c >= nc) {
        fits = false;
        continue;
      }
      if (!is_rotation(jt.channels[q])) {
        double acc = 0;
        for (int j = 0; j < nb; ++j) acc += w[static_cast<std::size_t>(j)] * ch(j, c);
        out[c] = static_cast<float>(acc / wsum);
      } else if (nr < 3) {
        ax[static_cast<std::size_t>(nr)] = channel_axis(jt.channels[q]), rc[static_cast<std::size_t>(nr)] = static_cast<int>(c), ++nr;
      } else {
        fits = false;
      }
    }
    // Joints every blended node holds at the same angles (fingers, toes) keep them.
    bool same = true;
    for (int q = 0; q < nr && same; ++q)
      for (int j = 1; j < nb && same; ++j)
        same = ch(j, static_cast<std::size_t>(rc[static_cast<std::size_t>(q)])) == base[static_cast<std::size_t>(rc[static_cast<std::size_t>(q)])];
    if (same) continue;  // out[] already holds the first node's angles
    Mat3 mean;
    bool as_rotation = nr == 3 && fits && ax[0] != ax[1] && ax[1] != ax[2] && ax[0] != ax[2];
    if (as_rotation) {
      for (auto& row : mean.m) row[0] = row[1] = row[2] = 0;
      for (int j = 0; j < nb; ++j) {
        Mat3 r;
        for (int q = 0; q < 3; ++q) r = r * axis_rotation(ax[static_cast<std::size_t>(q)], ch(j, static_cast<std::size_t>(rc[static_cast<std::size_t>(q)])));
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) mean.m[a][b] += w[static_cast<std::size_t>(j)] / wsum * r.m[a][b];
      }
      // The mean of rotation matrices is not a rotation (read back as angles, the middle axis's
      // angle shrinks); its nearest rotation is the chordal mean.
      as_rotation = nearest_rotation(mean);
    }
    if (as_rotation) {
      const std::array<double, 3> near{base[static_cast<std::size_t>(rc[0])], base[static_cast<std::size_t>(rc[1])],
                                       base[static_cast<std::size_t>(rc[2])]};
      const std::array<double, 3> e = euler_of(mean, ax, near);
      for (int q = 0; q < 3; ++q) out[static_cast<std::size_t>(rc[static_cast<std::size_t>(q)])] = static_cast<float>(e[static_cast<std::size_t>(q)]);
    } else {
      // Otherwise each rotation channel on its own: the first node's angle plus the weighted
      // mean of the differences from it, wrapped to (-180, 180].
      for (int q = 0; q < nr; ++q) {
        const std::size_t c = static_cast<std::size_t>(rc[static_cast<std::size_t>(q)]);
        double acc = 0;
        for (int j = 1; j < nb; ++j) acc += w[static_cast<std::size_t>(j)] * std::remainder(ch(j, c) - base[c], 360.0);
        out[c] = static_cast<float>(base[c] + acc / wsum);
      }
    }
  }
}

bool Tracker::commit(TrackOutput& out) noexcept {
  for (int i = 0; i < filled_; ++i) {
    const Slot& s = slot(i);
    views_[static_cast<std::size_t>(i)] = {s.states.data(), static_cast<std::size_t>(s.count)};
    view_ids_[static_cast<std::size_t>(i)] = s.frame;  // a slot's nodes never change once pushed
  }
  const std::span<const std::span<const Scored>> frames{views_.data(), static_cast<std::size_t>(filled_)};
  const PathResult r = selector_.best_path(
      adj_, (free_start_ || heading_open_ || opt_.mode == TrackMode::Global) ? -1 : committed_, frames, path_,
      HeadingCost{heading_, opt_.mode == TrackMode::Global ? Score{0} : opt_.turn_cost},
      {view_ids_.data(), static_cast<std::size_t>(filled_)});
  const Slot& first = slot(0);
  out.frame = first.frame;
  out.jumped = r.restarts > 0 && !free_start_ && !heading_open_;
  counters_.restarts += static_cast<std::uint64_t>(r.restarts);
  free_start_ = false;
  // The window was scored with the colours (the model was ready when its newest frame came):
  // this commit's path chose the heading, and later ones follow from it.
  if (heading_open_ && app_.ready() && slot(0).penalised) heading_open_ = false;
  if (r.valid) {
    committed_ = static_cast<int>(path_[0]);
    // Seeds: the best path ends at the newest frame.
    const auto totals = selector_.last_totals();
    const Slot& lastf = slot(filled_ - 1);
    for (int i = 0; i < lastf.count; ++i)
      ends_[static_cast<std::size_t>(i)] = {totals[static_cast<std::size_t>(i)], lastf.states[static_cast<std::size_t>(i)].node};
    keep_best_seeds(lastf.count);
  }
  out.node = static_cast<std::uint32_t>(committed_);
  FrameBlend now;
  choose_blend(first, out.node, now);
  temporal_blend(now, r.valid ? filled_ - 1 : 0, out);
  out.score = 0;
  for (int i = 0; i < first.count; ++i)
    if (first.states[static_cast<std::size_t>(i)].node == out.node) out.score = first.ncc[static_cast<std::size_t>(i)];
  if (!first.person) {
    out.status = TrackStatus::NoPerson;
  } else if (first.searching) {
    out.status = TrackStatus::Searching;
  } else if (out.score < opt_.lost_score) {
    out.status = TrackStatus::Lost;
  } else {
    out.status = TrackStatus::Tracking;
  }
  if (first.person && opt_.mode != TrackMode::Global) {
    low_run_ = out.score < opt_.lost_score ? low_run_ + 1 : 0;
    if (low_run_ >= opt_.lost_frames && research_left_ == 0) {
      ++counters_.researches;
      low_run_ = 0;
      request_research();
    }
  }
  head_ = (head_ + 1) % (lag_ + 1);
  --filled_;
  return true;
}

}  // namespace posegraph
