#include "algo/track/frame_pipeline.h"

#include "algo/vision/colour.h"

namespace posegraph {

FramePipeline::FramePipeline(const Graph& g, const PipelineOptions& opt)
    : seg_(g.camera().width, g.camera().height, opt.segment),
      enc_(g.canonical(), g.camera().width, g.camera().height),
      tracker_(g, opt.tracker),
      f_(static_cast<std::size_t>(g.canonical().pixels())),
      q_(static_cast<std::size_t>(g.canonical().pixels())),
      colours_(static_cast<std::size_t>(4 * colour_sample_count(g.canonical()))) {
  sil_.mask = Image8(g.camera().width, g.camera().height, 1);
}

bool FramePipeline::process(const FrameView& frame, TrackOutput& out) noexcept {
  person_ = seg_.segment(frame, sil_) && enc_.encode(sil_.mask, sil_.box, f_, q_);
  const bool colour = person_ && tracker_.appearance().on() &&
                      sample_colours(frame, sil_.mask, sil_.box, enc_.size(), colours_);
  return tracker_.push(person_ ? std::span<const std::uint8_t>(q_) : std::span<const std::uint8_t>(), out,
                       colour ? std::span<const std::uint8_t>(colours_) : std::span<const std::uint8_t>());
}

}  // namespace posegraph
