#pragma once
// Radiance filtering's pass (filter_indirect.comp; the method is engine/methods/radiance_filtering.*):
// gathers neighbours' radiance samples with this pixel's BSDF, adds the per-pixel direct light
// and accumulates the result.
#include <vector>

#include "vk/pipeline.h"
#include "shaders/shared.h"

namespace rfpt {

// The G-buffer, samples, direct, stats and gather need VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT: the
// pass reads them as texel buffers.
struct FilterBuffers {
  const vk::Buffer& gbuffer_geometry;  // GBufferGeometry per pixel
  const vk::Buffer& gbuffer_material;  // GBufferMaterial per pixel
  const vk::Buffer& samples;
  const vk::Buffer& direct;
  const vk::Buffer& stats;
  const vk::Buffer& accum;
  const vk::Buffer& counters;
  const vk::Buffer& aov;
  const vk::Buffer& gather;  // GatherRecords of the image and its apron (gather_index), written by the trace pass
  const vk::Buffer& record_history;  // earlier frames' GatherRecords, one image's worth per ring slot (read under motion)
  const vk::Buffer& temporal;        // TemporalConstants (read under motion)
  const vk::Buffer& direct_records;         // --rf-direct: DirectRecords, in the grid of `gather`
  const vk::Buffer& direct_record_history;  // --rf-direct under motion: earlier frames' DirectRecords, as record_history
};

class FilterPass {
 public:
  // filter_direct: compile the --rf-direct code in (RFPT_FILTER_SPEC_DIRECT).
  FilterPass(const vk::Context& ctx, const FilterBuffers& buffers, bool filter_direct = false);
  void record(VkCommandBuffer cmd, const gpu::FilterConstants& pc) const;

 private:
  vk::ComputePipeline pipeline_;
  std::vector<vk::Unique<VkBufferView>> views_;  // of the buffers read as uniform texel buffers
  vk::DescriptorSet set_;
};

}  // namespace rfpt
