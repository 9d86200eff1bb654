#version 460
// One path per pixel per dispatch, accumulated into a Kahan-compensated per-pixel sum.
#extension GL_EXT_ray_query : require
#extension GL_EXT_nonuniform_qualifier : require
#extension GL_GOOGLE_include_directive : require

#include "shared.h"
#include "common/path.glsl"
#include "common/accumulate.glsl"

layout(local_size_x = RFPT_WORKGROUP_X, local_size_y = RFPT_WORKGROUP_Y) in;
layout(push_constant) uniform Push { FrameConstants fc; };
layout(std430, set = 0, binding = RFPT_BINDING_ACCUM) buffer AccumBuffer { AccumPixel accum[]; };
layout(std430, set = 0, binding = RFPT_BINDING_COUNTERS) buffer CounterBuffer { Counters counters; };

void main() {
  uvec2 pix = gl_GlobalInvocationID.xy;
  if (pix.x >= fc.width || pix.y >= fc.height) return;
  uint index = pix.y * fc.width + pix.x;
  uint rng = rng_seed(index, fc.frame_index, fc.seed);

  vec2 jitter = rng_next2(rng);
  vec2 ndc = (vec2(pix) + jitter) / vec2(fc.width, fc.height) * 2.0 - 1.0;
  vec3 dir = normalize(fc.camera_forward.xyz + ndc.x * fc.camera_right.xyz - ndc.y * fc.camera_up.xyz);

  PathResult r = trace_path(fc.camera_position.xyz, dir, fc.emitter_count, fc.max_depth, fc.rr_start_depth, rng);
  vec3 L = r.direct + r.weight0 * r.incident;
  if ((fc.flags & RFPT_FLAG_INJECT_NAN) != 0u && index == 0u) L.x = uintBitsToFloat(0x7fc00000u);
  atomicAdd(counters.rays, r.rays);
  if (r.invalid || !is_finite(L)) {
    atomicAdd(counters.dropped_samples, 1u);
    return;
  }
  AccumPixel a = accum[index];  // cleared by the host on reset
  accumulate_sample(a, L);
  accum[index] = a;
}
