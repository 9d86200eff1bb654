#include "passes/reproject_pass.h"

#include <cstring>

namespace rfpt {

TemporalTargets TemporalTargets::make(const vk::Context& ctx, VkDeviceSize pixels, bool enabled, bool rf, bool atrous) {
  VkDeviceSize n = enabled ? pixels : 1;
  const VkBufferUsageFlags hb = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
  const VkBufferUsageFlags sb = hb | VK_BUFFER_USAGE_TRANSFER_SRC_BIT;
  TemporalTargets t{vk::Buffer(ctx, n * sizeof(gpu::AccumPixel), hb, false),
                    vk::Buffer(ctx, n * sizeof(gpu::AuxPixel), hb, false),
                    vk::Buffer(ctx, (enabled && rf ? pixels : 1) * sizeof(gpu::PixelStats), hb, false),
                    vk::Buffer(ctx, (enabled && atrous ? pixels : 1) * sizeof(gpu::AccumPixel), hb, false),
                    vk::Buffer(ctx, n * sizeof(gpu::TemporalAuxPixel), sb, false),
                    vk::Buffer(ctx, n * sizeof(gpu::TemporalAuxPixel), hb, false),
                    vk::Buffer(ctx, n * sizeof(gpu::AuxPixel), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, false),
                    vk::Buffer(ctx, n * sizeof(gpu::TemporalAuxPixel), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, false),
                    vk::Buffer(ctx, sizeof(gpu::TemporalConstants), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true)};
  std::memset(t.constants.mapped(), 0, sizeof(gpu::TemporalConstants));
  return t;
}

ReprojectPass::ReprojectPass(const vk::Context& ctx, const Buffers& b) {
  const auto SB = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
  std::vector<std::pair<uint32_t, const vk::Buffer*>> bound = {
      {RFPT_REPROJECT_BINDING_ACCUM, &b.accum},
      {RFPT_REPROJECT_BINDING_AUX, &b.aux},
      {RFPT_REPROJECT_BINDING_STATS, &b.stats},
      {RFPT_REPROJECT_BINDING_DIRECT_ACCUM, &b.direct_accum},
      {RFPT_REPROJECT_BINDING_HISTORY_ACCUM, &b.history_accum},
      {RFPT_REPROJECT_BINDING_HISTORY_AUX, &b.history_aux},
      {RFPT_REPROJECT_BINDING_HISTORY_STATS, &b.history_stats},
      {RFPT_REPROJECT_BINDING_HISTORY_DIRECT_ACCUM, &b.history_direct_accum},
      {RFPT_REPROJECT_BINDING_TEMPORAL, &b.constants},
      {RFPT_REPROJECT_BINDING_AUX_HISTORY, &b.aux_scratch},
      {RFPT_REPROJECT_BINDING_TEMPORAL_AUX, &b.temporal_aux},
      {RFPT_REPROJECT_BINDING_HISTORY_TEMPORAL_AUX, &b.history_temporal_aux},
      {RFPT_REPROJECT_BINDING_TEMPORAL_AUX_HISTORY, &b.temporal_aux_scratch}};
  std::vector<vk::BindingDesc> bindings;
  for (auto& [binding, buffer] : bound) bindings.push_back({binding, SB});
  pipeline_ = vk::ComputePipeline(ctx, "reproject", bindings, sizeof(uint32_t));
  set_ = vk::DescriptorSet(ctx, pipeline_);
  for (auto& [binding, buffer] : bound) set_.buffer(binding, *buffer);
}

void ReprojectPass::record(VkCommandBuffer cmd, uint32_t width, uint32_t height) const {
  uint32_t mode = RFPT_REPROJECT_GATHER;
  pipeline_.dispatch(cmd, set_.get(), &mode, sizeof(mode), width, height, RFPT_WORKGROUP_X, RFPT_WORKGROUP_Y);
  vk::buffer_barrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_WRITE_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                     VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT);
  mode = RFPT_REPROJECT_MERGE;
  pipeline_.dispatch(cmd, set_.get(), &mode, sizeof(mode), width, height, RFPT_WORKGROUP_X, RFPT_WORKGROUP_Y);
}

}  // namespace rfpt
