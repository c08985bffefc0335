// Which way the person faces: the body model's face and hair, per-node part labels, heading and
// mirror twins, and tracking on held-out CMU subjects rendered with another build and other
// colours (skipped with a message without the CMU clips).
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "algo/mocap/joints.h"
#include "algo/mocap/posture.h"
#include "algo/offline/evaluate.h"
#include "test_body.h"
#include "test_support.h"

using namespace posegraph;
namespace fs = std::filesystem;

namespace {

int count_label(const Image8& parts, PartLabel l) {
  int n = 0;
  for (std::uint8_t v : parts.data) n += part_label_of(v) == l;
  return n;
}

}  // namespace

TEST(Facing, FaceShowsOnlyTowardsTheCamera) {
  const Skeleton s = test::cmu_person(false);
  const CameraModel cam;
  ClipRenderer r(s, cam, kCmuMetresPerUnit);
  std::vector<double> frame(static_cast<std::size_t>(s.channel_count), 0.0);
  r.render(frame, 0, {}, 0);
  const Image8 mask0 = r.mask(), parts0 = r.parts();
  r.render(frame, 0, {}, 180);
  const Image8 parts180 = r.parts();
  const int face0 = count_label(parts0, PartLabel::Face), hair0 = count_label(parts0, PartLabel::Hair);
  const int face180 = count_label(parts180, PartLabel::Face), hair180 = count_label(parts180, PartLabel::Hair);
  std::printf("  facing the camera: face %d hair %d px; facing away: face %d hair %d px\n", face0, hair0, face180, hair180);
  // The zero pose faces +z, the default camera's side: mostly face, hair on top.
  EXPECT_GT(face0, 2 * hair0 / 3);
  EXPECT_GT(hair0, 0);
  // Turned away: the head is hair (the neck below it still skin).
  EXPECT_GT(hair180, face0);
  EXPECT_LT(face180, face0 / 2);
  // The face changes no silhouette pixel: the turned mask is the mirror of the first.
  int differ = 0;
  for (int y = 0; y < mask0.height; ++y)
    for (int x = 0; x < mask0.width; ++x) differ += (mask0.row(y)[x] != 0) != (r.mask().row(y)[mask0.width - 1 - x] != 0);
  EXPECT_LT(differ, 200);
}
