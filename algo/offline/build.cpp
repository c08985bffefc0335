#include "algo/offline/build.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <thread>

#include "algo/mocap/posture.h"
#include "algo/offline/clip_renderer.h"
#include "algo/offline/render.h"
#include "algo/vision/colour.h"
#include "algo/vision/segment.h"

namespace posegraph {

Result<Graph> build_graph(std::span<const Motion> clips, const CameraModel& cam, const BuildOptions& opt,
                          const Progress& progress, BuildReport* report, std::vector<float>* float_images) {
  const auto t0 = std::chrono::steady_clock::now();
  if (clips.empty()) return Error{"no clips to build from"};
  PostureSet set;
  set.scale = opt.scale;
  for (std::size_t i = 0; i < clips.size(); ++i)
    if (Status s = add_clip(set, clips[i], static_cast<int>(i), opt.fps); !s) return Error{s.error()};
  if (set.size() == 0) return Error{"the clips hold no frames"};

  const int tpose = find_tpose(set);
  std::vector<int> nodes = thin_postures(set, opt.node_threshold, tpose, [&](int d, int t) {
    if (progress) progress("thinning", d, t);
  });
  if (opt.yaw_copies > 1) {
    // The source postures' nodes, then the same nodes turned (copy k of posture p is k * n + p).
    const int n0 = set.size();
    if (Status s = add_turned_copies(set, opt.yaw_copies, static_cast<int>(clips.size())); !s) return Error{s.error()};
    const std::size_t m0 = nodes.size();
    for (int k = 1; k < opt.yaw_copies; ++k)
      for (std::size_t i = 0; i < m0; ++i) nodes.push_back(nodes[i] + k * n0);
  }
  if (progress) progress("edges", 0, 1);
  auto adj = threshold_edges(set, nodes, opt.edge_threshold);
  if (opt.max_degree > 0) bound_degree(set, nodes, opt.max_degree, adj);
  if (progress) progress("edges", 1, 1);

  GraphContents c;
  c.skeleton = set.skeleton;
  c.camera = cam;
  c.canonical = opt.canonical;
  c.meta.scale = opt.scale;
  c.meta.fps = opt.fps;
  c.meta.node_threshold = opt.node_threshold;
  c.meta.edge_threshold = opt.edge_threshold;
  c.meta.tpose_node = 0;  // thinning starts at the T-pose, so it is node 0
  c.meta.source_frames = static_cast<std::uint32_t>(set.size());
  c.meta.source_clips = static_cast<std::uint32_t>(clips.size());
  const std::size_t n = nodes.size(), ch = static_cast<std::size_t>(set.skeleton.channel_count);
  const std::size_t px = static_cast<std::size_t>(opt.canonical.pixels());
  c.channels.resize(n * ch);
  c.images.resize(n * px);
  const int gw = opt.canonical.width / kColourStep, gh = opt.canonical.height / kColourStep;
  const std::size_t ns = static_cast<std::size_t>(gw * gh);
  c.parts.resize(n * ns);
  c.adjacency = std::move(adj);
  if (progress) progress("twins", 0, 1);
  c.twins = posture_twins(set, nodes, cam.look_at - cam.position);
  if (progress) progress("twins", 1, 1);
  // A node and its twins are adjacent, so that a path can change heading at any frame.
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t k = 0; k < 2; ++k) {
      const std::uint32_t t = c.twins[2 * i + k];
      if (t == i) continue;
      for (auto [a, b] : {std::pair{i, static_cast<std::size_t>(t)}, std::pair{static_cast<std::size_t>(t), i}}) {
        auto& l = c.adjacency[a];
        const auto at = std::lower_bound(l.begin(), l.end(), static_cast<std::uint32_t>(b));
        if (at == l.end() || *at != b) l.insert(at, static_cast<std::uint32_t>(b));
      }
    }
  std::vector<float> fimg(n * px);
  for (std::size_t i = 0; i < n; ++i) {
    const auto chan = set.chan(nodes[i]);
    for (std::size_t k = 0; k < ch; ++k) c.channels[i * ch + k] = static_cast<float>(chan[k]);
  }

  // Render and encode one silhouette per node, in parallel (each worker owns its scratch).
  const BodyModel model(set.skeleton);
  const int threads = opt.threads > 0 ? opt.threads : std::max(1u, std::thread::hardware_concurrency());
  std::atomic<std::size_t> next{0}, done{0};
  std::atomic<bool> failed{false};
  auto worker = [&] {
    SilhouetteRenderer renderer(model, cam);
    SilhouetteEncoder enc(opt.canonical, cam.width, cam.height);
    Image8 mask(cam.width, cam.height, 1), parts(cam.width, cam.height, 1);
    std::vector<Vec3> pts(2 * set.skeleton.joints.size());
    std::vector<double> frame(ch);
    for (std::size_t i; (i = next++) < n;) {
      for (std::size_t k = 0; k < ch; ++k) frame[k] = c.channels[i * ch + k];
      pose_points(set.skeleton, frame, opt.scale, pts);
      renderer.render(pts, mask, &parts);
      const Rect box = mask_bounds(mask);
      if (!enc.encode(mask, box, {fimg.data() + i * px, px}, {c.images.data() + i * px, px})) failed = true;
      if (!box.empty())
        for (int y = 0; y < gh; ++y) {  // the colour-sample grid (vision/colour.h)
          const std::uint8_t* row = parts.row(box.y + canonical_source(y * kColourStep, box.height, opt.canonical.height));
          for (int x = 0; x < gw; ++x)
            c.parts[i * ns + static_cast<std::size_t>(y * gw + x)] = static_cast<std::uint8_t>(
                part_label_of(row[box.x + canonical_source(x * kColourStep, box.width, opt.canonical.width)]));
        }
      ++done;
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  {
    // The calling thread works too and reports progress between nodes.
    std::thread self(worker);
    while (done < n) {
      if (progress) progress("rendering", static_cast<int>(done.load()), static_cast<int>(n));
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    self.join();
  }
  for (auto& t : pool) t.join();
  if (progress) progress("rendering", static_cast<int>(n), static_cast<int>(n));
  if (failed) return Error{"a node's silhouette fell outside the camera image; check the camera file"};

  Result<Graph> g = make_graph(c);
  if (!g) return g;
  if (float_images) *float_images = std::move(fimg);
  if (report) {
    report->clips = static_cast<int>(clips.size());
    report->frames = set.size();
    report->nodes = g->node_count();
    report->edges = g->edge_count();
    report->mean_degree = 2.0 * g->edge_count() / g->node_count();
    report->bytes = g->bytes().size();
    report->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  return g;
}

}  // namespace posegraph
