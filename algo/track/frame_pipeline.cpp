#include "algo/track/frame_pipeline.h"

namespace posegraph {

FramePipeline::FramePipeline(const Graph& g, const PipelineOptions& opt)
    : seg_(g.camera().width, g.camera().height, opt.segment),
      enc_(g.canonical(), g.camera().width, g.camera().height),
      tracker_(g, opt.tracker),
      f_(static_cast<std::size_t>(g.canonical().pixels())),
      q_(static_cast<std::size_t>(g.canonical().pixels())) {
  sil_.mask = Image8(g.camera().width, g.camera().height, 1);
}

bool FramePipeline::process(const FrameView& frame, TrackOutput& out) noexcept {
  person_ = seg_.segment(frame, sil_) && enc_.encode(sil_.mask, sil_.box, f_, q_);
  return tracker_.push(person_ ? std::span<const std::uint8_t>(q_) : std::span<const std::uint8_t>(), out);
}

}  // namespace posegraph
