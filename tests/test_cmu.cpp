// Acceptance on real motion capture (CMU clips in ../shared or $POSEGRAPH_MOCAP_DIR; skipped
// with a message where absent). The graph is built from every subject but 08 at the default
// thresholds (about 1,400 nodes); subject 08's walking clips are the held-out test set.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "algo/offline/evaluate.h"
#include "paper_build.h"
#include "test_support.h"

using namespace posegraph;
namespace fs = std::filesystem;

namespace {

std::vector<std::string> clips(bool held_out) {
  std::vector<std::string> out;
  for (const auto& e : fs::directory_iterator(test::mocap_dir()))
    if (e.path().extension() == ".bvh" && (e.path().filename().string().rfind("08_", 0) == 0) == held_out)
      out.push_back(e.path().string());
  std::sort(out.begin(), out.end());
  return out;
}

struct Built {
  Graph graph;
  std::vector<float> node_float;
  BuildReport report;
};

const Built& built() {
  static const Built b = [] {
    Built r;
    std::vector<Motion> train;
    for (const auto& f : clips(false)) {
      auto m = read_bvh(f);
      EXPECT_TRUE(m.ok()) << m.error();
      if (m) train.push_back(std::move(m).value());
    }
    auto g = build_graph(train, CameraModel{}, test::paper_build_options(), {}, &r.report, &r.node_float);
    EXPECT_TRUE(g.ok()) << g.error();
    if (g) r.graph = std::move(g).value();
    return r;
  }();
  return b;
}

}  // namespace

TEST(Cmu, GraphAtThePapersScale) {
  POSEGRAPH_REQUIRE_MOCAP();
  const Built& b = built();
  std::printf("  %d clips, %d postures -> %d nodes, %d edges, mean degree %.1f, %zu bytes/node, %.1f s\n", b.report.clips,
              b.report.frames, b.report.nodes, b.report.edges, b.report.mean_degree, b.graph.bytes_per_node(),
              b.report.seconds);
  EXPECT_GT(b.graph.node_count(), 1100);
  EXPECT_LT(b.graph.node_count(), 1800);
  EXPECT_LT(b.graph.bytes_per_node(), 3200u);
}

TEST(Cmu, FixedPointAgreesWithFloatReferenceOnRealFrames) {
  POSEGRAPH_REQUIRE_MOCAP();
  const Built& b = built();
  const Graph& g = b.graph;
  const std::size_t px = static_cast<std::size_t>(g.canonical().pixels());
  Matcher m(g);
  const CameraModel cam = g.camera();
  Segmenter seg(cam.width, cam.height);
  SilhouetteEncoder enc(g.canonical(), cam.width, cam.height);
  Silhouette sil;
  std::vector<float> f(px);
  std::vector<std::uint8_t> q(px);
  int frames = 0, same_best = 0;
  double worst = 0;
  for (const auto& path : clips(true)) {
    auto clip = read_bvh(path);
    ASSERT_TRUE(clip.ok()) << clip.error();
    ClipRenderer r(clip->skeleton, cam, g.meta().scale);
    for (int i = 0; i < clip->frame_count(); i += 8) {
      const Image8& bgr = r.render(clip->frame(i), static_cast<unsigned>(i));
      ASSERT_TRUE(seg.segment(bgr.view_bgr(), sil));
      ASSERT_TRUE(enc.encode(sil.mask, sil.box, f, q));
      m.set_input(q);
      int best_fixed = 0, best_float = 0;
      Score bs = -kScoreOne;
      double bf = -2;
      for (int v = 0; v < g.node_count(); ++v) {
        const Score s = m.score(v);
        const double d = ncc_reference(f, {b.node_float.data() + static_cast<std::size_t>(v) * px, px});
        worst = std::max(worst, std::abs(score_to_double(s) - d));
        if (s > bs) bs = s, best_fixed = v;
        if (d > bf) bf = d, best_float = v;
      }
      ++frames;
      same_best += best_fixed == best_float;
    }
  }
  std::printf("  %d frames: largest |fixed - float| = %.5f, same best node in %.1f%%\n", frames, worst,
              100.0 * same_best / frames);
  EXPECT_GT(frames, 50);
  EXPECT_LT(worst, 0.02);
  EXPECT_GE(same_best, 0.99 * frames);
}

TEST(Cmu, PathSelectionOnHeldOutSubject) {
  POSEGRAPH_REQUIRE_MOCAP();
  const Graph& g = built().graph;
  EvalOptions eo;
  double path = 0, global = 0, oracle = 0, single = 0, w = 0;
  int differs = 0;
  for (const auto& f : clips(true)) {
    auto clip = read_bvh(f);
    ASSERT_TRUE(clip.ok()) << clip.error();
    auto r = evaluate_clip(g, *clip, fs::path(f).stem().string(), eo);
    ASSERT_TRUE(r.ok()) << r.error();
    std::printf("  %-6s %4d frames  path %6.1f  greedy %6.1f  global %6.1f  oracle %6.1f  single %6.1f mm  trimmed!=full %d\n",
                r->name.c_str(), r->frames, r->path_mm, r->greedy_mm, r->global_mm, r->oracle_mm, r->single_mm,
                r->trimmed_differs);
    path += r->path_mm * r->frames, global += r->global_mm * r->frames, oracle += r->oracle_mm * r->frames;
    single += r->single_mm * r->frames, w += r->frames, differs += r->trimmed_differs;
  }
  path /= w, global /= w, oracle /= w, single /= w;
  std::printf("  overall path %.1f  global %.1f  oracle %.1f  single %.1f mm  path/oracle %.2f  trimmed!=full %.1f%%\n",
              path, global, oracle, single, path / oracle, 100.0 * differs / w);
  EXPECT_LT(path, global);         // path selection beats per-frame global search
  EXPECT_LE(path, 1.8 * oracle);   // the acceptance bound on walking clips
  EXPECT_LT(path, 0.9 * single);   // far from what an image-blind matcher could do
  EXPECT_LT(differs, 0.05 * w);    // trimming rarely changes the answer
}
