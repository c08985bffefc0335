#include "algo/offline/evaluate.h"

#include "algo/mocap/joints.h"
#include "algo/vision/colour.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

namespace posegraph {

namespace {

// Hips-relative positions (metres) of the major joints for one set of channel values.
void major_positions(const Skeleton& skel, std::span<const double> frame, double scale, const std::vector<int>& major,
                     std::vector<Vec3>& scratch, Vec3* out) {
  forward_kinematics(skel, frame, scale, scratch);
  for (std::size_t k = 0; k < major.size(); ++k) out[k] = major[k] >= 0 ? scratch[major[k]] - scratch[0] : Vec3{};
}

double mpjpe(const Vec3* a, const Vec3* b, std::size_t m) {
  double s = 0;
  for (std::size_t k = 0; k < m; ++k) s += norm(a[k] - b[k]);
  return s / static_cast<double>(m);
}

// Signed angle a - b wrapped to (-pi, pi].
double angle_diff(double a, double b) {
  double d = std::fmod(a - b, 2 * kPi);
  if (d > kPi) d -= 2 * kPi;
  if (d <= -kPi) d += 2 * kPi;
  return d;
}

}  // namespace

double eval_yaw(const EvalOptions& opt, std::size_t i, std::size_t n) {
  if (opt.turn_deg == 0 || n == 0) return opt.heading_deg;
  const double t = static_cast<double>(i) / opt.fps, mid = 0.5 * static_cast<double>(n) / opt.fps;
  const double u = std::clamp(t - (mid - 0.5), 0.0, 1.0);  // one second centred mid-clip
  return opt.heading_deg + opt.turn_deg * u;
}

Result<ClipEval> evaluate_clip(const Graph& g, const Motion& clip, const std::string& name, const EvalOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::string& where = clip.source.empty() ? name : clip.source;  // for messages
  if (!g.skeleton().same_structure(clip.skeleton))
    return Error{where + ": skeleton differs from the graph's (joint names, hierarchy or channels)"};
  const Skeleton& skel = clip.skeleton;
  const double scale = g.meta().scale;
  const std::vector<int> major = major_joints(skel);
  const std::size_t m = major.size();
  const std::size_t ch = static_cast<std::size_t>(skel.channel_count);

  // Frames at the evaluation rate.
  std::vector<int> frames;
  const double clip_fps = clip.frame_time > 0 ? 1.0 / clip.frame_time : 120.0;
  const double step = (opt.fps > 0 && opt.fps < clip_fps) ? clip_fps / opt.fps : 1.0;
  for (double f = 0; f < clip.frame_count(); f += step) frames.push_back(static_cast<int>(f));
  const std::size_t nf = frames.size();
  if (nf == 0) return Error{where + ": no frames"};

  // Truth, and every node's rotations applied to this clip's skeleton.
  std::vector<Vec3> scratch(skel.joints.size());
  std::vector<Vec3> truth(nf * m), nodes(static_cast<std::size_t>(g.node_count()) * m);
  std::vector<double> buf(ch);
  for (std::size_t i = 0; i < nf; ++i) {
    major_positions(skel, clip.frame(frames[i]), scale, major, scratch, &truth[i * m]);
    const double yaw = eval_yaw(opt, i, nf);
    if (yaw != 0) {
      const Mat3 r = axis_rotation(1, yaw);
      for (std::size_t k = 0; k < m; ++k) truth[i * m + k] = r * truth[i * m + k];
    }
  }
  for (int v = 0; v < g.node_count(); ++v) {
    const auto c = g.channels(v);
    std::copy(c.begin(), c.end(), buf.begin());
    major_positions(skel, buf, scale, major, scratch, &nodes[static_cast<std::size_t>(v) * m]);
  }

  // Render, segment and encode every frame once; the trackers then share the encoded images.
  const CameraModel& cam = opt.camera ? *opt.camera : g.camera();
  if (cam.width != g.camera().width || cam.height != g.camera().height)
    return Error{name + ": the camera's image size differs from the graph's"};
  ClipRenderer renderer(skel, cam, scale, opt.build);
  Segmenter seg(cam.width, cam.height, opt.segment);
  SilhouetteEncoder enc(g.canonical(), cam.width, cam.height);
  Silhouette sil;
  sil.mask = Image8(cam.width, cam.height, 1);
  const std::size_t px = static_cast<std::size_t>(g.canonical().pixels());
  std::vector<std::uint8_t> q(nf * px);
  std::vector<char> person(nf), coloured(nf);
  const std::size_t cs = static_cast<std::size_t>(4 * colour_sample_count(g.canonical()));
  std::vector<std::uint8_t> colours(nf * cs);
  std::vector<float> f(px);
  ClipEval r;
  r.name = name;
  r.frames = static_cast<int>(nf);
  for (std::size_t i = 0; i < nf; ++i) {
    const Image8& bgr = renderer.render(clip.frame(frames[i]), static_cast<unsigned>(i), opt.screen, eval_yaw(opt, i, nf));
    person[i] = seg.segment(bgr.view_bgr(), sil) && enc.encode(sil.mask, sil.box, f, {q.data() + i * px, px});
    coloured[i] = person[i] && sample_colours(bgr.view_bgr(), sil.mask, sil.box, g.canonical(), {colours.data() + i * cs, cs});
    r.no_person += person[i] ? 0 : 1;
  }

  auto heading_wrong = [&](const std::vector<std::uint32_t>& out_nodes) {
    int wrong = 0;
    for (std::size_t i = 0; i < nf; ++i)
      wrong += std::abs(angle_diff(posture_heading(&nodes[out_nodes[i] * m]), posture_heading(&truth[i * m]))) > kPi / 2;
    return wrong;
  };
  // The blended output's error per frame (the path's run only).
  std::vector<float> blend_err;
  std::vector<float> blended(static_cast<std::size_t>(g.skeleton().channel_count));
  std::vector<Vec3> bpos(m);
  auto run = [&](const TrackerOptions& to, std::vector<std::uint32_t>& out_nodes, std::vector<float>* blend_out = nullptr) {
    Tracker t(g, to);
    out_nodes.assign(nf, 0);
    if (blend_out) blend_out->assign(nf, 0.0f);
    TrackOutput o;
    auto take = [&](const TrackOutput& x) {
      out_nodes[static_cast<std::size_t>(x.frame)] = x.node;
      if (!blend_out) return;
      blend_channels(g, x, blended);
      std::copy(blended.begin(), blended.end(), buf.begin());
      major_positions(skel, buf, scale, major, scratch, bpos.data());
      (*blend_out)[static_cast<std::size_t>(x.frame)] =
          static_cast<float>(1000.0 * mpjpe(bpos.data(), &truth[static_cast<std::size_t>(x.frame) * m], m));
    };
    for (std::size_t i = 0; i < nf; ++i) {
      const std::span<const std::uint8_t> in =
          person[i] ? std::span<const std::uint8_t>(q.data() + i * px, px) : std::span<const std::uint8_t>();
      const std::span<const std::uint8_t> col =
          coloured[i] ? std::span<const std::uint8_t>(colours.data() + i * cs, cs) : std::span<const std::uint8_t>();
      if (t.push(in, o, col)) take(o);
    }
    while (t.flush(o)) take(o);
    double s = 0;
    for (std::size_t i = 0; i < nf; ++i) s += mpjpe(&nodes[out_nodes[i] * m], &truth[i * m], m);
    return 1000.0 * s / static_cast<double>(nf);
  };
  std::vector<std::uint32_t> path_nodes, other;
  r.path_mm = run(opt.tracker, path_nodes, &blend_err);
  double bsum = 0;
  for (float e : blend_err) bsum += e;
  r.blend_mm = bsum / static_cast<double>(nf);
  TrackerOptions greedy = opt.tracker;
  greedy.lag = 0;
  r.greedy_mm = run(greedy, other);
  r.heading_wrong = heading_wrong(path_nodes);
  r.greedy_heading_wrong = heading_wrong(other);
  TrackerOptions global = opt.tracker;
  global.mode = TrackMode::Global;
  r.global_mm = run(global, other);
  if (opt.compare_full && opt.tracker.mode == TrackMode::Trimmed) {
    TrackerOptions full = opt.tracker;
    full.mode = TrackMode::Full;
    r.full_mm = run(full, other);
    for (std::size_t i = 0; i < nf; ++i) r.trimmed_differs += other[i] != path_nodes[i];
  }

  // Oracle and best single node.
  double oracle = 0;
  std::vector<double> per_node(static_cast<std::size_t>(g.node_count()), 0.0);
  if (opt.trace) r.trace.resize(nf);
  for (std::size_t i = 0; i < nf; ++i) {
    double best = std::numeric_limits<double>::infinity();
    for (int v = 0; v < g.node_count(); ++v) {
      const double e = mpjpe(&nodes[static_cast<std::size_t>(v) * m], &truth[i * m], m);
      best = std::min(best, e);
      per_node[static_cast<std::size_t>(v)] += e;
    }
    oracle += best;
    if (opt.trace) r.trace[i].oracle_mm = static_cast<float>(1000.0 * best);
  }
  r.oracle_mm = 1000.0 * oracle / static_cast<double>(nf);
  const auto single = std::min_element(per_node.begin(), per_node.end());
  r.single_mm = 1000.0 * *single / static_cast<double>(nf);
  if (opt.trace) {
    const Vec3* sv = &nodes[static_cast<std::size_t>(single - per_node.begin()) * m];
    for (std::size_t i = 0; i < nf; ++i) {
      EvalFrame& e = r.trace[i];
      const std::uint32_t v = path_nodes[i];
      const std::uint32_t swap = g.heading_twin(static_cast<int>(g.mirror_twin(static_cast<int>(v))));
      const double th = posture_heading(&truth[i * m]), ph = posture_heading(&nodes[v * m]);
      e.node = v;
      e.truth_heading = static_cast<float>(th * 180 / kPi);
      e.path_heading = static_cast<float>(ph * 180 / kPi);
      e.heading_wrong = std::abs(angle_diff(ph, th)) > kPi / 2;
      e.path_mm = static_cast<float>(1000.0 * mpjpe(&nodes[v * m], &truth[i * m], m));
      e.single_mm = static_cast<float>(1000.0 * mpjpe(sv, &truth[i * m], m));
      e.swap_mm = static_cast<float>(1000.0 * mpjpe(&nodes[swap * m], &truth[i * m], m));
      e.blend_mm = blend_err[i];
    }
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace posegraph
