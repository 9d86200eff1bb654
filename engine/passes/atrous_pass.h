#pragma once
// The a-trous image-filter baseline (atrous.comp): demodulate, `iterations` edge-avoiding
// B3-spline passes with doubling spacing, re-modulate. Reads the accumulation, writes `output`.
#include "shaders/shared.h"
#include "vk/pipeline.h"

namespace rfpt {

struct AtrousSettings {
  uint32_t iterations = 5;   // spacing 1, 2, 4, 8, 16
  float phi_color = 4.0f;    // luminance stop in standard deviations (SVGF paper)
  float phi_normal = 128.0f; // normal stop exponent (SVGF, Falcor)
  float phi_depth = 0.05f;   // relative camera-distance stop per pixel of spacing
};

// The a-trous baseline's per-frame targets, 1 element each when the method is not in use.
struct AtrousTargets {
  vk::Buffer direct_accum;      // gpu::AccumPixel: the direct part accumulated alone
  vk::Buffer ping, pong, output;  // vec4 per pixel
  static AtrousTargets make(const vk::Context& ctx, VkDeviceSize pixels, bool enabled);
};

class AtrousPass {
 public:
  struct Buffers {
    const vk::Buffer& accum;
    const vk::Buffer& direct_accum;
    const vk::Buffer& aux;
    const vk::Buffer& ping;
    const vk::Buffer& pong;
    const vk::Buffer& output;
  };
  AtrousPass(const vk::Context& ctx, const Buffers& buffers);
  void record(VkCommandBuffer cmd, uint32_t width, uint32_t height, const AtrousSettings& s) const;

 private:
  vk::ComputePipeline pipeline_;
  vk::DescriptorSet set_;
};

}  // namespace rfpt
