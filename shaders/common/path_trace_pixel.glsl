#ifndef RFPT_PATH_TRACE_PIXEL_GLSL
#define RFPT_PATH_TRACE_PIXEL_GLSL
// The trace pass's work for one pixel, shared by both backends' entry shaders (path_trace.comp
// with ray queries, path_trace.rgen with a ray-tracing pipeline): one path per pixel per
// dispatch, accumulated into a Kahan-compensated per-pixel sum, or handed to the radiance filter.
// The entry shader includes its tracing backend (common/trace_query.glsl or
// common/trace_pipeline.glsl) first.
#include "shared.h"
#include "common/path.glsl"
#include "common/shadow_batch_inline.glsl"  // unless the entry shader included another resolver first
#include "common/accumulate.glsl"
#include "common/sobol.glsl"
#include "common/tile.glsl"
#include "common/camera.glsl"

layout(push_constant) uniform Push { FrameConstants fc; };
layout(std140, set = 0, binding = RFPT_BINDING_CAMERA) uniform CameraBuffer { CameraParameters camera; };
layout(std430, set = 0, binding = RFPT_BINDING_ACCUM) buffer AccumBuffer { AccumPixel accum[]; };
layout(std430, set = 0, binding = RFPT_BINDING_COUNTERS) buffer CounterBuffer { Counters counters; };
layout(std430, set = 0, binding = RFPT_BINDING_GBUFFER) writeonly buffer GBufferGeometryBuffer { GBufferGeometry gbuffer_geometry[]; };
layout(std430, set = 0, binding = RFPT_BINDING_GBUFFER_MATERIAL) writeonly buffer GBufferMaterialBuffer { GBufferMaterial gbuffer_material[]; };
layout(std430, set = 0, binding = RFPT_BINDING_SAMPLES) writeonly buffer SampleBuffer { RadianceSample samples[]; };
layout(std430, set = 0, binding = RFPT_BINDING_DIRECT) writeonly buffer DirectBuffer { vec4 direct[]; };
layout(std430, set = 0, binding = RFPT_BINDING_AUX) buffer AuxBuffer { AuxPixel aux[]; };
layout(std430, set = 0, binding = RFPT_BINDING_TEMPORAL_AUX) buffer TemporalAuxBuffer { TemporalAuxPixel temporal_aux[]; };
layout(std430, set = 0, binding = RFPT_BINDING_DIRECT_ACCUM) buffer DirectAccumBuffer { AccumPixel direct_accum[]; };
layout(std430, set = 0, binding = RFPT_BINDING_STATS) buffer StatsBuffer { PixelStats stats[]; };
layout(std430, set = 0, binding = RFPT_BINDING_GATHER) writeonly buffer GatherBuffer { GatherRecord records[]; };
layout(std430, set = 0, binding = RFPT_BINDING_DIRECT_GATHER) writeonly buffer DirectGatherBuffer { DirectRecord direct_records[]; };

void accumulate_aux(uint index, PathResult r) {
  vec4 albedo = aux[index].albedo;
  albedo.w += 1.0;
  if (r.hit) {
    albedo.rgb += r.primary.base_color;
    aux[index].normal += vec4(r.primary.ns, 1.0);
    aux[index].position += vec4(r.primary.p, distance(r.primary.p, camera.view.position.xyz));
    if ((fc.flags & RFPT_FLAG_TEMPORAL_AUX) != 0u) {
      vec3 le = surface_emission(r.primary);
      temporal_aux[index].emission += vec4(le, luminance(le) * luminance(le));
      mat4x3 m = r.primary_object_to_world;
      for (int i = 0; i < 3; ++i) temporal_aux[index].object_to_world[i] = vec4(m[0][i], m[1][i], m[2][i], m[3][i]);
      temporal_aux[index].object = vec4(r.primary_object_p, 0.0);
      temporal_aux[index].key = uvec4(r.primary_key, 0u, 0u);
    }
  } else if ((fc.flags & RFPT_FLAG_TEMPORAL_AUX) != 0u) {
    temporal_aux[index].key = uvec4(0u);
  }
  aux[index].albedo = albedo;
}

// Radiance filtering: hand the primary hit, the direct part and the first indirect bounce to
// filter_indirect.comp instead of accumulating here.
// A passthrough pixel (emitter, near-specular or transmissive surface) is shaded by this pass's
// own estimate: its sample carries f cos / p * L with pdf -1 (a delta lobe has no density the
// filter could divide by).
// With RFPT_FLAG_RF_DIRECT a filtered pixel also shares its direct light: the primary hit's NEE
// sample becomes a second record (DirectRecord), and the MIS-weighted emission its BSDF sample
// found (emitted1, NEE's partner) joins the first bounce's radiance, so the pair reaches the
// neighbours together. Elsewhere both stay per pixel, as without the flag.
void write_radiance_sample(uint index, vec3 dir, PathResult r) {
  GBufferTexel g;
  g.wo = vec4(-dir, 0.0);
  RadianceSample rs;
  rs.direction_pdf = vec4(r.wi0, r.pdf0);
  if (!r.hit) {
    g.position = vec4(0.0);
    g.normal = vec4(0.0);
    g.shading = vec4(0.0);
    g.base_color = vec4(0.0);
    g.specular = vec4(0.0, 0.0, 0.0, float(RFPT_GBUFFER_BACKGROUND));
  } else {
    SurfaceHit h = r.primary;
    vec4 spec = h.specular;
    float area = pixel_footprint_area(camera, dir, h.p, h.ng);
    BsdfParams bp = surface_bsdf(h);
    // Rough transmissive surfaces are filtered like the rest: their samples on the far side pass
    // the hemisphere test of transmissive receivers only (filter_indirect.comp).
    bool lambertian = bsdf_is_lambertian(bp);
    bool passthrough = max3(surface_emission(h)) > 0.0 || (!lambertian && h.roughness < fc.rf_roughness_threshold);
    g.wo.w = pack_interface(bp);
    g.position = vec4(h.p, area);
    g.normal = vec4(h.ng, h.metallic);
    g.shading = vec4(h.ns, h.roughness);
    g.base_color = vec4(h.base_color, spec.w);
    g.specular = vec4(spec.rgb, float(passthrough ? RFPT_GBUFFER_PASSTHROUGH : RFPT_GBUFFER_FILTER));
  }
  bool gatherable = r.hit && !r.invalid && g.specular.w == float(RFPT_GBUFFER_FILTER);
  bool share_direct = gatherable && (fc.flags & RFPT_FLAG_RF_DIRECT) != 0u && r.primary.roughness >= RFPT_RF_DIRECT_MIN_ROUGHNESS;
  vec3 incident = share_direct ? r.incident + r.emitted1 : r.incident;  // what the record carries along w_j
  vec3 nee = r.nee0.f * r.nee0.lp;  // 0 unless RFPT_FLAG_RF_DIRECT
  vec3 direct_total = r.direct + r.weight0 * r.caustic;  // caustics stay per pixel too
  if (!share_direct) direct_total += nee + r.weight0 * r.emitted1;
  rs.radiance = vec4(incident, r.invalid ? 0.0 : 1.0);
  if (g.specular.w == float(RFPT_GBUFFER_PASSTHROUGH)) {
    rs.direction_pdf.w = -1.0;
    rs.radiance.rgb = r.weight0 * r.incident;
  }
  // Member-wise stores: a whole-struct OpStore between layouts is invalid SPIR-V before 1.4.
  gbuffer_geometry[index].position = g.position;
  gbuffer_geometry[index].normal = g.normal;
  gbuffer_geometry[index].shading = g.shading;
  gbuffer_material[index].base_color = g.base_color;
  gbuffer_material[index].specular = g.specular;
  gbuffer_material[index].wo = g.wo;
  samples[index].direction_pdf = rs.direction_pdf;
  samples[index].radiance = rs.radiance;
  direct[index] = vec4(direct_total, 0.0);
  uvec4 pn = uvec4(RFPT_GATHER_NONE), td = uvec4(0u);
  if (gatherable) {
    // A path that ended at the primary hit is a zero sample; its direction only has to pass the
    // hemisphere tests of pixels that pass the normal test, so the normal itself serves.
    bool traced = r.pdf0 > 0.0;
    pn = uvec4(floatBitsToUint(g.position.xyz), normal_pack10(g.normal.xyz));
    td = uvec4(floatBitsToUint(traced ? incident / r.pdf0 : vec3(0.0)), oct_pack(traced ? r.wi0 : g.normal.xyz));
  }
  uint ri = gather_index(index % fc.width, index / fc.width, fc.width);
  records[ri].position_normal = pn;
  records[ri].throughput_direction = td;
  if ((fc.flags & RFPT_FLAG_RF_DIRECT) != 0u) {
    // No light sample (no light drawn, occluded, a passthrough pixel): zero radiance along the
    // normal, which every receiver that passes the normal test accepts as the zero it is.
    bool lit = share_direct && max3(r.nee0.lp) > 0.0;
    uvec4 ld = uvec4(floatBitsToUint(lit ? r.nee0.lp : vec3(0.0)), oct_pack(lit ? r.nee0.wi : g.normal.xyz));
    if (!share_direct) ld.x = RFPT_DIRECT_NONE;
    direct_records[ri].light_direction = ld;
  }
  // Running moments of the unfiltered indirect estimate (f cos / p * L) and of the direct part,
  // updated here so the filter pass only reads them: its neighbourhood pooling then sees every
  // pixel's moments after this frame, whatever order the invocations run in. Only filtered hits
  // count, so the pooling needs no test of the neighbour's kind.
  vec3 y = r.weight0 * incident;
  if (gatherable && is_finite(y) && is_finite(direct_total)) {
    stats[index].moments += vec4(luminance(y), luminance(y) * luminance(y), luminance(direct_total), 1.0);
    if (share_direct) stats[index].direct_moments += vec4(luminance(nee), luminance(nee) * luminance(nee), 0.0, 1.0);
  }
}

// One path through pixel pix (the invocation's pixel: gl_GlobalInvocationID in path_trace.comp,
// gl_LaunchIDEXT in path_trace.rgen), its shadow rays still to resolve.
void trace_pixel_path(uvec2 pix, out PathResult r, out vec3 dir, out uint index, out uint gindex) {
  index = pix.y * fc.width + pix.x;  // into this tile's buffers
  uvec2 gpix = global_pixel(fc, pix);
  gindex = global_pixel_index(fc, gpix);  // what the pixel draws: the same in every tiling
  uint rng = rng_seed(gindex, fc.frame_index, fc.seed);

  // The per-pixel dimensions (pixel jitter, the primary hit's light sample, the camera's lens and
  // time where it reads them) are stratified across frames unless a test needs independent samples
  // for its variance estimates. Their order: common/sobol.glsl.
  vec2 jitter, u_light, u_lens = vec2(0.0);
  float u_time = 0.0;
  bool lens = camera_reads_lens_sample(camera), shutter = camera_reads_time(camera);
  if ((fc.flags & RFPT_FLAG_INDEPENDENT_SAMPLES) != 0u) {
    jitter = rng_next2(rng);
    u_light = rng_next2(rng);
    if (lens) u_lens = rng_next2(rng);
    if (shutter) u_time = rng_next(rng);
  } else {
    uint pixel_seed = pcg_hash(gindex ^ pcg_hash(fc.seed ^ 0x68bc21ebu));
    jitter = sobol_owen_2d(fc.frame_index, pixel_seed);
    u_light = sobol_owen_2d(fc.frame_index, pcg_hash(pixel_seed ^ RFPT_SOBOL_SALT_LIGHT));
    if (lens) u_lens = sobol_owen_2d(fc.frame_index, pcg_hash(pixel_seed ^ RFPT_SOBOL_SALT_LENS));
    if (shutter) u_time = sobol_owen_2d(fc.frame_index, pcg_hash(pixel_seed ^ RFPT_SOBOL_SALT_TIME)).x;
  }
  CameraRay ray = generate_ray(camera, gpix, jitter, u_lens, u_time);
  dir = ray.direction;

  r = trace_path(ray.origin, ray.direction, fc.emitter_count, fc.max_depth, fc.rr_start_depth, u_light,
                 (fc.flags & RFPT_FLAG_RF_DIRECT) != 0u, rng);
}

// The finished path into the pixel's sums, or handed to radiance filtering.
void accumulate_pixel(uint index, uint gindex, vec3 dir, PathResult r) {
  accumulate_aux(index, r);
  if ((fc.flags & RFPT_FLAG_RF_SAMPLES) != 0u) {
    atomicAdd(counters.rays, r.rays);
    write_radiance_sample(index, dir, r);
    return;
  }
  vec3 L = r.direct + r.weight0 * (r.emitted1 + r.incident + r.caustic);
  if ((fc.flags & RFPT_FLAG_INJECT_NAN) != 0u && gindex == 0u) L.x = uintBitsToFloat(0x7fc00000u);
  atomicAdd(counters.rays, r.rays);
  if (r.invalid || !is_finite(L)) {
    atomicAdd(counters.dropped_samples, 1u);
    return;
  }
  if ((fc.flags & RFPT_FLAG_SPLIT_ACCUM) != 0u) {
    AccumPixel d = direct_accum[index];
    accumulate_sample(d, r.direct + r.weight0 * r.emitted1);
    direct_accum[index].sum = d.sum;
    direct_accum[index].comp = d.comp;
    direct_accum[index].sum_sq = d.sum_sq;
  }
  AccumPixel a = accum[index];  // cleared by the host on reset
  accumulate_sample(a, L);
  accum[index].sum = a.sum;
  accum[index].comp = a.comp;
  accum[index].sum_sq = a.sum_sq;
}

// Every invocation calls it, with or without a pixel (resolve_deferred_shadows() may need the
// whole workgroup).
void path_trace_pixel(uvec2 pix) {
  bool inside = pix.x < fc.width && pix.y < fc.height;
  PathResult r;
  vec3 dir;
  uint index, gindex;
  if (inside) trace_pixel_path(pix, r, dir, index, gindex);
  resolve_deferred_shadows(r, inside);
  if (!inside) return;
  finish_path(r);
  accumulate_pixel(index, gindex, dir, r);
}
#endif
