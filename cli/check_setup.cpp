// posegraph check-setup: the first thing an integrator runs (issue 8). From frames of the empty
// scene and of the person in the T-stance it reports how well the screen keys (the margin
// between the screen's and the person's chroma, green spill on the person, shadow area,
// regions of the empty scene the key does not remove), whether the person fits the frame with
// a margin, and whether their apparent size and foot line agree with the camera file (a
// standard body in the T-stance rendered through it). Writes one picture with the findings and
// exits 1 with the reasons when the installation is unusable. Needs OpenCV.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>
#if POSEGRAPH_HAVE_OPENCV
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#endif

#include "algo/offline/clip_renderer.h"
#include "algo/vision/plate.h"
#include "algo/vision/setup_check.h"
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

  // The empty scene (algo/vision/setup_check.h, the checks posegraphd runs too) and its plate.
  using L = SetupFindings::Level;
  SetupFindings fd;
  Segmenter seg(w, h);
  Silhouette sil;
  PlateBuilder pb(w, h);
  EmptySceneCheck scene(w, h);
  for (const cv::Mat& f : empty) {
    seg.segment(bgr_view(f), sil);
    scene.add(bgr_view(f), seg, sil);
    if (sil.status != SegmentStatus::BadFrame) pb.add(bgr_view(f));
  }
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
  PersonCheckOptions po;
  po.margin = a.margin;
  po.expected = standard_tstance_box(*cam);
  if (plate && best_frame) po.key_iou = mask_iou(best_key.mask, best.mask);
  check_person(best_frame ? bgr_view(*best_frame) : bgr_view(person.front()), best, scene.screen(), po, fd);
  scene.report(fd);
  if (!plate) fd.add(L::Warning, "no clean plate could be made from the empty scene");
  const Rect expect = po.expected;

  // The picture: the person frame, its silhouette tinted, what does not key in red, the person's
  // box (green, red when unusable) and the camera file's expected box (yellow), the findings.
  cv::Mat pic = best_frame ? best_frame->clone() : empty.front().clone();
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = pic.ptr<std::uint8_t>(y) + 3 * x;
      if (best_frame && best.mask.row(y)[x]) p[0] = static_cast<std::uint8_t>(p[0] / 2 + 100);
      if (scene.unkeyed().row(y)[x]) p[2] = 255, p[1] = static_cast<std::uint8_t>(p[1] / 2);
    }
  if (!expect.empty())
    cv::rectangle(pic, cv::Rect(expect.x, expect.y, expect.width, expect.height), cv::Scalar(0, 220, 255), 1);
  if (best_frame)
    cv::rectangle(pic, cv::Rect(best.box.x, best.box.y, best.box.width, best.box.height),
                  fd.usable() ? cv::Scalar(0, 255, 0) : cv::Scalar(0, 0, 255), 2);
  int ty = 16;
  auto text = [&](const std::string& s, const cv::Scalar& c) {
    cv::putText(pic, s, cv::Point(6, ty), cv::FONT_HERSHEY_PLAIN, 0.8, cv::Scalar(0, 0, 0), 3);
    cv::putText(pic, s, cv::Point(6, ty), cv::FONT_HERSHEY_PLAIN, 0.8, c, 1);
    ty += 13;
  };
  const bool usable = fd.usable();
  text(usable ? "usable" : "UNUSABLE", usable ? cv::Scalar(0, 255, 0) : cv::Scalar(0, 0, 255));
  const L order[] = {L::Unusable, L::Warning, L::Info};
  const cv::Scalar colour[] = {cv::Scalar(0, 0, 255), cv::Scalar(0, 200, 255), cv::Scalar(255, 255, 255)};
  for (int k = 0; k < 3; ++k)
    for (int i = 0; i < fd.count; ++i)
      if (fd.lines[static_cast<std::size_t>(i)].level == order[k]) text(fd.lines[static_cast<std::size_t>(i)].text, colour[k]);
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
  const char* prefix[] = {"UNUSABLE: ", "warning: ", "  "};
  for (int k = 2; k >= 0; --k)
    for (int i = 0; i < fd.count; ++i)
      if (fd.lines[static_cast<std::size_t>(i)].level == order[k])
        std::printf("%s%s\n", prefix[k], fd.lines[static_cast<std::size_t>(i)].text);
  std::printf("%s; picture %s\n", usable ? "setup usable" : "setup unusable", a.out.c_str());
  return usable ? 0 : kExitFail;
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
