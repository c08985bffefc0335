#include "algo/offline/clip_renderer.h"

namespace posegraph {

void pose_points(const Skeleton& skel, std::span<const double> frame, double scale, std::span<Vec3> points) {
  const std::size_t j = skel.joints.size();
  forward_kinematics(skel, frame, scale, points.subspan(0, j), points.subspan(j, j));
  // Stand at the origin: remove the root's horizontal position (X and Z world axes).
  const Vec3 root = points[0];
  for (Vec3& p : points) p.x -= root.x, p.z -= root.z;
}

ClipRenderer::ClipRenderer(const Skeleton& skel, const CameraModel& cam, double scale)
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

}  // namespace posegraph
