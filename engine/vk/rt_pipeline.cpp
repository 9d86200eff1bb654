#include "vk/rt_pipeline.h"

#include <cstring>

namespace rfpt::vk {

namespace {
VkDeviceSize align_up(VkDeviceSize x, VkDeviceSize a) { return (x + a - 1) / a * a; }
}  // namespace

RayTracingPipeline::RayTracingPipeline(const Context& ctx, const RayTracingShaders& shaders, const std::vector<BindingDesc>& bindings,
                                       uint32_t push_bytes, uint32_t features)
    : trace_rays_(ctx.ext().cmdTraceRays), bindings_(bindings) {
  if (!ctx.has_ray_tracing_pipeline())
    throw DeviceError(ctx.device_name() + " lacks " VK_KHR_RAY_TRACING_PIPELINE_EXTENSION_NAME);
  VkDevice dev = ctx.device();
  set_layout_ = make_set_layout(ctx, bindings, kStages);
  layout_ = make_pipeline_layout(ctx, set_layout_, push_bytes, kStages);

  // Stages: raygen, the miss shaders, closest hit, any hit. Groups: raygen, one per miss shader,
  // the hit group.
  std::vector<Unique<VkShaderModule>> modules;
  std::vector<VkPipelineShaderStageCreateInfo> stages;
  VkSpecializationMapEntry entry{0 /* RFPT_SPEC_FEATURES */, 0, sizeof(uint32_t)};
  VkSpecializationInfo spec{1, &entry, sizeof(uint32_t), &features};
  auto add_stage = [&](const std::string& name, VkShaderStageFlagBits stage) {
    modules.push_back(make_shader_module(ctx, name));
    VkPipelineShaderStageCreateInfo si{VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
    si.stage = stage;
    si.module = modules.back();
    si.pName = "main";
    si.pSpecializationInfo = &spec;
    stages.push_back(si);
    return uint32_t(stages.size() - 1);
  };
  auto general_group = [](uint32_t stage) {
    VkRayTracingShaderGroupCreateInfoKHR g{VK_STRUCTURE_TYPE_RAY_TRACING_SHADER_GROUP_CREATE_INFO_KHR};
    g.type = VK_RAY_TRACING_SHADER_GROUP_TYPE_GENERAL_KHR;
    g.generalShader = stage;
    g.closestHitShader = g.anyHitShader = g.intersectionShader = VK_SHADER_UNUSED_KHR;
    return g;
  };
  std::vector<VkRayTracingShaderGroupCreateInfoKHR> groups;
  groups.push_back(general_group(add_stage(shaders.raygen, VK_SHADER_STAGE_RAYGEN_BIT_KHR)));
  for (const std::string& m : shaders.miss) groups.push_back(general_group(add_stage(m, VK_SHADER_STAGE_MISS_BIT_KHR)));
  VkRayTracingShaderGroupCreateInfoKHR hit{VK_STRUCTURE_TYPE_RAY_TRACING_SHADER_GROUP_CREATE_INFO_KHR};
  hit.type = VK_RAY_TRACING_SHADER_GROUP_TYPE_TRIANGLES_HIT_GROUP_KHR;
  hit.generalShader = hit.anyHitShader = hit.intersectionShader = VK_SHADER_UNUSED_KHR;
  hit.closestHitShader = add_stage(shaders.closest_hit, VK_SHADER_STAGE_CLOSEST_HIT_BIT_KHR);
  if (!shaders.any_hit.empty()) hit.anyHitShader = add_stage(shaders.any_hit, VK_SHADER_STAGE_ANY_HIT_BIT_KHR);
  groups.push_back(hit);

  VkRayTracingPipelineCreateInfoKHR ci{VK_STRUCTURE_TYPE_RAY_TRACING_PIPELINE_CREATE_INFO_KHR};
  ci.stageCount = (uint32_t)stages.size();
  ci.pStages = stages.data();
  ci.groupCount = (uint32_t)groups.size();
  ci.pGroups = groups.data();
  ci.maxPipelineRayRecursionDepth = 1;  // only the ray generation shader traces
  ci.layout = layout_;
  VkPipeline p;
  check(ctx.ext().createRTPipelines(dev, VK_NULL_HANDLE, VK_NULL_HANDLE, 1, &ci, nullptr, &p), "vkCreateRayTracingPipelinesKHR");
  pipeline_ = Unique<VkPipeline>(p, [dev](VkPipeline x) { vkDestroyPipeline(dev, x, nullptr); });
  build_binding_table(ctx, uint32_t(shaders.miss.size()));
}

// One record per group, no shader record data: each region starts on shaderGroupBaseAlignment,
// records are shaderGroupHandleSize rounded up to shaderGroupHandleAlignment apart.
void RayTracingPipeline::build_binding_table(const Context& ctx, uint32_t miss_count) {
  const VkPhysicalDeviceRayTracingPipelinePropertiesKHR& rp = ctx.rt_pipeline_properties();
  const VkDeviceSize handle = rp.shaderGroupHandleSize;
  const VkDeviceSize base = std::max<VkDeviceSize>(rp.shaderGroupBaseAlignment, 1);
  const VkDeviceSize stride = align_up(handle, std::max<VkDeviceSize>(rp.shaderGroupHandleAlignment, 1));
  const uint32_t group_count = 1 + miss_count + 1;
  std::vector<uint8_t> handles(group_count * handle);
  check(ctx.ext().getRTGroupHandles(ctx.device(), pipeline_, 0, group_count, handles.size(), handles.data()),
        "vkGetRayTracingShaderGroupHandlesKHR");

  const VkDeviceSize raygen_at = 0;
  const VkDeviceSize miss_at = align_up(stride, base);
  const VkDeviceSize hit_at = miss_at + align_up(miss_count * stride, base);
  const VkDeviceSize bytes = hit_at + stride;
  // The buffer's own address need not be base-aligned: allocate one alignment more and start there.
  table_ = Buffer(ctx, bytes + base, VK_BUFFER_USAGE_SHADER_BINDING_TABLE_BIT_KHR | VK_BUFFER_USAGE_SHADER_DEVICE_ADDRESS_BIT, true);
  const VkDeviceAddress start = align_up(table_.address(), base);
  uint8_t* mapped = static_cast<uint8_t*>(table_.mapped()) + (start - table_.address());
  std::memset(mapped, 0, bytes);
  std::memcpy(mapped + raygen_at, handles.data(), handle);
  for (uint32_t i = 0; i < miss_count; ++i) std::memcpy(mapped + miss_at + i * stride, handles.data() + (1 + i) * handle, handle);
  std::memcpy(mapped + hit_at, handles.data() + (1 + miss_count) * handle, handle);

  raygen_ = {start + raygen_at, stride, stride};
  miss_ = {start + miss_at, stride, miss_count * stride};
  hit_ = {start + hit_at, stride, stride};
  callable_ = {0, 0, 0};
}

void RayTracingPipeline::trace(VkCommandBuffer cmd, VkDescriptorSet set, const void* push, uint32_t push_bytes, uint32_t width,
                               uint32_t height) const {
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_RAY_TRACING_KHR, pipeline_);
  vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_RAY_TRACING_KHR, layout_, 0, 1, &set, 0, nullptr);
  if (push_bytes) vkCmdPushConstants(cmd, layout_, kStages, 0, push_bytes, push);
  trace_rays_(cmd, &raygen_, &miss_, &hit_, &callable_, width, height, 1);
}

}  // namespace rfpt::vk
