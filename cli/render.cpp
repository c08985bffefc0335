// posegraph render: a BVH clip as green-screen PNG frames through a camera. Needs OpenCV (for
// writing PNG); a build without it (a cross build) says so.
#include <cstdio>
#include <filesystem>
#include <memory>
#if POSEGRAPH_HAVE_OPENCV
#include <opencv2/imgcodecs.hpp>
#endif

#include "algo/core/units.h"
#include "algo/offline/clip_renderer.h"
#include "cli/commands.h"
#include "cli/common.h"

namespace posegraph::cli {
namespace fs = std::filesystem;

#if POSEGRAPH_HAVE_OPENCV
int render_clip(const Motion& clip, const CameraModel& cam, double scale, int every, const std::string& out,
                unsigned seed) {
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) return fail(out + ": cannot create folder: " + ec.message());
  ClipRenderer renderer(clip.skeleton, cam, scale);
  ProgressLine progress;
  int written = 0;
  const int total = (clip.frame_count() + every - 1) / every;
  for (int f = 0; f < clip.frame_count(); f += every) {
    const Image8& bgr = renderer.render(clip.frame(f), seed + static_cast<unsigned>(f));
    char name[32];
    std::snprintf(name, sizeof name, "frame_%05d.png", written);
    const cv::Mat m(bgr.height, bgr.width, CV_8UC3, const_cast<std::uint8_t*>(bgr.data.data()));
    if (!cv::imwrite((fs::path(out) / name).string(), m)) return fail(out + "/" + name + ": cannot write");
    progress("rendering", ++written, total);
  }
  std::printf("wrote %d frames to %s\n", written, out.c_str());
  return 0;
}
#else
// Built without OpenCV (a cross build for a board): no image files to write.
int render_clip(const Motion&, const CameraModel&, double, int, const std::string&, unsigned) {
  return fail("this posegraph was built without OpenCV: `render` (and the demo) are not available");
}
#endif

namespace {

struct RenderArgs {
  std::string clip, camera, out;
  int every = 1;
  double scale = kCmuMetresPerUnit;
};

int run_render(const RenderArgs& a) {
  auto m = read_bvh(a.clip);
  if (!m) return fail(m.error());
  auto cam = camera_or_default(a.camera);
  if (!cam) return fail(cam.error());
  return render_clip(*m, *cam, a.scale, a.every, a.out, 1);
}

}  // namespace

Command add_render(CLI::App& app) {
  auto a = std::make_shared<RenderArgs>();
  auto* cmd = app.add_subcommand("render", "Render green-screen PNG frames of a clip");
  cmd->add_option("CLIP", a->clip, "BVH clip")->required()->check(CLI::ExistingFile);
  cmd->add_option("--camera", a->camera, "Camera file (TOML)")->check(CLI::ExistingFile);
  cmd->add_option("--out", a->out, "Output folder")->required();
  cmd->add_option("--every", a->every, "Render every K-th frame")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--scale", a->scale, "Metres per BVH unit")->capture_default_str()->check(CLI::PositiveNumber);
  return {cmd, [a] { return run_render(*a); }};
}

}  // namespace posegraph::cli
