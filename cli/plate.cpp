// posegraph plate: a clean plate (algo/vision/plate.h) from a video or frame folder of the
// empty scene, for `track --plate` and posegraphd ([segment] plate). Unusable frames are left
// out; whatever else is in view (furniture, props) is learned into the plate, so the frames
// must show the scene without anybody. Needs OpenCV for decoding.
#include <cstdio>
#include <memory>
#if POSEGRAPH_HAVE_OPENCV
#include <opencv2/imgproc.hpp>
#endif

#include "algo/vision/plate.h"
#include "cli/commands.h"
#include "cli/common.h"
#include "cli/frame_source.h"

namespace posegraph::cli {
namespace {

struct PlateArgs {
  std::string input, out, camera;
  int max_frames = 100;
};

#if POSEGRAPH_HAVE_OPENCV
int run_plate(const PlateArgs& a) {
  auto cam = camera_or_default(a.camera);
  if (!cam) return fail(cam.error());
  FrameSource src;
  if (Status s = src.open(a.input); !s) return fail(s.error());
  PlateBuilder pb(cam->width, cam->height);
  Segmenter seg(cam->width, cam->height);
  Silhouette sil;
  cv::Mat frame;
  std::string err;
  int read = 0, with_person = 0, bad = 0;
  while (pb.frames() < a.max_frames && src.next(frame, err)) {
    ++read;
    if (frame.cols != cam->width || frame.rows != cam->height)
      return fail(a.input + ": frame " + std::to_string(read) + " is " + std::to_string(frame.cols) + "x" +
                  std::to_string(frame.rows) + ", the camera is " + std::to_string(cam->width) + "x" +
                  std::to_string(cam->height));
    if (!frame.isContinuous()) frame = frame.clone();
    const FrameView v = bgr_view(frame);
    seg.segment(v, sil);
    with_person += sil.status == SegmentStatus::Person;  // furniture counts too: learned
    if (sil.status == SegmentStatus::BadFrame) {
      ++bad;
      continue;
    }
    pb.add(v);
  }
  if (!err.empty()) return fail(err);
  if (pb.frames() == 0)
    return fail(a.input + ": no frame of the empty scene (" + std::to_string(read) + " read, " +
                std::to_string(bad) + " unusable)");
  auto plate = pb.finish();
  if (!plate) return fail(plate.error());
  if (Status s = plate->save(a.out); !s) return fail(s.error());
  const ScreenModel& sc = plate->screen();
  std::printf("plate %s: %dx%d from %d frames (%d unusable left out; %d showed objects off the screen, now part of "
              "the plate); screen Y %d U %d V %d%s\n",
              a.out.c_str(), plate->width(), plate->height(), plate->frames(), bad, with_person, sc.y, sc.u, sc.v,
              sc.valid ? "" : " (no keying screen seen: the plate alone will decide)");
  return 0;
}
#else
int run_plate(const PlateArgs&) {
  return fail("this posegraph was built without OpenCV: `plate` is not available; use a build with OpenCV");
}
#endif

}  // namespace

Command add_plate(CLI::App& app) {
  auto a = std::make_shared<PlateArgs>();
  auto* cmd = app.add_subcommand("plate", "Learn a clean plate from a video or frame folder of the empty scene");
  cmd->add_option("--input", a->input, "Video file or folder of PNG/JPEG frames of the empty scene")
      ->required()
      ->check(CLI::ExistingPath);
  cmd->add_option("--out", a->out, "Plate file to write")->required();
  cmd->add_option("--camera", a->camera, "Camera file (default: the built-in 640x480 camera)")->check(CLI::ExistingFile);
  cmd->add_option("--max-frames", a->max_frames, "Use at most this many frames")
      ->capture_default_str()
      ->check(CLI::Range(1, 100000));
  return {cmd, [a] { return run_plate(*a); }};
}

}  // namespace posegraph::cli
