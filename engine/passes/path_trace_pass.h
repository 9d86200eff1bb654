#pragma once
// The path tracing pass: one path per pixel, accumulated into the per-pixel Kahan sums. The same
// shader code (shaders/common/path_trace_pixel.glsl) runs as a compute shader with ray queries
// or as the ray generation shader of a ray-tracing pipeline (vk::TraceBackend).
#include "scene/gpu_scene.h"
#include "vk/pipeline.h"
#include "vk/rt_pipeline.h"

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
    const vk::Buffer& temporal_aux;  // temporal reuse: TemporalAuxPixel (written with RFPT_FLAG_TEMPORAL_AUX)
  };
  // features: the shader's RFPT_FEATURE_* specialisation (normally scene.features()).
  // backend: Query or Pipeline (resolve_backend() turns Auto into one); the pipeline backend has
  // only "path_trace" (its stages path_trace_rgen, trace_closest_rchit, trace_alpha_rahit with
  // RFPT_FEATURE_ALPHA, trace_miss_rmiss and trace_shadow_rmiss).
  PathTracePass(const vk::Context& ctx, const GpuScene& scene, const Outputs& out, const char* shader, uint32_t features,
                vk::TraceBackend backend = vk::TraceBackend::Query);
  void record(VkCommandBuffer cmd, const gpu::FrameConstants& fc) const;
  vk::TraceBackend backend() const { return backend_; }
  // The pipeline stage its shaders run in, for the barriers around it.
  VkPipelineStageFlags stage() const;

 private:
  vk::TraceBackend backend_;
  vk::ComputePipeline compute_;     // Query
  vk::RayTracingPipeline tracing_;  // Pipeline
  vk::DescriptorSet set_;
};

}  // namespace rfpt
