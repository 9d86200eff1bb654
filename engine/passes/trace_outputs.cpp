#include "passes/trace_outputs.h"

#include <cstring>

namespace rfpt {

void TraceOutputs::declare(uint32_t w, uint32_t h, uint32_t flags, std::vector<BufferNeed>* needs) {
  const uint64_t pixels = uint64_t(w) * h;
  needs->push_back({"accumulation buffer", pixels, sizeof(gpu::AccumPixel), BufferNeed::Storage});
  needs->push_back({"first-hit AOV buffer", pixels, sizeof(gpu::AuxPixel), BufferNeed::Storage});
  if (flags & RFPT_FLAG_RF_SAMPLES) {
    const uint64_t records = gpu::gather_record_count(w, h);
    needs->push_back({"G-buffer", pixels, sizeof(gpu::GBufferGeometry), BufferNeed::Storage});
    needs->push_back({"G-buffer material", pixels, sizeof(gpu::GBufferMaterial)});
    needs->push_back({"radiance sample buffer", pixels, sizeof(gpu::RadianceSample), BufferNeed::Storage});
    needs->push_back({"direct light buffer", pixels, sizeof(glm::vec4)});
    needs->push_back({"moments buffer", pixels, sizeof(gpu::PixelStats)});
    needs->push_back({"gather record buffer", records, sizeof(gpu::GatherRecord), BufferNeed::Storage});
    needs->push_back({"gather record buffer", records, sizeof(gpu::GatherRecord), BufferNeed::Texels, false});
    if (flags & RFPT_FLAG_RF_DIRECT) needs->push_back({"direct record buffer", records, sizeof(gpu::DirectRecord)});
  }
  if (flags & RFPT_FLAG_SPLIT_ACCUM) needs->push_back({"direct-light accumulation buffer", pixels, sizeof(gpu::AccumPixel), BufferNeed::Storage});
  if (flags & RFPT_FLAG_TEMPORAL_AUX) needs->push_back({"temporal AOV buffer", pixels, sizeof(gpu::TemporalAuxPixel)});
}

TraceOutputs TraceOutputs::make(const vk::Context& ctx, uint32_t width, uint32_t height, uint32_t flags) {
  const VkDeviceSize pixels = VkDeviceSize(width) * height;
  const bool rf = flags & RFPT_FLAG_RF_SAMPLES;
  const VkDeviceSize rf_pixels = rf ? pixels : 1;
  const VkDeviceSize records = rf ? gpu::gather_record_count(width, height) : 1;
  const VkDeviceSize direct_records = rf && (flags & RFPT_FLAG_RF_DIRECT) ? records : 1;
  const VkBufferUsageFlags sb = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
  const VkBufferUsageFlags tb = sb | VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT;  // a filter reads these as texels
  TraceOutputs t;
  t.flags = flags;
  t.accum = vk::Buffer(ctx, pixels * sizeof(gpu::AccumPixel), sb, false);
  t.counters = vk::Buffer(ctx, sizeof(gpu::Counters), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true);
  std::memset(t.counters.mapped(), 0, sizeof(gpu::Counters));
  t.aux = vk::Buffer(ctx, pixels * sizeof(gpu::AuxPixel), sb, false);
  t.primary_hit_geometry = vk::Buffer(ctx, rf_pixels * sizeof(gpu::GBufferGeometry), tb, false);
  t.primary_hit_material = vk::Buffer(ctx, rf_pixels * sizeof(gpu::GBufferMaterial), tb, false);
  t.radiance_samples = vk::Buffer(ctx, rf_pixels * sizeof(gpu::RadianceSample), tb, false);
  t.direct_light = vk::Buffer(ctx, rf_pixels * sizeof(glm::vec4), tb, false);
  t.moments = vk::Buffer(ctx, rf_pixels * sizeof(gpu::PixelStats), tb, false);
  t.gather_records = vk::Buffer(ctx, records * sizeof(gpu::GatherRecord), tb, false);
  t.direct_records = vk::Buffer(ctx, direct_records * sizeof(gpu::DirectRecord), tb, false);
  t.direct_accum = vk::Buffer(ctx, ((flags & RFPT_FLAG_SPLIT_ACCUM) ? pixels : 1) * sizeof(gpu::AccumPixel), sb, false);
  t.temporal_aux = vk::Buffer(ctx, ((flags & RFPT_FLAG_TEMPORAL_AUX) ? pixels : 1) * sizeof(gpu::TemporalAuxPixel), sb, false);
  return t;
}

void TraceOutputs::record_clear(VkCommandBuffer cmd) const {
  for (const vk::Buffer* b : {&accum, &moments, &aux, &temporal_aux, &direct_accum}) vkCmdFillBuffer(cmd, b->get(), 0, VK_WHOLE_SIZE, 0);
  vkCmdFillBuffer(cmd, gather_records.get(), 0, VK_WHOLE_SIZE, RFPT_GATHER_NONE);  // the apron's empty records
  vkCmdFillBuffer(cmd, direct_records.get(), 0, VK_WHOLE_SIZE, 0);                  // and their zero light
}

}  // namespace rfpt
