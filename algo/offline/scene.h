#pragma once
// Harder green-screen test scenes than compose_green_screen(): what real studios show and the
// flat synthetic backdrop does not (green spill on light clothing, shadows on the floor and
// the cloth, wrinkles, tracking markers, a prop beside the person, dark or bluish screens, a
// white-balance shift, motion blur). Each frame comes with its truth mask (the person only,
// never the prop). For segmentation tests and the segment_iou measurement.
#include <cstdint>
#include <vector>

#include "algo/core/image.h"

namespace posegraph {

struct SceneOptions {
  unsigned seed = 1;
  double gradient = 0.35;     // lighting fall-off across the frame (as GreenScreenOptions)
  double noise_sigma = 4.0;   // sensor noise, grey levels
  double screen_bgr[3] = {40, 170, 50};  // the backdrop at full light
  double screen_gain = 1.0;   // < 1: an under-lit (dark) screen
  double half_light = 1.0;    // the screen's own lights: the lower half (or the left half,
  bool half_left = false;     // half_left) lit at this share, with a soft 32-px transition
  bool light_clothes = false; // white shirt and sleeves, light-grey trousers
  // Albedo overrides (BGR, 0..255; negative = the default above): shirt and sleeves,
  // trousers, skin (head, neck, hands).
  double shirt_bgr[3] = {-1, -1, -1}, trousers_bgr[3] = {-1, -1, -1}, skin_bgr[3] = {-1, -1, -1};
  double spill = 0.0;         // share of the light on the person reflected off the screen
                              // (doubled within a few pixels of the silhouette's edge)
  double wrinkles = 0.0;      // depth of the folds in the cloth (0..0.5 darker)
  bool markers = false;       // tracking crosses taped on the cloth
  double shadow = 0.0;        // darkening in the person's cast and floor shadows (0..0.8)
  Rect prop;                  // a red chair drawn in this box (scene-fixed); empty = none
  double wb_bgr[3] = {1, 1, 1};  // camera white-balance gains applied to the whole frame
  int motion_blur = 0;        // the person moves this many pixels sideways during exposure
};

// Composes a BGR frame of the scene with the person given by `mask` (255 = person) and `parts`
// (renderer part id + 1 per person pixel, may be null) and writes the truth silhouette (the
// person as seen after motion blur: more than half covered) into `truth`. An empty mask gives
// the empty scene (a clean plate frame).
void compose_scene(const Image8& mask, const Image8* parts, const SceneOptions& opt,
                   Image8& bgr_out, Image8& truth_out);

// An NV12 copy of a BGR frame as a camera's ISP makes it: BT.601 limited range, chroma the
// mean of each 2x2 block.
struct Nv12Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> y, uv;
  FrameView view() const;
};
void bgr_to_nv12(const Image8& bgr, Nv12Image& out);

}  // namespace posegraph
