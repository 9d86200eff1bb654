#ifndef RFPT_PATH_GLSL
#define RFPT_PATH_GLSL
// Unidirectional path tracing with next-event estimation of emissive triangles, combined with
// BSDF sampling by the power heuristic. The result is split at the primary hit so radiance
// filtering can reuse the first indirect bounce: L = direct + weight0 * (emitted1 + incident).
// emitted1, the MIS-weighted emission found by the first BSDF sample, is direct light: it pairs
// with the primary hit's own NEE, so it stays per pixel and only `incident` is filtered.
#include "common/random.glsl"
#include "common/bsdf.glsl"
#include "common/offset_ray.glsl"
#include "common/scene.glsl"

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

float light_pdf(uint emitter, vec3 from, vec3 to, vec3 light_ng) {
  EmissiveTriangle e = emitters[emitter];
  float area = e.p0.w;
  float pmf = e.p1.w;
  if (!(area > 0.0) || !(pmf > 0.0)) return 0.0;
  vec3 d = to - from;
  float dist2 = dot(d, d);
  float c = abs(dot(normalize(d), light_ng));
  if (!(c > 0.0)) return 0.0;
  return pmf / area * dist2 / c;
}

// NEE at a surface point: one emissive triangle by power, a uniform point on it, MIS-weighted.
// u is one 2D point: u.x picks the triangle and, rescaled within the triangle's share of the
// CDF, places the point together with u.y, so a stratified u stays stratified on the lights.
vec3 sample_direct(SurfaceHit h, vec3 wo_l, BsdfParams bp, vec3 t, vec3 b, uint emitter_count, vec2 u, inout uint rays) {
  if (emitter_count == 0u) return vec3(0.0);
  uint lo = 0u, hi = emitter_count - 1u;
  while (lo < hi) {
    uint mid = (lo + hi) >> 1u;
    if (emitters[mid].p2.w <= u.x) lo = mid + 1u; else hi = mid;
  }
  EmissiveTriangle e = emitters[lo];
  if (!(e.p1.w > 0.0) || !(e.p0.w > 0.0)) return vec3(0.0);
  float cdf_hi = e.p2.w, cdf_lo = cdf_hi - e.p1.w;
  float ux = clamp((u.x - cdf_lo) / e.p1.w, 0.0, 0.99999994);
  vec2 bb = sample_triangle(vec2(ux, u.y));
  vec3 lp = e.p0.xyz * (1.0 - bb.x - bb.y) + e.p1.xyz * bb.x + e.p2.xyz * bb.y;
  vec3 ln = cross(e.p1.xyz - e.p0.xyz, e.p2.xyz - e.p0.xyz) * e.uv2.w;
  float ll = length(ln);
  if (!(ll > 0.0) || isinf(ll)) return vec3(0.0);
  ln /= ll;
  vec3 d = lp - h.p;
  float dist2 = dot(d, d);
  if (!(dist2 > 0.0)) return vec3(0.0);
  vec3 wi = d * inversesqrt(dist2);
  float cos_l = -dot(wi, ln);
  Material m = materials[floatBitsToUint(e.uv2.z)];
  if (cos_l <= 0.0 && m.double_sided == 0u) return vec3(0.0);
  cos_l = abs(cos_l);
  if (dot(wi, h.ng) <= 0.0 || !(cos_l > 0.0)) return vec3(0.0);
  vec3 wi_l = vec3(dot(wi, t), dot(wi, b), dot(wi, h.ns));
  vec3 f = bsdf_eval(bp, wo_l, wi_l);
  if (max3(f) <= 0.0) return vec3(0.0);
  vec2 uv = e.uv01.xy * (1.0 - bb.x - bb.y) + e.uv01.zw * bb.x + e.uv2.xy * bb.y;
  vec3 le = m.emission.rgb * sample_texture(m.emissive_tex, uv).rgb;
  float pdf_l = e.p1.w / e.p0.w * dist2 / cos_l;
  vec3 from = offset_ray(h.p, h.ng);
  vec3 to = offset_ray(lp, dot(ln, wi) < 0.0 ? ln : -ln);
  rays += 1u;
  if (!visible(from, to)) return vec3(0.0);
  float w = power_heuristic(pdf_l, bsdf_pdf(bp, wo_l, wi_l));
  return f * le * (w / pdf_l);
}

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
    if (rayQueryGetIntersectionTypeEXT(q, true) == gl_RayQueryCommittedIntersectionNoneEXT) break;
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
