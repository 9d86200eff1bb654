#version 460
// Test-only: the path tracer's per-pixel Sobol points (sobol_owen_2d). Invocation i writes point
// i % sample_count of the sequence scrambled by seed pcg_hash(i / sample_count ^ pc.seed).
#extension GL_GOOGLE_include_directive : require
#include "shared.h"
#include "common/random.glsl"
#include "common/sobol.glsl"

layout(local_size_x = RFPT_TEST_WORKGROUP) in;
layout(push_constant) uniform Push { AccumTestConstants pc; };
layout(std430, binding = RFPT_TEST_BINDING_OUT) writeonly buffer Out { vec4 points[]; };

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= pc.count) return;
  uint sequence = i / pc.sample_count, index = i % pc.sample_count;
  points[i] = vec4(sobol_owen_2d(index, pcg_hash(sequence ^ pc.seed)), 0.0, 0.0);
}
