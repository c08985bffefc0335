#pragma once
// Frame colours on the canonical grid, for the live appearance model: the frame pixel nearest
// each sampled canonical pixel (every `step`-th in both directions), in a fixed-point
// luma/chroma space (Y, Cb, Cr; BT.601 integer weights), four bytes a sample: Y, Cb, Cr and 1
// where the silhouette covers the pixel (0 elsewhere, the colour then meaningless).
#include <cstdint>
#include <span>

#include "algo/core/image.h"
#include "algo/vision/encode.h"

namespace posegraph {

inline constexpr int kColourStep = 2;  // appearance samples every other canonical pixel
inline int colour_sample_count(CanonicalSize c) { return (c.width / kColourStep) * (c.height / kColourStep); }

// out: 4 * colour_sample_count(size) bytes. Returns false (out untouched) for an unsupported
// frame, an empty box or one outside the mask. Never allocates.
bool sample_colours(const FrameView& frame, const Image8& mask, const Rect& box, CanonicalSize size,
                    std::span<std::uint8_t> out) noexcept;

}  // namespace posegraph
