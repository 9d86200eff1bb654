#include "passes/filter_pass.h"

namespace rfpt {

FilterPass::FilterPass(const vk::Context& ctx, const FilterBuffers& b) {
  const auto SB = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
  pipeline_ = vk::ComputePipeline(ctx, "filter_indirect",
                                  {{RFPT_FILTER_BINDING_GBUFFER, SB},
                                   {RFPT_FILTER_BINDING_SAMPLES, SB},
                                   {RFPT_FILTER_BINDING_DIRECT, SB},
                                   {RFPT_FILTER_BINDING_STATS, SB},
                                   {RFPT_FILTER_BINDING_ACCUM, SB},
                                   {RFPT_FILTER_BINDING_COUNTERS, SB},
                                   {RFPT_FILTER_BINDING_AOV, SB}},
                                  sizeof(gpu::FilterConstants));
  set_ = vk::DescriptorSet(ctx, pipeline_);
  set_.buffer(RFPT_FILTER_BINDING_GBUFFER, b.gbuffer);
  set_.buffer(RFPT_FILTER_BINDING_SAMPLES, b.samples);
  set_.buffer(RFPT_FILTER_BINDING_DIRECT, b.direct);
  set_.buffer(RFPT_FILTER_BINDING_STATS, b.stats);
  set_.buffer(RFPT_FILTER_BINDING_ACCUM, b.accum);
  set_.buffer(RFPT_FILTER_BINDING_COUNTERS, b.counters);
  set_.buffer(RFPT_FILTER_BINDING_AOV, b.aov);
}

void FilterPass::record(VkCommandBuffer cmd, const gpu::FilterConstants& pc) const {
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline_.get());
  VkDescriptorSet s = set_.get();
  vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline_.layout(), 0, 1, &s, 0, nullptr);
  vkCmdPushConstants(cmd, pipeline_.layout(), VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(pc), &pc);
  vkCmdDispatch(cmd, (pc.width + RFPT_WORKGROUP_X - 1) / RFPT_WORKGROUP_X, (pc.height + RFPT_WORKGROUP_Y - 1) / RFPT_WORKGROUP_Y, 1);
}

}  // namespace rfpt
