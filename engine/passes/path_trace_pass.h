#pragma once
// The path tracing compute pass: one path per pixel, accumulated into the per-pixel Kahan sums.
#include "scene/gpu_scene.h"
#include "vk/pipeline.h"

namespace rfpt {

class PathTracePass {
 public:
  PathTracePass(const vk::Context& ctx, const GpuScene& scene, const vk::Buffer& accum, const vk::Buffer& counters);
  void record(VkCommandBuffer cmd, const gpu::FrameConstants& fc) const;

 private:
  vk::ComputePipeline pipeline_;
  vk::DescriptorSet set_;
};

}  // namespace rfpt
