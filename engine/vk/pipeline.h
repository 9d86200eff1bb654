#pragma once
// A compute pipeline with its descriptor set layout, and descriptor sets for it (or for any layout).
#include <string>
#include <vector>

#include "vk/resources.h"

namespace rfpt::vk {

struct BindingDesc {
  uint32_t binding;
  VkDescriptorType type;
  uint32_t count = 1;
};

// What every kind of pipeline is made of (this file's compute pipeline, rt_pipeline.h's
// ray-tracing pipeline): a set layout whose bindings `stages` see, a pipeline layout with one set
// and `push_bytes` of push constants, shader modules of embedded shaders.
Unique<VkDescriptorSetLayout> make_set_layout(const Context& ctx, const std::vector<BindingDesc>& bindings, VkShaderStageFlags stages);
Unique<VkPipelineLayout> make_pipeline_layout(const Context& ctx, VkDescriptorSetLayout set_layout, uint32_t push_bytes,
                                              VkShaderStageFlags stages);
Unique<VkShaderModule> make_shader_module(const Context& ctx, const std::string& shader);

class ComputePipeline {
 public:
  ComputePipeline() = default;
  // features: the shader's specialisation constant RFPT_SPEC_FEATURES (RFPT_FEATURE_* bits), so a
  // pipeline compiles only the code its scene needs; shaders without that constant ignore it.
  ComputePipeline(const Context& ctx, const std::string& shader, const std::vector<BindingDesc>& bindings, uint32_t push_bytes,
                  uint32_t features = 0xffffffffu);
  VkPipeline get() const { return pipeline_; }
  VkPipelineLayout layout() const { return layout_; }
  VkDescriptorSetLayout set_layout() const { return set_layout_; }
  const std::vector<BindingDesc>& bindings() const { return bindings_; }
  // Binds this pipeline and `set`, pushes `push_bytes` of constants and dispatches enough
  // workgroups of size group_x * group_y to cover width * height invocations.
  void dispatch(VkCommandBuffer cmd, VkDescriptorSet set, const void* push, uint32_t push_bytes, uint32_t width, uint32_t height,
                uint32_t group_x, uint32_t group_y) const;

 private:
  std::vector<BindingDesc> bindings_;
  Unique<VkDescriptorSetLayout> set_layout_;
  Unique<VkPipelineLayout> layout_;
  Unique<VkPipeline> pipeline_;
};

class DescriptorSet {
 public:
  DescriptorSet() = default;
  DescriptorSet(const Context& ctx, VkDescriptorSetLayout set_layout, const std::vector<BindingDesc>& bindings);
  DescriptorSet(const Context& ctx, const ComputePipeline& pipeline) : DescriptorSet(ctx, pipeline.set_layout(), pipeline.bindings()) {}
  VkDescriptorSet get() const { return set_; }
  void buffer(uint32_t binding, const Buffer& b);  // a storage buffer
  void uniform_buffer(uint32_t binding, const Buffer& b);
  void images(uint32_t binding, const std::vector<VkDescriptorImageInfo>& infos);
  void storage_image(uint32_t binding, VkImageView view);
  // type: VK_DESCRIPTOR_TYPE_UNIFORM_TEXEL_BUFFER or VK_DESCRIPTOR_TYPE_STORAGE_TEXEL_BUFFER.
  void texel_buffer(uint32_t binding, VkDescriptorType type, VkBufferView view);
  void acceleration_structure(uint32_t binding, VkAccelerationStructureKHR as);

 private:
  // A write of `count` descriptors of `type` at `binding`, its payload pointer still to set.
  VkWriteDescriptorSet write(uint32_t binding, VkDescriptorType type, uint32_t count = 1) const;

  VkDevice device_ = VK_NULL_HANDLE;
  VkDeviceSize max_storage_range_ = 0;
  Unique<VkDescriptorPool> pool_;
  VkDescriptorSet set_ = VK_NULL_HANDLE;
};

}  // namespace rfpt::vk
