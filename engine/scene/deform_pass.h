#pragma once
// Skinning and morphing on the device: the compute pass that poses every Scene::deformations
// entry's vertices (shaders/deform.comp) into the GpuScene's vertex buffer, from rest vertices,
// influences and morph deltas uploaded once and a pose (joint matrices, morph weights) written
// per update. GpuScene runs it, then refits the deforming meshes' BLASes.
#include <vector>

#include "scene/scene.h"
#include "vk/pipeline.h"

namespace rfpt {

class DeformPass {
 public:
  DeformPass() = default;
  // Nothing is made for a scene without deformations (empty() then).
  DeformPass(const vk::Context& ctx, const Scene& scene, const vk::Buffer& scene_vertices);
  bool empty() const { return dispatches_.empty(); }

  // Writes the pose of `scene` (its nodes' world matrices and weights, after update_world()) into
  // the host-visible pose buffers: the device must no longer read them.
  void set_pose(const Scene& scene);
  // Records the dispatches, then a barrier that makes the vertices visible to acceleration-
  // structure builds and shaders.
  void record(VkCommandBuffer cmd, VkPipelineStageFlags shader_stages) const;

 private:
  vk::ComputePipeline pipeline_;
  vk::DescriptorSet set_;
  vk::Buffer rest_, influences_, deltas_, weights_, joints_;
  std::vector<gpu::DeformConstants> dispatches_;  // one per Scene::deformations entry, in its order
};

}  // namespace rfpt
