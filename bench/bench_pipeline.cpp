// Per-frame processing from a decoded 640x480 frame to a pose, stage by stage, on a graph built
// with BuildOptions' defaults (about 5,700 nodes from the CMU clips). Image decoding is
// excluded (frames are rendered into memory first).
//
//   ./build/bench/bench_pipeline --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
//
// Graph: built at start-up from the CMU clips in $POSEGRAPH_MOCAP_DIR (or ../shared/mocap/train)
// with the default settings, else from generated motions (fewer nodes; the figure printed
// says how many).
// $POSEGRAPH_BENCH_GRAPHS (graph files separated by ':') adds BM_FramePipelineGraph/NAME: the
// whole frame on each of those graphs, with and without the colour cues, in the same run
// (the cost-against-density table of issue 9).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>

#include "algo/offline/evaluate.h"
#include "algo/match/matcher.h"
#include "algo/mocap/motion_gen.h"
#include "algo/offline/build.h"
#include "algo/offline/clip_renderer.h"
#include "algo/track/frame_pipeline.h"
#include "tests/mocap_dir.h"

using namespace posegraph;
namespace fs = std::filesystem;

namespace {

struct Fixture {
  Graph graph;
  std::vector<Image8> frames;                 // BGR 640x480 test frames
  std::vector<Silhouette> sils;               // their segmentations
  std::vector<std::vector<std::uint8_t>> qs;  // their canonical quantised images
  std::vector<std::vector<float>> fs_;        // and unquantised
  std::vector<float> node_float;              // N x pixels, for the float reference
  std::string source;
};

std::vector<Motion> cmu_clips(const std::string& dir) {
  std::vector<Motion> out;
  std::vector<std::string> files;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.path().extension() == ".bvh") files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  for (const auto& f : files) {
    const std::string base = fs::path(f).filename().string();
    if (base.rfind("08_", 0) == 0) continue;  // the held-out subject (see the eval note)
    auto m = read_bvh(f);
    if (m) out.push_back(std::move(m).value());
  }
  return out;
}

Fixture& fixture() {
  static Fixture* fx = [] {
    auto* f = new Fixture;
    const std::string mocap = test::mocap_dir();
    BuildOptions bo;
    std::vector<Motion> clips;
    if (fs::exists(mocap + "/02_01.bvh")) {
      clips = cmu_clips(mocap);
      f->source = "CMU clips";
    } else {
      clips = generate_training_set(6, 8);
      bo.node_threshold = 0.15;
      bo.edge_threshold = 0.4;
      f->source = "generated motions";
    }
    auto g = build_graph(clips, CameraModel{}, bo, {}, nullptr, &f->node_float);
    if (!g) {
      std::fprintf(stderr, "bench: %s\n", g.error().c_str());
      std::exit(1);
    }
    f->graph = std::move(g).value();
    std::printf("graph: %d nodes, %d edges from %s\n", f->graph.node_count(), f->graph.edge_count(), f->source.c_str());

    // A test clip (generated, so it is the same everywhere), rendered at 30 fps.
    const Motion clip = generate_demo_motion({});
    const CameraModel cam = f->graph.camera();
    ClipRenderer r(clip.skeleton, cam, bo.scale);
    Segmenter seg(cam.width, cam.height);
    SilhouetteEncoder enc(f->graph.canonical(), cam.width, cam.height);
    const std::size_t px = static_cast<std::size_t>(f->graph.canonical().pixels());
    for (int i = 0; i < clip.frame_count(); i += 4) {
      Image8 bgr = r.render(clip.frame(i), static_cast<unsigned>(i));
      Silhouette s;
      if (!seg.segment(bgr.view_bgr(), s)) continue;
      std::vector<std::uint8_t> q(px);
      std::vector<float> fl(px);
      enc.encode(s.mask, s.box, fl, q);
      f->frames.push_back(std::move(bgr));
      f->sils.push_back(std::move(s));
      f->qs.push_back(std::move(q));
      f->fs_.push_back(std::move(fl));
    }
    return f;
  }();
  return *fx;
}

void BM_Segmentation(benchmark::State& st) {
  Fixture& f = fixture();
  Segmenter seg(f.graph.camera().width, f.graph.camera().height);
  Silhouette s;
  std::size_t i = 0;
  for (auto _ : st) {
    benchmark::DoNotOptimize(seg.segment(f.frames[i++ % f.frames.size()].view_bgr(), s));
  }
}
BENCHMARK(BM_Segmentation)->Unit(benchmark::kMicrosecond);

void BM_DistanceImage(benchmark::State& st) {
  Fixture& f = fixture();
  SilhouetteEncoder enc(f.graph.canonical(), f.graph.camera().width, f.graph.camera().height);
  std::vector<float> fl(static_cast<std::size_t>(f.graph.canonical().pixels()));
  std::vector<std::uint8_t> q(fl.size());
  std::size_t i = 0;
  for (auto _ : st) {
    const Silhouette& s = f.sils[i++ % f.sils.size()];
    benchmark::DoNotOptimize(enc.encode(s.mask, s.box, fl, q));
  }
}
BENCHMARK(BM_DistanceImage)->Unit(benchmark::kMicrosecond);

// Every node scored, fixed point (what a global re-search costs), with the given dot-product
// kernel (the process default: $POSEGRAPH_MATCHER_KERNEL, else the fastest this CPU has).
void match_fixed_all_nodes(benchmark::State& st, const MatcherKernel& k) {
  Fixture& f = fixture();
  Matcher m(f.graph, k);
  std::size_t i = 0;
  Score best = 0;
  for (auto _ : st) {
    m.set_input(f.qs[i++ % f.qs.size()]);
    for (int v = 0; v < f.graph.node_count(); ++v) best = std::max(best, m.score(v));
    benchmark::DoNotOptimize(best);
  }
  st.counters["nodes"] = f.graph.node_count();
  st.SetLabel(k.name);
}
void BM_MatchFixedAllNodes(benchmark::State& st) {
  match_fixed_all_nodes(st, matcher_kernel());
}
BENCHMARK(BM_MatchFixedAllNodes)->Unit(benchmark::kMicrosecond);

// One canonical-size dot product on images already in L1: the kernel alone, no memory traffic.
void dot_u8_in_cache(benchmark::State& st, const MatcherKernel& k) {
  const int n = fixture().graph.canonical().pixels();
  std::vector<std::uint8_t> a(static_cast<std::size_t>(n)), b(a.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    a[i] = static_cast<std::uint8_t>(i * 7), b[i] = static_cast<std::uint8_t>(i * 13 + 5);
  for (auto _ : st) {
    benchmark::DoNotOptimize(a.data());
    benchmark::DoNotOptimize(k.dot_u8(a.data(), b.data(), n));
  }
  st.SetBytesProcessed(static_cast<std::int64_t>(st.iterations()) * 2 * n);
  st.SetLabel(k.name);
}

// The coarse bound's dot product (a frame's block sums with every node's) over all nodes, with
// the kernel's general dot_u16 or with dot_coarse (block sums at most kCoarseMax), the form
// Matcher::upper_bound uses on a graph whose sums are in range.
void coarse_all_nodes(benchmark::State& st, const MatcherKernel& k, bool narrow) {
  Fixture& f = fixture();
  const int nc = f.graph.coarse_count();
  std::vector<std::uint16_t> in(static_cast<std::size_t>(nc));
  image_stats(f.qs[0].data(), f.graph.canonical(), in.data());
  const auto dot = narrow ? k.dot_coarse : k.dot_u16;
  std::uint64_t s = 0;
  for (auto _ : st) {
    for (int v = 0; v < f.graph.node_count(); ++v) s += dot(in.data(), f.graph.coarse(v), nc);
    benchmark::DoNotOptimize(s);
  }
  st.counters["nodes"] = f.graph.node_count();
  st.SetLabel(k.name);
}

// The same once per kernel this binary and CPU have (BM_MatchFixedAllNodes/kernel:NAME, the
// dot product alone as BM_MatchDotU8InCache/kernel:NAME, the coarse dot products as
// BM_CoarseAllNodes/kernel:NAME/dot_u16 and /dot_coarse), so the scalar reference and the
// vector paths compare in one run. Registered during static initialisation, right after the
// one above.
const int kPerKernelMatchBenchmarks = [] {
  for (std::string_view name : available_matcher_kernels()) {
    const MatcherKernel* k = find_matcher_kernel(name);
    const std::string bm = "BM_MatchFixedAllNodes/kernel:" + std::string(name);
    benchmark::RegisterBenchmark(bm.c_str(), [k](benchmark::State& st) {
      match_fixed_all_nodes(st, *k);
    })->Unit(benchmark::kMicrosecond);
    benchmark::RegisterBenchmark(("BM_MatchDotU8InCache/kernel:" + std::string(name)).c_str(),
                                 [k](benchmark::State& st) { dot_u8_in_cache(st, *k); });
    for (bool narrow : {false, true})
      benchmark::RegisterBenchmark(
          ("BM_CoarseAllNodes/kernel:" + std::string(name) + (narrow ? "/dot_coarse" : "/dot_u16")).c_str(),
          [k, narrow](benchmark::State& st) { coarse_all_nodes(st, *k, narrow); })
          ->Unit(benchmark::kMicrosecond);
  }
  return 0;
}();

// The same in double precision on unquantised images (the reference).
void BM_MatchFloatAllNodes(benchmark::State& st) {
  Fixture& f = fixture();
  const std::size_t px = static_cast<std::size_t>(f.graph.canonical().pixels());
  std::size_t i = 0;
  double best = 0;
  for (auto _ : st) {
    const auto& in = f.fs_[i++ % f.fs_.size()];
    for (int v = 0; v < f.graph.node_count(); ++v)
      best = std::max(best, ncc_reference(in, {f.node_float.data() + v * px, px}));
    benchmark::DoNotOptimize(best);
  }
}
BENCHMARK(BM_MatchFloatAllNodes)->Unit(benchmark::kMicrosecond);

// Tracker step (trimmed candidates + cascade + DP path selection) on pre-encoded frames.
void BM_TrackerStep(benchmark::State& st) {
  Fixture& f = fixture();
  TrackerOptions to;
  to.mode = static_cast<TrackMode>(st.range(0));
  to.lag = static_cast<int>(st.range(1));
  Tracker t(f.graph, to);
  TrackOutput o;
  std::size_t i = 0;
  for (auto _ : st) {
    benchmark::DoNotOptimize(t.push(f.qs[i++ % f.qs.size()], o));
  }
  const auto& c = t.counters().cascade;
  st.counters["cand/frame"] = static_cast<double>(c.candidates) / static_cast<double>(t.counters().frames);
  st.counters["full/frame"] = static_cast<double>(c.full) / static_cast<double>(t.counters().frames);
}
BENCHMARK(BM_TrackerStep)
    ->ArgNames({"mode", "lag"})
    ->Args({static_cast<int>(TrackMode::Trimmed), 12})
    ->Args({static_cast<int>(TrackMode::Trimmed), 0})
    ->Args({static_cast<int>(TrackMode::Full), 12})
    ->Args({static_cast<int>(TrackMode::Global), 0})
    ->Unit(benchmark::kMicrosecond);

// The whole per-frame path: decoded BGR frame -> segmentation -> distance image -> trimmed
// matching -> path selection -> committed pose.
void BM_FramePipeline(benchmark::State& st) {
  Fixture& f = fixture();
  PipelineOptions po;
  po.tracker.lag = static_cast<int>(st.range(0));
  if (!st.range(1)) po.tracker.appearance.weight = po.tracker.appearance.facing_weight = 0;  // colour cue off
  po.tracker.twins = st.range(2) != 0;
  if (!po.tracker.twins) po.tracker.turn_cost = 0;
  FramePipeline p(f.graph, po);
  TrackOutput o;
  std::size_t i = 0;
  for (auto _ : st) {
    benchmark::DoNotOptimize(p.process(f.frames[i++ % f.frames.size()].view_bgr(), o));
  }
}
BENCHMARK(BM_FramePipeline)
    ->ArgNames({"lag", "appearance", "twins"})
    ->Args({12, 1, 1})
    ->Args({0, 1, 1})
    ->Args({12, 0, 0})  // as before issue 9: no colour cue, no twins among the candidates
    ->Args({0, 0, 0})
    ->Unit(benchmark::kMicrosecond);

// The output pose the daemon publishes: blend_channels() over the tracker's outputs for the test
// frames (lag 12; blend candidates, temporal half-width), one output per iteration; not part of
// BM_FramePipeline (which includes the tracker's choice of the blend nodes).
void BM_OutputBlend(benchmark::State& st) {
  Fixture& f = fixture();
  PipelineOptions po;
  po.tracker.lag = 12;
  po.tracker.blend = static_cast<int>(st.range(0));
  po.tracker.temporal = static_cast<int>(st.range(1));
  FramePipeline p(f.graph, po);
  std::vector<TrackOutput> outs;
  TrackOutput o;
  for (const Image8& fr : f.frames)
    if (p.process(fr.view_bgr(), o)) outs.push_back(o);
  while (p.flush(o)) outs.push_back(o);
  if (outs.empty()) {
    st.SkipWithError("no outputs");
    return;
  }
  std::vector<float> pose(static_cast<std::size_t>(f.graph.skeleton().channel_count));
  std::size_t i = 0;
  double nodes = 0;
  for (const TrackOutput& x : outs) nodes += x.blend_count;
  for (auto _ : st) {
    blend_channels(f.graph, outs[i++ % outs.size()], pose);
    benchmark::DoNotOptimize(pose.data());
  }
  st.counters["nodes/blend"] = nodes / static_cast<double>(outs.size());
}
BENCHMARK(BM_OutputBlend)
    ->ArgNames({"blend", "temporal"})
    ->Args({8, 3})
    ->Args({8, 0})
    ->Args({1, 0})
    ->Unit(benchmark::kMicrosecond);

// The whole frame on other graphs ($POSEGRAPH_BENCH_GRAPHS), same frames, in the same run.
void frame_pipeline_on(benchmark::State& st, const Graph& g, bool cues) {
  Fixture& f = fixture();
  PipelineOptions po;
  po.tracker.lag = 12;
  // cues: the tracker's defaults (twins, colour and facing cues, turn cost); otherwise the
  // silhouette alone, as before issue 9.
  if (!cues) {
    po.tracker.appearance.weight = po.tracker.appearance.facing_weight = 0;
    po.tracker.twins = false, po.tracker.turn_cost = 0;
  }
  FramePipeline p(g, po);
  TrackOutput o;
  std::size_t i = 0;
  for (auto _ : st) {
    benchmark::DoNotOptimize(p.process(f.frames[i++ % f.frames.size()].view_bgr(), o));
  }
  const auto& c = p.tracker().counters().cascade;
  st.counters["nodes"] = g.node_count();
  st.counters["degree"] = 2.0 * g.edge_count() / g.node_count();
  const double frames = static_cast<double>(p.tracker().counters().frames);
  st.counters["cand/frame"] = static_cast<double>(c.candidates) / frames;
  st.counters["full/frame"] = static_cast<double>(c.full) / frames;
  st.counters["states/frame"] = static_cast<double>(c.survivors) / frames;
}

const int kPerGraphBenchmarks = [] {
  const char* env = std::getenv("POSEGRAPH_BENCH_GRAPHS");
  if (!env || !*env) return 0;
  static std::vector<std::unique_ptr<Graph>> graphs;
  std::string list = env;
  for (std::size_t at = 0; at <= list.size();) {
    const std::size_t end = std::min(list.find(':', at), list.size());
    const std::string path = list.substr(at, end - at);
    at = end + 1;
    if (path.empty()) continue;
    auto g = Graph::load(path);
    if (!g) {
      std::fprintf(stderr, "bench: %s\n", g.error().c_str());
      std::exit(1);
    }
    graphs.push_back(std::make_unique<Graph>(std::move(g).value()));
    const Graph* gp = graphs.back().get();
    const std::string name = fs::path(path).stem().string();
    for (bool cues : {true, false})
      benchmark::RegisterBenchmark(("BM_FramePipelineGraph/" + name + (cues ? "/cues" : "/silhouette")).c_str(),
                                   [gp, cues](benchmark::State& st) { frame_pipeline_on(st, *gp, cues); })
          ->Unit(benchmark::kMicrosecond);
  }
  return 0;
}();

}  // namespace

BENCHMARK_MAIN();
