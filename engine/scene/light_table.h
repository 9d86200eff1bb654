#pragma once
// Every light of a scene in the form the shaders sample: emissive triangles (EmitterTable),
// punctual lights and the environment, with one selection distribution over all of them in
// proportion to estimated power (notes/environment-and-materials-design.md).
#include <string>
#include <vector>

#include "scene/gpu_scene.h"

namespace rfpt {

struct LightTable {
  gpu::LightInfo info{};
  std::vector<gpu::PunctualLight> punctual;  // with pmf (intensity.w) and cdf (cone.z)
  std::vector<glm::vec4> env_texels;         // rgb radiance (untinted), w = probability of the texel
  std::vector<float> env_cdf;                // marginal (H+1), then H conditional CDFs (W+1 each)
  double triangle_power = 0.0, punctual_power = 0.0, environment_power = 0.0;  // watts (estimates)
};

// triangle_power: the EmitterTable's total (sum of area * luminance * sides), converted here to
// flux by pi.
LightTable build_light_table(const Scene& scene, uint32_t emitter_count, double triangle_power);

// The scene's light sources in words, e.g. "12 emissive triangles, 1 spot light, environment
// sky.hdr" or "none" (the first stderr line of render and view, and the stats JSON).
std::string describe_lights(const Scene& scene);

}  // namespace rfpt
