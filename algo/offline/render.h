#pragma once
// Silhouette renderer: a character model of tapered capsules (head, neck, torso, pelvis,
// upper/lower arms, hands, thighs, shins, feet) with adult proportions, posed by forward
// kinematics and drawn through the installation's pinhole camera.
#include <cstdint>
#include <span>
#include <vector>

#include "algo/mocap/bvh.h"
#include "algo/vision/camera_model.h"
#include "algo/core/image.h"

namespace posegraph {

struct Capsule {
  int from = -1, to = -1;       // point indices: < J is a joint, >= J is End Site of joint (i-J)
  double r0 = 0.05, r1 = 0.05;  // radii in metres at `from` and `to`
  std::uint8_t part = 0;        // body part id (colour in previews / demo frames)
};

// Maps a skeleton's joints to body parts by name (CMU/cgspeed names and common aliases such as
// "LeftThigh", "l_knee"). Joints it does not recognise still get a thin capsule per bone, so
// any skeleton renders.
class BodyModel {
 public:
  explicit BodyModel(const Skeleton& skel);
  std::span<const Capsule> capsules() const { return capsules_; }
  int joint_count() const { return joints_; }

 private:
  std::vector<Capsule> capsules_;
  int joints_ = 0;
};

// Renders a posed body. `points` has 2*J entries: J joint world positions (metres) followed by
// J End Site positions (as forward_kinematics' `joints` and `ends`).
// The mask is camera-sized, 255 = person, 0 = background. `parts` (optional, same size) gets
// the part id + 1 of the nearest capsule per person pixel.
class SilhouetteRenderer {
 public:
  SilhouetteRenderer(const BodyModel& model, const CameraModel& cam);
  void render(std::span<const Vec3> points, Image8& mask, Image8* parts = nullptr) const;
  const CameraModel& camera() const { return cam_; }

 private:
  const BodyModel& model_;
  CameraModel cam_;
  Projector proj_;
};

struct GreenScreenOptions {
  unsigned seed = 1;
  double gradient = 0.35;    // lighting fall-off across the frame (0 = flat)
  double noise_sigma = 4.0;  // sensor noise, grey levels
};

// Composes a colour test frame (BGR24) from a mask and part ids: a green backdrop with a
// lighting gradient and noise, clothes and skin in non-green colours.
void compose_green_screen(const Image8& mask, const Image8* parts, const GreenScreenOptions& opt,
                          Image8& bgr_out);

}  // namespace posegraph
