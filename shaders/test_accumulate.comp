#version 460
// Test-only: feeds a long stream of values through accumulate_sample (the path tracer's running
// sum) and, for contrast, a plain float running mean.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"
#include "common/random.glsl"
#include "common/accumulate.glsl"

layout(local_size_x = RFPT_TEST_WORKGROUP) in;
layout(push_constant) uniform Push { AccumTestConstants pc; };
layout(std430, binding = RFPT_TEST_BINDING_OUT) writeonly buffer Out { AccumPixel results[]; };
layout(std430, binding = RFPT_TEST_BINDING_IN) writeonly buffer Naive { vec4 naive[]; };

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= pc.count) return;
  uint rng = rng_seed(i, 0u, pc.seed);
  AccumPixel a = AccumPixel(vec4(0.0), vec4(0.0), vec4(0.0));
  vec3 m = vec3(0.0);
  for (uint k = 0u; k < pc.sample_count; ++k) {
    // Values spread over two decades, like radiance samples.
    float u = rng_next(rng);
    vec3 x = vec3(u, 10.0 * u * u, 0.1 + u);
    accumulate_sample(a, x);
    m += (x - m) / float(k + 1u);
  }
  results[i].sum = a.sum;
  results[i].comp = a.comp;
  results[i].sum_sq = a.sum_sq;
  naive[i] = vec4(m, 0.0);
}
