#pragma once
// The a-trous image-filter baseline (atrous.comp): path tracing with the direct light accumulated
// apart, then on demand the albedo-demodulated indirect light filtered by `iterations`
// edge-avoiding B3-spline passes of doubling spacing (SVGF's spatial filter), re-modulated, and
// the direct light added back unfiltered.
#include <cstdint>

namespace rfpt {

struct MethodInfo;

struct AtrousSettings {
  uint32_t iterations = 5;   // spacing 1, 2, 4, 8, 16
  float phi_color = 4.0f;    // luminance stop in standard deviations (SVGF paper)
  float phi_normal = 128.0f; // normal stop exponent (SVGF, Falcor)
  float phi_depth = 0.05f;   // relative camera-distance stop per pixel of spacing
};

const MethodInfo& atrous_method();

}  // namespace rfpt
