// Segmentation alone, 640x480, one core: today's key (legacy) against the new one, on BGR and
// NV12 input, without and with a clean plate, in the same run.
//
//   ./build/bench/bench_segment --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <vector>

#include "algo/core/units.h"
#include "algo/mocap/motion_gen.h"
#include "algo/offline/clip_renderer.h"
#include "algo/offline/render.h"
#include "algo/offline/scene.h"
#include "algo/vision/plate.h"
#include "algo/vision/segment.h"

using namespace posegraph;

namespace {

struct Fixture {
  std::vector<Image8> bgr;
  std::vector<Nv12Image> nv12;
  CleanPlate plate;
};

// Frames of the generated demo motion in a studio scene (shadows, folds, markers, spill).
Fixture& fixture() {
  static Fixture* fx = [] {
    auto* f = new Fixture;
    const Motion clip = generate_demo_motion({});
    const Skeleton& skel = clip.skeleton;
    const BodyModel model(skel);
    const CameraModel cam{};
    const SilhouetteRenderer r(model, cam);
    std::vector<Vec3> pts(2 * skel.joints.size());
    Image8 mask, parts, truth;
    SceneOptions so;
    so.shadow = 0.5, so.wrinkles = 0.3, so.markers = true, so.spill = 0.15;
    for (int i = 0; i < clip.frame_count() && f->bgr.size() < 24; i += clip.frame_count() / 24) {
      pose_points(skel, clip.frame(i), kCmuMetresPerUnit, pts);
      r.render(pts, mask, &parts);
      so.seed = static_cast<unsigned>(i + 1);
      Image8 bgr;
      compose_scene(mask, &parts, so, bgr, truth);
      Nv12Image nv;
      bgr_to_nv12(bgr, nv);
      f->bgr.push_back(std::move(bgr));
      f->nv12.push_back(std::move(nv));
    }
    PlateBuilder pb(cam.width, cam.height);
    Image8 empty(cam.width, cam.height, 1, 0), bgr;
    for (unsigned k = 0; k < 4; ++k) {
      so.seed = 1000 + k;
      compose_scene(empty, nullptr, so, bgr, truth);
      pb.add(bgr.view_bgr());
    }
    f->plate = pb.finish().value();
    return f;
  }();
  return *fx;
}

void run(benchmark::State& st, bool legacy, bool nv12, bool plate) {
  Fixture& f = fixture();
  SegmentOptions o;
  o.legacy = legacy;
  Segmenter seg(640, 480, o);
  if (plate) seg.set_plate(&f.plate);
  Silhouette s;
  s.mask = Image8(640, 480, 1);
  std::size_t i = 0, found = 0;
  for (auto _ : st) {
    const std::size_t k = i++ % f.bgr.size();
    found += seg.segment(nv12 ? f.nv12[k].view() : f.bgr[k].view_bgr(), s);
    benchmark::DoNotOptimize(s.mask.data.data());
  }
  st.counters["found"] = static_cast<double>(found) / static_cast<double>(i ? i : 1);
}

}  // namespace

BENCHMARK_CAPTURE(run, old_bgr, true, false, false)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(run, old_nv12, true, true, false)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(run, new_bgr, false, false, false)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(run, new_nv12, false, true, false)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(run, new_bgr_plate, false, false, true)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(run, new_nv12_plate, false, true, true)->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
