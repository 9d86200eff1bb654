#ifndef RFPT_BARE_LOOP_GLSL
#define RFPT_BARE_LOOP_GLSL
// Benchmark-only baselines (rfpt_bench): the bare ray-query loop, a primary ray and 3
// cosine-sampled bounces with no materials, on the same scene and bindings as the path tracer, so
// the benchmark can say how close the path tracer comes to raw traversal speed. Its rays see the
// same surfaces as the path tracer's (the path tracer's own trace_closest(), with the same alpha
// test). With RFPT_BARE_SHADOW_RAYS (bench_bare_shadow_rays.comp) every hit also traces a shadow
// ray to a uniformly chosen point of a uniformly chosen emissive triangle where that point is above
// the surface and faces it, as the path tracer's NEE does: the path tracer's kinds of rays, still
// without its shading, so PT against it separates the shading's cost from the shadow rays' (the
// depth stays fixed at 4, so Russian roulette's uneven path lengths still count against PT).
#extension GL_EXT_ray_query : require
#extension GL_EXT_nonuniform_qualifier : require
#extension GL_GOOGLE_include_directive : require

#include "shared.h"
#include "common/random.glsl"
#include "common/offset_ray.glsl"
#include "common/trace_query.glsl"
#include "common/tile.glsl"
#include "common/camera.glsl"

layout(local_size_x = RFPT_WORKGROUP_X, local_size_y = RFPT_WORKGROUP_Y) in;
layout(push_constant) uniform Push { FrameConstants fc; };
layout(std140, set = 0, binding = RFPT_BINDING_CAMERA) uniform CameraBuffer { CameraParameters camera; };
layout(std430, set = 0, binding = RFPT_BINDING_ACCUM) buffer AccumBuffer { AccumPixel accum[]; };
layout(std430, set = 0, binding = RFPT_BINDING_COUNTERS) buffer CounterBuffer { Counters counters; };

void main() {
  uvec2 pix = gl_GlobalInvocationID.xy;
  if (pix.x >= fc.width || pix.y >= fc.height) return;
  uint index = pix.y * fc.width + pix.x;
  uvec2 gpix = global_pixel(fc, pix);
  uint rng = rng_seed(global_pixel_index(fc, gpix), fc.frame_index, fc.seed);
  CameraRay ray = generate_ray(camera, gpix, rng_next2(rng), vec2(0.0), 0.0);  // a pinhole's: the baseline reads no lens or time
  vec3 dir = ray.direction;
  vec3 origin = ray.origin;
  uint rays = 0u;
  float hits = 0.0;
  for (uint depth = 0u; depth < 4u; ++depth) {
    HitRecord hr;
    bool found = trace_closest(origin, dir, 1e30, hr);
    rays += 1u;
    if (!found) break;
    hits += 1.0;
    vec3 p = origin + hr.t * dir;
    SurfaceHit h = committed_hit(hr, dir);
    vec3 n = h.front ? h.ng : -h.ng;
#ifdef RFPT_BARE_SHADOW_RAYS
    if (fc.emitter_count > 0u) {
      vec2 u = rng_next2(rng);
      EmissiveTriangle e = scene_emitter(min(uint(rng_next(rng) * float(fc.emitter_count)), fc.emitter_count - 1u));
      vec2 bb = sample_triangle(u);
      vec3 lpos = e.p0.xyz * (1.0 - bb.x - bb.y) + e.p1.xyz * bb.x + e.p2.xyz * bb.y;
      vec3 ln = cross(e.p1.xyz - e.p0.xyz, e.p2.xyz - e.p0.xyz) * e.uv2.w;
      vec3 d = lpos - p;
      if (dot(d, n) > 0.0 && dot(d, ln) < 0.0) {
        vec3 from = offset_ray(p, n), to = offset_ray(lpos, normalize(ln));  // the light's side that faces p
        float len = length(to - from);
        if (len > 0.0) {
          rays += 1u;
          if (trace_visible(from, (to - from) / len, len)) hits += 0.5;
        }
      }
    }
#endif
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
#endif
