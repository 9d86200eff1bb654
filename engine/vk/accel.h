#pragma once
// Bottom- and top-level acceleration structures, built on the device.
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
  static AccelerationStructure build_blas(const Context& ctx, const std::vector<TriangleGeometry>& geometries);
  static AccelerationStructure build_tlas(const Context& ctx, const std::vector<VkAccelerationStructureInstanceKHR>& instances);

 private:
  static AccelerationStructure build(const Context& ctx, VkAccelerationStructureTypeKHR type,
                                     const std::vector<VkAccelerationStructureGeometryKHR>& geoms,
                                     const std::vector<uint32_t>& primitive_counts);
  Buffer storage_;
  Unique<VkAccelerationStructureKHR> handle_;
  VkDeviceAddress address_ = 0;
  Buffer instance_buffer_;  // TLAS only: the instance array stays alive with the TLAS
};

}  // namespace rfpt::vk
