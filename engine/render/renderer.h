#pragma once
// Drives the passes frame by frame: progressive accumulation, counters, GPU timings, readback.
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "passes/path_trace_pass.h"
#include "scene/gpu_scene.h"
#include "vk/timer.h"

namespace rfpt {

struct RenderSettings {
  uint32_t width = 512, height = 512;
  uint32_t seed = 0;
  uint32_t max_depth = 64;     // a guard only: Russian roulette ends paths long before
  uint32_t rr_start_depth = 3;
  uint32_t debug_flags = 0;    // RFPT_FLAG_* (tests)
};

struct RenderStats {
  uint32_t frames = 0;
  uint64_t dropped_samples = 0;
  uint64_t rays = 0;
  std::map<std::string, double> gpu_ms;  // per pass, summed over frames
};

// The accumulated image: per-pixel mean and variance of that mean (both RGB), and sample counts.
struct FrameImage {
  uint32_t width = 0, height = 0;
  std::vector<float> mean;      // w*h*3
  std::vector<float> variance;  // w*h*3, variance of the mean
  std::vector<float> count;     // w*h valid samples
};

gpu::FrameConstants make_frame_constants(const Camera& cam, uint32_t width, uint32_t height);

class Renderer {
 public:
  Renderer(const vk::Context& ctx, const Scene& scene, const RenderSettings& settings);
  ~Renderer();
  void set_camera(const Camera& cam);
  void reset();
  void render(uint32_t frames);
  FrameImage resolve() const;
  const RenderStats& stats() const { return stats_; }
  const RenderSettings& settings() const { return settings_; }
  const GpuScene& gpu_scene() const { return *scene_; }

 private:
  const vk::Context& ctx_;
  RenderSettings settings_;
  Camera camera_;
  std::unique_ptr<GpuScene> scene_;
  vk::Buffer accum_, counters_;
  std::unique_ptr<PathTracePass> path_trace_;
  vk::GpuTimer timer_;
  vk::Unique<VkCommandPool> pool_;
  VkCommandBuffer cmd_ = VK_NULL_HANDLE;
  vk::Unique<VkFence> fence_;
  RenderStats stats_;
  bool needs_clear_ = true;
};

}  // namespace rfpt
