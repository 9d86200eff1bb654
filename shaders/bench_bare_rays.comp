#version 460
// Benchmark-only baseline: the bare ray-query loop (a primary ray and 3 cosine-sampled bounces,
// no materials, no NEE) on the same scene and bindings, so rfpt_bench can say how close the
// full path tracer comes to raw traversal speed. Its rays see the same surfaces as the path
// tracer's (the same alpha test), so the two trace the same geometry.
#extension GL_EXT_ray_query : require
#extension GL_EXT_nonuniform_qualifier : require
#extension GL_GOOGLE_include_directive : require

#include "shared.h"
#include "common/random.glsl"
#include "common/offset_ray.glsl"
#include "common/trace_query.glsl"
#include "common/tile.glsl"

layout(local_size_x = RFPT_WORKGROUP_X, local_size_y = RFPT_WORKGROUP_Y) in;
layout(push_constant) uniform Push { FrameConstants fc; };
layout(std430, set = 0, binding = RFPT_BINDING_ACCUM) buffer AccumBuffer { AccumPixel accum[]; };
layout(std430, set = 0, binding = RFPT_BINDING_COUNTERS) buffer CounterBuffer { Counters counters; };

void main() {
  uvec2 pix = gl_GlobalInvocationID.xy;
  if (pix.x >= fc.width || pix.y >= fc.height) return;
  uint index = pix.y * fc.width + pix.x;
  uvec2 gpix = global_pixel(fc, pix);
  uint rng = rng_seed(global_pixel_index(fc, gpix), fc.frame_index, fc.seed);
  vec3 dir = camera_ray(fc, gpix, rng_next2(rng));
  vec3 origin = fc.camera_position.xyz;
  uint rays = 0u;
  float hits = 0.0;
  for (uint depth = 0u; depth < 4u; ++depth) {
    // The path tracer's own traversal (trace_closest: alpha-tested where the scene has alpha), so
    // both trace the same surfaces and the comparison measures shading, NEE and MIS alone.
    HitRecord hr;
    bool found = trace_closest(origin, dir, 1e30, hr);
    rays += 1u;
    if (!found) break;
    hits += 1.0;
    vec3 p = origin + hr.t * dir;
    SurfaceHit h = committed_hit(hr, dir);
    vec3 n = h.front ? h.ng : -h.ng;
    vec3 tt, bb;
    make_basis(n, tt, bb);
    vec3 l = sample_cosine_hemisphere(rng_next2(rng));
    dir = tt * l.x + bb * l.y + n * l.z;
    origin = offset_ray(p, n);
  }
  atomicAdd(counters.rays, rays);
  AccumPixel a = accum[index];
  a.sum += vec4(vec3(hits), 1.0);
  accum[index].sum = a.sum;
}
