#pragma once
// The path tracing pass: one path per pixel, accumulated into the per-pixel Kahan sums, and, as the
// method asks by its trace flags, the primary-hit and radiance records it reads (TraceOutputs).
// The same shader code (shaders/common/path_trace_pixel.glsl) runs as a compute shader with ray
// queries or as the ray generation shader of a ray-tracing pipeline (vk::TraceBackend).
#include "passes/trace_outputs.h"
#include "scene/gpu_scene.h"
#include "vk/pipeline.h"
#include "vk/rt_pipeline.h"

namespace rfpt {

// The trace pass's pipeline, made apart from the pass so that the Renderer can have lavapipe compile
// it (~0.3 s of LLVM for path_trace) on a second thread while the GpuScene prepares the geometry
// and builds the acceleration structures. It depends on the scene only through the features it is
// specialised for and the size of the texture array.
struct TracePipeline {
  vk::TraceBackend backend = vk::TraceBackend::Query;
  uint32_t features = 0, texture_count = 0;
  vk::ComputePipeline compute;     // Query
  vk::RayTracingPipeline tracing;  // Pipeline
  // shader: "path_trace", or a shader with the same bindings (bench_bare_rays). features: the
  // shader's RFPT_FEATURE_* specialisation (normally the GpuScene's). backend: Query or Pipeline
  // (resolve_backend() turns Auto into one); the pipeline backend has only "path_trace" (its stages
  // path_trace_rgen, trace_closest_rchit, trace_alpha_rahit with RFPT_FEATURE_ALPHA,
  // trace_miss_rmiss and trace_shadow_rmiss).
  static TracePipeline make(const vk::Context& ctx, const char* shader, uint32_t texture_count, uint32_t features, vk::TraceBackend backend);
};

class PathTracePass {
 public:
  // camera: the gpu::CameraParameters uniform buffer, which the caller writes between submits.
  // pipeline: made by TracePipeline::make() for this scene's texture count.
  PathTracePass(const vk::Context& ctx, const GpuScene& scene, const TraceOutputs& outputs, const vk::Buffer& camera, TracePipeline pipeline);
  void record(VkCommandBuffer cmd, const gpu::FrameConstants& fc) const;
  vk::TraceBackend backend() const { return pipeline_.backend; }
  uint32_t features() const { return pipeline_.features; }  // the RFPT_FEATURE_* bits the shader is specialised for
  // The pipeline stage its shaders run in, for the barriers around it.
  VkPipelineStageFlags stage() const;

 private:
  TracePipeline pipeline_;
  vk::DescriptorSet set_;
};

}  // namespace rfpt
