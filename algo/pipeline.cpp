#include "pipeline.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <thread>

#include "posture.h"

namespace posegraph {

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

void pose_points(const Skeleton& skel, std::span<const double> frame, double scale, std::span<Vec3> points) {
  const std::size_t j = skel.joints.size();
  forward_kinematics(skel, frame, scale, points.subspan(0, j), points.subspan(j, j));
  // Stand at the origin: remove the root's horizontal position (X and Z world axes).
  const Vec3 root = points[0];
  for (Vec3& p : points) p.x -= root.x, p.z -= root.z;
}

ClipRenderer::ClipRenderer(const Skeleton& skel, const Camera& cam, double scale)
    : skel_(skel),
      scale_(scale),
      model_(skel),
      renderer_(model_, cam),
      mask_(cam.width, cam.height, 1),
      parts_(cam.width, cam.height, 1),
      points_(2 * skel.joints.size()) {}

const Image8& ClipRenderer::render(std::span<const double> frame, unsigned seed, const GreenScreenOptions& screen) {
  pose_points(skel_, frame, scale_, points_);
  renderer_.render(points_, mask_, &parts_);
  GreenScreenOptions so = screen;
  so.seed = screen.seed + seed;
  compose_green_screen(mask_, &parts_, so, bgr_);
  return bgr_;
}

Result<Graph> build_graph(std::span<const Motion> clips, const Camera& cam, const BuildOptions& opt,
                          const Progress& progress, BuildReport* report, std::vector<float>* float_images) {
  const auto t0 = std::chrono::steady_clock::now();
  if (clips.empty()) return Error{"no clips to build from"};
  PostureSet set;
  set.scale = opt.scale;
  for (std::size_t i = 0; i < clips.size(); ++i)
    if (Status s = add_clip(set, clips[i], static_cast<int>(i), opt.fps); !s) return Error{s.error()};
  if (set.size() == 0) return Error{"the clips hold no frames"};

  const int tpose = find_tpose(set);
  const std::vector<int> nodes = thin_postures(set, opt.node_threshold, tpose, [&](int d, int t) {
    if (progress) progress("thinning", d, t);
  });
  if (progress) progress("edges", 0, 1);
  auto adj = threshold_edges(set, nodes, opt.edge_threshold);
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
  c.positions.resize(n * static_cast<std::size_t>(set.dims));
  c.images.resize(n * px);
  c.adjacency = std::move(adj);
  std::vector<float> fimg(n * px);
  for (std::size_t i = 0; i < n; ++i) {
    const auto chan = set.chan(nodes[i]);
    for (std::size_t k = 0; k < ch; ++k) c.channels[i * ch + k] = static_cast<float>(chan[k]);
    const auto v = set.vec(nodes[i]);
    std::copy(v.begin(), v.end(), c.positions.begin() + static_cast<std::ptrdiff_t>(i * set.dims));
  }

  // Render and encode one silhouette per node, in parallel (each worker owns its scratch).
  const BodyModel model(set.skeleton);
  const int threads = opt.threads > 0 ? opt.threads : std::max(1u, std::thread::hardware_concurrency());
  std::atomic<std::size_t> next{0}, done{0};
  std::atomic<bool> failed{false};
  auto worker = [&] {
    SilhouetteRenderer renderer(model, cam);
    SilhouetteEncoder enc(opt.canonical, cam.width, cam.height);
    Image8 mask(cam.width, cam.height, 1);
    std::vector<Vec3> pts(2 * set.skeleton.joints.size());
    std::vector<double> frame(ch);
    for (std::size_t i; (i = next++) < n;) {
      for (std::size_t k = 0; k < ch; ++k) frame[k] = c.channels[i * ch + k];
      pose_points(set.skeleton, frame, opt.scale, pts);
      renderer.render(pts, mask);
      const Rect box = mask_bounds(mask);
      if (!enc.encode(mask, box, {fimg.data() + i * px, px}, {c.images.data() + i * px, px})) failed = true;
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

FramePipeline::FramePipeline(const Graph& g, const PipelineOptions& opt)
    : seg_(g.camera().width, g.camera().height, opt.segment),
      enc_(g.canonical(), g.camera().width, g.camera().height),
      tracker_(g, opt.tracker),
      f_(static_cast<std::size_t>(g.canonical().pixels())),
      q_(static_cast<std::size_t>(g.canonical().pixels())) {
  sil_.mask = Image8(g.camera().width, g.camera().height, 1);
}

bool FramePipeline::process(const FrameView& frame, TrackOutput& out) noexcept {
  person_ = seg_.segment(frame, sil_) && enc_.encode(sil_.mask, sil_.box, f_, q_);
  return tracker_.push(person_ ? std::span<const std::uint8_t>(q_) : std::span<const std::uint8_t>(), out);
}

}  // namespace posegraph
