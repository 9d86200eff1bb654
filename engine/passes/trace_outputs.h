#pragma once
// What the trace pass writes each frame, for the methods to read: the accumulation every method
// shares, the primary-hit record (the G-buffer) and the radiance records of the first indirect
// bounce that a gathering method filters, and the split accumulations an image filter or
// reprojection needs. Which of them a render has follows from the trace flags its method asks for
// (RFPT_FLAG_*); the others are 1-element buffers, since the trace shader binds them all.
#include <vector>

#include "shaders/shared.h"
#include "vk/resources.h"

namespace rfpt {

// A device buffer a render allocates, as image_size_error() and the tiler see it.
struct BufferNeed {
  enum Limit { Storage, Texels, Unchecked };
  const char* what;         // names the buffer in messages ("accumulation buffer")
  uint64_t count = 0, bytes_each = 0;
  // Which descriptor limit binding it whole must pass: maxStorageBufferRange or
  // maxTexelBufferElements (16-byte texels); Unchecked where a checked buffer of the same render
  // is at least as large.
  Limit limit = Unchecked;
  bool per_pixel = true;    // counts toward the device bytes per pixel (a second view of a buffer does not)
};

struct TraceOutputs {
  uint32_t flags = 0;  // the RFPT_FLAG_* they were made for
  vk::Buffer accum;      // gpu::AccumPixel per pixel
  vk::Buffer counters;   // gpu::Counters, host-visible
  vk::Buffer aux;        // gpu::AuxPixel per pixel
  // RFPT_FLAG_RF_SAMPLES: the primary hit (GBufferGeometry, GBufferMaterial), the first bounce's
  // RadianceSample, the primary hit's direct light (vec4), the per-pixel moments (PixelStats) and
  // the compact GatherRecords of the image and its apron; read as texels.
  vk::Buffer primary_hit_geometry, primary_hit_material, radiance_samples, direct_light, moments, gather_records;
  vk::Buffer direct_records;  // RFPT_FLAG_RF_DIRECT: DirectRecords in the grid of gather_records
  vk::Buffer direct_accum;    // RFPT_FLAG_SPLIT_ACCUM: gpu::AccumPixel of the direct part alone
  vk::Buffer temporal_aux;    // RFPT_FLAG_TEMPORAL_AUX: gpu::TemporalAuxPixel per pixel

  static TraceOutputs make(const vk::Context& ctx, uint32_t width, uint32_t height, uint32_t flags);
  // The buffers make() allocates for these flags, in the order their limits are checked.
  static void declare(uint32_t width, uint32_t height, uint32_t flags, std::vector<BufferNeed>* needs);
  // Restarts accumulation: zero sums, and empty records in the gather grid's apron.
  void record_clear(VkCommandBuffer cmd) const;
};

}  // namespace rfpt
