#pragma once
// The scene on the device: geometry, materials, textures, the emitter table for next-event
// estimation, one BLAS per mesh and a TLAS over the instances. A scene that moves (its node
// locals changed and Scene::update_world() called) is brought up to date by update().
#include <vector>

#include "scene/bvh_prep.h"
#include "scene/deform_pass.h"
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

// What the geometry and emitter tables take from the prepared geometry, kept by GpuScene so that
// update() builds them for new transforms without the vertices: per prepared mesh and primitive,
// its geometry-table entry and, if it emits, its triangles in object space.
struct EmitterSource {
  struct Primitive {
    gpu::GeometryInfo info{};  // emitter_offset is set per instance
    bool emissive = false;
    float luminance = 0.0f;    // of the emission times its texture's mean
    double sides = 1.0;        // 2 for a double-sided material
    std::vector<glm::vec3> positions;  // three per triangle, object space
    std::vector<glm::vec2> uvs;
  };
  std::vector<std::vector<Primitive>> meshes;  // empty for a mesh no instance uses
};

// What the last update() spent posing deforming meshes (host time of each submit; benchmarks).
struct DeformTiming {
  double deform_ms = 0.0;  // the deform pass (skinning and morphing)
  double refit_ms = 0.0;   // refitting the deforming meshes' BLASes
  size_t refits = 0;
};

class GpuScene {
 public:
  // Builds everything with the levers of scene.bvh (bvh_prep.h).
  GpuScene(const vk::Context& ctx, const Scene& scene);

  // Brings the device up to date with `scene`, the scene this was built from after it moved:
  // deforming meshes posed by the deform pass and their BLASes refitted, new instance transforms
  // (the TLAS is rebuilt in place, instances in the order a fresh preparation would give them, see
  // AccelerationStructure::rebuild_tlas), the geometry and emitter tables, the light table
  // (punctual lights where their nodes are now, the selection distribution from the new powers)
  // and camera(). No BLAS is rebuilt; every handle and device address stays, so Renderers keep
  // their descriptor sets; version() changes, and a Renderer notices at its next render(): it
  // restarts its accumulation, reprojects its history under temporal reuse, or, told by
  // Renderer::continue_exposure() that the motion lies within one exposure, keeps accumulating.
  // Materials, textures, the environment and the rest geometry are those built with. Waits for
  // the device to go idle first.
  // Throws std::logic_error, changing nothing, if the scene is not one this was built from (instance
  // count, their meshes, punctual light count), if an instance that the flatten lever baked into
  // world space has moved (naming it: build a new GpuScene to move it), or if the motion turns the
  // scene's emissive or punctual lights off or on (the shaders are specialised for them).
  // With the split lever, the edges stay split as they were for the old transforms (the surface
  // is the same; a fresh build would split other edges).
  void update(const Scene& scene);
  // Changes with every update(): a Renderer compares it with the one its image was rendered at.
  uint64_t version() const { return version_; }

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
  const DeformTiming& deform_timing() const { return deform_timing_; }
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
  // What update() needs: the context, how the instances were made and ordered, the emitter
  // source, each Scene instance's mesh and the punctual light count built with.
  const vk::Context* ctx_ = nullptr;
  InstancePlan plan_;
  EmitterSource emitter_source_;
  std::vector<uint32_t> instance_meshes_;
  size_t punctual_count_ = 0;
  uint64_t version_ = 0;
  // Skinned and morphing meshes: the pass that poses them, the BLASes it moves and their scratch.
  DeformPass deform_;
  std::vector<uint32_t> refit_blas_;
  vk::Buffer refit_scratch_;
  DeformTiming deform_timing_;
  void deform(const Scene& scene);  // poses the deforming meshes and refits their BLASes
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
// The two halves of it: what stays while the scene moves, and the tables for the instances' transforms.
EmitterSource emitter_source(const Scene& scene, const SceneGeometry& geometry);
EmitterTable build_emitter_table(const EmitterSource& source, const std::vector<Instance>& instances);

}  // namespace rfpt
