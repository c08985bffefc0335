#pragma once
// Clean plate: a per-pixel model of the empty scene (mean and spread of luma per pixel, of
// chroma per 2x2 block as YUV420 carries it), learned from a few frames of the scene with
// nobody in it, and the screen model seen at learning time (to follow a later white-balance
// or exposure change). The segmenter combines it with the chroma key (segment.h).
//
// File (little-endian): "PGPLATE1", u32 version, u32 width, u32 height, u32 frames,
// i32 screen u, v, y, f32 screen saturation, u32 screen valid, then the planes y_mean, y_spread (w x h),
// u_mean, v_mean, c_spread (cw x ch, cw = (w + 1) / 2), then u32 FNV-1a of everything before.
#include <cstdint>
#include <string>
#include <vector>

#include "algo/core/image.h"
#include "algo/core/result.h"
#include "algo/vision/segment.h"

namespace posegraph {

class CleanPlate {
 public:
  static constexpr std::uint32_t kVersion = 1;
  CleanPlate() = default;
  int width() const { return w_; }
  int height() const { return h_; }
  int frames() const { return frames_; }
  bool empty() const { return w_ == 0; }
  const ScreenModel& screen() const { return screen_; }
  // Per pixel (w x h) and per 2x2 block ((w+1)/2 x (h+1)/2).
  const std::uint8_t* y_mean() const { return ym_.data(); }
  const std::uint8_t* y_spread() const { return ys_.data(); }
  const std::uint8_t* block_y() const { return by_.data(); }
  const std::uint8_t* u_mean() const { return um_.data(); }
  const std::uint8_t* v_mean() const { return vm_.data(); }
  const std::uint8_t* c_spread() const { return cs_.data(); }

  Status save(const std::string& path) const;
  // Loads and checks magic, version, checksum and, when given (> 0), the expected size; the
  // message names the file and what is wrong.
  static Result<CleanPlate> load(const std::string& path, int expect_width = 0, int expect_height = 0);

 private:
  friend class PlateBuilder;
  void derive_blocks();
  int w_ = 0, h_ = 0, frames_ = 0;
  ScreenModel screen_;
  std::vector<std::uint8_t> ym_, ys_, by_, um_, vm_, cs_;
};

// Accumulates frames of the empty scene (allocation-free per frame after construction).
class PlateBuilder {
 public:
  PlateBuilder(int width, int height);
  // False (frame ignored) when the frame has the wrong size or format.
  bool add(const FrameView& frame) noexcept;
  int frames() const { return n_; }
  // Needs at least one frame; the screen model comes from the last frame added.
  Result<CleanPlate> finish() const;

 private:
  int w_, h_, cw_, ch_, n_ = 0;
  std::vector<std::uint32_t> ysum_, ysq_, usum_, vsum_, csq_;
  Segmenter seg_;  // for the screen model of the frames
  Silhouette sil_;
  ScreenModel last_screen_;
};

// An ignore mask for Segmenter::set_ignore() from a binary PGM (P5, maxval <= 255) of the
// frame's size: non-zero = never the person. The message names the file and what is wrong.
Result<Image8> load_ignore_mask(const std::string& path, int width, int height);

}  // namespace posegraph
