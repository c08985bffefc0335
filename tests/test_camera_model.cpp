#include "algo/vision/camera_model.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>

using namespace posegraph;

namespace {

const char* kDefault = R"([camera]
width = 640
height = 480
fov_y_deg = 45.0
position_m = [0.0, 1.0, 4.0]
look_at_m = [0.0, 0.9, 0.0]
)";

bool contains(const std::string& s, const std::string& sub) {
  return s.find(sub) != std::string::npos;
}

}  // namespace

TEST(Camera, ParsesDefaultExample) {
  auto r = parse_camera(kDefault, "cam.toml");
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ(r->width, 640);
  EXPECT_EQ(r->height, 480);
  EXPECT_DOUBLE_EQ(r->fov_y_deg, 45.0);
  EXPECT_EQ(r->position, (Vec3{0.0, 1.0, 4.0}));
  EXPECT_EQ(r->look_at, (Vec3{0.0, 0.9, 0.0}));
  EXPECT_EQ(r->up, (Vec3{0.0, 1.0, 0.0}));
  EXPECT_EQ(*r, CameraModel{});  // the example is the default camera
}

TEST(Camera, IntegersAcceptedForNumbersAndOptionalUp) {
  auto r = parse_camera(
      "[camera]\nwidth = 320\nheight = 240\nfov_y_deg = 60\nposition_m = [1, 2, 3]\n"
      "look_at_m = [0, 1, 0]\nup = [0, 0, 1]\n",
      "c.toml");
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_DOUBLE_EQ(r->fov_y_deg, 60.0);
  EXPECT_EQ(r->position, (Vec3{1, 2, 3}));
  EXPECT_EQ(r->up, (Vec3{0, 0, 1}));
}

TEST(Camera, FormatRoundTrips) {
  CameraModel c;
  c.width = 1280;
  c.height = 720;
  c.fov_y_deg = 38.123456789012345;
  c.position = {0.1, 1.2345678901234567, -3.0};
  c.look_at = {1e-7, 0.9, 2.0};
  c.up = {0.0, 1.0, 0.1};
  const std::string text = format_camera(c);
  auto r = parse_camera(text, "fmt.toml");
  ASSERT_TRUE(r.ok()) << r.error() << "\n" << text;
  EXPECT_EQ(*r, c);
}

TEST(Camera, LoadFromFileAndMissingFile) {
  const std::string path = ::testing::TempDir() + "posegraph_cam_test.toml";
  {
    std::ofstream f(path);
    f << kDefault;
  }
  auto r = load_camera(path);
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ(r->width, 640);
  std::remove(path.c_str());
  auto bad = load_camera(path);
  ASSERT_FALSE(bad.ok());
  EXPECT_TRUE(contains(bad.error(), path)) << bad.error();
}

TEST(Camera, UnknownKeyNamesFileLineAndKey) {
  auto r = parse_camera(
      "[camera]\nheight = 480\nfov_y_deg = 45.0\nwidht = 640\n"
      "position_m = [0.0, 1.0, 4.0]\nlook_at_m = [0.0, 0.9, 0.0]\n",
      "cam.toml");
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(contains(r.error(), "cam.toml:4: unknown key camera.widht")) << r.error();
}

TEST(Camera, UnknownTableRefused) {
  auto r = parse_camera(std::string(kDefault) + "\n[lens]\nk1 = 0.1\n", "cam.toml");
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(contains(r.error(), "cam.toml:8:")) << r.error();
  EXPECT_TRUE(contains(r.error(), "lens")) << r.error();
}

TEST(Camera, WrongTypeNamesKeyAndLine) {
  auto r = parse_camera(
      "[camera]\nwidth = \"640\"\nheight = 480\nfov_y_deg = 45.0\n"
      "position_m = [0.0, 1.0, 4.0]\nlook_at_m = [0.0, 0.9, 0.0]\n",
      "cam.toml");
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(contains(r.error(), "cam.toml:2: camera.width:")) << r.error();
  EXPECT_TRUE(contains(r.error(), "integer")) << r.error();

  auto v = parse_camera(
      "[camera]\nwidth = 640\nheight = 480\nfov_y_deg = 45.0\n"
      "position_m = [0.0, 1.0]\nlook_at_m = [0.0, 0.9, 0.0]\n",
      "cam.toml");
  ASSERT_FALSE(v.ok());
  EXPECT_TRUE(contains(v.error(), "cam.toml:5: camera.position_m:")) << v.error();

  auto e = parse_camera(
      "[camera]\nwidth = 640\nheight = 480\nfov_y_deg = 45.0\n"
      "position_m = [0.0, 1.0, 4.0]\nlook_at_m = [0.0, \"x\", 0.0]\n",
      "cam.toml");
  ASSERT_FALSE(e.ok());
  EXPECT_TRUE(contains(e.error(), "cam.toml:6: camera.look_at_m:")) << e.error();

  auto f = parse_camera(
      "[camera]\nwidth = 640.0\nheight = 480\nfov_y_deg = 45.0\n"
      "position_m = [0.0, 1.0, 4.0]\nlook_at_m = [0.0, 0.9, 0.0]\n",
      "cam.toml");
  ASSERT_FALSE(f.ok());
  EXPECT_TRUE(contains(f.error(), "cam.toml:2: camera.width:")) << f.error();
}

TEST(Camera, MissingKeyNamed) {
  auto r = parse_camera(
      "[camera]\nwidth = 640\nheight = 480\nfov_y_deg = 45.0\n"
      "look_at_m = [0.0, 0.9, 0.0]\n",
      "cam.toml");
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(contains(r.error(), "cam.toml:1: camera.position_m: missing")) << r.error();

  auto t = parse_camera("width = 640\n", "cam.toml");
  ASSERT_FALSE(t.ok());
  EXPECT_TRUE(contains(t.error(), "cam.toml:1:")) << t.error();

  auto none = parse_camera("", "empty.toml");
  ASSERT_FALSE(none.ok());
  EXPECT_TRUE(contains(none.error(), "empty.toml")) << none.error();
  EXPECT_TRUE(contains(none.error(), "camera")) << none.error();
}

TEST(Camera, OutOfRangeRefused) {
  auto w = parse_camera(
      "[camera]\nwidth = 8\nheight = 480\nfov_y_deg = 45.0\n"
      "position_m = [0.0, 1.0, 4.0]\nlook_at_m = [0.0, 0.9, 0.0]\n",
      "cam.toml");
  ASSERT_FALSE(w.ok());
  EXPECT_TRUE(contains(w.error(), "cam.toml:2: camera.width:")) << w.error();
  EXPECT_TRUE(contains(w.error(), "range")) << w.error();

  auto h = parse_camera(
      "[camera]\nwidth = 640\nheight = 10000\nfov_y_deg = 45.0\n"
      "position_m = [0.0, 1.0, 4.0]\nlook_at_m = [0.0, 0.9, 0.0]\n",
      "cam.toml");
  ASSERT_FALSE(h.ok());
  EXPECT_TRUE(contains(h.error(), "cam.toml:3: camera.height:")) << h.error();

  auto f = parse_camera(
      "[camera]\nwidth = 640\nheight = 480\nfov_y_deg = 175.0\n"
      "position_m = [0.0, 1.0, 4.0]\nlook_at_m = [0.0, 0.9, 0.0]\n",
      "cam.toml");
  ASSERT_FALSE(f.ok());
  EXPECT_TRUE(contains(f.error(), "cam.toml:4: camera.fov_y_deg:")) << f.error();

  auto n = parse_camera(
      "[camera]\nwidth = 640\nheight = 480\nfov_y_deg = nan\n"
      "position_m = [0.0, 1.0, 4.0]\nlook_at_m = [0.0, 0.9, 0.0]\n",
      "cam.toml");
  ASSERT_FALSE(n.ok());
  EXPECT_TRUE(contains(n.error(), "cam.toml:4: camera.fov_y_deg:")) << n.error();

  auto same = parse_camera(
      "[camera]\nwidth = 640\nheight = 480\nfov_y_deg = 45.0\n"
      "position_m = [0.0, 1.0, 4.0]\nlook_at_m = [0, 1, 4]\n",
      "cam.toml");
  ASSERT_FALSE(same.ok());
  EXPECT_TRUE(contains(same.error(), "cam.toml:6: camera.look_at_m:")) << same.error();

  auto up = parse_camera(
      "[camera]\nwidth = 640\nheight = 480\nfov_y_deg = 45.0\n"
      "position_m = [0.0, 1.0, 4.0]\nlook_at_m = [0.0, 1.0, 0.0]\nup = [0, 0, 2]\n",
      "cam.toml");
  ASSERT_FALSE(up.ok());
  EXPECT_TRUE(contains(up.error(), "cam.toml:7: camera.up:")) << up.error();
}

TEST(Camera, SyntaxErrorReportsLineAndColumn) {
  auto r = parse_camera("[camera]\nwidth = 640\nheight = = 480\n", "cam.toml");
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(contains(r.error(), "cam.toml:3:")) << r.error();

  auto dup = parse_camera("[camera]\nwidth = 640\nwidth = 320\n", "cam.toml");
  ASSERT_FALSE(dup.ok());
  EXPECT_TRUE(contains(dup.error(), "cam.toml:3:")) << dup.error();
}

TEST(Projector, LookAtHitsImageCentre) {
  const CameraModel cam;
  const Projector p(cam);
  double x = 0, y = 0, d = 0;
  ASSERT_TRUE(p.project(cam.look_at, x, y, d));
  EXPECT_NEAR(x, 320.0, 1e-9);
  EXPECT_NEAR(y, 240.0, 1e-9);
  EXPECT_NEAR(d, norm(cam.look_at - cam.position), 1e-12);
  EXPECT_NEAR(p.focal_px(), 240.0 / std::tan(deg2rad(22.5)), 1e-9);
}

TEST(Projector, AxesAndScale) {
  const CameraModel cam;
  const Projector p(cam);
  double cx = 0, cy = 0, cd = 0;
  ASSERT_TRUE(p.project(cam.look_at, cx, cy, cd));

  double x = 0, y = 0, d = 0;
  ASSERT_TRUE(p.project(cam.look_at + Vec3{0, 0.5, 0}, x, y, d));
  EXPECT_LT(y, cy - 10);  // above -> higher in the image
  EXPECT_NEAR(x, cx, 1e-9);

  ASSERT_TRUE(p.project(cam.look_at + Vec3{0.5, 0, 0}, x, y, d));
  EXPECT_GT(x, cx + 10);  // +X (the T-pose's left, facing the camera) is image right
  // A lateral offset at the look-at point scales with focal / depth.
  EXPECT_NEAR(x - cx, 0.5 * p.focal_px() / cd, 1e-6);

  // Points behind the camera, or within the near plane, are not projected.
  EXPECT_FALSE(p.project(cam.position + Vec3{0, 0, 1.0}, x, y, d));
  EXPECT_FALSE(p.project(cam.position, x, y, d));
  const Vec3 fwd = normalized(cam.look_at - cam.position);
  EXPECT_FALSE(p.project(cam.position + fwd * 0.04, x, y, d));
  EXPECT_TRUE(p.project(cam.position + fwd * 0.06, x, y, d));
}

TEST(Projector, PixelCentresAtHalf) {
  CameraModel cam;
  cam.width = 4;
  cam.height = 4;
  cam.fov_y_deg = 90.0;
  cam.position = {0, 0, 1};
  cam.look_at = {0, 0, 0};
  const Projector p(cam);
  EXPECT_NEAR(p.focal_px(), 2.0, 1e-12);
  double x = 0, y = 0, d = 0;
  // A ray through the centre of pixel (0, 0): offset (-1.5, -1.5) px from the centre at depth 1.
  ASSERT_TRUE(p.project(Vec3{-1.5 / 2.0, 1.5 / 2.0, 0}, x, y, d));
  EXPECT_NEAR(x, 0.5, 1e-12);
  EXPECT_NEAR(y, 0.5, 1e-12);
}
