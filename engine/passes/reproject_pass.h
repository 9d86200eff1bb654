#pragma once
// Accumulator reprojection under camera motion (reproject.comp): adds to each pixel of the new
// view the previous frame's accumulated sums where its primary hit lay, where depth, normal and
// albedo tests find the same surface, capped at a history length.
#include "shaders/shared.h"
#include "vk/pipeline.h"

namespace rfpt {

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
  };
  ReprojectPass(const vk::Context& ctx, const Buffers& buffers);
  // Two dispatches with a barrier between them.
  void record(VkCommandBuffer cmd, uint32_t width, uint32_t height) const;

 private:
  vk::ComputePipeline pipeline_;
  vk::DescriptorSet set_;
};

}  // namespace rfpt
