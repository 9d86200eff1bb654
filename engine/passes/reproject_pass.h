#pragma once
// Accumulator reprojection under camera motion (reproject.comp): adds to each pixel of the new
// view the previous frame's accumulated sums where its primary hit lay, where depth, normal and
// albedo tests find the same surface, capped at a history length.
#include "passes/trace_outputs.h"
#include "shaders/shared.h"
#include "vk/pipeline.h"

namespace rfpt {

// Temporal reuse's targets, 1 element each where unused: the previous frame's copies of the trace
// outputs that reprojection carries over (copied before a frame after a move), the previous
// frame's TemporalAuxPixel sums, the reprojection's scratch, the host-written TemporalConstants.
struct TemporalTargets {
  vk::Buffer history_accum, history_aux, history_stats, history_direct_accum;
  vk::Buffer history_temporal_aux;
  vk::Buffer aux_scratch, temporal_aux_scratch;  // the aux history each pixel takes, merged in a second dispatch
  vk::Buffer constants;  // gpu::TemporalConstants, host-visible
  // trace_flags: the trace outputs to carry over (moments with RFPT_FLAG_RF_SAMPLES, the direct
  // accumulation with RFPT_FLAG_SPLIT_ACCUM).
  static TemporalTargets make(const vk::Context& ctx, VkDeviceSize pixels, bool enabled, uint32_t trace_flags);
  // The last frame's trace outputs become the history, and the outputs restart from zero (the
  // reprojection adds the history back where it finds the same surface).
  void record_history_copy(VkCommandBuffer cmd, const TraceOutputs& trace, VkPipelineStageFlags shader_stages) const;
};

class ReprojectPass {
 public:
  // This frame's sums (holding only this frame's sample when the pass runs) and the previous
  // frame's. stats and direct_accum are read and written only where TemporalConstants::flags say.
  struct Buffers {
    const vk::Buffer& accum;
    const vk::Buffer& aux;
    const vk::Buffer& stats;
    const vk::Buffer& direct_accum;
    const vk::Buffer& history_accum;
    const vk::Buffer& history_aux;
    const vk::Buffer& history_stats;
    const vk::Buffer& history_direct_accum;
    const vk::Buffer& constants;  // TemporalConstants
    const vk::Buffer& aux_scratch;  // AuxPixel per pixel: the aux history taken, merged in a second dispatch
    const vk::Buffer& temporal_aux;          // TemporalAuxPixel: this frame's
    const vk::Buffer& history_temporal_aux;  // the previous frame's
    const vk::Buffer& temporal_aux_scratch;  // as aux_scratch
  };
  ReprojectPass(const vk::Context& ctx, const Buffers& buffers);
  ReprojectPass(const vk::Context& ctx, const TraceOutputs& trace, const TemporalTargets& temporal);
  // Two dispatches with a barrier between them.
  void record(VkCommandBuffer cmd, uint32_t width, uint32_t height) const;

 private:
  vk::ComputePipeline pipeline_;
  vk::DescriptorSet set_;
};

}  // namespace rfpt
