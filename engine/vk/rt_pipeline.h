#pragma once
// A ray-tracing pipeline (VK_KHR_ray_tracing_pipeline): one ray generation shader, miss shaders
// and one triangle hit group, with the shader binding table that addresses them.
#include <string>
#include <vector>

#include "vk/pipeline.h"

namespace rfpt::vk {

// Embedded shader names (vk/shader_registry.h), all of them specialised alike.
struct RayTracingShaders {
  std::string raygen;
  std::vector<std::string> miss;  // miss index 0, 1, ... of traceRayEXT
  std::string closest_hit;
  std::string any_hit;            // "" = a hit group without one (opaque hits are never tested)
};

class RayTracingPipeline {
 public:
  RayTracingPipeline() = default;
  // features: every stage's specialisation constant RFPT_SPEC_FEATURES, as ComputePipeline's.
  // The bindings and the push constants are visible to every ray-tracing stage.
  RayTracingPipeline(const Context& ctx, const RayTracingShaders& shaders, const std::vector<BindingDesc>& bindings, uint32_t push_bytes,
                     uint32_t features = 0xffffffffu);
  VkPipeline get() const { return pipeline_; }
  VkDescriptorSetLayout set_layout() const { return set_layout_; }
  const std::vector<BindingDesc>& bindings() const { return bindings_; }
  // Binds this pipeline and `set`, pushes `push_bytes` of constants and launches width x height rays.
  void trace(VkCommandBuffer cmd, VkDescriptorSet set, const void* push, uint32_t push_bytes, uint32_t width, uint32_t height) const;

  static constexpr VkShaderStageFlags kStages = VK_SHADER_STAGE_RAYGEN_BIT_KHR | VK_SHADER_STAGE_MISS_BIT_KHR |
                                                VK_SHADER_STAGE_CLOSEST_HIT_BIT_KHR | VK_SHADER_STAGE_ANY_HIT_BIT_KHR;

 private:
  void build_binding_table(const Context& ctx, uint32_t miss_count);

  PFN_vkCmdTraceRaysKHR trace_rays_ = nullptr;
  std::vector<BindingDesc> bindings_;
  Unique<VkDescriptorSetLayout> set_layout_;
  Unique<VkPipelineLayout> layout_;
  Unique<VkPipeline> pipeline_;
  Buffer table_;  // the shader binding table: raygen, miss and hit regions
  VkStridedDeviceAddressRegionKHR raygen_{}, miss_{}, hit_{}, callable_{};
};

}  // namespace rfpt::vk
