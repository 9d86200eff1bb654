#include "passes/atrous_pass.h"

namespace rfpt {

AtrousTargets AtrousTargets::make(const vk::Context& ctx, VkDeviceSize pixels, bool enabled) {
  VkDeviceSize n = enabled ? pixels : 1;
  const VkBufferUsageFlags sb = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
  return AtrousTargets{vk::Buffer(ctx, n * sizeof(gpu::AccumPixel), sb, false), vk::Buffer(ctx, n * sizeof(glm::vec4), sb, false),
                       vk::Buffer(ctx, n * sizeof(glm::vec4), sb, false), vk::Buffer(ctx, n * sizeof(glm::vec4), sb, false)};
}

AtrousPass::AtrousPass(const vk::Context& ctx, const Buffers& b) {
  const auto SB = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
  pipeline_ = vk::ComputePipeline(ctx, "atrous",
                                  {{RFPT_ATROUS_BINDING_ACCUM, SB},
                                   {RFPT_ATROUS_BINDING_DIRECT_ACCUM, SB},
                                   {RFPT_ATROUS_BINDING_AUX, SB},
                                   {RFPT_ATROUS_BINDING_PING, SB},
                                   {RFPT_ATROUS_BINDING_PONG, SB},
                                   {RFPT_ATROUS_BINDING_OUTPUT, SB}},
                                  sizeof(gpu::AtrousConstants));
  set_ = vk::DescriptorSet(ctx, pipeline_);
  set_.buffer(RFPT_ATROUS_BINDING_ACCUM, b.accum);
  set_.buffer(RFPT_ATROUS_BINDING_DIRECT_ACCUM, b.direct_accum);
  set_.buffer(RFPT_ATROUS_BINDING_AUX, b.aux);
  set_.buffer(RFPT_ATROUS_BINDING_PING, b.ping);
  set_.buffer(RFPT_ATROUS_BINDING_PONG, b.pong);
  set_.buffer(RFPT_ATROUS_BINDING_OUTPUT, b.output);
}

void AtrousPass::record(VkCommandBuffer cmd, uint32_t width, uint32_t height, const AtrousSettings& s) const {
  gpu::AtrousConstants pc{};
  pc.width = width;
  pc.height = height;
  pc.phi_color = s.phi_color;
  pc.phi_normal = s.phi_normal;
  pc.phi_depth = s.phi_depth;
  auto dispatch = [&]() {
    pipeline_.dispatch(cmd, set_.get(), &pc, sizeof(pc), width, height, RFPT_WORKGROUP_X, RFPT_WORKGROUP_Y);
    vk::buffer_barrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_WRITE_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                       VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT);
  };
  pc.mode = RFPT_ATROUS_PREPARE;
  dispatch();
  bool in_ping = true;  // PREPARE wrote ping
  for (uint32_t i = 0; i < s.iterations; ++i) {
    pc.mode = RFPT_ATROUS_STEP;
    pc.step = 1u << i;
    pc.src_is_ping = in_ping ? 1u : 0u;
    dispatch();
    in_ping = !in_ping;
  }
  pc.mode = RFPT_ATROUS_COMPOSE;
  pc.src_is_ping = in_ping ? 1u : 0u;
  dispatch();
}

}  // namespace rfpt
