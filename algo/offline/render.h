#pragma once
// Silhouette renderer: a character model of tapered capsules (head, neck, torso, pelvis,
// upper/lower arms, hands, thighs, shins, feet) with adult proportions, posed by forward
// kinematics and drawn through the installation's pinhole camera.
#include <cstdint>
#include <span>
#include <vector>

#include "algo/core/image.h"
#include "algo/graph/part_labels.h"
#include "algo/mocap/bvh.h"
#include "algo/vision/camera_model.h"

namespace posegraph {

struct Capsule {
  int from = -1, to = -1;       // point indices: < J is a joint, >= J is End Site of joint (i-J)
  double r0 = 0.05, r1 = 0.05;  // radii in metres at `from` and `to`
  std::uint8_t part = 0;        // body part id (colour in previews / demo frames)
};

// The body part label (graph PARTS section) of a renderer part id + 1, as the renderer's
// `parts` image holds it; PartLabel::None for 0.
PartLabel part_label_of(std::uint8_t part_value);

// Maps a skeleton's joints to body parts by name (CMU/cgspeed names and common aliases such as
// "LeftThigh", "l_knee"). Joints it does not recognise still get a thin capsule per bone, so
// any skeleton renders.
class BodyModel {
 public:
  // `girth` scales every radius (a slimmer or broader build than the default adult).
  explicit BodyModel(const Skeleton& skel, double girth = 1.0);
  std::span<const Capsule> capsules() const { return capsules_; }
  int joint_count() const { return joints_; }

  // The face: a skin patch on the front of the head capsule (the rest of the head is hair),
  // placed per pose from the head axis and the shoulder line. -1 when the skeleton lacks them.
  struct FaceGeometry {
    int head_from = -1, head_to = -1, shoulder_l = -1, shoulder_r = -1;
    double radius = 0;  // the head capsule's mean radius, metres
  };
  const FaceGeometry& face() const { return face_; }

 private:
  std::vector<Capsule> capsules_;
  int joints_ = 0;
  FaceGeometry face_;
};

// Renders a posed body. `points` has 2*J entries: J joint world positions (metres) followed by
// J End Site positions (as forward_kinematics' `joints` and `ends`).
// The mask is camera-sized, 255 = person, 0 = background. `parts` (optional, same size) gets
// the part id + 1 of the nearest capsule per person pixel, with the face (which changes no
// silhouette pixel) on the front of the head when the head faces the camera.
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

// Clothing, skin and hair colours (BGR, 0..255).
struct BodyPalette {
  struct Bgr {
    double b, g, r;
  };
  Bgr skin{125, 155, 225}, hair{35, 45, 70}, shirt{70, 55, 175}, sleeve{60, 50, 160},
      trousers{150, 50, 90}, shoes{50, 30, 100}, other{120, 110, 125};
};
// Seed 0: the default palette; any other seed draws a different person (skin tone, hair,
// shirt, trousers and shoes; nothing green enough to be keyed out).
BodyPalette palette_from_seed(unsigned seed);

struct GreenScreenOptions {
  unsigned seed = 1;
  double gradient = 0.35;    // lighting fall-off across the frame (0 = flat)
  double noise_sigma = 4.0;  // sensor noise, grey levels
  BodyPalette palette;       // the person's colours
};

// Sensor noise for composed frames: xorshift32, the sum of the four bytes of one draw is
// near-Gaussian (mean 510, sd 147.8), scaled to `sigma` grey levels. The same seed gives the
// same sequence.
class SensorNoise {
 public:
  SensorNoise(unsigned seed, double sigma) : state_(seed * 2654435761u + 0x9E3779B9u), gain_(sigma / 147.8) {
    if (state_ == 0) state_ = 1;
  }
  double operator()() {
    state_ ^= state_ << 13;
    state_ ^= state_ >> 17;
    state_ ^= state_ << 5;
    const int s = static_cast<int>((state_ & 0xFF) + ((state_ >> 8) & 0xFF) + ((state_ >> 16) & 0xFF) + (state_ >> 24));
    return (s - 510) * gain_;
  }

 private:
  std::uint32_t state_;
  double gain_;
};

// Composes a colour test frame (BGR24) from a mask and part ids: a green backdrop with a
// lighting gradient and noise, clothes and skin in non-green colours.
void compose_green_screen(const Image8& mask, const Image8* parts, const GreenScreenOptions& opt,
                          Image8& bgr_out);

}  // namespace posegraph
