#include "algo/offline/clip_renderer.h"

#include "algo/core/units.h"
#include "algo/mocap/joints.h"
#include "algo/mocap/motion_gen.h"
#include "algo/vision/segment.h"

namespace posegraph {

void pose_points(const Skeleton& skel, std::span<const double> frame, double scale, std::span<Vec3> points) {
  const std::size_t j = skel.joints.size();
  forward_kinematics(skel, frame, scale, points.subspan(0, j), points.subspan(j, j));
  // Stand at the origin: remove the root's horizontal position (X and Z world axes).
  const Vec3 root = points[0];
  for (Vec3& p : points) p.x -= root.x, p.z -= root.z;
}

Rect standard_tstance_box(const CameraModel& cam) {
  const Skeleton skel = make_cmu_like_skeleton();
  const BodyModel model(skel);
  const SilhouetteRenderer r(model, cam);
  const Motion t = generate_motion(MotionKind::TPose);
  std::vector<Vec3> pts(2 * skel.joints.size());
  pose_points(skel, t.frame(0), kCmuMetresPerUnit, pts);
  Image8 m;
  r.render(pts, m, nullptr);
  return mask_bounds(m);
}

Skeleton with_limb_scale(const Skeleton& skel, double limbs) {
  Skeleton out = skel;
  const std::vector<JointLabel> lab = label_joints(skel);
  for (std::size_t j = 0; j < out.joints.size(); ++j) {
    const int p = out.joints[j].parent;
    if (p < 0) continue;
    const JointRole r = lab[static_cast<std::size_t>(p)].role;
    if (r == JointRole::UpperArm || r == JointRole::ForeArm || r == JointRole::UpLeg || r == JointRole::Leg)
      out.joints[j].offset = out.joints[j].offset * limbs;
  }
  return out;
}

ClipRenderer::ClipRenderer(const Skeleton& skel, const CameraModel& cam, double scale, const BodyBuild& build)
    : skel_(build.limbs == 1.0 ? skel : with_limb_scale(skel, build.limbs)),
      scale_(scale),
      model_(skel_, build.girth),
      renderer_(model_, cam),
      mask_(cam.width, cam.height, 1),
      parts_(cam.width, cam.height, 1),
      points_(2 * skel.joints.size()) {}

const Image8& ClipRenderer::render(std::span<const double> frame, unsigned seed, const GreenScreenOptions& screen,
                                   double yaw_deg) {
  pose_points(skel_, frame, scale_, points_);
  if (yaw_deg != 0) {
    const Mat3 r = axis_rotation(1, yaw_deg);
    for (Vec3& p : points_) p = r * p;
  }
  renderer_.render(points_, mask_, &parts_);
  GreenScreenOptions so = screen;
  so.seed = screen.seed + seed;
  compose_green_screen(mask_, &parts_, so, bgr_);
  return bgr_;
}

}  // namespace posegraph
