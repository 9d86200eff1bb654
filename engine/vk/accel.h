#pragma once
// Bottom- and top-level acceleration structures, built on the device.
#include <cstdint>
#include <vector>

#include "vk/resources.h"

namespace rfpt::vk {

class AccelerationStructure {
 public:
  AccelerationStructure() = default;
  VkAccelerationStructureKHR get() const { return handle_; }
  VkDeviceAddress address() const { return address_; }

  struct TriangleGeometry {
    VkDeviceAddress vertices;  // first vertex's position (float3)
    VkDeviceSize stride;
    uint32_t max_vertex;
    VkDeviceAddress indices;   // uint32
    uint32_t triangle_count;
    bool opaque;
  };
  // Sizes of one build: the structure as built, after compaction (== size when not compacted),
  // and the scratch buffer it needed.
  struct BuildInfo {
    VkDeviceSize size = 0, compacted_size = 0, scratch_size = 0;
  };
  // compact: build with ALLOW_COMPACTION, query the compacted size and copy into a structure of
  // that size (VK_COPY_ACCELERATION_STRUCTURE_MODE_COMPACT_KHR); the original is freed.
  // refittable: build with ALLOW_UPDATE (and without compaction) so record_refit() can move the
  // structure with its vertices (a skinned or morphing mesh).
  static AccelerationStructure build_blas(const Context& ctx, const std::vector<TriangleGeometry>& geometries, bool compact = false,
                                          BuildInfo* info = nullptr, bool refittable = false);
  // A refittable BLAS: records an in-place update (VK_BUILD_ACCELERATION_STRUCTURE_MODE_UPDATE_KHR)
  // from the geometry it was built with, whose vertices have moved (same triangles, same counts):
  // the tree keeps its topology and its boxes follow the vertices. `scratch` holds at least
  // refit_scratch_size() bytes aligned to the device's scratch alignment; the caller orders the
  // vertex writes before and the scratch reuse after (one refit at a time per scratch buffer).
  void record_refit(const Context& ctx, VkCommandBuffer cmd, VkDeviceAddress scratch) const;
  VkDeviceSize refit_scratch_size() const { return refit_scratch_size_; }
  bool refittable() const { return !refit_geometries_.empty(); }
  static AccelerationStructure build_tlas(const Context& ctx, const std::vector<VkAccelerationStructureInstanceKHR>& instances,
                                          bool compact = false, BuildInfo* info = nullptr);
  // Builds this TLAS again, in place, from `instances` (as many as it holds; new transforms,
  // custom indices or BLASes): its handle, address and storage stay, so the descriptor sets that
  // bind it stay valid, and the tree is the one a fresh build of these instances makes (a rebuild,
  // not a refit). A compacted TLAS smaller than a build needs is built aside and copied in
  // compacted; std::logic_error if even that does not fit, or if this is not a TLAS. The caller
  // makes sure the device no longer reads the TLAS.
  void rebuild_tlas(const Context& ctx, const std::vector<VkAccelerationStructureInstanceKHR>& instances);
  VkDeviceSize size() const { return storage_.size(); }
  // Acceleration-structure builds so far in this process, BLASes and TLASes together, in-place
  // rebuilds included: what a viewer or batch renderer that means to reuse its scene can count to
  // show that it did.
  static uint64_t builds_so_far();
  static uint64_t blas_builds_so_far();
  static uint64_t tlas_rebuilds_so_far();  // rebuild_tlas() calls: a moving scene's TLAS, every structure kept
  static uint64_t blas_refits_so_far();    // record_refit() calls: deforming meshes

 private:
  static AccelerationStructure build(const Context& ctx, VkAccelerationStructureTypeKHR type,
                                     const std::vector<VkAccelerationStructureGeometryKHR>& geoms,
                                     const std::vector<uint32_t>& primitive_counts, bool compact, BuildInfo* info, bool refittable = false);
  static VkAccelerationStructureGeometryKHR instance_geometry(VkDeviceAddress instances);
  static AccelerationStructure create(const Context& ctx, VkAccelerationStructureTypeKHR type, VkDeviceSize size);
  Buffer storage_;
  Unique<VkAccelerationStructureKHR> handle_;
  VkDeviceAddress address_ = 0;
  Buffer instance_buffer_;  // TLAS only: the instance array stays alive with the TLAS
  uint32_t instance_count_ = 0;
  bool compacted_build_ = false;  // built with ALLOW_COMPACTION
  // A refittable BLAS: what it was built from, for record_refit().
  std::vector<VkAccelerationStructureGeometryKHR> refit_geometries_;
  std::vector<uint32_t> refit_counts_;
  VkDeviceSize refit_scratch_size_ = 0;
};

}  // namespace rfpt::vk
