#pragma once
// The path tracing compute pass: one path per pixel, accumulated into the per-pixel Kahan sums.
#include "scene/gpu_scene.h"
#include "vk/pipeline.h"

namespace rfpt {

class PathTracePass {
 public:
  // shader: "path_trace", or a shader with the same bindings (bench_bare_rays).
  struct Outputs {
    const vk::Buffer& accum;
    const vk::Buffer& counters;
    const vk::Buffer& gbuffer_geometry;  // radiance filtering outputs (written with RFPT_FLAG_RF_SAMPLES)
    const vk::Buffer& gbuffer_material;
    const vk::Buffer& samples;
    const vk::Buffer& direct;
    const vk::Buffer& aux;
    const vk::Buffer& direct_accum;  // a-trous: the direct part accumulated alone
    const vk::Buffer& stats;         // radiance filtering: per-pixel running moments
    const vk::Buffer& gather;        // radiance filtering: the compact records neighbours gather
  };
  // features: the shader's RFPT_FEATURE_* specialisation (normally scene.features()).
  PathTracePass(const vk::Context& ctx, const GpuScene& scene, const Outputs& out, const char* shader, uint32_t features);
  void record(VkCommandBuffer cmd, const gpu::FrameConstants& fc) const;

 private:
  vk::ComputePipeline pipeline_;
  vk::DescriptorSet set_;
};

}  // namespace rfpt
