// posegraph check-setup: the first thing an integrator runs (issue 8). From frames of the empty
// scene and of the person in the T-stance it reports how well the screen keys (the margin
// between the screen's and the person's chroma, green spill on the person, shadow area,
// regions of the empty scene the key does not remove), whether the person fits the frame with
// a margin, and whether their apparent size and foot line agree with the camera file (a
// standard body in the T-stance rendered through it). Writes one picture with the findings and
// exits 1 with the reasons when the installation is unusable. Needs OpenCV.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>
#if POSEGRAPH_HAVE_OPENCV
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#endif

#include "algo/core/units.h"
#include "algo/mocap/motion_gen.h"
#include "algo/offline/clip_renderer.h"
#include "algo/offline/render.h"
#include "algo/vision/plate.h"
#include "cli/commands.h"
#include "cli/common.h"
#include "cli/frame_source.h"

namespace posegraph::cli {
namespace {

struct CheckArgs {
  std::string empty, person, camera, out = "check-setup.png";
  int margin = 16;
  int max_frames = 30;
};

#if POSEGRAPH_HAVE_OPENCV
struct Findings {
  std::vector<std::string> unusable, warnings, info;
  void line(std::vector<std::string>& to, const char* fmt, double a = 0, double b = 0, double c = 0) {
    char buf[256];
    std::snprintf(buf, sizeof buf, fmt, a, b, c);
    to.emplace_back(buf);
  }
};

// Saturation along the screen's chroma direction, relative to the screen's own (1 = as the screen).
double screen_likeness(const ScreenModel& s, int b, int g, int r) {
  int y, u, v;
  bgr_to_ycbcr(b, g, r, y, u, v);
  const double su = s.u - 128.0, sv = s.v - 128.0, len = std::hypot(su, sv);
  if (len < 1 || s.saturation <= 0) return 0;
  const double along = ((u - 128.0) * su + (v - 128.0) * sv) / len;
  return along / std::max(y - 16, 8) / s.saturation;
}

int run_check(const CheckArgs& a) {
  auto cam = camera_or_default(a.camera);
  if (!cam) return fail(cam.error());
  const int w = cam->width, h = cam->height;
  auto read_frames = [&](const std::string& input, std::vector<cv::Mat>& out) -> Status {
    FrameSource src;
    if (Status s = src.open(input); !s) return s;
    cv::Mat f;
    std::string err;
    while (static_cast<int>(out.size()) < a.max_frames && src.next(f, err)) {
      if (f.cols != w || f.rows != h)
        return Error{input + ": frame " + std::to_string(out.size() + 1) + " is " + std::to_string(f.cols) + "x" +
                     std::to_string(f.rows) + ", the camera is " + std::to_string(w) + "x" + std::to_string(h)};
      out.push_back(f.clone());
    }
    if (!err.empty()) return Error{err};
    if (out.empty()) return Error{input + ": no frames"};
    return {};
  };
  std::vector<cv::Mat> empty, person;
  if (Status s = read_frames(a.empty, empty); !s) return fail(s.error());
  if (Status s = read_frames(a.person, person); !s) return fail(s.error());

  Findings fd;
  // The empty scene: the screen model, what the key leaves (objects, lights, unlit cloth),
  // shadows (screen chroma, much darker than the screen), and the plate.
  Segmenter seg(w, h);
  Silhouette sil;
  PlateBuilder pb(w, h);
  ScreenModel screen;
  int bad = 0;
  cv::Mat unkeyed(h, w, CV_8U, cv::Scalar(0));
  for (const cv::Mat& f : empty) {
    seg.segment(bgr_view(f), sil);
    if (sil.status == SegmentStatus::BadFrame) {
      ++bad;
      continue;
    }
    if (!screen.valid && seg.screen().valid) screen = seg.screen();
    if (sil.status == SegmentStatus::Person)
      for (int i = 0; i < w * h; ++i) unkeyed.data[i] |= sil.mask.data[static_cast<std::size_t>(i)];
    pb.add(bgr_view(f));
  }
  if (!screen.valid) {
    fd.unusable.push_back("no keying screen found in the empty scene (" + std::to_string(bad) + " of " +
                          std::to_string(empty.size()) + " frames unusable: black, saturated or no green/blue screen)");
  }
  const double unkeyed_share = cv::countNonZero(unkeyed) / static_cast<double>(w * h);
  long shadow = 0, screen_px = 0;
  if (screen.valid) {
    const cv::Mat& f = empty.front();
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const std::uint8_t* p = f.ptr<std::uint8_t>(y) + 3 * x;
        if (screen_likeness(screen, p[0], p[1], p[2]) < 0.6) continue;
        ++screen_px;
        int yy, u, v;
        bgr_to_ycbcr(p[0], p[1], p[2], yy, u, v);
        shadow += yy - 16 < 0.6 * (screen.y - 16);
      }
  }
  const double shadow_share = screen_px ? static_cast<double>(shadow) / static_cast<double>(screen_px) : 0.0;
  auto plate = pb.frames() ? pb.finish() : Result<CleanPlate>(Error{"no frame of the empty scene"});

  // The person: the frame with the largest silhouette (with the plate when there is one).
  Segmenter key(w, h), with_plate(w, h);
  if (plate) with_plate.set_plate(&*plate);
  Silhouette best, best_key;
  const cv::Mat* best_frame = nullptr;
  for (const cv::Mat& f : person) {
    Silhouette s, k;
    with_plate.segment(bgr_view(f), s);
    key.segment(bgr_view(f), k);
    if (s.status == SegmentStatus::Person && s.area > best.area) best = s, best_key = k, best_frame = &f;
  }
  Rect expect;
  {
    // A standard body (the generated skeleton) in the T-stance through the camera file.
    const Skeleton skel = make_cmu_like_skeleton();
    const BodyModel model(skel);
    const SilhouetteRenderer r(model, *cam);
    const Motion t = generate_motion(MotionKind::TPose);
    std::vector<Vec3> pts(2 * skel.joints.size());
    pose_points(skel, t.frame(0), kCmuMetresPerUnit, pts);
    Image8 m;
    r.render(pts, m, nullptr);
    expect = mask_bounds(m);
  }
  if (!best_frame) {
    fd.unusable.push_back("no person found in the T-stance frames");
  } else {
    const Rect& b = best.box;
    // Key margin and spill: how screen-like the person's pixels are (sure person below 0.30,
    // sure screen from 0.55 of the screen's saturation).
    std::vector<double> like;
    like.reserve(static_cast<std::size_t>(best.area));
    for (int y = b.y; y < b.y + b.height; ++y)
      for (int x = b.x; x < b.x + b.width; ++x)
        if (best.mask.row(y)[x]) {
          const std::uint8_t* p = best_frame->ptr<std::uint8_t>(y) + 3 * x;
          like.push_back(screen.valid ? screen_likeness(screen, p[0], p[1], p[2]) : 0.0);
        }
    std::sort(like.begin(), like.end());
    const double p95 = like.empty() ? 0 : like[like.size() * 95 / 100];
    const double spill = like.empty() ? 0
                                      : static_cast<double>(like.end() - std::lower_bound(like.begin(), like.end(), 0.30)) /
                                            static_cast<double>(like.size());
    fd.line(fd.info, "key margin: the person's most screen-like 5%% reach %.2f of the screen's saturation (margin %.2f)",
            p95, 1 - p95);
    fd.line(fd.info, "spill: %.1f%% of the person's pixels are screen-hued beyond the sure-person limit", 100 * spill);
    const double key_iou = mask_iou(best_key.mask, best.mask);
    if (plate) fd.line(fd.info, "key alone against key with plate: silhouette IoU %.3f", key_iou);
    if (1 - p95 < 0.3) fd.line(fd.warnings, "small key margin (%.2f): clothing close to the screen's colour", 1 - p95);
    if (spill > 0.05) fd.line(fd.warnings, "green spill on %.1f%% of the person: more distance to the screen or less fill light on it", 100 * spill);
    if (plate && key_iou < 0.85)
      fd.line(fd.warnings, "without the plate the silhouette differs a lot (IoU %.3f): keep the plate valid", key_iou);
    // Fits with margin.
    const int left = b.x, top = b.y, right = w - (b.x + b.width), bottom = h - (b.y + b.height);
    const int least = std::min({left, top, right, bottom});
    fd.line(fd.info, "person box %.0fx%.0f px, nearest border %.0f px", b.width, b.height, least);
    if (least < a.margin) {
      const char* side = least == left ? "left" : least == right ? "right" : least == top ? "top" : "bottom";
      fd.unusable.push_back("the person comes within " + std::to_string(least) + " px of the " + side +
                            " border (need " + std::to_string(a.margin) + "): move the camera back or zoom out");
    }
    // Apparent size and foot line against the camera file.
    if (!expect.empty()) {
      const double ratio = static_cast<double>(b.height) / expect.height;
      const int foot = b.y + b.height, efoot = expect.y + expect.height;
      fd.line(fd.info, "apparent height %.2f x the camera file's standard body; foot line y %.0f (expected %.0f)", ratio,
              foot, efoot);
      if (ratio < 0.7 || ratio > 1.4)
        fd.line(fd.unusable, "apparent size %.2f x what the camera file predicts: the camera file does not match the camera's placement",
                ratio);
      else if (ratio < 0.85 || ratio > 1.18)
        fd.line(fd.warnings, "apparent size %.2f x what the camera file predicts: check the camera's distance and focal length", ratio);
      if (std::abs(foot - efoot) > 0.1 * expect.height)
        fd.line(fd.warnings, "foot line %.0f px from the camera file's (y %.0f): check the camera's height and tilt",
                foot - efoot, efoot);
    }
  }
  fd.line(fd.info, "screen: Y %.0f, chroma (%.0f, %.0f)", screen.y, screen.u, screen.v);
  fd.line(fd.info, "shadow area: %.1f%% of the visible screen is much darker than the screen", 100 * shadow_share);
  fd.line(fd.info, "unkeyed in the empty scene: %.1f%% of the frame", 100 * unkeyed_share);
  if (shadow_share > 0.15) fd.line(fd.warnings, "shadows on %.1f%% of the screen: light the screen more evenly", 100 * shadow_share);
  if (unkeyed_share > 0.02)
    fd.line(fd.warnings, "%.1f%% of the empty scene does not key (objects, lights, unlit cloth): the plate learns them; "
            "[segment] ignore for what moves", 100 * unkeyed_share);
  if (!plate) fd.warnings.push_back("no clean plate could be made from the empty scene");

  // The picture: the person frame, its silhouette tinted, what does not key in red, the person's
  // box (green, red when unusable) and the camera file's expected box (yellow), the findings.
  cv::Mat pic = best_frame ? best_frame->clone() : empty.front().clone();
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = pic.ptr<std::uint8_t>(y) + 3 * x;
      if (best_frame && best.mask.row(y)[x]) p[0] = static_cast<std::uint8_t>(p[0] / 2 + 100);
      if (unkeyed.at<std::uint8_t>(y, x)) p[2] = 255, p[1] = static_cast<std::uint8_t>(p[1] / 2);
    }
  if (!expect.empty())
    cv::rectangle(pic, cv::Rect(expect.x, expect.y, expect.width, expect.height), cv::Scalar(0, 220, 255), 1);
  if (best_frame)
    cv::rectangle(pic, cv::Rect(best.box.x, best.box.y, best.box.width, best.box.height),
                  fd.unusable.empty() ? cv::Scalar(0, 255, 0) : cv::Scalar(0, 0, 255), 2);
  int ty = 16;
  auto text = [&](const std::string& s, const cv::Scalar& c) {
    cv::putText(pic, s, cv::Point(6, ty), cv::FONT_HERSHEY_PLAIN, 0.8, cv::Scalar(0, 0, 0), 3);
    cv::putText(pic, s, cv::Point(6, ty), cv::FONT_HERSHEY_PLAIN, 0.8, c, 1);
    ty += 13;
  };
  text(fd.unusable.empty() ? "usable" : "UNUSABLE", fd.unusable.empty() ? cv::Scalar(0, 255, 0) : cv::Scalar(0, 0, 255));
  for (const auto& s : fd.unusable) text(s, cv::Scalar(0, 0, 255));
  for (const auto& s : fd.warnings) text(s, cv::Scalar(0, 200, 255));
  for (const auto& s : fd.info) text(s, cv::Scalar(255, 255, 255));
  const std::string tmp = a.out + ".tmp.png";
  bool wrote = false;
  try {
    wrote = cv::imwrite(tmp, pic);
  } catch (const cv::Exception&) {
    wrote = false;
  }
  std::error_code ec;
  if (!wrote || (std::filesystem::rename(tmp, a.out, ec), ec)) {
    std::filesystem::remove(tmp, ec);
    return fail(a.out + ": cannot write the picture");
  }
  for (const auto& s : fd.info) std::printf("  %s\n", s.c_str());
  for (const auto& s : fd.warnings) std::printf("warning: %s\n", s.c_str());
  for (const auto& s : fd.unusable) std::printf("UNUSABLE: %s\n", s.c_str());
  std::printf("%s; picture %s\n", fd.unusable.empty() ? "setup usable" : "setup unusable", a.out.c_str());
  return fd.unusable.empty() ? 0 : kExitFail;
}
#else
int run_check(const CheckArgs&) {
  return fail("this posegraph was built without OpenCV: `check-setup` is not available; use a build with OpenCV");
}
#endif

}  // namespace

Command add_check_setup(CLI::App& app) {
  auto a = std::make_shared<CheckArgs>();
  auto* cmd = app.add_subcommand("check-setup", "Check a green-screen installation from the empty scene and a T-stance");
  cmd->add_option("--empty", a->empty, "Video file or folder of PNG/JPEG frames of the empty scene")
      ->required()
      ->check(CLI::ExistingPath);
  cmd->add_option("--person", a->person, "Video file or folder of frames of the person in the T-stance")
      ->required()
      ->check(CLI::ExistingPath);
  cmd->add_option("--camera", a->camera, "Camera file (default: the built-in 640x480 camera)")->check(CLI::ExistingFile);
  cmd->add_option("--out", a->out, "Picture of the findings to write (PNG)")->capture_default_str();
  cmd->add_option("--margin", a->margin, "Pixels the person must keep from every border")
      ->capture_default_str()
      ->check(CLI::Range(0, 1000));
  cmd->add_option("--max-frames", a->max_frames, "Read at most this many frames of each input")
      ->capture_default_str()
      ->check(CLI::Range(1, 10000));
  return {cmd, [a] { return run_check(*a); }};
}

}  // namespace posegraph::cli
