#pragma once
// The scene on the device: geometry, materials, textures, the emitter table for next-event
// estimation, one BLAS per mesh and a TLAS over the instances.
#include <vector>

#include "scene/bvh_prep.h"
#include "scene/scene.h"
#include "vk/accel.h"

namespace rfpt {

// What building the acceleration structures cost (benchmarks): host time of the geometry
// preparation, of the BLAS builds and of the TLAS build (each includes its compaction copy), and
// the structures' sizes as built and after compaction (equal to as built when not compacted).
struct AccelBuildStats {
  BvhPrepOptions options;
  BvhPrepStats prep;
  size_t triangles = 0, instances = 0, blas_count = 0;
  double blas_ms = 0.0, tlas_ms = 0.0;
  uint64_t blas_bytes = 0, blas_compacted_bytes = 0, blas_scratch_bytes = 0;
  uint64_t tlas_bytes = 0, tlas_compacted_bytes = 0;
  uint64_t geometry_bytes = 0;  // vertex and index buffers
};

class GpuScene {
 public:
  // Builds everything with the levers of scene.bvh (bvh_prep.h).
  GpuScene(const vk::Context& ctx, const Scene& scene);

  // gpu::SceneAddresses: the device addresses of the vertex, index, geometry, material and
  // emitter tables, which the shaders read only through these (shared.h says why).
  const vk::Buffer& addresses() const { return addresses_; }
  const vk::Buffer& texture_transforms() const { return texture_transforms_; }
  const vk::Buffer& light_info() const { return light_info_; }
  const vk::Buffer& punctual_lights() const { return punctual_; }
  const vk::Buffer& env_texels() const { return env_texels_; }
  const vk::Buffer& env_cdf() const { return env_cdf_; }
  // RFPT_FEATURE_* bits the scene needs: the specialisation constant of its shaders.
  uint32_t features() const { return features_; }

  VkAccelerationStructureKHR tlas() const { return tlas_.get(); }
  uint32_t emitter_count() const { return emitter_count_; }
  const AccelBuildStats& build_stats() const { return build_stats_; }
  double emitted_power() const { return total_power_; }
  const Camera& camera() const { return camera_; }  // the scene's camera, where a Renderer starts
  // One combined image sampler per texture slot (at least one, a white dummy, so the binding is never empty).
  const std::vector<VkDescriptorImageInfo>& texture_descriptors() const { return texture_infos_; }

 private:
  vk::Buffer vertices_, indices_, geometries_, materials_, emitters_, addresses_;
  vk::Buffer texture_transforms_, light_info_, punctual_, env_texels_, env_cdf_;
  uint32_t features_ = 0;
  std::vector<vk::AccelerationStructure> blas_;
  vk::AccelerationStructure tlas_;
  std::vector<vk::Texture> textures_;
  std::vector<vk::Unique<VkSampler>> samplers_;  // index: repeat_u + 2 * repeat_v + 4 * nearest
  std::vector<VkDescriptorImageInfo> texture_infos_;
  Camera camera_;
  uint32_t emitter_count_ = 0;
  double total_power_ = 0.0;
  AccelBuildStats build_stats_;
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
// The same over prepared geometry (bvh_prep.h): what GpuScene uploads.
EmitterTable build_emitter_table(const Scene& scene, const SceneGeometry& geometry);

}  // namespace rfpt
