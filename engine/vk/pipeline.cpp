#include "vk/pipeline.h"

#include <map>
#include <string>

#include "vk/shader_registry.h"

namespace rfpt {
const EmbeddedShader& find_shader(const std::string& name) {
  for (size_t i = 0; i < kEmbeddedShaderCount; ++i)
    if (name == kEmbeddedShaders[i].name) return kEmbeddedShaders[i];
  throw std::runtime_error("internal error: shader '" + name + "' was not built");
}
}  // namespace rfpt

namespace rfpt::vk {

Unique<VkDescriptorSetLayout> make_set_layout(const Context& ctx, const std::vector<BindingDesc>& bindings, VkShaderStageFlags stages) {
  VkDevice dev = ctx.device();
  std::vector<VkDescriptorSetLayoutBinding> lb;
  for (auto& b : bindings) lb.push_back({b.binding, b.type, b.count, stages, nullptr});
  VkDescriptorSetLayoutCreateInfo dci{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
  dci.bindingCount = (uint32_t)lb.size();
  dci.pBindings = lb.data();
  VkDescriptorSetLayout dsl;
  check(vkCreateDescriptorSetLayout(dev, &dci, nullptr, &dsl), "vkCreateDescriptorSetLayout");
  return Unique<VkDescriptorSetLayout>(dsl, [dev](VkDescriptorSetLayout x) { vkDestroyDescriptorSetLayout(dev, x, nullptr); });
}

Unique<VkPipelineLayout> make_pipeline_layout(const Context& ctx, VkDescriptorSetLayout set_layout, uint32_t push_bytes,
                                              VkShaderStageFlags stages) {
  VkDevice dev = ctx.device();
  VkPushConstantRange range{stages, 0, push_bytes};
  VkPipelineLayoutCreateInfo pci{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
  pci.setLayoutCount = 1;
  pci.pSetLayouts = &set_layout;
  pci.pushConstantRangeCount = push_bytes ? 1 : 0;
  pci.pPushConstantRanges = &range;
  VkPipelineLayout pl;
  check(vkCreatePipelineLayout(dev, &pci, nullptr, &pl), "vkCreatePipelineLayout");
  return Unique<VkPipelineLayout>(pl, [dev](VkPipelineLayout x) { vkDestroyPipelineLayout(dev, x, nullptr); });
}

Unique<VkShaderModule> make_shader_module(const Context& ctx, const std::string& shader) {
  VkDevice dev = ctx.device();
  const EmbeddedShader& spv = find_shader(shader);
  VkShaderModuleCreateInfo sci{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
  sci.codeSize = spv.word_count * 4;
  sci.pCode = spv.words;
  VkShaderModule mod;
  check(vkCreateShaderModule(dev, &sci, nullptr, &mod), "vkCreateShaderModule");
  return Unique<VkShaderModule>(mod, [dev](VkShaderModule x) { vkDestroyShaderModule(dev, x, nullptr); });
}

ComputePipeline::ComputePipeline(const Context& ctx, const std::string& shader, const std::vector<BindingDesc>& bindings,
                                 uint32_t push_bytes, uint32_t features)
    : bindings_(bindings) {
  VkDevice dev = ctx.device();
  set_layout_ = make_set_layout(ctx, bindings, VK_SHADER_STAGE_COMPUTE_BIT);
  layout_ = make_pipeline_layout(ctx, set_layout_, push_bytes, VK_SHADER_STAGE_COMPUTE_BIT);
  Unique<VkShaderModule> module = make_shader_module(ctx, shader);

  VkComputePipelineCreateInfo cci{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
  cci.stage = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
  cci.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
  cci.stage.module = module;
  cci.stage.pName = "main";
  VkSpecializationMapEntry entry{0 /* RFPT_SPEC_FEATURES */, 0, sizeof(uint32_t)};
  VkSpecializationInfo spec{1, &entry, sizeof(uint32_t), &features};
  cci.stage.pSpecializationInfo = &spec;
  cci.layout = layout_;
  VkPipeline p;
  check(vkCreateComputePipelines(dev, VK_NULL_HANDLE, 1, &cci, nullptr, &p), "vkCreateComputePipelines");
  pipeline_ = Unique<VkPipeline>(p, [dev](VkPipeline x) { vkDestroyPipeline(dev, x, nullptr); });
}

void ComputePipeline::dispatch(VkCommandBuffer cmd, VkDescriptorSet set, const void* push, uint32_t push_bytes, uint32_t width,
                               uint32_t height, uint32_t group_x, uint32_t group_y) const {
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline_);
  vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, layout_, 0, 1, &set, 0, nullptr);
  if (push_bytes) vkCmdPushConstants(cmd, layout_, VK_SHADER_STAGE_COMPUTE_BIT, 0, push_bytes, push);
  vkCmdDispatch(cmd, (width + group_x - 1) / group_x, (height + group_y - 1) / group_y, 1);
}

DescriptorSet::DescriptorSet(const Context& ctx, VkDescriptorSetLayout set_layout, const std::vector<BindingDesc>& bindings)
    : device_(ctx.device()), max_storage_range_(ctx.properties().limits.maxStorageBufferRange) {
  std::map<VkDescriptorType, uint32_t> counts;
  for (auto& b : bindings) counts[b.type] += b.count;
  std::vector<VkDescriptorPoolSize> sizes;
  for (auto& [type, n] : counts) sizes.push_back({type, n});
  VkDescriptorPoolCreateInfo pci{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
  pci.maxSets = 1;
  pci.poolSizeCount = (uint32_t)sizes.size();
  pci.pPoolSizes = sizes.data();
  VkDescriptorPool pool;
  VkDevice dev = device_;
  check(vkCreateDescriptorPool(dev, &pci, nullptr, &pool), "vkCreateDescriptorPool");
  pool_ = Unique<VkDescriptorPool>(pool, [dev](VkDescriptorPool x) { vkDestroyDescriptorPool(dev, x, nullptr); });
  VkDescriptorSetLayout dsl = set_layout;
  VkDescriptorSetAllocateInfo ai{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
  ai.descriptorPool = pool;
  ai.descriptorSetCount = 1;
  ai.pSetLayouts = &dsl;
  check(vkAllocateDescriptorSets(dev, &ai, &set_), "vkAllocateDescriptorSets");
}

VkWriteDescriptorSet DescriptorSet::write(uint32_t binding, VkDescriptorType type, uint32_t count) const {
  VkWriteDescriptorSet w{VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
  w.dstSet = set_;
  w.dstBinding = binding;
  w.descriptorCount = count;
  w.descriptorType = type;
  return w;
}

void DescriptorSet::buffer(uint32_t binding, const Buffer& b) {
  // Bound whole: a larger buffer would be invalid usage (the renderer checks image sizes first,
  // with a better message; this catches every other caller).
  if (b.size() > max_storage_range_)
    throw InputError("a " + std::to_string(b.size() >> 20) + " MiB storage buffer exceeds this device's maxStorageBufferRange (" +
                     std::to_string(max_storage_range_ >> 20) + " MiB)");
  VkDescriptorBufferInfo info{b.get(), 0, VK_WHOLE_SIZE};
  VkWriteDescriptorSet w = write(binding, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER);
  w.pBufferInfo = &info;
  vkUpdateDescriptorSets(device_, 1, &w, 0, nullptr);
}

void DescriptorSet::uniform_buffer(uint32_t binding, const Buffer& b) {
  VkDescriptorBufferInfo info{b.get(), 0, VK_WHOLE_SIZE};
  VkWriteDescriptorSet w = write(binding, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER);
  w.pBufferInfo = &info;
  vkUpdateDescriptorSets(device_, 1, &w, 0, nullptr);
}

void DescriptorSet::images(uint32_t binding, const std::vector<VkDescriptorImageInfo>& infos) {
  VkWriteDescriptorSet w = write(binding, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, (uint32_t)infos.size());
  w.pImageInfo = infos.data();
  vkUpdateDescriptorSets(device_, 1, &w, 0, nullptr);
}

void DescriptorSet::storage_image(uint32_t binding, VkImageView view) {
  VkDescriptorImageInfo info{VK_NULL_HANDLE, view, VK_IMAGE_LAYOUT_GENERAL};
  VkWriteDescriptorSet w = write(binding, VK_DESCRIPTOR_TYPE_STORAGE_IMAGE);
  w.pImageInfo = &info;
  vkUpdateDescriptorSets(device_, 1, &w, 0, nullptr);
}

void DescriptorSet::texel_buffer(uint32_t binding, VkDescriptorType type, VkBufferView view) {
  VkWriteDescriptorSet w = write(binding, type);
  w.pTexelBufferView = &view;
  vkUpdateDescriptorSets(device_, 1, &w, 0, nullptr);
}

void DescriptorSet::acceleration_structure(uint32_t binding, VkAccelerationStructureKHR as) {
  VkWriteDescriptorSetAccelerationStructureKHR asw{VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET_ACCELERATION_STRUCTURE_KHR};
  asw.accelerationStructureCount = 1;
  asw.pAccelerationStructures = &as;
  VkWriteDescriptorSet w = write(binding, VK_DESCRIPTOR_TYPE_ACCELERATION_STRUCTURE_KHR);
  w.pNext = &asw;
  vkUpdateDescriptorSets(device_, 1, &w, 0, nullptr);
}

}  // namespace rfpt::vk
