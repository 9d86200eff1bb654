#pragma once
// The radiance filtering pass (filter_indirect.comp): gathers neighbours' radiance samples with
// this pixel's BSDF, adds the per-pixel direct light and accumulates the result.
#include "vk/pipeline.h"
#include "shaders/shared.h"

namespace rfpt {

struct FilterBuffers {
  const vk::Buffer& gbuffer;
  const vk::Buffer& samples;
  const vk::Buffer& direct;
  const vk::Buffer& stats;
  const vk::Buffer& accum;
  const vk::Buffer& counters;
  const vk::Buffer& aov;
  const vk::Buffer& gather;  // GatherRecord per pixel, written by the trace pass
};

class FilterPass {
 public:
  FilterPass(const vk::Context& ctx, const FilterBuffers& buffers);
  void record(VkCommandBuffer cmd, const gpu::FilterConstants& pc) const;

 private:
  vk::ComputePipeline pipeline_;
  vk::Unique<VkBufferView> gather_view_;  // the records as RGBA32UI texels
  vk::DescriptorSet set_;
};

}  // namespace rfpt
