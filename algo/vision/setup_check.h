#pragma once
// Installation checks (issue 8): how well the screen keys, whether the person fits the frame
// with a margin, and whether their apparent size and foot line agree with the camera file.
// One implementation for `posegraph check-setup` (cli/check_setup.cpp, which adds the picture)
// and for posegraphd, which runs the same checks on its first frames (daemon/setup_monitor.h).
// The findings are fixed-size text lines; adding frames and checking allocate nothing, so the
// daemon can run them on its vision thread.
#include <array>
#include <cstdint>

#include "algo/core/image.h"
#include "algo/vision/segment.h"

namespace posegraph {

struct SetupFindings {
  enum class Level : std::uint8_t { Info, Warning, Unusable };
  struct Line {
    Level level = Level::Info;
    char text[200] = {};
  };
  static constexpr int kMaxLines = 16;
  std::array<Line, kMaxLines> lines{};
  int count = 0;

  void add(Level level, const char* fmt, ...) noexcept __attribute__((format(printf, 3, 4)));
  int count_of(Level level) const noexcept;
  bool usable() const noexcept { return count_of(Level::Unusable) == 0; }
  // The first line of this level, or nullptr.
  const char* first(Level level) const noexcept;
  void clear() noexcept { count = 0; }
};

// The pixel's YCbCr (BT.601 limited range) in any FrameView format.
void pixel_ycbcr(const FrameView& f, int x, int y, int& yy, int& u, int& v) noexcept;

// Saturation along the screen's chroma direction, relative to the screen's own (1 = as the
// screen, 0 = neutral or the opposite hue).
double screen_likeness(const ScreenModel& s, int y, int u, int v) noexcept;

// The empty scene, from a few frames that the segmenter found without a person: the screen
// model, what the key leaves (objects, lights, unlit cloth) and shadows (screen chroma, much
// darker than the screen).
class EmptySceneCheck {
 public:
  EmptySceneCheck(int width, int height);  // the only allocation: the unkeyed map
  void reset() noexcept;
  // After seg.segment(frame, sil) on a frame of the empty scene.
  void add(const FrameView& frame, const Segmenter& seg, const Silhouette& sil) noexcept;
  int frames() const noexcept { return frames_; }
  int bad_frames() const noexcept { return bad_; }
  const ScreenModel& screen() const noexcept { return screen_; }
  const Image8& unkeyed() const noexcept { return unkeyed_; }  // 255 where the key left something
  double unkeyed_share() const noexcept;
  double shadow_share() const noexcept;
  // Appends the findings: unusable without a screen; warnings for shadows and unkeyed area.
  void report(SetupFindings& out) const noexcept;

 private:
  int w_, h_;
  Image8 unkeyed_;
  ScreenModel screen_;
  int frames_ = 0, bad_ = 0;
  long unkeyed_px_ = 0, shadow_px_ = 0, screen_px_ = 0;
};

struct PersonCheckOptions {
  int margin = 16;  // pixels the person must keep from every border
  Rect expected;    // the camera file's standard body in the T-stance (empty: not checked)
  double key_iou = -1;  // silhouette IoU of the key alone against key with plate (< 0: no plate)
};

// The person in the T-stance, segmented in `frame` as `person`, against the screen model.
void check_person(const FrameView& frame, const Silhouette& person, const ScreenModel& screen,
                  const PersonCheckOptions& opt, SetupFindings& out) noexcept;

}  // namespace posegraph
