#pragma once
// Green-screen segmentation of one colour frame into the person's binary silhouette.
// All scratch memory is allocated in the constructor; segment() never allocates or throws.
//
// The key is estimated from every frame itself (ScreenModel: the dominant chroma cluster,
// border samples weighted up), decided on chroma direction and saturation in YCbCr with
// hysteresis, optionally combined with a learned clean plate (algo/vision/plate.h). It works
// at chroma resolution (2x2 blocks: what YUV420/NV12 carry natively) and refines the
// silhouette's edge at full resolution.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "algo/core/image.h"

namespace posegraph {

class CleanPlate;

struct SegmentOptions {
  // Today's key (G - max(R, B) against brightness, largest blob), kept for comparison only.
  bool legacy = false;
  double green_ratio = 0.12;    // legacy: background when (G - max(R,B)) / (G + 1) exceeds this
  int min_green = 12;           // legacy: and G - max(R,B) is at least this
  // Chroma key, relative to the screen's own saturation s (chroma along the screen's direction
  // per unit of luma, estimated per frame): sure background at >= sure_bg * s, sure person
  // below sure_fg * s; between, the neighbours decide. Light clothing with a green cast has
  // the screen's hue but a small fraction of its saturation (spill stays person); shadows and
  // folds in the cloth are darker with the same saturation (they stay background).
  double sure_bg = 0.55;
  double sure_fg = 0.30;
  // Sure background also needs chroma along the screen within this many of the screen's own
  // chroma noise (sigma, measured per frame) of s (Y - 16): a colour outside the screen's
  // noise is not the screen, however near its saturation (green spill on grey cloth is a dull
  // green the lit screen never shows). 0: off. An uncertain pixel leans to the screen above
  // the midpoint of the two limits.
  double screen_noise = 4.0;
  double max_hue_deg = 30.0;    // chroma direction tolerance around the screen's hue
  // Spill: a screen-hued pixel this many times brighter (Y - 16) than the screen's bright end
  // (its 90th percentile) is not sure background / is sure person.
  double spill_unsure = 1.2;
  double spill_person = 1.5;
  // Mixtures beyond the key's uncertain band. A pixel is decided as a mixture of the screen and
  // the person (cut at half) wherever it lies on the line between the two within the screen's
  // noise, sure person by the key included (motion blur mixes a red shirt with green screen into
  // a dull colour the key calls person), and blocks inside the silhouette that are more
  // screen-like than a block nearby are decided per pixel (a narrow gap between the legs or
  // beside an arm, blurred, has no pure screen in it). The screen's end is then also searched
  // up to mix_reach blocks away within the person's box. Off (the default): only uncertain
  // pixels next to the screen are mixtures. On, a 12-px motion blur's worst frame goes from
  // 0.86 to 0.92 IoU, but segment() costs about 1.5 times the instructions and a blue screen
  // with purple trousers loses (0.91 -> 0.86): docs/segmentation.md.
  bool mix_person = false;
  int mix_reach = 16;
  // Blurred narrow gaps and fringes, without mix_person's cost (on by default). An uncertain
  // pixel with no sure-background block within 8 blocks is a mixture too when its block is a
  // gap: more screen-like than a block up to 6 blocks away on both sides of its row or column
  // (a narrow gap between the legs or beside an arm, blurred, holds no pure screen); the screen's
  // end is then searched up to mix_reach blocks away within the person's box. And a sure-person
  // pixel whose chroma leans to the screen's side, in a block more screen-like than one on any
  // side (a blurred edge's ramp), is a mixture when it lies on the line between the screen and
  // the person within the noise. A uniform colour next to the screen (purple trousers on a blue
  // screen) is neither. A 12-px motion blur's worst held-out frame: 0.860 -> 0.914 IoU (BGR),
  // 0.867 -> 0.903 (NV12), for about 6 % more instructions: docs/segmentation.md.
  bool gap_mix = true;
  int min_person_pixels = 400;  // smaller components are noise; none left -> no person
  int max_hole_pixels = 600;    // background islands inside the person up to this are filled
  bool denoise = true;          // 3x3 majority (sure = 1, uncertain = 1/2) before labelling
  // Only the region around the previous frame's person (and the hint box) is classified, with a
  // sparse watch of the rest (the screen model's samples): the region grows over anything the
  // watch sees that is not screen and over components that reach its edge. Off: every frame whole.
  bool roi = true;
};

enum class SegmentStatus : std::uint8_t {
  Person,     // a person-like component was kept
  NoPerson,   // the frame shows the scene without anybody
  BadFrame,   // unusable: all black, saturated, no screen visible, person filling the frame
  WrongFrame, // not the size or format this segmenter was made for
};
const char* segment_status_name(SegmentStatus s);

// The screen's colour as estimated from one frame (YCbCr, BT.601 limited range).
struct ScreenModel {
  bool valid = false;
  int u = 128, v = 128;     // mean chroma of the dominant cluster
  int y = 0;                // its mean luma
  double saturation = 0;    // |chroma along the screen direction| / (Y - 16), median
  double coverage = 0;      // share of the samples in the cluster
  double noise = 0;         // robust spread of its chroma along the screen direction (code values)
};

// Caller-owned and reused from frame to frame. Contract: the mask is zero outside box (as
// segment() leaves it). segment() clears only the previous box's pixels, so a caller that
// writes into the mask, or gives it a mask of its own, must zero it or widen box to cover
// what it wrote (a fresh Silhouette, or a mask made as Image8(w, h, 1), is zero).
struct Silhouette {
  Image8 mask;   // frame-sized, 255 = person, 0 = background (only the kept component)
  Rect box;      // bounding box of the mask; empty when no person was found (then all zero)
  int area = 0;  // person pixels
  SegmentStatus status = SegmentStatus::NoPerson;
};

enum class PlateState : std::uint8_t { None, InUse, Invalid, Stale };
const char* plate_state_name(PlateState s);

class Segmenter {
 public:
  Segmenter(int width, int height, const SegmentOptions& opt = {});
  // Returns true when a person was found (out.status == Person). False with an empty box
  // otherwise; out.status says why.
  bool segment(const FrameView& frame, Silhouette& out) noexcept;
  int width() const { return w_; }
  int height() const { return h_; }

  // A clean plate of the empty scene (not owned; must outlive its use). Refused (false,
  // plate_state() == Invalid) when its size differs from the segmenter's. nullptr: none.
  bool set_plate(const CleanPlate* plate) noexcept;
  PlateState plate_state() const { return plate_state_; }
  // Regions that are never the person (furniture the plate cannot learn): 255 = ignore.
  // Frame-sized, or refused (false).
  bool set_ignore(const Image8& mask);
  // The tracked person's box (e.g. the previous frame's): the component that continues it is
  // kept rather than the largest. Empty: the previous frame's own result is used.
  void set_hint(const Rect& box) noexcept { hint_ = box; }
  const ScreenModel& screen() const { return screen_; }

 private:
  struct Run {
    std::int32_t x0, x1, y;  // inclusive span of one row
  };
  struct Box {
    std::int32_t x0, y0, x1, y1;
  };
  struct CellRect {  // inclusive range of 4x4-pixel cells
    int x0, y0, x1, y1;
    bool operator==(const CellRect&) const = default;
  };
  CellRect full_region() const noexcept { return {0, 0, (cw_ + 1) / 2 - 1, (ch_ + 1) / 2 - 1}; }
  CellRect region() const noexcept;
  CellRect watch_hits(const CellRect& r) const noexcept;
  CellRect edge_hits(const CellRect& r, std::int32_t nr) const noexcept;
  void extend(const FrameView& f, const CellRect& r, const CellRect& g, bool plate) noexcept;
  template <class Fn>
  void spans(const CellRect& r, bool watch, Fn&& fn) const noexcept;
  void sample_span(const FrameView& f, int cy, int cx0, int cx1, int step) noexcept;
  void classify_coarse_span(int cy, int cx0, int cx1, int step, bool plate, long& key_bg, long& disagree) noexcept;
  void legacy_key(const FrameView& frame, std::uint8_t* key) noexcept;
  void block_span(const FrameView& frame, int by, int bx0, int bx1, int step) noexcept;
  void coarse_samples(const FrameView& frame, const CellRect& r, bool watch) noexcept;
  void classify_coarse(bool plate, long& key_bg, long& disagree, const CellRect& r, bool watch) noexcept;
  void plate_span(const std::uint8_t* y, const std::uint8_t* u, const std::uint8_t* v, std::size_t row, int bx0,
                  int step, int n, std::uint8_t* o, long& key_bg, long& disagree) const noexcept;
  // The screen model's sample blocks, row by row: every 2nd block of the four block rows and
  // columns along the frame's border (fn(bx, by, true)), every 8th of every 8th block row elsewhere.
  template <class Fn>
  void for_each_screen_sample(Fn&& fn) const noexcept;
  void estimate_screen() noexcept;
  bool match_plate() noexcept;
  void classify_span(int by, int bx0, int bx1, bool plate) noexcept;
  void classify_blocks(const FrameView& frame, const CellRect& r, bool plate) noexcept;
  // Over cells or blocks [x0, x1) x [y0, y1) of a bordered grid.
  void majority(const std::uint8_t* in, std::uint8_t* out, int x0, int y0, int x1, int y1, int threshold) noexcept;
  std::int32_t label(const std::uint8_t* grid, int x0, int y0, int x1, int y1) noexcept;
  std::int32_t choose(std::int32_t nr, int scale) noexcept;
  std::int32_t keep(std::int32_t nr, std::int32_t best, Box& box) noexcept;
  std::int32_t holes(std::int32_t nk, const Box& box, int max_hole) noexcept;
  struct Neighbours {
    int bx, by, n;  // n < 0: the entries are not made yet (neighbours() makes them)
    // The block whose nine entries (n == 9) j .. hue still hold: the next block to its right
    // takes six of them over (neighbours()). -2: none.
    int made_bx = -2, made_by = -2;
    std::size_t bi, bo;  // the block's planes (its own or its cell's sample) and its own index
    std::size_t j[9];
    std::int16_t y[9];       // mean luma
    std::uint8_t pos[9];     // place around the block: 3 (dy + 1) + dx + 1
    std::int32_t along[9];   // the key's chroma terms (key_class() without the luma tests)
    std::uint8_t hue[9];     // bit 0: hue far off (person), 1: hue and length of a screen, 2: leans
    // The nearest sure-background and sure-person blocks within kMixReach blocks along the
    // block's row and column (mean luma, chroma), when both exist: an uncertain pixel between
    // them is a mixture of the two, cut at half. Found by mix_ends() for the first uncertain
    // pixel of the block (mix_done).
    bool mix = false, mix_done = false;
    int b[3], f[3];
    // The nine blocks' chroma along the screen's direction spans at most kFlatSigmas of the
    // screen's noise: no edge crosses them, so an uncertain pixel here is not a mixture of the
    // screen and the person but a colour of its own (dull purple on a blue screen, spill on
    // light cloth), and it keeps the key's class (no lean, no mixture cut).
    bool flat = false, flat_done = false;
    // ramp_block() of the block, -1 until a pixel needs it.
    int ramp = -1;
  };
  static constexpr int kGapReach = 6;  // gap_block(): blocks 2, 4, 6 away
  static constexpr int kFlatSigmas = 6;
  std::int32_t flat_span_ = 0;  // kFlatSigmas x the screen's noise (x 256)
  static constexpr int kMixReach = 8;
  int win_x0_ = 0, win_y0_ = 0, win_x1_ = -1, win_y1_ = -1;  // refine()'s blocks: the far mixture search
  std::int64_t line_r2_ = 0;  // a mixture's squared distance from its line, bound (x 1)
  bool mixed_block(int bx, int by) const noexcept;
  std::int32_t along_at(int bx, int by) const noexcept;
  bool ramp_block(int bx, int by) const noexcept;
  bool gap_block(int bx, int by) const noexcept;
  void make_along(int bx0, int by0, int bx1, int by1) noexcept;
  std::vector<std::int32_t> along_;  // mix_person: per block, chroma along the screen (make_along())
  void neighbours(int bx, int by, Neighbours& nb) noexcept;
  void mix_ends(Neighbours& nb) const noexcept;
  void flat_test(Neighbours& nb) noexcept;
  int pixel_class(const FrameView& f, int x, int y, Neighbours& nb) noexcept;
  int key_class(int y, int u, int v) const noexcept;
  bool key_leans_screen(int y, int u, int v) const noexcept;
  int plate_class(int y, int u, int v, int py, int pu, int pv, int spread) const noexcept;
  int connected(std::uint8_t* m, int& x0, int& y0, int& x1, int& y1) noexcept;
  int fill_holes(std::uint8_t* m, std::int32_t ng, int max_hole, const std::uint8_t* blocks) noexcept;
  void refine(const FrameView& f, std::int32_t nk, std::int32_t ng, int max_hole, Silhouette& out) noexcept;

  int w_, h_, cw_, ch_;
  int stride_ = 0;   // padded row stride of the grids (one border cell each side, SWAR slack)
  SegmentOptions opt_;
  std::int16_t green_max_[256] = {};  // legacy: background iff max(R, B) <= green_max_[G]
  std::vector<std::int16_t> y_max_;       // legacy YUV: luma ceiling per chroma sample
  std::vector<std::int16_t> uv_ceiling_;  // legacy YUV: luma ceiling by (U << 8 | V)
  std::vector<std::uint8_t> fg_, tmp_;  // 0/1/2 per cell, (rows + 2) x stride_, border ring
  std::vector<std::uint8_t> by_, bu_, bv_;  // per 2x2 block: mean luma, chroma
  std::vector<std::uint16_t> rowsum_;        // BGR: two rows added (3 * w + 3)
  std::vector<std::uint8_t> ignore_;        // per block: 1 = ignore
  std::vector<std::uint8_t> cell_;          // per 2x2 blocks: uniform class + 1, 0 = refine
  std::vector<std::uint8_t> coarse_;        // the cells' classes (bordered), 3x3 min and max
  std::vector<std::uint8_t> sy_, su_, sv_, sc_;  // per cell: its sample block's planes and class
  struct WatchRun {
    std::int32_t y, x0, x1, step;  // cells x0, x0 + step, ... <= x1 of cell row y
  };
  std::vector<WatchRun> watch_;  // cells (row order) sampled outside the region: estimate_screen()'s
  // Per frame, per block planes j: the key's chroma terms (Neighbours::along * 8 + hue) in the low
  // 32 bits, made by neighbours() on first use in the frame whose stamp_ is in the high 32 bits.
  std::vector<std::uint64_t> terms_;
  std::uint32_t stamp_ = 0;
  std::uint64_t recip_[256] = {};           // plate: 2^32 / max(py - 16, 4) + 1 (exact division)
  // The planes of block (bx, by): its own, or its cell's sample when the cell was uniform.
  std::size_t plane_index(int bx, int by) const noexcept {
    const std::size_t c = static_cast<std::size_t>(by >> 1) * ((cw_ + 1) / 2) + (bx >> 1);
    return cell_[c] ? static_cast<std::size_t>(by & ~1) * cw_ + (bx & ~1) : static_cast<std::size_t>(by) * cw_ + bx;
  }
  bool have_ignore_ = false;
  std::vector<Run> runs_, gaps_;
  std::vector<std::int32_t> parent_, area_;
  std::vector<Box> boxes_;
  std::vector<std::uint8_t> border_;
  std::vector<std::uint16_t> hist_;  // screen estimation: 32 x 32 chroma histogram
  std::vector<std::int16_t> samples_;  // (u, v, y) triples of the sampled blocks
  std::vector<double> cluster_along_;   // estimate_screen(): the hue cluster's chroma along k
  std::vector<std::int16_t> cluster_y_; // and luma
  ScreenModel screen_;
  int frame_y_ = 0;
  double dark_share_ = 0, bright_share_ = 0;
  // Per-frame key constants (fixed point, from screen_).
  std::int32_t ku_ = 0, kv_ = 0;          // screen chroma direction, |k| = 256
  std::int32_t thr_bg_ = 0, thr_fg_ = 0;  // along * 256 >= thr * (Y - 16)
  std::int32_t tan_ = 0, tan2_ = 0;       // |perp| * 256 <= tan * along
  std::int32_t min_along_ = 0;
  std::int32_t thr_s_ = 0, noise_ = 0;    // sure background also: along >= thr_s_ (Y - 16) - noise_
  std::int32_t bg_limit(std::int32_t yb) const noexcept { return std::max(thr_bg_ * yb, thr_s_ * yb - noise_); }
  std::int32_t lean_limit(std::int32_t yb) const noexcept { return (bg_limit(yb) + thr_fg_ * yb) >> 1; }
  int y_unsure_ = 255, y_person_ = 255;
  const CleanPlate* plate_ = nullptr;
  PlateState plate_state_ = PlateState::None;
  std::int32_t plate_du_ = 0, plate_dv_ = 0, plate_gain_ = 256;  // live vs plate screen
  Rect hint_, last_box_;
};

// The chroma key's per-frame constants (Segmenter's fixed-point thresholds) and its class of n
// samples (0 sure background, 1 uncertain, 2 sure person): key_classes() is SSE2 where the build
// has it (key_classes_form() says which), the same integers as key_classes_scalar(). For tests.
struct KeyConsts {
  std::int32_t ku, kv, tb, tf, t1, t2, ma, yu, yp, ts, tn;
};
void key_classes(const KeyConsts& k, const std::uint8_t* y, const std::uint8_t* u, const std::uint8_t* v, int n,
                 std::uint8_t* out) noexcept;
void key_classes_scalar(const KeyConsts& k, const std::uint8_t* y, const std::uint8_t* u, const std::uint8_t* v, int n,
                        std::uint8_t* out) noexcept;
const char* key_classes_form() noexcept;

// pixel_class()'s chroma choice on an edge: the entry i of nine (a block and its eight
// neighbours, row by row) with the least |y[i] - yy| + near[i], the first one on ties (y, yy:
// luma 0..255; near: the distance term, 0..255). nearest_of_nine() is SSE2 or NEON where the
// build has it (nearest_of_nine_form() says which), the same index as nearest_of_nine_scalar().
int nearest_of_nine(const std::int16_t* y, const std::int16_t* near, int yy) noexcept;
int nearest_of_nine_scalar(const std::int16_t* y, const std::int16_t* near, int yy) noexcept;
const char* nearest_of_nine_form() noexcept;

// segment()'s block planes from BGR (rgb: RGB) input: the mean luma and chroma (BT.601 limited
// range, the four pixels added, coefficients x 4) of n 2x2 blocks of rows p0 and p1 whose left
// pixels are 2 k pixels apart (k >= 1), into oy, ou, ov. bgr_block_means() is SSSE3 (x86-64,
// chosen at run time where the CPU has it) or NEON (aarch64) for k = 1 and 2, over the blocks
// whose vector reads (8 blocks: 48 k bytes) lie within the first `avail` bytes of p0 and of p1,
// and the scalar form for the rest; bgr_block_means_form() says which. The same bytes as
// bgr_block_means_scalar().
void bgr_block_means(const std::uint8_t* p0, const std::uint8_t* p1, std::size_t avail, int n, int k, bool rgb,
                     std::uint8_t* oy, std::uint8_t* ou, std::uint8_t* ov) noexcept;
void bgr_block_means_scalar(const std::uint8_t* p0, const std::uint8_t* p1, int n, int k, bool rgb, std::uint8_t* oy,
                            std::uint8_t* ou, std::uint8_t* ov) noexcept;
const char* bgr_block_means_form() noexcept;

// Bounding box of the non-zero pixels of a mask (empty if none).
Rect mask_bounds(const Image8& mask);
// Intersection over union of the non-zero pixels of two same-sized masks (1 when both empty).
double mask_iou(const Image8& a, const Image8& b);

// BT.601 limited-range YCbCr of one BGR pixel (OpenCV's BGR2YUV_I420 integer formulas).
inline void bgr_to_ycbcr(int b, int g, int r, int& y, int& u, int& v) {
  y = 16 + ((66 * r + 129 * g + 25 * b + 128) >> 8);
  u = 128 + ((-38 * r - 74 * g + 112 * b + 128) >> 8);
  v = 128 + ((112 * r - 94 * g - 18 * b + 128) >> 8);
}

}  // namespace posegraph
