#include "scene/deform_pass.h"

#include <cstring>
#include <stdexcept>
#include <string>

namespace rfpt {

DeformPass::DeformPass(const vk::Context& ctx, const Scene& scene, const vk::Buffer& scene_vertices) {
  if (scene.deformations.empty()) return;
  std::vector<gpu::Vertex> rest;
  std::vector<gpu::DeformInfluence> influences;
  std::vector<glm::vec4> deltas;
  uint32_t weights = 0, joints = 0;
  for (const Deformation& d : scene.deformations) {
    if (size_t(d.first_vertex) + d.vertex_count > scene.vertices.size())
      throw std::logic_error("DeformPass: a deformation's vertices lie outside the scene's (" + scene.source + ")");
    gpu::DeformConstants c{};
    c.rest_first = uint32_t(rest.size());
    c.posed_first = d.first_vertex;
    c.vertex_count = d.vertex_count;
    c.influence_sets = d.skin >= 0 ? d.influence_sets : 0u;
    c.influence_first = uint32_t(influences.size());
    c.target_count = d.target_count;
    c.delta_first = uint32_t(deltas.size());
    c.weight_first = weights;
    c.joint_first = joints;
    rest.insert(rest.end(), scene.vertices.begin() + d.first_vertex, scene.vertices.begin() + d.first_vertex + d.vertex_count);
    for (size_t k = 0; k < d.joints.size() && c.influence_sets; ++k) influences.push_back({d.joints[k], d.weights[k]});
    deltas.insert(deltas.end(), d.deltas.begin(), d.deltas.end());
    weights += d.target_count;
    joints += d.skin >= 0 ? uint32_t(scene.skins.at(d.skin).joints.size()) : 0u;
    dispatches_.push_back(c);
  }
  const VkBufferUsageFlags storage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
  rest_ = vk::upload_vector(ctx, rest, storage);
  influences_ = vk::upload_vector(ctx, influences, storage);
  deltas_ = vk::upload_vector(ctx, deltas, storage);
  weights_ = vk::Buffer(ctx, std::max<uint32_t>(weights, 1) * sizeof(float), storage, true);
  joints_ = vk::Buffer(ctx, std::max<uint32_t>(joints, 1) * sizeof(glm::mat4), storage, true);

  const auto SB = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
  const std::vector<std::pair<uint32_t, const vk::Buffer*>> bound = {{RFPT_DEFORM_BINDING_REST, &rest_},
                                                                     {RFPT_DEFORM_BINDING_POSED, &scene_vertices},
                                                                     {RFPT_DEFORM_BINDING_INFLUENCES, &influences_},
                                                                     {RFPT_DEFORM_BINDING_DELTAS, &deltas_},
                                                                     {RFPT_DEFORM_BINDING_WEIGHTS, &weights_},
                                                                     {RFPT_DEFORM_BINDING_JOINTS, &joints_}};
  std::vector<vk::BindingDesc> bindings;
  for (auto& [binding, buffer] : bound) bindings.push_back({binding, SB});
  pipeline_ = vk::ComputePipeline(ctx, "deform", bindings, sizeof(gpu::DeformConstants));
  set_ = vk::DescriptorSet(ctx, pipeline_);
  for (auto& [binding, buffer] : bound) set_.buffer(binding, *buffer);
}

void DeformPass::set_pose(const Scene& scene) {
  if (empty()) return;
  if (scene.deformations.size() != dispatches_.size())
    throw std::logic_error("DeformPass::set_pose: " + std::to_string(scene.deformations.size()) + " deformations, built with " +
                           std::to_string(dispatches_.size()));
  float* w = static_cast<float*>(weights_.mapped());
  glm::mat4* j = static_cast<glm::mat4*>(joints_.mapped());
  for (size_t i = 0; i < dispatches_.size(); ++i) {
    const Deformation& d = scene.deformations[i];
    const gpu::DeformConstants& c = dispatches_[i];
    const std::vector<float>& node_weights = scene.nodes.at(d.node).weights;
    for (uint32_t t = 0; t < c.target_count; ++t) w[c.weight_first + t] = t < node_weights.size() ? node_weights[t] : 0.0f;
    const std::vector<glm::mat4> joints = scene.joint_matrices(d);
    std::memcpy(j + c.joint_first, joints.data(), joints.size() * sizeof(glm::mat4));
  }
}

void DeformPass::record(VkCommandBuffer cmd, VkPipelineStageFlags shader_stages) const {
  if (empty()) return;
  vk::buffer_barrier(cmd, shader_stages | VK_PIPELINE_STAGE_ACCELERATION_STRUCTURE_BUILD_BIT_KHR,
                     VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_ACCELERATION_STRUCTURE_READ_BIT_KHR, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                     VK_ACCESS_SHADER_WRITE_BIT);
  for (const gpu::DeformConstants& c : dispatches_)
    pipeline_.dispatch(cmd, set_.get(), &c, sizeof(c), c.vertex_count, 1, RFPT_DEFORM_GROUP, 1);
  vk::buffer_barrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_WRITE_BIT,
                     VK_PIPELINE_STAGE_ACCELERATION_STRUCTURE_BUILD_BIT_KHR | shader_stages, VK_ACCESS_SHADER_READ_BIT);
}

}  // namespace rfpt
