#include "passes/reproject_pass.h"

namespace rfpt {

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
      {RFPT_REPROJECT_BINDING_AUX_HISTORY, &b.aux_scratch}};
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
