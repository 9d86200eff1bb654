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
                                   {RFPT_FILTER_BINDING_AOV, SB},
                                   {RFPT_FILTER_BINDING_GATHER, VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER}},
                                  sizeof(gpu::FilterConstants));
  set_ = vk::DescriptorSet(ctx, pipeline_);
  set_.buffer(RFPT_FILTER_BINDING_GBUFFER, b.gbuffer);
  set_.buffer(RFPT_FILTER_BINDING_SAMPLES, b.samples);
  set_.buffer(RFPT_FILTER_BINDING_DIRECT, b.direct);
  set_.buffer(RFPT_FILTER_BINDING_STATS, b.stats);
  set_.buffer(RFPT_FILTER_BINDING_ACCUM, b.accum);
  set_.buffer(RFPT_FILTER_BINDING_COUNTERS, b.counters);
  set_.buffer(RFPT_FILTER_BINDING_AOV, b.aov);
  VkBufferViewCreateInfo vi{VK_STRUCTURE_TYPE_BUFFER_VIEW_CREATE_INFO};
  vi.buffer = b.gather.get();
  vi.format = VK_FORMAT_R32G32B32A32_UINT;
  vi.range = VK_WHOLE_SIZE;
  VkDevice dev = ctx.device();
  VkBufferView view;
  vk::check(vkCreateBufferView(dev, &vi, nullptr, &view), "vkCreateBufferView");
  gather_view_ = vk::Unique<VkBufferView>(view, [dev](VkBufferView x) { vkDestroyBufferView(dev, x, nullptr); });
  set_.uniform_texel_buffer(RFPT_FILTER_BINDING_GATHER, view);
}

void FilterPass::record(VkCommandBuffer cmd, const gpu::FilterConstants& pc) const {
  pipeline_.dispatch(cmd, set_.get(), &pc, sizeof(pc), pc.width, pc.height, RFPT_WORKGROUP_X, RFPT_WORKGROUP_Y);
}

}  // namespace rfpt
