#pragma once
// Body-part labels of a node's canonical part-label image (graph section PARTS, 4 bits a
// pixel): which part of the body is visible at each canonical pixel, 0 where the node's
// silhouette is absent. Left and right are the person's own.
#include <cstdint>

namespace posegraph {

enum class PartLabel : std::uint8_t {
  None,
  Face,      // skin: the front of the head (and the neck)
  Hair,      // the back and top of the head
  Torso,     // shirt
  Pelvis,    // trousers, between the thighs
  UpperArmL,
  UpperArmR,
  ForeArmL,  // forearm and hand
  ForeArmR,
  ThighL,
  ThighR,
  ShinL,
  ShinR,
  Feet,
};
inline constexpr int kPartLabelCount = 14;

// The label a left/right mirror of the body would show at the same place.
constexpr PartLabel mirrored(PartLabel l) {
  switch (l) {
    case PartLabel::UpperArmL: return PartLabel::UpperArmR;
    case PartLabel::UpperArmR: return PartLabel::UpperArmL;
    case PartLabel::ForeArmL: return PartLabel::ForeArmR;
    case PartLabel::ForeArmR: return PartLabel::ForeArmL;
    case PartLabel::ThighL: return PartLabel::ThighR;
    case PartLabel::ThighR: return PartLabel::ThighL;
    case PartLabel::ShinL: return PartLabel::ShinR;
    case PartLabel::ShinR: return PartLabel::ShinL;
    default: return l;
  }
}

// Appearance classes: labels that share one colour (a person's left and right sleeve are the
// same cloth). The live appearance model keeps one colour statistic per class.
enum class AppearanceClass : std::uint8_t { None, Face, Hair, Shirt, Sleeve, Skin, Trousers, Shoes };
inline constexpr int kAppearanceClassCount = 8;

constexpr AppearanceClass appearance_class(PartLabel l) {
  switch (l) {
    case PartLabel::Face: return AppearanceClass::Face;
    case PartLabel::Hair: return AppearanceClass::Hair;
    case PartLabel::Torso: return AppearanceClass::Shirt;
    case PartLabel::UpperArmL:
    case PartLabel::UpperArmR: return AppearanceClass::Sleeve;
    case PartLabel::ForeArmL:
    case PartLabel::ForeArmR: return AppearanceClass::Skin;
    case PartLabel::Pelvis:
    case PartLabel::ThighL:
    case PartLabel::ThighR:
    case PartLabel::ShinL:
    case PartLabel::ShinR: return AppearanceClass::Trousers;
    case PartLabel::Feet: return AppearanceClass::Shoes;
    default: return AppearanceClass::None;
  }
}

}  // namespace posegraph
