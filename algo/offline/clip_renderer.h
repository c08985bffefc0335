#pragma once
// Rendered clips: the frames of a BVH clip as the installation's camera would see them, with
// their true silhouettes. For test clips, demos, graph building and accuracy evaluation.
#include <span>
#include <vector>

#include "algo/core/geometry.h"
#include "algo/core/image.h"
#include "algo/mocap/bvh.h"
#include "algo/offline/render.h"
#include "algo/vision/camera_model.h"

namespace posegraph {

// World points (joints then End Sites, metres) of one BVH frame for rendering: the body stands
// at the origin (the root's horizontal translation is removed; height and rotation are kept).
void pose_points(const Skeleton& skel, std::span<const double> frame, double scale, std::span<Vec3> points);

// The box a standard adult (the generated skeleton) standing in the T-stance at the origin
// occupies in the camera's image: what `check-setup` and posegraphd compare the person with.
Rect standard_tstance_box(const CameraModel& cam);

// A body build other than the default adult: `girth` scales every capsule radius, `limbs`
// the length of the upper arms, forearms, thighs and shins.
struct BodyBuild {
  double girth = 1.0;
  double limbs = 1.0;
};
// The skeleton with its arm and leg bones scaled by `limbs`.
Skeleton with_limb_scale(const Skeleton& skel, double limbs);

// Renders frames of a clip as the installation's camera would see them: the body standing at
// the origin (pose_points), its silhouette, and a green-screen colour frame around it. Used to
// make test clips, demos and accuracy evaluations. Buffers are reused between frames.
class ClipRenderer {
 public:
  ClipRenderer(const Skeleton& skel, const CameraModel& cam, double scale, const BodyBuild& build = {});
  // The BGR frame for one BVH frame; `seed` varies the sensor noise per frame. `yaw_deg`
  // turns the whole body about the vertical through its root (a clip facing elsewhere).
  const Image8& render(std::span<const double> frame, unsigned seed, const GreenScreenOptions& screen = {},
                       double yaw_deg = 0);
  const Image8& mask() const { return mask_; }    // the true silhouette of the last frame
  const Image8& parts() const { return parts_; }  // its part ids (render.h)

 private:
  Skeleton skel_;
  double scale_;
  BodyModel model_;
  SilhouetteRenderer renderer_;
  Image8 mask_, parts_, bgr_;
  std::vector<Vec3> points_;
};

}  // namespace posegraph
