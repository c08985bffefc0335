#pragma once
// Pinhole camera of the installation, read from a TOML camera file:
//   [camera]
//   width = 640
//   height = 480
//   fov_y_deg = 45.0
//   position_m = [0.0, 1.0, 4.0]
//   look_at_m = [0.0, 0.9, 0.0]
// World: Y up, metres, floor at y = 0; the CMU T-pose faces +Z, i.e. towards that camera.
#include <string>
#include <string_view>

#include "algo/core/geometry.h"
#include "algo/core/result.h"

namespace posegraph {

struct CameraModel {
  int width = 640;
  int height = 480;
  double fov_y_deg = 45.0;
  Vec3 position{0.0, 1.0, 4.0};
  Vec3 look_at{0.0, 0.9, 0.0};
  Vec3 up{0.0, 1.0, 0.0};

  bool operator==(const CameraModel&) const = default;
};

// Unknown keys, missing keys, wrong types and out-of-range values are refused with
// "FILE:LINE: camera.KEY: message".
Result<CameraModel> load_camera(const std::string& path);
Result<CameraModel> parse_camera(std::string_view toml_text, const std::string& name_for_errors);
std::string format_camera(const CameraModel& cam);  // TOML text that parse_camera reads back

// World -> pixel projection (pixel centres at integer + 0.5; y grows downwards).
class Projector {
 public:
  explicit Projector(const CameraModel& cam);
  // Returns false when the point is behind the camera (depth <= near plane).
  bool project(const Vec3& world, double& px, double& py, double& depth) const;
  double focal_px() const { return f_; }  // focal length in pixels (vertical)

 private:
  CameraModel cam_;
  Vec3 right_, up_, fwd_;
  double f_ = 1;
};

}  // namespace posegraph
