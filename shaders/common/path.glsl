#ifndef RFPT_PATH_GLSL
#define RFPT_PATH_GLSL
// Unidirectional path tracing with next-event estimation of every light (common/lights.glsl),
// combined with BSDF sampling by the power heuristic (delta lights: NEE alone). The result is split at the primary hit so radiance
// filtering can reuse the first indirect bounce: L = direct + weight0 * (emitted1 + incident).
// emitted1, the MIS-weighted emission found by the first BSDF sample, is direct light: it pairs
// with the primary hit's own NEE, so it stays per pixel and only `incident` is filtered.
#include "common/random.glsl"
#include "common/bsdf.glsl"
#include "common/offset_ray.glsl"
#include "common/scene.glsl"
#include "common/lights.glsl"

struct PathResult {
  vec3 direct;        // emission seen by the camera + NEE at the primary hit
  vec3 emitted1;      // MIS-weighted emission of the first bounce's hit (direct light via BSDF sampling)
  vec3 incident;      // indirect radiance arriving along the first bounce (the rest of the path, its own NEE/MIS included)
  vec3 weight0;       // f * cos / pdf of the first indirect direction (0 when the path ended)
  vec3 wi0;           // first indirect direction (world)
  float pdf0;
  bool hit;           // primary ray hit a surface
  SurfaceHit primary;
  uint rays;
  bool invalid;       // a NaN/Inf appeared; the sample is dropped
};

// primary_light_u: the 2D point of the primary hit's light sample (stratified across frames by
// the caller); deeper vertices draw theirs from rng.
PathResult trace_path(vec3 origin, vec3 dir, uint emitter_count, uint max_depth, uint rr_start, vec2 primary_light_u, inout uint rng) {
  PathResult r;
  r.direct = vec3(0.0);
  r.incident = vec3(0.0);
  r.emitted1 = vec3(0.0);
  r.weight0 = vec3(0.0);
  r.wi0 = vec3(0.0);
  r.pdf0 = 0.0;
  r.hit = false;
  r.rays = 0u;
  r.invalid = false;

  vec3 beta = vec3(1.0);  // throughput relative to the current segment's start (camera or primary hit)
  float prev_pdf = 0.0;
  vec3 prev_p = origin;
  for (uint depth = 0u; depth < max_depth; ++depth) {
    rayQueryEXT q;
    rayQueryInitializeEXT(q, tlas, gl_RayFlagsNoneEXT, 0xff, origin, 0.0, dir, 1e30);
    trace_query(q);
    r.rays += 1u;
    if (rayQueryGetIntersectionTypeEXT(q, true) == gl_RayQueryCommittedIntersectionNoneEXT) {
      // The ray escapes: the environment, MIS-weighted against its NEE after a BSDF sample.
      if (has_environment()) {
        vec3 le = environment_radiance(dir);
        if (depth == 0u) {
          if (light_info.env_tint.w > 0.0) r.direct += le;
        } else {
          float w = power_heuristic(prev_pdf, environment_pdf(dir));
          if (depth == 1u) r.emitted1 += le * w;
          else r.incident += beta * le * w;
        }
      }
      break;
    }
    SurfaceHit h = committed_hit(q, dir);
    if (depth == 0u) { r.hit = true; }

    vec3 le = surface_emission(h);
    if (max3(le) > 0.0) {
      float w = 1.0;
      if (depth > 0u && h.emitter != RFPT_NO_EMITTER && emitter_count > 0u)
        w = power_heuristic(prev_pdf, light_pdf(h.emitter, prev_p, h.p, h.ng));
      if (depth == 0u) r.direct += le;
      else if (depth == 1u) r.emitted1 += le * w;
      else r.incident += beta * le * w;
    }
    // Shade on the side the ray arrived from.
    if (!h.front) { h.ng = -h.ng; h.ns = -h.ns; }
    vec3 wo = -dir;
    float ns_wo = dot(h.ns, wo);
    if (ns_wo < 1e-4) h.ns = normalize(h.ns - wo * (ns_wo - 1e-4));
    if (depth == 0u) r.primary = h;
    vec3 t, b;
    make_basis(h.ns, t, b);
    vec3 wo_l = vec3(dot(wo, t), dot(wo, b), dot(wo, h.ns));
    vec4 spec = h.specular;
    BsdfParams bp = make_bsdf(h.base_color, h.metallic, h.roughness, spec.rgb, spec.w);

    vec2 u_light = depth == 0u ? primary_light_u : rng_next2(rng);
    vec3 ld = sample_direct(h, wo_l, bp, t, b, emitter_count, u_light, r.rays);
    if (depth == 0u) r.direct += ld; else r.incident += beta * ld;

    BsdfSample s = bsdf_sample(bp, wo_l, vec3(rng_next2(rng), rng_next(rng)));
    if (!s.valid) break;
    vec3 wi = t * s.wi.x + b * s.wi.y + h.ns * s.wi.z;
    // Shading normals never send a path below the geometric surface.
    if (dot(wi, h.ng) <= 0.0) break;
    if (depth == 0u) {
      r.weight0 = s.weight;
      r.wi0 = wi;
      r.pdf0 = s.pdf;
    } else {
      beta *= s.weight;
    }
    prev_pdf = s.pdf;
    prev_p = h.p;
    origin = offset_ray(h.p, h.ng);
    dir = wi;
    if (depth + 1u >= rr_start) {
      float survive = min(max3(beta * r.weight0), 0.95);
      if (rng_next(rng) >= survive) break;
      beta /= survive;
    }
  }
  r.invalid = !is_finite(r.direct) || !is_finite(r.incident) || !is_finite(r.emitted1) || !is_finite(r.weight0);
  return r;
}
#endif
