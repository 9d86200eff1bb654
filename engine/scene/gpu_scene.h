#pragma once
// The scene on the device: geometry, materials, textures, the emitter table for next-event
// estimation, one BLAS per mesh and a TLAS over the instances.
#include <vector>

#include "scene/scene.h"
#include "vk/accel.h"

namespace rfpt {

class GpuScene {
 public:
  GpuScene(const vk::Context& ctx, const Scene& scene);

  const vk::Buffer& vertices() const { return vertices_; }
  const vk::Buffer& indices() const { return indices_; }
  const vk::Buffer& geometries() const { return geometries_; }
  const vk::Buffer& materials() const { return materials_; }
  const vk::Buffer& emitters() const { return emitters_; }
  const vk::Buffer& texture_transforms() const { return texture_transforms_; }
  const vk::Buffer& light_info() const { return light_info_; }
  const vk::Buffer& punctual_lights() const { return punctual_; }
  const vk::Buffer& env_texels() const { return env_texels_; }
  const vk::Buffer& env_cdf() const { return env_cdf_; }
  // RFPT_FEATURE_* bits the scene needs: the specialisation constant of its shaders.
  uint32_t features() const { return features_; }

  VkAccelerationStructureKHR tlas() const { return tlas_.get(); }
  uint32_t emitter_count() const { return emitter_count_; }
  double emitted_power() const { return total_power_; }
  // One combined image sampler per texture slot (at least one, a white dummy, so the binding is never empty).
  const std::vector<VkDescriptorImageInfo>& texture_descriptors() const { return texture_infos_; }

 private:
  vk::Buffer vertices_, indices_, geometries_, materials_, emitters_;
  vk::Buffer texture_transforms_, light_info_, punctual_, env_texels_, env_cdf_;
  uint32_t features_ = 0;
  std::vector<vk::AccelerationStructure> blas_;
  vk::AccelerationStructure tlas_;
  std::vector<vk::Texture> textures_;
  std::vector<vk::Unique<VkSampler>> samplers_;  // index: repeat_u + 2 * repeat_v + 4 * nearest
  std::vector<VkDescriptorImageInfo> texture_infos_;
  uint32_t emitter_count_ = 0;
  double total_power_ = 0.0;
};

// The emitter table on the CPU (also used by tests): world-space emissive triangles with their
// selection probabilities, and each geometry's first emitter.
struct EmitterTable {
  std::vector<gpu::EmissiveTriangle> triangles;
  std::vector<gpu::GeometryInfo> geometries;  // per (instance, primitive), in TLAS custom-index order
  std::vector<uint32_t> instance_geometry_base;
  double total_power = 0.0;
};
EmitterTable build_emitter_table(const Scene& scene);

}  // namespace rfpt
