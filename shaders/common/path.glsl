#ifndef RFPT_PATH_GLSL
#define RFPT_PATH_GLSL
// Unidirectional path tracing with next-event estimation of every light (common/lights.glsl),
// combined with BSDF sampling by the power heuristic (delta lights: NEE alone). The result is split at the primary hit so radiance
// filtering can reuse the first indirect bounce: L = direct + weight0 * (emitted1 + incident + caustic).
// emitted1, the MIS-weighted emission found by the first BSDF sample, is direct light: it pairs
// with the primary hit's own NEE, so it stays per pixel and only `incident` is filtered.
//
// Transmission (RFPT_FEATURE_TRANSMISSION): a sample continues on the side of the geometric
// surface it points to, its ray offset to that side. NEE samples only directions above the
// geometric surface and shadow rays are blocked by glass (as in Mitsuba), so emission reached
// below it, like emission reached by a delta lobe, takes the full weight (no MIS); NEE is
// skipped where the whole BSDF is delta. Volumes (RFPT_FEATURE_VOLUME), non-nested: a ray that
// hits the back face of a material with thickness > 0 travelled inside it, and the throughput
// takes that material's Beer-Lambert transmittance over the distance.
//
// Rays are traced by whichever backend the entry shader included first (trace_closest() and
// trace_visible(): common/trace_query.glsl or common/trace_pipeline.glsl).
#ifndef RFPT_TRACE_BACKEND
#error "include common/trace_query.glsl or common/trace_pipeline.glsl before common/path.glsl"
#endif
#include "common/random.glsl"
#include "common/bsdf.glsl"
#include "common/offset_ray.glsl"
#include "common/scene.glsl"
#include "common/lights.glsl"

struct PathResult {
  vec3 direct;        // emission seen by the camera + NEE at the primary hit (unless filter_direct: then nee0 has it)
  vec3 emitted1;      // MIS-weighted emission of the first bounce's hit (direct light via BSDF sampling)
  vec3 incident;      // indirect radiance arriving along the first bounce (the rest of the path, its own NEE/MIS included)
  vec3 caustic;       // the part of it that went on through a delta lobe or a surface at the first bounce's hit
                      // (caustics, light seen in glass): it varies too fast to share, so it stays per pixel
  vec3 weight0;       // f * cos / pdf of the first indirect direction (0 when the path ended)
  vec3 wi0;           // first indirect direction (world)
  float pdf0;
  bool hit;           // primary ray hit a surface
  SurfaceHit primary;
  mat4x3 primary_object_to_world;  // the primary hit's instance transform
  uvec2 primary_key;               // its geometry-table index + 1 (0: no hit) and its first index
  vec3 primary_object_p;           // its position in object space
  LightSample nee0;   // filter_direct: the primary hit's NEE sample, not in `direct` (its estimate is nee0.f * nee0.lp)
  uint rays;
  bool invalid;       // a NaN/Inf appeared; the sample is dropped (set by finish_path())
};
#include "common/deferred_shadows.glsl"

// The BSDF of a hit, seen from the side the ray arrived on (h.front: from outside a volume).
bool surface_thin(SurfaceHit h) { return !has_feature(RFPT_FEATURE_TRANSMISSION) || !(scene_material(h.material).thickness > 0.0); }
BsdfParams surface_bsdf(SurfaceHit h) {
  return make_bsdf_full(h.base_color, h.metallic, h.roughness, h.specular.rgb, h.specular.w, scene_material(h.material).ior,
                        h.transmission, surface_thin(h), !h.front);
}
// Beer-Lambert transmittance over distance t inside material m: sigma = -ln(color) / distance.
vec3 volume_transmittance(Material m, float t) {
  if (!(m.thickness > 0.0) || !(m.attenuation.w > 0.0)) return vec3(1.0);
  vec3 c = clamp(m.attenuation.rgb, 1e-6, 1.0);
  return exp(log(c) * (t / m.attenuation.w));
}

// primary_light_u: the 2D point of the primary hit's light sample (stratified across frames by
// the caller); deeper vertices draw theirs from rng. filter_direct (--rf-direct): the primary
// hit's NEE sample is kept apart in nee0, a radiance sample that radiance filtering shares with
// the neighbours, instead of being added to `direct`.
PathResult trace_path(vec3 origin, vec3 dir, uint emitter_count, uint max_depth, uint rr_start, vec2 primary_light_u, bool filter_direct,
                      inout uint rng) {
  PathResult r;
  r.direct = vec3(0.0);
  r.incident = vec3(0.0);
  r.caustic = vec3(0.0);
  r.emitted1 = vec3(0.0);
  r.weight0 = vec3(0.0);
  r.wi0 = vec3(0.0);
  r.pdf0 = 0.0;
  r.hit = false;
  r.primary_key = uvec2(0u);
  r.primary_object_to_world = mat4x3(1.0);
  r.primary_object_p = vec3(0.0);
  r.nee0 = no_light();
  r.rays = 0u;
  r.invalid = false;
  deferred_shadow_count = 0u;

  vec3 beta = vec3(1.0);  // throughput relative to the current segment's start (camera or primary hit)
  vec3 tr0 = vec3(1.0);   // transmittance of the camera ray's segment (a camera inside a volume)
  float eta_scale = 1.0;  // the product of eta^2 over the volume boundaries crossed
  float prev_pdf = 0.0;
  bool caustic = false;  // the first bounce's hit continued through a delta lobe or its surface
  bool prev_no_mis = false;  // the last bounce was a delta lobe or a transmission: emission takes the full weight
  vec3 prev_p = origin;
  for (uint depth = 0u; depth < max_depth; ++depth) {
    HitRecord hr;
    bool found = trace_closest(origin, dir, 1e30, hr);
    r.rays += 1u;
    if (!found) {
      // The ray escapes: the environment, MIS-weighted against its NEE after a BSDF sample.
      if (has_environment()) {
        vec3 le = environment_radiance(dir);
        if (depth == 0u) {
          if (light_info.env_tint.w > 0.0) r.direct += le;
        } else {
          float w = prev_no_mis ? 1.0 : power_heuristic(prev_pdf, environment_pdf(dir));
          if (depth == 1u) r.emitted1 += beta * le * w;
          else if (caustic) r.caustic += beta * le * w; else r.incident += beta * le * w;
        }
      }
      break;
    }
    SurfaceHit h = committed_hit(hr, dir);
    if (depth == 0u) {
      r.hit = true;
      r.primary_object_to_world = hr.object_to_world;
      r.primary_key = uvec2(hr.gi + 1u, scene_geometry(hr.gi).first_index);
      r.primary_object_p = hr.world_to_object * vec4(h.p, 1.0);
    }
    if (has_feature(RFPT_FEATURE_VOLUME) && !h.front) {
      vec3 tr = volume_transmittance(scene_material(h.material), hr.t);
      if (depth == 0u) tr0 = tr; else beta *= tr;
    }

    vec3 le = surface_emission(h);
    if (max3(le) > 0.0) {
      float w = 1.0;
      if (depth > 0u && !prev_no_mis && h.emitter != RFPT_NO_EMITTER && emitter_count > 0u)
        w = power_heuristic(prev_pdf, light_pdf(h.emitter, prev_p, h.p, h.ng));
      if (depth == 0u) r.direct += le;
      else if (depth == 1u) r.emitted1 += beta * le * w;
      else if (caustic) r.caustic += beta * le * w; else r.incident += beta * le * w;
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
    BsdfParams bp = surface_bsdf(h);

    vec2 u_light = depth == 0u ? primary_light_u : rng_next2(rng);
    if (!bsdf_is_delta(bp)) {
      bool keep = depth == 0u && filter_direct;
      LightSample ls = sample_direct(h, wo_l, bp, t, b, emitter_count, u_light, keep);
      // A punctual light's sample stays per pixel: the shared record of this frame is then zero
      // radiance, the share of the light this pixel's NEE sent to the other kinds.
      bool as_nee0 = keep && !ls.delta;
      uint bucket = as_nee0 ? RFPT_SHADOW_NEE0 : depth == 0u ? RFPT_SHADOW_DIRECT : caustic ? RFPT_SHADOW_CAUSTIC : RFPT_SHADOW_INCIDENT;
      vec3 ld = depth == 0u ? ls.f * ls.lp : beta * (ls.f * ls.lp);
      bool deferred = false;
      if (ls.shadow_tmax > 0.0) {
        r.rays += 1u;
        // Traced after the path (common/deferred_shadows.glsl); the camera segment's
        // transmittance, applied to the sums below when the path ends, is final by now.
        deferred = defer_shadow(ls.shadow_o, ls.shadow_d, ls.shadow_tmax, ld * tr0, bucket);
        if (!deferred && !trace_visible(ls.shadow_o, ls.shadow_d, ls.shadow_tmax)) {
          ls.lp = vec3(0.0);
          ld = vec3(0.0);
        }
      }
      if (as_nee0) r.nee0 = ls;
      else if (!deferred) add_light_sample(r, bucket, ld);
    }

    BsdfSample s = bsdf_sample(bp, wo_l, vec3(rng_next2(rng), rng_next(rng)));
    if (!s.valid) break;
    vec3 wi = t * s.wi.x + b * s.wi.y + h.ns * s.wi.z;
    // Shading normals never send a path below an opaque surface. Through a transmissive one the
    // path continues on whichever side of the geometric surface wi points, as Mitsuba's rays
    // do: a refraction near the critical angle leaves nearly tangentially, and ending the paths
    // that the shading normal's tilt sends to the other side darkens a glass object's rim.
    float side = dot(wi, h.ng);
    if (side == 0.0 || (side < 0.0 && !bsdf_has_transmission(bp))) break;
    // The BSDF's 1/eta^2 radiance scaling belongs to crossings of the geometric surface (where
    // the next hit's face decides the medium): moved there, it cancels exactly between a closed
    // volume's entry and exit even where the shading normal's tilt puts a refraction on the
    // near side or a reflection on the far side.
    bool refracts = bsdf_has_transmission(bp) && !bp.thin && !bsdf_straight_transmission(bp);
    if (refracts && (side < 0.0) != s.transmitted) s.weight *= s.transmitted ? bp.eta * bp.eta : 1.0 / (bp.eta * bp.eta);
    // Russian roulette looks at the throughput without that scaling (pbrt's etaScale): inside
    // glass it would otherwise end paths for a factor that their exit undoes.
    if (refracts && side < 0.0) eta_scale *= bp.eta * bp.eta;
    if (depth == 0u) {
      r.weight0 = s.weight;
      r.wi0 = wi;
      r.pdf0 = s.pdf;
    } else {
      beta *= s.weight;
    }
    prev_pdf = s.pdf;
    // NEE samples only directions above the geometric surface: below it the BSDF sample is the
    // only strategy.
    prev_no_mis = s.delta || side < 0.0;
    if (depth == 1u) caustic = prev_no_mis;
    prev_p = h.p;
    origin = offset_ray(h.p, side < 0.0 ? -h.ng : h.ng);
    dir = wi;
    if (depth + 1u >= rr_start) {
      // Survival in proportion to the throughput, at most 0.95 (as Mitsuba), except after a
      // delta lobe, where a throughput of 1 survives for sure: a lossless chain of total
      // internal reflections (light trapped near a glass sphere's rim for hundreds of bounces)
      // would otherwise get a weight of 0.95^-n that no practical sample count ever draws.
      float survive = min(max3(beta * r.weight0) * eta_scale, s.delta ? 1.0 : 0.95);
      if (survive < 1.0) {
        if (rng_next(rng) >= survive) break;
        beta /= survive;
      }
    }
  }
  r.direct *= tr0;
  r.nee0.lp *= tr0;
  r.emitted1 *= tr0;
  r.incident *= tr0;
  r.caustic *= tr0;
  return r;
}

// After the path's deferred shadow rays are resolved (resolve_deferred_shadows()).
void finish_path(inout PathResult r) {
  r.invalid = !is_finite(r.direct) || !is_finite(r.incident) || !is_finite(r.caustic) || !is_finite(r.emitted1) || !is_finite(r.weight0) ||
              !is_finite(r.nee0.lp) || !is_finite(r.nee0.f);
}
#endif
