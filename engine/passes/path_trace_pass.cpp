#include "passes/path_trace_pass.h"

#include <cstring>
#include <stdexcept>
#include <string>

namespace rfpt {

namespace {

std::vector<vk::BindingDesc> trace_bindings(uint32_t texture_count) {
  const auto SB = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
  return {{RFPT_BINDING_TLAS, VK_DESCRIPTOR_TYPE_ACCELERATION_STRUCTURE_KHR},
          {RFPT_BINDING_SCENE_ADDRESSES, SB},
          {RFPT_BINDING_ACCUM, SB},
          {RFPT_BINDING_COUNTERS, SB},
          {RFPT_BINDING_GBUFFER, SB},
          {RFPT_BINDING_SAMPLES, SB},
          {RFPT_BINDING_DIRECT, SB},
          {RFPT_BINDING_AUX, SB},
          {RFPT_BINDING_DIRECT_ACCUM, SB},
          {RFPT_BINDING_STATS, SB},
          {RFPT_BINDING_GATHER, SB},
          {RFPT_BINDING_DIRECT_GATHER, SB},
          {RFPT_BINDING_GBUFFER_MATERIAL, SB},
          {RFPT_BINDING_TEXTURE_TRANSFORMS, SB},
          {RFPT_BINDING_LIGHT_INFO, SB},
          {RFPT_BINDING_PUNCTUAL_LIGHTS, SB},
          {RFPT_BINDING_ENV_TEXELS, SB},
          {RFPT_BINDING_ENV_CDF, SB},
          {RFPT_BINDING_TEMPORAL_AUX, SB},
          {RFPT_BINDING_CAMERA, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER},
          {RFPT_BINDING_TEXTURES, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, texture_count}};
}

}  // namespace

TracePipeline TracePipeline::make(const vk::Context& ctx, const char* shader, uint32_t texture_count, uint32_t features, vk::TraceBackend backend) {
  TracePipeline p;
  p.backend = backend;
  p.features = features;
  p.texture_count = texture_count;
  std::vector<vk::BindingDesc> bindings = trace_bindings(texture_count);
  if (backend == vk::TraceBackend::Pipeline) {
    if (std::string(shader) != "path_trace")
      throw InputError(std::string("the ray-tracing-pipeline backend has no ") + shader + " shader (it has path_trace only)");
    vk::RayTracingShaders rt;
    rt.raygen = "path_trace_rgen";
    rt.miss = {"trace_miss_rmiss", "trace_shadow_rmiss"};  // RFPT_MISS_HIT, RFPT_MISS_SHADOW
    rt.closest_hit = "trace_closest_rchit";
    // Without alpha-tested geometry every triangle is opaque and no any-hit shader would run.
    if (features & RFPT_FEATURE_ALPHA) rt.any_hit = "trace_alpha_rahit";
    p.tracing = vk::RayTracingPipeline(ctx, rt, bindings, sizeof(gpu::FrameConstants), features);
  } else {
    p.compute = vk::ComputePipeline(ctx, shader, bindings, sizeof(gpu::FrameConstants), features);
  }
  return p;
}

PathTracePass::PathTracePass(const vk::Context& ctx, const GpuScene& scene, const TraceOutputs& out, const vk::Buffer& camera,
                             TracePipeline pipeline)
    : pipeline_(std::move(pipeline)) {
  if (pipeline_.texture_count != scene.texture_descriptors().size())
    throw std::logic_error("PathTracePass: the pipeline's texture array does not match the scene's");
  if (pipeline_.backend == vk::TraceBackend::Pipeline)
    set_ = vk::DescriptorSet(ctx, pipeline_.tracing.set_layout(), pipeline_.tracing.bindings());
  else
    set_ = vk::DescriptorSet(ctx, pipeline_.compute);
  set_.acceleration_structure(RFPT_BINDING_TLAS, scene.tlas());
  set_.buffer(RFPT_BINDING_SCENE_ADDRESSES, scene.addresses());
  set_.buffer(RFPT_BINDING_ACCUM, out.accum);
  set_.buffer(RFPT_BINDING_COUNTERS, out.counters);
  set_.buffer(RFPT_BINDING_AUX, out.aux);
  set_.buffer(RFPT_BINDING_GBUFFER, out.primary_hit_geometry);  // written with RFPT_FLAG_RF_SAMPLES
  set_.buffer(RFPT_BINDING_GBUFFER_MATERIAL, out.primary_hit_material);
  set_.buffer(RFPT_BINDING_SAMPLES, out.radiance_samples);
  set_.buffer(RFPT_BINDING_DIRECT, out.direct_light);
  set_.buffer(RFPT_BINDING_STATS, out.moments);
  set_.buffer(RFPT_BINDING_GATHER, out.gather_records);
  set_.buffer(RFPT_BINDING_DIRECT_GATHER, out.direct_records);  // written with RFPT_FLAG_RF_DIRECT
  set_.buffer(RFPT_BINDING_DIRECT_ACCUM, out.direct_accum);     // written with RFPT_FLAG_SPLIT_ACCUM
  set_.buffer(RFPT_BINDING_TEMPORAL_AUX, out.temporal_aux);     // written with RFPT_FLAG_TEMPORAL_AUX
  set_.buffer(RFPT_BINDING_TEXTURE_TRANSFORMS, scene.texture_transforms());
  set_.buffer(RFPT_BINDING_LIGHT_INFO, scene.light_info());
  set_.buffer(RFPT_BINDING_PUNCTUAL_LIGHTS, scene.punctual_lights());
  set_.buffer(RFPT_BINDING_ENV_TEXELS, scene.env_texels());
  set_.buffer(RFPT_BINDING_ENV_CDF, scene.env_cdf());
  set_.images(RFPT_BINDING_TEXTURES, scene.texture_descriptors());
  set_.uniform_buffer(RFPT_BINDING_CAMERA, camera);
}

void PathTracePass::record(VkCommandBuffer cmd, const gpu::FrameConstants& fc) const {
  if (pipeline_.backend == vk::TraceBackend::Pipeline)
    pipeline_.tracing.trace(cmd, set_.get(), &fc, sizeof(fc), fc.width, fc.height);
  else
    pipeline_.compute.dispatch(cmd, set_.get(), &fc, sizeof(fc), fc.width, fc.height, RFPT_WORKGROUP_X, RFPT_WORKGROUP_Y);
}

VkPipelineStageFlags PathTracePass::stage() const {
  return pipeline_.backend == vk::TraceBackend::Pipeline ? VK_PIPELINE_STAGE_RAY_TRACING_SHADER_BIT_KHR : VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT;
}

}  // namespace rfpt
