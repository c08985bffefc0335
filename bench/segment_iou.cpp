// Silhouette IoU of the segmenter per scene condition (algo/offline/scene.h), today's key
// (legacy) against the new one, BGR and NV12, without and with a clean plate, in one table.
//
//   ./build/bench/segment_iou [--frames DIR CONDITION]   (writes that condition's frames as PNG)
//   ./build/bench/segment_iou --list CONDITION   (also prints every frame's IoU of that condition)
//   ./build/bench/segment_iou --only C1,C2   (only these conditions: for quick looks)
//   ./build/bench/segment_iou --mix-person   (the "new" columns with SegmentOptions::mix_person)
//   ./build/bench/segment_iou --digest   (also prints an FNV-1a digest of every mask of every
//                                         column: a speed change must leave it unchanged)
//
// Threshold choices were made on the "tune" rows only (seed 1; T-pose, walk, arm raise; the
// standard build). The "held" rows were never looked at while choosing: other conditions (a
// blue screen, everything at once), other motions (reach, squat, wave, turn), another seed and
// two other body builds (10% taller, 10% shorter), and later: a steep gradient, a screen with
// its left half dim, other clothing (grey-green shirt and khaki trousers, black) and skin tones.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "algo/core/units.h"
#include "algo/mocap/motion_gen.h"
#include "algo/offline/clip_renderer.h"
#include "algo/offline/render.h"
#include "algo/offline/scene.h"
#include "algo/vision/plate.h"
#include "algo/vision/segment.h"
#if POSEGRAPH_HAVE_OPENCV
#include <opencv2/imgcodecs.hpp>
#endif

using namespace posegraph;

namespace {

struct Condition {
  const char* name;
  bool held;
  SceneOptions scene;
  bool prop = false;
};

std::vector<Condition> conditions() {
  std::vector<Condition> c;
  auto add = [&](const char* name, bool held, auto edit, bool prop = false) {
    Condition k{name, held, SceneOptions{}, prop};
    edit(k.scene);
    c.push_back(k);
  };
  add("clean", false, [](SceneOptions&) {});
  add("clean_strong_gradient", false, [](SceneOptions& s) { s.gradient = 0.5, s.noise_sigma = 6; });
  add("spill_light_clothes", false, [](SceneOptions& s) { s.light_clothes = true, s.spill = 0.3; });
  add("floor_and_cast_shadow", false, [](SceneOptions& s) { s.shadow = 0.6; });
  add("wrinkles_markers", false, [](SceneOptions& s) { s.wrinkles = 0.35, s.markers = true; });
  add("red_chair_touching", false, [](SceneOptions&) {}, true);
  add("dark_screen", false, [](SceneOptions& s) { s.screen_gain = 0.35; });
  add("bluish_screen", false, [](SceneOptions& s) { s.screen_bgr[0] = 120, s.screen_bgr[1] = 150, s.screen_bgr[2] = 45; });
  add("white_balance_shift", false, [](SceneOptions& s) { s.wb_bgr[0] = 1.15, s.wb_bgr[2] = 0.85; });
  add("motion_blur_12px", false, [](SceneOptions& s) { s.motion_blur = 12; });
  // A screen whose lower half is lit at a third (its own lights; a fault found last session).
  add("half_lit_screen", false, [](SceneOptions& s) { s.half_light = 1.0 / 3; });
  add("blue_screen", true, [](SceneOptions& s) { s.screen_bgr[0] = 190, s.screen_bgr[1] = 90, s.screen_bgr[2] = 35; });
  add("everything_dark", true, [](SceneOptions& s) {
    s.screen_gain = 0.5, s.light_clothes = true, s.spill = 0.35, s.shadow = 0.5, s.wrinkles = 0.3, s.markers = true;
    s.wb_bgr[0] = 0.9, s.wb_bgr[2] = 1.1, s.motion_blur = 6, s.gradient = 0.5, s.noise_sigma = 6;
  }, true);
  // Uneven lighting, clothing and skin never tuned on.
  add("steep_gradient", true, [](SceneOptions& s) { s.gradient = 1.0; });
  add("left_half_dim_screen", true, [](SceneOptions& s) { s.half_light = 0.45, s.half_left = true, s.shadow = 0.5; });
  add("grey_green_shirt_khaki", true, [](SceneOptions& s) {
    s.shirt_bgr[0] = 110, s.shirt_bgr[1] = 140, s.shirt_bgr[2] = 110;
    s.trousers_bgr[0] = 90, s.trousers_bgr[1] = 140, s.trousers_bgr[2] = 130, s.spill = 0.15;
  });
  add("dark_skin_light_clothes", true, [](SceneOptions& s) {
    s.skin_bgr[0] = 45, s.skin_bgr[1] = 65, s.skin_bgr[2] = 105, s.light_clothes = true, s.spill = 0.3;
  });
  // Motion blur at lengths and on clothes the gap rule was not chosen on.
  add("motion_blur_6px", true, [](SceneOptions& s) { s.motion_blur = 6; });
  add("motion_blur_20px", true, [](SceneOptions& s) { s.motion_blur = 20; });
  add("motion_blur_12px_light_clothes", true, [](SceneOptions& s) { s.motion_blur = 12, s.light_clothes = true, s.spill = 0.3; });
  add("light_skin_black_clothes", true, [](SceneOptions& s) {
    s.skin_bgr[0] = 175, s.skin_bgr[1] = 195, s.skin_bgr[2] = 240, s.spill = 0.15;
    s.shirt_bgr[0] = s.shirt_bgr[1] = s.shirt_bgr[2] = 30, s.trousers_bgr[0] = 35, s.trousers_bgr[1] = s.trousers_bgr[2] = 30;
  });
  return c;
}

struct Pose {
  std::vector<Vec3> points;
  double build;  // body scale
  bool held;
};

std::vector<Pose> poses(const Skeleton& skel) {
  std::vector<Pose> out;
  auto take = [&](MotionKind kind, unsigned seed, double build, bool held) {
    GenOptions g;
    g.seed = seed;
    const Motion m = generate_motion(kind, g);
    for (int i = 60; i < m.frame_count(); i += 180) {
      Pose p{std::vector<Vec3>(2 * skel.joints.size()), build, held};
      pose_points(skel, m.frame(i), kCmuMetresPerUnit * build, p.points);
      out.push_back(std::move(p));
    }
  };
  for (MotionKind k : {MotionKind::TPose, MotionKind::WalkInPlace, MotionKind::ArmRaise}) take(k, 1, 1.0, false);
  for (MotionKind k : {MotionKind::Reach, MotionKind::Squat, MotionKind::Wave, MotionKind::Turn}) {
    take(k, 5, 1.1, true);
    take(k, 6, 0.9, true);
  }
  return out;
}

struct Stat {
  std::vector<double> v;
  double median() {
    if (v.empty()) return 0;
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  }
  double worst() const { return v.empty() ? 0 : *std::min_element(v.begin(), v.end()); }
};

constexpr int kColumns = 5;
const char* kColumnNames[kColumns] = {"old BGR", "new BGR", "new NV12", "new+plate BGR", "new+plate NV12"};

}  // namespace

int main(int argc, char** argv) {
  std::string dump_dir, dump_cond, list_cond, only;
  bool digest = false, mix_person = false;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--frames") == 0 && i + 2 < argc) {
      dump_dir = argv[++i], dump_cond = argv[++i];
    } else if (std::strcmp(argv[i], "--digest") == 0) {
      digest = true;
    } else if (std::strcmp(argv[i], "--list") == 0 && i + 1 < argc) {
      list_cond = argv[++i];
    } else if (std::strcmp(argv[i], "--mix-person") == 0) {
      mix_person = true;
    } else if (std::strcmp(argv[i], "--only") == 0 && i + 1 < argc) {
      only = std::string(",") + argv[++i] + ",";
    } else {
      std::fprintf(stderr, "usage: segment_iou [--frames DIR CONDITION] [--list CONDITION] [--only C1,C2,...] [--digest] [--mix-person]\n");
      return 2;
    }
  }
  const Skeleton skel = make_cmu_like_skeleton();
  const BodyModel model(skel);
  const CameraModel cam{};
  const SilhouetteRenderer renderer(model, cam);
  const std::vector<Pose> ps = poses(skel);
  const std::vector<Condition> conds = conditions();

  // The chair stands beside the standard build's T-pose, touching its right leg.
  Image8 mask, parts, bgr, truth;
  renderer.render(ps[0].points, mask, &parts);
  const Rect tb = mask_bounds(mask);
  const Rect chair{tb.x + tb.width / 2 + tb.height / 12, tb.y + tb.height / 2, tb.height / 4, tb.height / 2};

  std::printf("%-24s %-5s %5s", "condition", "set", "n");
  for (const char* c : kColumnNames) std::printf(" | %-16s", c);
  std::printf("\n%-24s %-5s %5s", "", "", "");
  for (int c = 0; c < kColumns; ++c) std::printf(" | %7s %8s", "median", "worst");
  std::printf("\n");
  Stat hard_all[kColumns], hard_tune[kColumns], hard_held[kColumns], clean_all[kColumns];
  SegmentOptions legacy, opts;
  legacy.legacy = true;
  opts.mix_person = mix_person;
  Nv12Image nv;
  std::uint64_t hash[kColumns];
  std::fill(hash, hash + kColumns, 14695981039346656037ULL);
  auto fold = [](std::uint64_t& hv, const Silhouette& sil) {
    for (std::uint8_t b : sil.mask.data) hv = (hv ^ b) * 1099511628211ULL;
    for (int b : {sil.box.x, sil.box.y, sil.box.width, sil.box.height, sil.area, static_cast<int>(sil.status)})
      hv = (hv ^ static_cast<std::uint32_t>(b)) * 1099511628211ULL;
  };
  for (const Condition& cond : conds) {
    if (!dump_dir.empty() && dump_cond != cond.name) continue;
    if (!only.empty() && only.find(std::string(",") + cond.name + ",") == std::string::npos) continue;
    SceneOptions so = cond.scene;
    if (cond.prop) so.prop = chair;
    // The plate: four frames of the empty scene (another noise seed each), at the plate's
    // white balance (the shift is what happens after it was learned).
    PlateBuilder pb(cam.width, cam.height);
    Image8 empty(cam.width, cam.height, 1, 0);
    for (unsigned k = 0; k < 4; ++k) {
      SceneOptions e = so;
      e.seed = 1000 + k;
      e.wb_bgr[0] = e.wb_bgr[1] = e.wb_bgr[2] = 1.0;
      compose_scene(empty, nullptr, e, bgr, truth);
      pb.add(bgr.view_bgr());
    }
    const CleanPlate plate = pb.finish().value();
    Stat tune[kColumns], held[kColumns];
    int n = 0;
    for (std::size_t pi = 0; pi < ps.size(); ++pi) {
      const Pose& p = ps[pi];
      renderer.render(p.points, mask, &parts);
      so.seed = static_cast<unsigned>(pi + (p.held ? 500 : 1));
      compose_scene(mask, &parts, so, bgr, truth);
      bgr_to_nv12(bgr, nv);
      if (!dump_dir.empty() && dump_cond == cond.name) {
#if POSEGRAPH_HAVE_OPENCV
        std::filesystem::create_directories(dump_dir);
        char name[64];
        std::snprintf(name, sizeof name, "/%04d.png", static_cast<int>(pi));
        cv::imwrite(dump_dir + name, cv::Mat(bgr.height, bgr.width, CV_8UC3, bgr.data.data()));
        if (pi == 0) {
          SceneOptions e = so;
          compose_scene(empty, nullptr, e, bgr, truth);
          std::filesystem::create_directories(dump_dir + "_empty");
          cv::imwrite(dump_dir + "_empty/0000.png", cv::Mat(bgr.height, bgr.width, CV_8UC3, bgr.data.data()));
          compose_scene(mask, &parts, so, bgr, truth);
        }
#endif
      }
      Silhouette sil;
      double r[kColumns];
      Segmenter old_seg(cam.width, cam.height, legacy), seg(cam.width, cam.height, opts),
          pseg(cam.width, cam.height, opts);
      pseg.set_plate(&plate);
      old_seg.segment(bgr.view_bgr(), sil), r[0] = mask_iou(sil.mask, truth), fold(hash[0], sil);
      seg.segment(bgr.view_bgr(), sil), r[1] = mask_iou(sil.mask, truth), fold(hash[1], sil);
      seg.segment(nv.view(), sil), r[2] = mask_iou(sil.mask, truth), fold(hash[2], sil);
      pseg.segment(bgr.view_bgr(), sil), r[3] = mask_iou(sil.mask, truth), fold(hash[3], sil);
      pseg.segment(nv.view(), sil), r[4] = mask_iou(sil.mask, truth), fold(hash[4], sil);
#if POSEGRAPH_HAVE_OPENCV
      if (!dump_dir.empty() && dump_cond == cond.name) {
        // Errors of the new key without a plate (BGR): magenta = extra, green = missed.
        seg.segment(bgr.view_bgr(), sil);
        cv::Mat o(bgr.height, bgr.width, CV_8UC3);
        for (std::size_t i = 0; i < truth.data.size(); ++i) {
          const bool a = sil.mask.data[i] != 0, t = truth.data[i] != 0;
          o.data[3 * i] = o.data[3 * i + 2] = a ? (t ? 255 : 255) : 0;
          o.data[3 * i + 1] = t ? 255 : 0;
        }
        char name[64];
        std::snprintf(name, sizeof name, "/err_%04d.png", static_cast<int>(pi));
        cv::imwrite(dump_dir + name, o);
      }
#endif
      if (list_cond == cond.name) {
        std::printf("  frame %3zu %-4s build %.1f", pi, p.held ? "held" : "tune", p.build);
        for (int c = 0; c < kColumns; ++c) std::printf(" %7.3f", r[c]);
        std::printf("\n");
      }
      for (int c = 0; c < kColumns; ++c) {
        (p.held ? held : tune)[c].v.push_back(r[c]);
        const bool clean = std::strncmp(cond.name, "clean", 5) == 0;
        (clean ? clean_all : hard_all)[c].v.push_back(r[c]);
        if (!clean) ((cond.held || p.held) ? hard_held : hard_tune)[c].v.push_back(r[c]);
      }
      ++n;
    }
    for (int h = 0; h < 2; ++h) {
      Stat* s = h ? held : tune;
      std::printf("%-24s %-5s %5zu", cond.name, (cond.held || h) ? "held" : "tune", s[0].v.size());
      for (int c = 0; c < kColumns; ++c) std::printf(" | %7.3f %8.3f", s[c].median(), s[c].worst());
      std::printf("\n");
    }
  }
  auto summary = [&](const char* name, Stat* s) {
    std::printf("%-30s %5zu", name, s[0].v.size());
    for (int c = 0; c < kColumns; ++c) std::printf(" | %7.3f %8.3f", s[c].median(), s[c].worst());
    std::printf("\n");
  };
  std::printf("\n");
  summary("ALL hard (no clean)", hard_all);
  summary("hard, tuning frames", hard_tune);
  summary("hard, held-out frames", hard_held);
  summary("clean scenes", clean_all);
  if (digest) {
    std::printf("\nmask digest");
    for (int c = 0; c < kColumns; ++c) std::printf(" | %s %016llx", kColumnNames[c], static_cast<unsigned long long>(hash[c]));
    std::printf("\n");
  }
  return 0;
}
