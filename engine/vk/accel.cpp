#include "vk/accel.h"

#include <algorithm>
#include <atomic>
#include <cstring>
#include <stdexcept>
#include <string>

namespace rfpt::vk {

namespace {
std::atomic<uint64_t> build_count{0}, blas_build_count{0}, tlas_rebuild_count{0}, blas_refit_count{0};
}  // namespace

// A one-query pool for a structure's compacted size.
static Unique<VkQueryPool> compacted_size_query(VkDevice dev) {
  VkQueryPoolCreateInfo qi{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
  qi.queryType = VK_QUERY_TYPE_ACCELERATION_STRUCTURE_COMPACTED_SIZE_KHR;
  qi.queryCount = 1;
  VkQueryPool qp;
  check(vkCreateQueryPool(dev, &qi, nullptr, &qp), "vkCreateQueryPool");
  return Unique<VkQueryPool>(qp, [dev](VkQueryPool x) { vkDestroyQueryPool(dev, x, nullptr); });
}

static VkDeviceSize align_up(VkDeviceSize v, VkDeviceSize a) { return (v + a - 1) / a * a; }

AccelerationStructure AccelerationStructure::create(const Context& ctx, VkAccelerationStructureTypeKHR type, VkDeviceSize size) {
  const Dispatch& ext = ctx.ext();
  VkDevice dev = ctx.device();
  AccelerationStructure as;
  as.storage_ = Buffer(ctx, size, VK_BUFFER_USAGE_ACCELERATION_STRUCTURE_STORAGE_BIT_KHR | VK_BUFFER_USAGE_SHADER_DEVICE_ADDRESS_BIT, false);
  VkAccelerationStructureCreateInfoKHR ci{VK_STRUCTURE_TYPE_ACCELERATION_STRUCTURE_CREATE_INFO_KHR};
  ci.buffer = as.storage_.get();
  ci.size = size;
  ci.type = type;
  VkAccelerationStructureKHR h;
  check(ext.createAS(dev, &ci, nullptr, &h), "vkCreateAccelerationStructureKHR");
  auto destroy = ext.destroyAS;
  as.handle_ = Unique<VkAccelerationStructureKHR>(h, [dev, destroy](VkAccelerationStructureKHR x) { destroy(dev, x, nullptr); });
  VkAccelerationStructureDeviceAddressInfoKHR ai{VK_STRUCTURE_TYPE_ACCELERATION_STRUCTURE_DEVICE_ADDRESS_INFO_KHR};
  ai.accelerationStructure = h;
  as.address_ = ext.getASAddress(dev, &ai);
  return as;
}

// Compaction entry points, loaded here rather than in Context's dispatch table (only this file uses them).
struct CompactionDispatch {
  PFN_vkCmdWriteAccelerationStructuresPropertiesKHR write_properties = nullptr;
  PFN_vkCmdCopyAccelerationStructureKHR copy = nullptr;
};
static CompactionDispatch compaction_dispatch(const Context& ctx) {
  CompactionDispatch d;
  d.write_properties = (PFN_vkCmdWriteAccelerationStructuresPropertiesKHR)vkGetDeviceProcAddr(ctx.device(), "vkCmdWriteAccelerationStructuresPropertiesKHR");
  d.copy = (PFN_vkCmdCopyAccelerationStructureKHR)vkGetDeviceProcAddr(ctx.device(), "vkCmdCopyAccelerationStructureKHR");
  return d;
}

AccelerationStructure AccelerationStructure::build(const Context& ctx, VkAccelerationStructureTypeKHR type,
                                                   const std::vector<VkAccelerationStructureGeometryKHR>& geoms,
                                                   const std::vector<uint32_t>& counts, bool compact, BuildInfo* build_info, bool refittable) {
  const Dispatch& ext = ctx.ext();
  VkDevice dev = ctx.device();
  if (refittable) compact = false;
  CompactionDispatch cd = compact ? compaction_dispatch(ctx) : CompactionDispatch{};
  if (!cd.write_properties || !cd.copy) compact = false;
  VkAccelerationStructureBuildGeometryInfoKHR info{VK_STRUCTURE_TYPE_ACCELERATION_STRUCTURE_BUILD_GEOMETRY_INFO_KHR};
  info.type = type;
  info.flags = VK_BUILD_ACCELERATION_STRUCTURE_PREFER_FAST_TRACE_BIT_KHR;
  if (compact) info.flags |= VK_BUILD_ACCELERATION_STRUCTURE_ALLOW_COMPACTION_BIT_KHR;
  if (refittable) info.flags |= VK_BUILD_ACCELERATION_STRUCTURE_ALLOW_UPDATE_BIT_KHR;
  info.mode = VK_BUILD_ACCELERATION_STRUCTURE_MODE_BUILD_KHR;
  info.geometryCount = (uint32_t)geoms.size();
  info.pGeometries = geoms.data();
  VkAccelerationStructureBuildSizesInfoKHR sizes{VK_STRUCTURE_TYPE_ACCELERATION_STRUCTURE_BUILD_SIZES_INFO_KHR};
  ext.getASBuildSizes(dev, VK_ACCELERATION_STRUCTURE_BUILD_TYPE_DEVICE_KHR, &info, counts.data(), &sizes);

  AccelerationStructure as = create(ctx, type, sizes.accelerationStructureSize);
  VkAccelerationStructureKHR h = as.handle_.get();

  VkDeviceSize align = ctx.min_as_scratch_alignment();
  Buffer scratch(ctx, sizes.buildScratchSize + align,
                 VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_SHADER_DEVICE_ADDRESS_BIT, false);
  info.dstAccelerationStructure = h;
  info.scratchData.deviceAddress = align_up(scratch.address(), align);

  std::vector<VkAccelerationStructureBuildRangeInfoKHR> ranges(geoms.size());
  for (size_t i = 0; i < geoms.size(); ++i) ranges[i] = {counts[i], 0, 0, 0};
  const VkAccelerationStructureBuildRangeInfoKHR* range_ptr = ranges.data();
  Unique<VkQueryPool> pool;
  if (compact) {
    pool = compacted_size_query(dev);
  }
  submit_now(ctx, [&](VkCommandBuffer cmd) {
    if (compact) vkCmdResetQueryPool(cmd, pool.get(), 0, 1);
    ext.cmdBuildAS(cmd, 1, &info, &range_ptr);
    buffer_barrier(cmd, VK_PIPELINE_STAGE_ACCELERATION_STRUCTURE_BUILD_BIT_KHR, VK_ACCESS_ACCELERATION_STRUCTURE_WRITE_BIT_KHR,
                   VK_PIPELINE_STAGE_ACCELERATION_STRUCTURE_BUILD_BIT_KHR | ctx.shader_stages(),
                   VK_ACCESS_ACCELERATION_STRUCTURE_READ_BIT_KHR);
    if (compact) cd.write_properties(cmd, 1, &h, VK_QUERY_TYPE_ACCELERATION_STRUCTURE_COMPACTED_SIZE_KHR, pool.get(), 0);
  });
  BuildInfo bi;
  bi.size = bi.compacted_size = sizes.accelerationStructureSize;
  bi.scratch_size = sizes.buildScratchSize;
  if (compact) {
    VkDeviceSize compacted = 0;
    check(vkGetQueryPoolResults(dev, pool.get(), 0, 1, sizeof(compacted), &compacted, sizeof(compacted),
                                VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT),
          "vkGetQueryPoolResults");
    if (compacted > 0 && compacted < sizes.accelerationStructureSize) {
      AccelerationStructure small = create(ctx, type, compacted);
      VkCopyAccelerationStructureInfoKHR copy{VK_STRUCTURE_TYPE_COPY_ACCELERATION_STRUCTURE_INFO_KHR};
      copy.src = h;
      copy.dst = small.handle_.get();
      copy.mode = VK_COPY_ACCELERATION_STRUCTURE_MODE_COMPACT_KHR;
      submit_now(ctx, [&](VkCommandBuffer cmd) {
        cd.copy(cmd, &copy);
        buffer_barrier(cmd, VK_PIPELINE_STAGE_ACCELERATION_STRUCTURE_BUILD_BIT_KHR, VK_ACCESS_ACCELERATION_STRUCTURE_WRITE_BIT_KHR,
                       VK_PIPELINE_STAGE_ACCELERATION_STRUCTURE_BUILD_BIT_KHR | VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                       VK_ACCESS_ACCELERATION_STRUCTURE_READ_BIT_KHR);
      });
      bi.compacted_size = compacted;
      as = std::move(small);
    }
  }
  as.compacted_build_ = compact;
  if (refittable) {
    as.refit_geometries_ = geoms;
    as.refit_counts_ = counts;
    as.refit_scratch_size_ = std::max<VkDeviceSize>(sizes.updateScratchSize, 1);
  }
  if (build_info) *build_info = bi;
  build_count.fetch_add(1, std::memory_order_relaxed);
  if (type == VK_ACCELERATION_STRUCTURE_TYPE_BOTTOM_LEVEL_KHR) blas_build_count.fetch_add(1, std::memory_order_relaxed);
  return as;
}

uint64_t AccelerationStructure::builds_so_far() { return build_count.load(std::memory_order_relaxed); }
uint64_t AccelerationStructure::blas_builds_so_far() { return blas_build_count.load(std::memory_order_relaxed); }
uint64_t AccelerationStructure::tlas_rebuilds_so_far() { return tlas_rebuild_count.load(std::memory_order_relaxed); }
uint64_t AccelerationStructure::blas_refits_so_far() { return blas_refit_count.load(std::memory_order_relaxed); }

AccelerationStructure AccelerationStructure::build_blas(const Context& ctx, const std::vector<TriangleGeometry>& geometries, bool compact,
                                                        BuildInfo* info, bool refittable) {
  std::vector<VkAccelerationStructureGeometryKHR> geoms;
  std::vector<uint32_t> counts;
  for (auto& g : geometries) {
    VkAccelerationStructureGeometryKHR geom{VK_STRUCTURE_TYPE_ACCELERATION_STRUCTURE_GEOMETRY_KHR};
    geom.geometryType = VK_GEOMETRY_TYPE_TRIANGLES_KHR;
    // Alpha-masked geometry is not opaque so candidate hits reach the shader's alpha test.
    geom.flags = g.opaque ? VK_GEOMETRY_OPAQUE_BIT_KHR : VK_GEOMETRY_NO_DUPLICATE_ANY_HIT_INVOCATION_BIT_KHR;
    auto& tri = geom.geometry.triangles;
    tri.sType = VK_STRUCTURE_TYPE_ACCELERATION_STRUCTURE_GEOMETRY_TRIANGLES_DATA_KHR;
    tri.vertexFormat = VK_FORMAT_R32G32B32_SFLOAT;
    tri.vertexData.deviceAddress = g.vertices;
    tri.vertexStride = g.stride;
    tri.maxVertex = g.max_vertex;
    tri.indexType = VK_INDEX_TYPE_UINT32;
    tri.indexData.deviceAddress = g.indices;
    geoms.push_back(geom);
    counts.push_back(g.triangle_count);
  }
  return build(ctx, VK_ACCELERATION_STRUCTURE_TYPE_BOTTOM_LEVEL_KHR, geoms, counts, compact, info, refittable);
}

void AccelerationStructure::record_refit(const Context& ctx, VkCommandBuffer cmd, VkDeviceAddress scratch) const {
  if (!refittable()) throw std::logic_error("AccelerationStructure::record_refit: not built refittable");
  VkAccelerationStructureBuildGeometryInfoKHR info{VK_STRUCTURE_TYPE_ACCELERATION_STRUCTURE_BUILD_GEOMETRY_INFO_KHR};
  info.type = VK_ACCELERATION_STRUCTURE_TYPE_BOTTOM_LEVEL_KHR;
  info.flags = VK_BUILD_ACCELERATION_STRUCTURE_PREFER_FAST_TRACE_BIT_KHR | VK_BUILD_ACCELERATION_STRUCTURE_ALLOW_UPDATE_BIT_KHR;
  info.mode = VK_BUILD_ACCELERATION_STRUCTURE_MODE_UPDATE_KHR;
  info.srcAccelerationStructure = handle_.get();
  info.dstAccelerationStructure = handle_.get();
  info.geometryCount = (uint32_t)refit_geometries_.size();
  info.pGeometries = refit_geometries_.data();
  info.scratchData.deviceAddress = scratch;
  std::vector<VkAccelerationStructureBuildRangeInfoKHR> ranges(refit_counts_.size());
  for (size_t i = 0; i < ranges.size(); ++i) ranges[i] = {refit_counts_[i], 0, 0, 0};
  const VkAccelerationStructureBuildRangeInfoKHR* range_ptr = ranges.data();
  ctx.ext().cmdBuildAS(cmd, 1, &info, &range_ptr);
  build_count.fetch_add(1, std::memory_order_relaxed);
  blas_refit_count.fetch_add(1, std::memory_order_relaxed);
}

VkAccelerationStructureGeometryKHR AccelerationStructure::instance_geometry(VkDeviceAddress instances) {
  VkAccelerationStructureGeometryKHR geom{VK_STRUCTURE_TYPE_ACCELERATION_STRUCTURE_GEOMETRY_KHR};
  geom.geometryType = VK_GEOMETRY_TYPE_INSTANCES_KHR;
  geom.geometry.instances.sType = VK_STRUCTURE_TYPE_ACCELERATION_STRUCTURE_GEOMETRY_INSTANCES_DATA_KHR;
  geom.geometry.instances.arrayOfPointers = VK_FALSE;
  geom.geometry.instances.data.deviceAddress = instances;
  return geom;
}

AccelerationStructure AccelerationStructure::build_tlas(const Context& ctx, const std::vector<VkAccelerationStructureInstanceKHR>& instances,
                                                        bool compact, BuildInfo* info) {
  Buffer inst = upload_vector(ctx, instances,
                              VK_BUFFER_USAGE_ACCELERATION_STRUCTURE_BUILD_INPUT_READ_ONLY_BIT_KHR | VK_BUFFER_USAGE_SHADER_DEVICE_ADDRESS_BIT);
  AccelerationStructure as = build(ctx, VK_ACCELERATION_STRUCTURE_TYPE_TOP_LEVEL_KHR, {instance_geometry(inst.address())},
                                   {(uint32_t)instances.size()}, compact, info);
  as.instance_buffer_ = std::move(inst);
  as.instance_count_ = (uint32_t)instances.size();
  return as;
}

void AccelerationStructure::rebuild_tlas(const Context& ctx, const std::vector<VkAccelerationStructureInstanceKHR>& instances) {
  if (!instance_buffer_ || !handle_) throw std::logic_error("AccelerationStructure::rebuild_tlas: not a TLAS");
  if (instances.size() != instance_count_)
    throw std::logic_error("AccelerationStructure::rebuild_tlas: " + std::to_string(instances.size()) + " instances for a TLAS of " +
                           std::to_string(instance_count_));
  const Dispatch& ext = ctx.ext();
  VkDevice dev = ctx.device();
  const VkDeviceSize bytes = VkDeviceSize(instances.size()) * sizeof(VkAccelerationStructureInstanceKHR);
  Buffer staging(ctx, std::max<VkDeviceSize>(bytes, 1), VK_BUFFER_USAGE_TRANSFER_SRC_BIT, true);
  if (bytes) std::memcpy(staging.mapped(), instances.data(), bytes);

  VkAccelerationStructureGeometryKHR geom = instance_geometry(instance_buffer_.address());
  VkAccelerationStructureBuildGeometryInfoKHR info{VK_STRUCTURE_TYPE_ACCELERATION_STRUCTURE_BUILD_GEOMETRY_INFO_KHR};
  info.type = VK_ACCELERATION_STRUCTURE_TYPE_TOP_LEVEL_KHR;
  info.flags = VK_BUILD_ACCELERATION_STRUCTURE_PREFER_FAST_TRACE_BIT_KHR;
  if (compacted_build_) info.flags |= VK_BUILD_ACCELERATION_STRUCTURE_ALLOW_COMPACTION_BIT_KHR;
  info.mode = VK_BUILD_ACCELERATION_STRUCTURE_MODE_BUILD_KHR;
  info.geometryCount = 1;
  info.pGeometries = &geom;
  const uint32_t count = instance_count_;
  VkAccelerationStructureBuildSizesInfoKHR sizes{VK_STRUCTURE_TYPE_ACCELERATION_STRUCTURE_BUILD_SIZES_INFO_KHR};
  ext.getASBuildSizes(dev, VK_ACCELERATION_STRUCTURE_BUILD_TYPE_DEVICE_KHR, &info, &count, &sizes);

  // A build needs the whole build size: a TLAS compacted below it is built aside, then compacted into place.
  const bool in_place = storage_.size() >= sizes.accelerationStructureSize;
  AccelerationStructure aside;
  CompactionDispatch cd;
  Unique<VkQueryPool> pool;
  if (!in_place) {
    cd = compaction_dispatch(ctx);
    if (!cd.write_properties || !cd.copy) throw std::logic_error("AccelerationStructure::rebuild_tlas: a compacted TLAS without compaction entry points");
    aside = create(ctx, VK_ACCELERATION_STRUCTURE_TYPE_TOP_LEVEL_KHR, sizes.accelerationStructureSize);
    pool = compacted_size_query(dev);
  }
  VkAccelerationStructureKHR dst = in_place ? handle_.get() : aside.handle_.get();
  VkDeviceSize align = ctx.min_as_scratch_alignment();
  Buffer scratch(ctx, sizes.buildScratchSize + align, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_SHADER_DEVICE_ADDRESS_BIT, false);
  info.dstAccelerationStructure = dst;
  info.scratchData.deviceAddress = align_up(scratch.address(), align);
  VkAccelerationStructureBuildRangeInfoKHR range{count, 0, 0, 0};
  const VkAccelerationStructureBuildRangeInfoKHR* range_ptr = &range;
  submit_now(ctx, [&](VkCommandBuffer cmd) {
    if (bytes) {
      VkBufferCopy region{0, 0, bytes};
      vkCmdCopyBuffer(cmd, staging.get(), instance_buffer_.get(), 1, &region);
    }
    buffer_barrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT | ctx.shader_stages(), VK_ACCESS_TRANSFER_WRITE_BIT,
                   VK_PIPELINE_STAGE_ACCELERATION_STRUCTURE_BUILD_BIT_KHR,
                   VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_ACCELERATION_STRUCTURE_READ_BIT_KHR | VK_ACCESS_ACCELERATION_STRUCTURE_WRITE_BIT_KHR);
    if (!in_place) vkCmdResetQueryPool(cmd, pool.get(), 0, 1);
    ext.cmdBuildAS(cmd, 1, &info, &range_ptr);
    buffer_barrier(cmd, VK_PIPELINE_STAGE_ACCELERATION_STRUCTURE_BUILD_BIT_KHR, VK_ACCESS_ACCELERATION_STRUCTURE_WRITE_BIT_KHR,
                   VK_PIPELINE_STAGE_ACCELERATION_STRUCTURE_BUILD_BIT_KHR | ctx.shader_stages(), VK_ACCESS_ACCELERATION_STRUCTURE_READ_BIT_KHR);
    if (!in_place) cd.write_properties(cmd, 1, &dst, VK_QUERY_TYPE_ACCELERATION_STRUCTURE_COMPACTED_SIZE_KHR, pool.get(), 0);
  });
  if (!in_place) {
    VkDeviceSize compacted = 0;
    check(vkGetQueryPoolResults(dev, pool.get(), 0, 1, sizeof(compacted), &compacted, sizeof(compacted),
                                VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT),
          "vkGetQueryPoolResults");
    if (compacted == 0 || compacted > storage_.size())
      throw std::logic_error("AccelerationStructure::rebuild_tlas: the rebuilt TLAS compacts to " + std::to_string(compacted) +
                             " bytes, more than the " + std::to_string(storage_.size()) + " the TLAS was compacted to");
    VkCopyAccelerationStructureInfoKHR copy{VK_STRUCTURE_TYPE_COPY_ACCELERATION_STRUCTURE_INFO_KHR};
    copy.src = dst;
    copy.dst = handle_.get();
    copy.mode = VK_COPY_ACCELERATION_STRUCTURE_MODE_COMPACT_KHR;
    submit_now(ctx, [&](VkCommandBuffer cmd) {
      cd.copy(cmd, &copy);
      buffer_barrier(cmd, VK_PIPELINE_STAGE_ACCELERATION_STRUCTURE_BUILD_BIT_KHR, VK_ACCESS_ACCELERATION_STRUCTURE_WRITE_BIT_KHR,
                     VK_PIPELINE_STAGE_ACCELERATION_STRUCTURE_BUILD_BIT_KHR | ctx.shader_stages(), VK_ACCESS_ACCELERATION_STRUCTURE_READ_BIT_KHR);
    });
  }
  build_count.fetch_add(1, std::memory_order_relaxed);
  tlas_rebuild_count.fetch_add(1, std::memory_order_relaxed);
}

}  // namespace rfpt::vk
