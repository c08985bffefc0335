// The installation checks shared by `posegraph check-setup` and posegraphd
// (algo/vision/setup_check.h), on scenes from the project's renderer, in BGR and NV12.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "algo/core/units.h"
#include "algo/mocap/motion_gen.h"
#include "algo/offline/clip_renderer.h"
#include "algo/offline/scene.h"
#include "algo/vision/setup_check.h"

using namespace posegraph;
using L = SetupFindings::Level;

namespace {

bool has(const SetupFindings& fd, L level, const std::string& text) {
  for (int i = 0; i < fd.count; ++i)
    if (fd.lines[static_cast<std::size_t>(i)].level == level &&
        std::string(fd.lines[static_cast<std::size_t>(i)].text).find(text) != std::string::npos)
      return true;
  return false;
}

std::string dump(const SetupFindings& fd) {
  std::string s;
  for (int i = 0; i < fd.count; ++i) s += std::string(fd.lines[static_cast<std::size_t>(i)].text) + "\n";
  return s;
}

// The standard body in the T-stance through the default camera, composed into a scene.
struct TStance {
  Image8 bgr, truth;
  explicit TStance(const SceneOptions& opt) {
    const Motion t = generate_motion(MotionKind::TPose);
    ClipRenderer r(t.skeleton, CameraModel{}, kCmuMetresPerUnit);
    r.render(t.frame(0), 1);
    compose_scene(r.mask(), &r.parts(), opt, bgr, truth);
  }
};

Image8 empty_scene(const SceneOptions& opt) {
  Image8 none(640, 480, 1, 0), bgr, truth;
  compose_scene(none, nullptr, opt, bgr, truth);
  return bgr;
}

struct SceneResult {
  SetupFindings fd;
  double shadow = 0;
  ScreenModel screen;
};

SceneResult check_scene(const FrameView& f, int frames = 3) {
  Segmenter seg(640, 480);
  Silhouette sil;
  EmptySceneCheck c(640, 480);
  for (int i = 0; i < frames; ++i) {
    seg.segment(f, sil);
    c.add(f, seg, sil);
  }
  SceneResult r;
  c.report(r.fd);
  r.shadow = c.shadow_share();
  r.screen = c.screen();
  EXPECT_EQ(c.frames(), frames);
  return r;
}

}  // namespace

TEST(SetupCheck, EmptySceneFindsTheScreenInBgrAndNv12Alike) {
  const Image8 bgr = empty_scene({});
  Nv12Image nv;
  bgr_to_nv12(bgr, nv);
  const SceneResult a = check_scene(bgr.view_bgr()), b = check_scene(nv.view());
  EXPECT_TRUE(a.fd.usable()) << dump(a.fd);
  EXPECT_TRUE(b.fd.usable()) << dump(b.fd);
  EXPECT_TRUE(has(a.fd, L::Info, "screen: Y")) << dump(a.fd);
  EXPECT_LT(a.shadow, 0.05);
  EXPECT_NEAR(a.shadow, b.shadow, 0.02);
  EXPECT_NEAR(a.screen.u, b.screen.u, 3);
  EXPECT_NEAR(a.screen.v, b.screen.v, 3);
  EXPECT_FALSE(has(a.fd, L::Warning, "shadows"));
}

TEST(SetupCheck, AShadowOnTheScreenIsReported) {
  Image8 bgr = empty_scene({});
  for (int y = 360; y < 480; ++y)  // the floor (the lower quarter) in shadow: half the light
    for (int x = 0; x < 3 * 640; ++x) bgr.row(y)[x] = static_cast<std::uint8_t>(bgr.row(y)[x] / 2);
  const SceneResult r = check_scene(bgr.view_bgr());
  EXPECT_GT(r.shadow, 0.2) << dump(r.fd);
  EXPECT_LT(r.shadow, 0.3) << dump(r.fd);
  EXPECT_TRUE(has(r.fd, L::Warning, "shadows on")) << dump(r.fd);
  EXPECT_FALSE(has(r.fd, L::Warning, "does not key")) << dump(r.fd);  // the key takes shadows as screen
}

TEST(SetupCheck, NoScreenIsUnusable) {
  const Image8 black(640, 480, 3, 0);
  const SceneResult r = check_scene(black.view_bgr(), 4);
  EXPECT_FALSE(r.fd.usable());
  EXPECT_TRUE(has(r.fd, L::Unusable, "no keying screen found in the empty scene (4 of 4 frames unusable"))
      << dump(r.fd);
}

// The person: spill raises the spill share and warns; the standard body through the camera it
// was rendered with agrees in size; a camera file that predicts another size, or a margin the
// person does not keep, makes the installation unusable.
TEST(SetupCheck, PersonSpillMarginAndSizeAgainstTheCamera) {
  SceneOptions clean, spilled;
  spilled.light_clothes = true;
  spilled.spill = 0.35;
  const TStance a(clean), b(spilled);
  const Rect expected = standard_tstance_box(CameraModel{});
  ASSERT_FALSE(expected.empty());
  auto check = [&](const Image8& bgr, const PersonCheckOptions& po, bool nv12) {
    Segmenter seg(640, 480);
    Silhouette sil;
    Nv12Image nv;
    bgr_to_nv12(bgr, nv);
    const FrameView f = nv12 ? nv.view() : bgr.view_bgr();
    seg.segment(f, sil);
    SetupFindings fd;
    check_person(f, sil, seg.screen(), po, fd);
    return fd;
  };
  PersonCheckOptions po;
  po.expected = expected;
  for (bool nv12 : {false, true}) {
    SCOPED_TRACE(nv12 ? "NV12" : "BGR");
    const SetupFindings ok = check(a.bgr, po, nv12);
    EXPECT_TRUE(ok.usable()) << dump(ok);
    EXPECT_TRUE(has(ok, L::Info, "apparent height")) << dump(ok);
    EXPECT_FALSE(has(ok, L::Warning, "apparent size")) << dump(ok);
    EXPECT_FALSE(has(ok, L::Warning, "green spill")) << dump(ok);
    const SetupFindings sp = check(b.bgr, po, nv12);
    EXPECT_TRUE(has(sp, L::Warning, "green spill on")) << dump(sp);
  }
  PersonCheckOptions far = po;
  far.expected.height = expected.height / 2;  // the camera file puts the body twice as far away
  EXPECT_TRUE(has(check(a.bgr, far, false), L::Unusable, "the camera file does not match"));
  PersonCheckOptions wide = po;
  wide.margin = 400;
  EXPECT_TRUE(has(check(a.bgr, wide, false), L::Unusable, "border (need 400)"));
  Silhouette none;
  SetupFindings fd;
  check_person(a.bgr.view_bgr(), none, ScreenModel{}, po, fd);
  EXPECT_TRUE(has(fd, L::Unusable, "no person found"));
}

TEST(SetupCheck, FindingsAreBoundedAndCounted) {
  SetupFindings fd;
  for (int i = 0; i < 40; ++i) fd.add(i % 2 ? L::Warning : L::Info, "line %d with a long text %s", i, std::string(300, 'x').c_str());
  EXPECT_EQ(fd.count, SetupFindings::kMaxLines);
  EXPECT_EQ(fd.count_of(L::Warning), SetupFindings::kMaxLines / 2);
  EXPECT_TRUE(fd.usable());
  EXPECT_STREQ(fd.first(L::Unusable), nullptr);
  EXPECT_EQ(std::string(fd.first(L::Warning)).rfind("line 1 with", 0), 0u);
  EXPECT_LT(std::string(fd.first(L::Info)).size(), sizeof(SetupFindings::Line::text));
}
