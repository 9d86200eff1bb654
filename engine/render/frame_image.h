#pragma once
// What a render gives back: the accumulated image with its AOVs, and what it cost.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace rfpt {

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
  std::vector<float> albedo;    // w*h*3 mean first-hit base colour (0 on background)
  std::vector<float> normal;    // w*h*3 mean first-hit shading normal, world space, in [-1, 1]
  std::vector<float> depth;     // w*h mean camera distance of the first hit (0 on background)
  // Radiance filtering debug outputs of the last frame (empty for path tracing), w*h each.
  std::vector<float> rf_radius_px, rf_gathered, rf_variance;
};

}  // namespace rfpt
