#pragma once
// The live appearance model: this person's colours per body part, learned while tracking, and
// each candidate node's appearance penalty from the colours under its part labels.
//
// Colours are fixed-point (Y, Cb, Cr) samples on the canonical grid (vision/colour.h). One
// statistic per appearance class (part_labels.h: face, hair, shirt, sleeve, skin, trousers,
// shoes; left and right share one). It learns only from confidently matched committed frames,
// and only at pixels where the committed node and its mirror twin (the posture with the same
// silhouette, facing the other way) agree on the class: the pixels whose class does not
// depend on the heading. The face is never learned on its own: it is skin, costed against the
// hands and forearms (which every heading calls skin); hair only where the twin really faces
// the other way (the top of the head). Where a node's twin does not face the other way (the
// graph has no such posture) the two agree on face pixels too, and before this rule a person
// facing away taught the face class her hair (held-out 07_01, issue 9 note). A wrong heading
// therefore cannot teach it wrong face or hair colours.
// The first `warmup` such frames set the statistics; later frames move them by 2^-rate_shift.
// Fixed point throughout; no allocation after construction.
#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "algo/graph/graph.h"
#include "algo/match/matcher.h"
#include "algo/track/path.h"

namespace posegraph {

struct AppearanceOptions {
  // Penalty weight (Q15; 0: appearance off). On by default since issue 9's start-up rule
  // (TrackerOptions::open_heading) and the skin/hair learning rule: chosen with head_weight,
  // excess_cost and facing_weight on the tuning split (06_01, 06_10, 06_14; issue 9 note).
  Score weight = kScoreOne;
  // Head (face, hair) samples count this many times. 4 lets the head tell front from back, but
  // makes the cue match the head's own turn between postures, which the body does not follow:
  // on subject 08 in the graph's colours, weights 4/2/1/0 give 93.5/87.2/85.7/88.1 mm (84.4 off).
  // Front from back is told by the facing cue (facing_weight) instead.
  int head_weight = 1;
  // A sample's cost under a label is how much worse its class explains the colour than the
  // class that explains it best (colours no class fits, or two classes share, are then no
  // evidence), instead of its distance to the label's class.
  bool excess_cost = true;
  int warmup = 5;            // confident frames before the model is used
  int rate_shift = 5;        // refresh rate 1/32 per confident frame after the warm-up
  int tolerance = 48;        // colour distance (|dY|/2 + |dCb| + |dCr|) that costs the most
  // The facing cue: under a node's head labels (face, hair), each live sample whose nearest
  // learned colour is skin (hands, forearms) or hair is called so; the samples called wrongly
  // over max(called head samples, 8), times this weight (Q15), add to the penalty. It does not
  // depend on how well other colours match, so it tells front from back on its own (a face is
  // skin like the hands, hair is not). Tuning split (06_01, 06_10, 06_14; path mm, own colours /
  // other person as recorded, facing away, turning; issue 9 note): 0: 97.5/103.8/94.5/99.9,
  // 0.25: 95.2/96.9/100.9/101.0 (heading wrong 0.4 % in all four), 0.5: 98.3/98.5/102.2/103.3,
  // 1: 105.6/119.7/115.6/125.8. Re-chosen with absent_head 0.5 on the grown tuning split
  // (scripts/heldout-eval.sh --tuning: 06_01, 06_06, 06_10, 06_11, 06_14, 01_01 as two people;
  // path mm / heading wrong recorded, away, turn): 0.5: 107.0/9.8 %, 103.6/6.7 %, 119.6/14.1 %;
  // 0.25: 109.2/11.0 %, 101.9/6.3 %, 119.0/14.1 %; 0.125: 101.4/7.7 %, 95.2/3.6 %, 110.4/10.5 %.
  Score facing_weight = kScoreOne / 8;
  // A node whose head labels give fewer than the facing cue's floor of 8 called head samples
  // counts each sample it lacks below the floor as this much wrong (Q15; 0: absence costs
  // nothing). Without it a node that shows no head at all (a bowed head hidden by the shoulders
  // from behind) pays no facing cost, less than the right heading's face with a few wrong
  // samples: held-out 02_05's facing-away runs (issue 9, heading5 note). Chosen on the tuning
  // split (scripts/heldout-eval.sh --tuning, both people; path mm recorded/away/turn, all
  // rows): 0: 109.3/101.9/120.8 (heading wrong 11.0/6.3/14.7 %), 0.5: 109.2/101.9/119.0
  // (11.0/6.3/14.1 %), 1: 109.1/102.0/119.0 (11.0/6.3/14.1 %); c5's 06_14 turning round:
  // 150.3 mm / 16.7 % wrong at 0, 117.2 / 0.0 % at 0.5.
  Score absent_head = kScoreOne / 2;
};

class AppearanceModel {
 public:
  // `heading`: per node, 1/256 turns (path.h, HeadingCost), kept by the caller; empty: no
  // node's twin counts as facing the other way (hair is then never learned).
  AppearanceModel(const Graph& g, const AppearanceOptions& opt, std::span<const std::uint8_t> heading = {});
  void reset() noexcept;
  bool ready() const noexcept { return frames_ >= opt_.warmup && on() && g_.has_parts(); }
  bool on() const noexcept { return opt_.weight > 0 || opt_.facing_weight > 0; }
  int frames_learned() const noexcept { return frames_; }

  // Per frame, before penalty(): the frame's colour samples (4 bytes each).
  void prepare(std::span<const std::uint8_t> samples) noexcept;
  // Mean colour cost (Q15, 0 = every visible part matches) of the prepared frame under the
  // node's part labels (head samples head_weight times), times the weight.
  Score penalty(int node) const noexcept;
  // The same from the per-sample tables, one sample at a time (the form without SSE2 or NEON;
  // tests check that the two agree).
  Score penalty_scalar(int node) const noexcept;
  // Which form penalty() uses: "ssse3" or "sse2" (x86-64, by what the CPU has), "neon"
  // (aarch64) or "scalar".
  static const char* penalty_form() noexcept;
#if defined(__SSE2__) && defined(__x86_64__)
  // Both x86 forms, so that tests compare each with penalty_scalar() whichever penalty() uses;
  // penalty_ssse3() only where the CPU has SSSE3.
  Score penalty_sse2(int node) const noexcept;
  Score penalty_ssse3(int node) const noexcept;
#endif
  // Learns from a confidently matched frame committed to `node`.
  void learn(int node, std::span<const std::uint8_t> samples) noexcept;

  // The learned mean (Y, Cb, Cr) of a class, Q8; count 0 when never seen.
  struct ClassStat {
    std::int32_t mean[3] = {0, 0, 0};
    std::int32_t frames = 0;
  };
  const ClassStat& stat(AppearanceClass c) const { return cls_[static_cast<std::size_t>(c)]; }

 private:
  const Graph& g_;
  std::span<const std::uint8_t> heading_;
  AppearanceOptions opt_;
  int gw_, gh_, samples_;
  int frames_ = 0;
  std::array<ClassStat, kAppearanceClassCount> cls_{};
  std::vector<std::uint8_t> cost_;       // samples x classes: 0..255, the prepared frame
  std::vector<std::uint8_t> valid_;      // samples: the frame's silhouette covers it
  std::vector<std::uint8_t> skin_;       // samples: 1 nearer skin than hair, 0 nearer hair
  bool facing_ = false;                  // skin_ is meaningful (skin and hair both learned)
  std::vector<std::uint8_t> class_lut_;  // part label -> appearance class
  // What penalty() adds up, per covered sample of the prepared frame (the first valid_count_
  // of valid_index_) and class: (weight x cost) | weight << 32; with facing_ also
  // head | wrong << 16. A node's penalty is then one table look-up per covered sample.
  std::vector<std::uint32_t> valid_index_;
  int valid_count_ = 0;
  std::vector<std::uint64_t> cost_table_;
  std::vector<std::uint64_t> facing_table_;
  // penalty()'s vector forms (SSE2/SSSE3, NEON), over the samples padded to a multiple of 16: per class the
  // prepared cost of each covered sample (0 elsewhere); 0xff masks of the covered samples, of
  // those called hair and of those called skin.
  int padded_ = 0;
  std::vector<std::uint8_t> block_cost_;   // classes x padded_
  std::vector<std::uint8_t> block_masks_;  // 3 x padded_
#if defined(__SSE2__) && defined(__x86_64__)
  bool ssse3_ = false;  // penalty() uses penalty_ssse3()
#endif
  Score finish(std::uint64_t terms, std::uint64_t facing) const noexcept;
  // penalty()'s vector forms: cost sums and sample counts (body and head apart) to finish().
  Score finish_counts(std::uint64_t body, std::uint64_t head, std::uint64_t n_all, std::uint64_t n_head,
                      std::uint64_t called, std::uint64_t wrong) const noexcept;
};

}  // namespace posegraph
