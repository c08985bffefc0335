#include "algo/mocap/posture.h"

#include "algo/mocap/joints.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace posegraph {

void posture_vector(const Skeleton& skel, std::span<const double> frame, double scale,
                    std::span<Vec3> scratch, std::span<float> out) {
  forward_kinematics(skel, frame, scale, scratch);
  const Vec3 root = scratch[0];
  for (std::size_t j = 0; j < skel.joints.size(); ++j) {
    const Vec3 p = scratch[j] - root;
    out[3 * j + 0] = static_cast<float>(p.x);
    out[3 * j + 1] = static_cast<float>(p.y);
    out[3 * j + 2] = static_cast<float>(p.z);
  }
}

Status add_clip(PostureSet& set, const Motion& clip, int clip_index, double fps) {
  // Clips read from files are named by their file, generated ones by their index.
  const std::string where = clip.source.empty() ? "clip " + std::to_string(clip_index) : clip.source;
  if (set.dims == 0) {
    set.skeleton = clip.skeleton;
    set.skeleton_source = where;
    set.dims = 3 * static_cast<int>(clip.skeleton.joints.size());
  } else if (!set.skeleton.same_structure(clip.skeleton)) {
    return Error{where + ": skeleton differs from the first clip's, " + set.skeleton_source +
                 " (joint names, hierarchy or channels)"};
  }
  const double clip_fps = clip.frame_time > 0 ? 1.0 / clip.frame_time : 120.0;
  const double step = (fps > 0 && fps < clip_fps) ? clip_fps / fps : 1.0;
  std::vector<Vec3> scratch(set.skeleton.joints.size());
  std::vector<float> v(static_cast<std::size_t>(set.dims));
  for (double f = 0; f < clip.frame_count(); f += step) {
    const int i = static_cast<int>(f);
    const auto fr = clip.frame(i);
    posture_vector(set.skeleton, fr, set.scale, scratch, v);
    set.vectors.insert(set.vectors.end(), v.begin(), v.end());
    set.channels.insert(set.channels.end(), fr.begin(), fr.end());
    set.clip.push_back(clip_index);
    set.frame.push_back(i);
  }
  return {};
}

bool turn_frame(const Skeleton& skel, std::span<double> frame, double deg) {
  if (skel.joints.empty()) return false;
  const Joint& root = skel.joints[0];
  std::array<int, 3> ax{}, rc{};
  int nr = 0, px = -1, pz = -1;
  for (std::size_t q = 0; q < root.channels.size(); ++q) {
    const int c = root.first_channel + static_cast<int>(q);
    if (c < 0 || static_cast<std::size_t>(c) >= frame.size()) return false;
    const Channel ch = root.channels[q];
    if (!is_rotation(ch)) {
      if (channel_axis(ch) == 0) px = c;
      if (channel_axis(ch) == 2) pz = c;
    } else if (nr < 3) {
      ax[static_cast<std::size_t>(nr)] = channel_axis(ch), rc[static_cast<std::size_t>(nr)] = c, ++nr;
    } else {
      return false;
    }
  }
  if (nr != 3 || ax[0] == ax[1] || ax[1] == ax[2] || ax[0] == ax[2]) return false;
  const Mat3 yaw = axis_rotation(1, deg);
  Mat3 r = yaw;
  std::array<double, 3> near{};
  for (int q = 0; q < 3; ++q) {
    near[static_cast<std::size_t>(q)] = frame[static_cast<std::size_t>(rc[static_cast<std::size_t>(q)])];
    r = r * axis_rotation(ax[static_cast<std::size_t>(q)], near[static_cast<std::size_t>(q)]);
  }
  const std::array<double, 3> e = euler_of(r, ax, near);
  for (int q = 0; q < 3; ++q) frame[static_cast<std::size_t>(rc[static_cast<std::size_t>(q)])] = e[static_cast<std::size_t>(q)];
  if (px >= 0 && pz >= 0) {
    const Vec3 p = yaw * Vec3{frame[static_cast<std::size_t>(px)], 0, frame[static_cast<std::size_t>(pz)]};
    frame[static_cast<std::size_t>(px)] = p.x, frame[static_cast<std::size_t>(pz)] = p.z;
  }
  return true;
}

Status add_turned_copies(PostureSet& set, int copies, int clip_count) {
  if (copies <= 1) return {};
  const int n = set.size();
  const std::size_t d = static_cast<std::size_t>(set.dims), ch = static_cast<std::size_t>(set.skeleton.channel_count);
  set.vectors.reserve(set.vectors.size() * static_cast<std::size_t>(copies));
  set.channels.reserve(set.channels.size() * static_cast<std::size_t>(copies));
  std::vector<double> frame(ch);
  for (int k = 1; k < copies; ++k) {
    const double deg = 360.0 * k / copies;
    // Exact for the quarter turns (180: x and z negated), so heading twins are exact copies.
    double c = std::cos(deg2rad(deg)), s = std::sin(deg2rad(deg));
    if (std::fmod(deg, 90.0) == 0) c = std::round(c), s = std::round(s);
    for (int p = 0; p < n; ++p) {
      const auto src = set.chan(p);
      std::copy(src.begin(), src.end(), frame.begin());
      if (!turn_frame(set.skeleton, frame, deg))
        return Error{set.skeleton_source + ": the root's rotation is not three channels about three axes, so the postures "
                     "cannot be turned (yaw copies)"};
      set.channels.insert(set.channels.end(), frame.begin(), frame.end());
      const std::size_t at = set.vectors.size();
      set.vectors.resize(at + d);
      const float* v = set.vectors.data() + static_cast<std::size_t>(p) * d;
      float* o = set.vectors.data() + at;
      for (std::size_t j = 0; j < d; j += 3) {
        o[j] = static_cast<float>(c * v[j] + s * v[j + 2]);
        o[j + 1] = v[j + 1];
        o[j + 2] = static_cast<float>(-s * v[j] + c * v[j + 2]);
      }
      set.clip.push_back(set.clip[static_cast<std::size_t>(p)] + k * clip_count);
      set.frame.push_back(set.frame[static_cast<std::size_t>(p)]);
    }
  }
  return {};
}

static float sq_dist(const float* a, const float* b, int n) {
  float s = 0;
  for (int i = 0; i < n; ++i) {
    const float d = a[i] - b[i];
    s += d * d;
  }
  return s;
}

float posture_distance(std::span<const float> a, std::span<const float> b) {
  return std::sqrt(sq_dist(a.data(), b.data(), static_cast<int>(a.size())));
}

std::vector<int> thin_postures(const PostureSet& set, double threshold, int first_key,
                               const std::function<void(int, int)>& progress) {
  const int n = set.size();
  std::vector<int> nodes;
  if (n == 0) return nodes;
  std::vector<int> pool(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) pool[static_cast<std::size_t>(i)] = i;
  const float t2 = static_cast<float>(threshold * threshold);
  int key = std::clamp(first_key, 0, n - 1);
  std::size_t live = pool.size();
  while (live > 0) {
    const float* kv = set.vec(key).data();
    // Steps 2-4: drop the key and every posture within the threshold, compacting the pool;
    // step 5: remember the closest survivor. Ties go to the earlier posture (deterministic).
    std::size_t w = 0;
    int next = -1;
    float best = std::numeric_limits<float>::infinity();
    for (std::size_t r = 0; r < live; ++r) {
      const int p = pool[r];
      if (p == key) continue;
      const float d = sq_dist(kv, set.vec(p).data(), set.dims);
      if (d <= t2) continue;
      pool[w++] = p;
      if (d < best || (d == best && p < next)) best = d, next = p;
    }
    live = w;
    nodes.push_back(key);
    if (progress) progress(n - static_cast<int>(live), n);
    key = next;
  }
  return nodes;
}

PostureIndex::PostureIndex(const PostureSet& set, std::span<const int> rows) : dims_(set.dims) {
  const std::size_t m = rows.size(), d = static_cast<std::size_t>(dims_);
  mean_.assign(d, 0.0), axis_.assign(d, 0.0);
  if (m == 0 || d == 0) return;
  for (int r : rows)
    for (std::size_t k = 0; k < d; ++k) mean_[k] += set.vec(r)[k];
  for (double& v : mean_) v /= static_cast<double>(m);
  // Principal axis by power iteration on the covariance (any unit vector keeps the search
  // exact; the principal one makes it fast). Deterministic start.
  for (std::size_t k = 0; k < d; ++k) axis_[k] = 1.0 / std::sqrt(static_cast<double>(d)) * (k % 2 ? 1 : -1);
  std::vector<double> next(d);
  for (int it = 0; it < 30; ++it) {
    std::fill(next.begin(), next.end(), 0.0);
    for (int r : rows) {
      const auto v = set.vec(r);
      double p = 0;
      for (std::size_t k = 0; k < d; ++k) p += (v[k] - mean_[k]) * axis_[k];
      for (std::size_t k = 0; k < d; ++k) next[k] += p * (v[k] - mean_[k]);
    }
    double norm = 0;
    for (double x : next) norm += x * x;
    norm = std::sqrt(norm);
    if (!(norm > 0)) break;
    for (std::size_t k = 0; k < d; ++k) axis_[k] = next[k] / norm;
  }
  std::vector<std::pair<double, std::uint32_t>> order(m);
  for (std::size_t i = 0; i < m; ++i) order[i] = {project(set.vec(rows[i]).data()), static_cast<std::uint32_t>(i)};
  std::sort(order.begin(), order.end());
  vec_.resize(m * d), proj_.resize(m), item_.resize(m);
  for (std::size_t i = 0; i < m; ++i) {
    proj_[i] = order[i].first, item_[i] = order[i].second;
    const auto v = set.vec(rows[order[i].second]);
    std::copy(v.begin(), v.end(), vec_.begin() + static_cast<std::ptrdiff_t>(i * d));
  }
}

double PostureIndex::project(const float* q) const {
  double p = 0;
  for (std::size_t k = 0; k < mean_.size(); ++k) p += (q[k] - mean_[k]) * axis_[k];
  return p;
}

namespace {
// A projection gap g rules an item out only when g^2 exceeds d2 by more than rounding could
// explain (the distances are float sums, the projections double).
bool beyond(double gap, double d2) { return gap * gap > d2 * (1 + 1e-4) + 1e-9; }
}  // namespace

int PostureIndex::nearest(const float* q) const {
  const std::size_t m = item_.size();
  if (m == 0) return -1;
  const double pq = project(q);
  const std::size_t at = static_cast<std::size_t>(std::lower_bound(proj_.begin(), proj_.end(), pq) - proj_.begin());
  float best = std::numeric_limits<float>::infinity();
  std::uint32_t arg = 0;
  auto visit = [&](std::size_t i) {
    const float dd = sq_dist(q, vec_.data() + i * static_cast<std::size_t>(dims_), dims_);
    if (dd < best || (dd == best && item_[i] < arg)) best = dd, arg = item_[i];
  };
  std::size_t lo = at, hi = at;  // next to look at: lo - 1 downwards, hi upwards
  bool down = lo > 0, up = hi < m;
  while (down || up) {
    // Take the side whose next projection is nearer.
    const bool take_up = up && (!down || proj_[hi] - pq <= pq - proj_[lo - 1]);
    if (take_up) {
      if (beyond(proj_[hi] - pq, best)) up = false;
      else visit(hi++), up = hi < m;
    } else {
      if (beyond(pq - proj_[lo - 1], best)) down = false;
      else visit(--lo), down = lo > 0;
    }
  }
  return static_cast<int>(arg);
}

void PostureIndex::within(const float* q, float t2, std::vector<std::uint32_t>& out) const {
  out.clear();
  const std::size_t m = item_.size();
  const double pq = project(q);
  std::size_t i = static_cast<std::size_t>(std::lower_bound(proj_.begin(), proj_.end(), pq) - proj_.begin());
  for (std::size_t k = i; k < m && !beyond(proj_[k] - pq, t2); ++k)
    if (sq_dist(q, vec_.data() + k * static_cast<std::size_t>(dims_), dims_) <= t2) out.push_back(item_[k]);
  for (std::size_t k = i; k > 0 && !beyond(pq - proj_[k - 1], t2); --k)
    if (sq_dist(q, vec_.data() + (k - 1) * static_cast<std::size_t>(dims_), dims_) <= t2) out.push_back(item_[k - 1]);
  std::sort(out.begin(), out.end());
}

std::vector<std::vector<std::uint32_t>> threshold_edges(const PostureSet& set,
                                                        std::span<const int> nodes,
                                                        double threshold) {
  const std::size_t m = nodes.size();
  std::vector<std::vector<std::uint32_t>> adj(m);
  const float t2 = static_cast<float>(threshold * threshold);
  const PostureIndex index(set, nodes);
  std::vector<std::uint32_t> near;
  for (std::size_t i = 0; i < m; ++i) {
    index.within(set.vec(nodes[i]).data(), t2, near);
    for (std::uint32_t j : near)
      if (j != i) adj[i].push_back(j);
  }
  return adj;
}

std::vector<std::uint32_t> posture_twins(const PostureSet& set, std::span<const int> nodes, Vec3 view_dir) {
  const std::size_t m = nodes.size(), d = static_cast<std::size_t>(set.dims), nj = d / 3;
  const std::vector<int> partner = mirror_joints(set.skeleton);
  view_dir.y = 0;
  const Vec3 v = norm(view_dir) > 0 ? normalized(view_dir) : Vec3{0, 0, 1};
  std::vector<float> turned(d), mirrored(d);
  std::vector<std::uint32_t> out(2 * m);
  const PostureIndex index(set, nodes);
  for (std::size_t i = 0; i < m; ++i) {
    const auto p = set.vec(nodes[i]);
    for (std::size_t j = 0; j < nj; ++j) {
      const Vec3 q{p[3 * j], p[3 * j + 1], p[3 * j + 2]};
      turned[3 * j] = -p[3 * j], turned[3 * j + 1] = p[3 * j + 1], turned[3 * j + 2] = -p[3 * j + 2];
      const Vec3 r = q - v * (2 * dot(q, v));
      const std::size_t k = static_cast<std::size_t>(partner[j]);
      mirrored[3 * k] = static_cast<float>(r.x), mirrored[3 * k + 1] = static_cast<float>(r.y);
      mirrored[3 * k + 2] = static_cast<float>(r.z);
    }
    out[2 * i] = static_cast<std::uint32_t>(index.nearest(turned.data()));
    out[2 * i + 1] = static_cast<std::uint32_t>(index.nearest(mirrored.data()));
  }
  return out;
}

void bound_degree(const PostureSet& set, std::span<const int> nodes, int k,
                  std::vector<std::vector<std::uint32_t>>& adj) {
  const std::size_t m = nodes.size();
  std::vector<std::vector<std::uint32_t>> out(m);
  auto link = [&](std::uint32_t a, std::uint32_t b) {
    if (a == b) return;
    out[a].push_back(b), out[b].push_back(a);
  };
  std::vector<std::pair<float, std::uint32_t>> near;
  for (std::size_t i = 0; i < m; ++i) {
    near.clear();
    for (std::uint32_t j : adj[i]) near.emplace_back(sq_dist(set.vec(nodes[i]).data(), set.vec(nodes[j]).data(), set.dims), j);
    const std::size_t keep = std::min(near.size(), static_cast<std::size_t>(std::max(k, 0)));
    std::partial_sort(near.begin(), near.begin() + static_cast<std::ptrdiff_t>(keep), near.end());
    for (std::size_t t = 0; t < keep; ++t) link(static_cast<std::uint32_t>(i), near[t].second);
  }
  // Temporal edges: every posture's nearest node, consecutive postures of one clip linked.
  const PostureIndex index(set, nodes);
  std::uint32_t prev = 0;
  for (int p = 0; p < set.size(); ++p) {
    const std::uint32_t node = m ? static_cast<std::uint32_t>(index.nearest(set.vec(p).data())) : 0;
    if (p > 0 && set.clip[static_cast<std::size_t>(p)] == set.clip[static_cast<std::size_t>(p - 1)]) link(prev, node);
    prev = node;
  }
  for (auto& l : out) {
    std::sort(l.begin(), l.end());
    l.erase(std::unique(l.begin(), l.end()), l.end());
  }
  adj = std::move(out);
}

int find_tpose(const PostureSet& set) {
  if (set.size() == 0) return -1;
  std::vector<double> zero(static_cast<std::size_t>(set.skeleton.channel_count), 0.0);
  std::vector<Vec3> scratch(set.skeleton.joints.size());
  std::vector<float> t(static_cast<std::size_t>(set.dims));
  posture_vector(set.skeleton, zero, set.scale, scratch, t);
  int best = 0;
  float bd = std::numeric_limits<float>::infinity();
  for (int i = 0; i < set.size(); ++i) {
    const float d = sq_dist(t.data(), set.vec(i).data(), set.dims);
    if (d < bd) bd = d, best = i;
  }
  return best;
}

}  // namespace posegraph
