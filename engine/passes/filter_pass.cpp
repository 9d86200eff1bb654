#include "passes/filter_pass.h"

#include <algorithm>

#include "shaders/gather_record.h"

namespace rfpt {

FilterPass::FilterPass(const vk::Context& ctx, const FilterBuffers& b, bool filter_direct) {
  // Read-only inputs are uniform texel buffers: on lavapipe a 16-byte texel fetch costs about half
  // of a storage-buffer load of the same bytes, which it gathers word by word with bounds checks.
  const auto SB = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, TB = VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER;
  pipeline_ = vk::ComputePipeline(ctx, "filter_indirect",
                                  {{RFPT_FILTER_BINDING_GBUFFER, TB},
                                   {RFPT_FILTER_BINDING_SAMPLES, TB},
                                   {RFPT_FILTER_BINDING_DIRECT, TB},
                                   {RFPT_FILTER_BINDING_STATS, TB},
                                   {RFPT_FILTER_BINDING_ACCUM, SB},
                                   {RFPT_FILTER_BINDING_COUNTERS, SB},
                                   {RFPT_FILTER_BINDING_AOV, SB},
                                   {RFPT_FILTER_BINDING_GATHER, TB},
                                   {RFPT_FILTER_BINDING_GBUFFER_MATERIAL, TB},
                                   {RFPT_FILTER_BINDING_RECORD_HISTORY, TB},
                                   {RFPT_FILTER_BINDING_TEMPORAL, SB},
                                   {RFPT_FILTER_BINDING_DIRECT_GATHER, TB},
                                   {RFPT_FILTER_BINDING_DIRECT_HISTORY, TB}},
                                  sizeof(gpu::FilterConstants), filter_direct ? RFPT_FILTER_SPEC_DIRECT : 0u);
  set_ = vk::DescriptorSet(ctx, pipeline_);
  auto texels = [&](uint32_t binding, const vk::Buffer& buffer, VkFormat format) {
    views_.push_back(vk::make_buffer_view(ctx, buffer, format));
    set_.texel_buffer(binding, TB, views_.back().get());
  };
  texels(RFPT_FILTER_BINDING_GBUFFER, b.gbuffer_geometry, VK_FORMAT_R32G32B32A32_SFLOAT);
  texels(RFPT_FILTER_BINDING_GBUFFER_MATERIAL, b.gbuffer_material, VK_FORMAT_R32G32B32A32_SFLOAT);
  texels(RFPT_FILTER_BINDING_SAMPLES, b.samples, VK_FORMAT_R32G32B32A32_SFLOAT);
  texels(RFPT_FILTER_BINDING_DIRECT, b.direct, VK_FORMAT_R32G32B32A32_SFLOAT);
  texels(RFPT_FILTER_BINDING_STATS, b.stats, VK_FORMAT_R32G32B32A32_SFLOAT);
  texels(RFPT_FILTER_BINDING_GATHER, b.gather, VK_FORMAT_R32G32B32A32_UINT);
  texels(RFPT_FILTER_BINDING_RECORD_HISTORY, b.record_history, VK_FORMAT_R32G32B32A32_UINT);
  texels(RFPT_FILTER_BINDING_DIRECT_GATHER, b.direct_records, VK_FORMAT_R32G32B32A32_UINT);
  texels(RFPT_FILTER_BINDING_DIRECT_HISTORY, b.direct_record_history, VK_FORMAT_R32G32B32A32_UINT);
  set_.buffer(RFPT_FILTER_BINDING_TEMPORAL, b.temporal);
  set_.buffer(RFPT_FILTER_BINDING_ACCUM, b.accum);
  set_.buffer(RFPT_FILTER_BINDING_COUNTERS, b.counters);
  set_.buffer(RFPT_FILTER_BINDING_AOV, b.aov);
}

void FilterPass::record(VkCommandBuffer cmd, const gpu::FilterConstants& pc) const {
  pipeline_.dispatch(cmd, set_.get(), &pc, sizeof(pc), pc.width, pc.height, RFPT_WORKGROUP_X, RFPT_WORKGROUP_Y);
}

}  // namespace rfpt
