#include "passes/reproject_pass.h"

#include <cstring>

#include <algorithm>

namespace rfpt {

TemporalTargets TemporalTargets::make(const vk::Context& ctx, VkDeviceSize pixels, bool enabled, uint32_t trace_flags) {
  VkDeviceSize n = enabled ? pixels : 1;
  const VkBufferUsageFlags hb = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
  TemporalTargets t{vk::Buffer(ctx, n * sizeof(gpu::AccumPixel), hb, false),
                    vk::Buffer(ctx, n * sizeof(gpu::AuxPixel), hb, false),
                    vk::Buffer(ctx, (enabled && (trace_flags & RFPT_FLAG_RF_SAMPLES) ? pixels : 1) * sizeof(gpu::PixelStats), hb, false),
                    vk::Buffer(ctx, (enabled && (trace_flags & RFPT_FLAG_SPLIT_ACCUM) ? pixels : 1) * sizeof(gpu::AccumPixel), hb, false),
                    vk::Buffer(ctx, n * sizeof(gpu::TemporalAuxPixel), hb, false),
                    vk::Buffer(ctx, n * sizeof(gpu::AuxPixel), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, false),
                    vk::Buffer(ctx, n * sizeof(gpu::TemporalAuxPixel), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, false),
                    vk::Buffer(ctx, sizeof(gpu::TemporalConstants), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true)};
  std::memset(t.constants.mapped(), 0, sizeof(gpu::TemporalConstants));
  return t;
}

void TemporalTargets::record_history_copy(VkCommandBuffer cmd, const TraceOutputs& trace, VkPipelineStageFlags shaders) const {
  vk::buffer_barrier(cmd, shaders, VK_ACCESS_SHADER_WRITE_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_READ_BIT);
  auto copy = [&](const vk::Buffer& from, const vk::Buffer& to) {
    VkBufferCopy region{0, 0, std::min(from.size(), to.size())};
    vkCmdCopyBuffer(cmd, from.get(), to.get(), 1, &region);
  };
  copy(trace.accum, history_accum);
  copy(trace.aux, history_aux);
  copy(trace.temporal_aux, history_temporal_aux);
  if (trace.flags & RFPT_FLAG_RF_SAMPLES) copy(trace.moments, history_stats);
  if (trace.flags & RFPT_FLAG_SPLIT_ACCUM) copy(trace.direct_accum, history_direct_accum);
  vk::buffer_barrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_READ_BIT | VK_ACCESS_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT,
                     VK_ACCESS_TRANSFER_WRITE_BIT);
  for (const vk::Buffer* b : {&trace.accum, &trace.aux, &trace.moments, &trace.direct_accum, &trace.temporal_aux})
    vkCmdFillBuffer(cmd, b->get(), 0, VK_WHOLE_SIZE, 0);
  vk::buffer_barrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT, shaders, VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT);
}

ReprojectPass::ReprojectPass(const vk::Context& ctx, const TraceOutputs& t, const TemporalTargets& h)
    : ReprojectPass(ctx, Buffers{t.accum, t.aux, t.moments, t.direct_accum, h.history_accum, h.history_aux, h.history_stats, h.history_direct_accum,
                                 h.constants, h.aux_scratch, t.temporal_aux, h.history_temporal_aux, h.temporal_aux_scratch}) {}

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
