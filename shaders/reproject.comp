#version 460
// Accumulator reprojection under camera motion (the temporal half of SVGF, Schied et al. 2017,
// applied to every method's running sums): each pixel of the new view looks up where its primary
// hit lay in the previous frame and adds that pixel's accumulated sums, bilinearly, where depth,
// normal and albedo say it is the same surface. Rejected taps are disocclusions: the pixel starts
// from its own sample. The history counts at most max_history - 1 frames (an exponential average
// beyond), so a moving view follows the scene; a still one accumulates exactly as without motion.
//
// Runs after the trace pass, which has written this frame's sample into buffers cleared for it:
// the sums are additive, so adding the history afterwards is the same as starting from it.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"
#include "common/view_projection.glsl"
#include "common/sampling.glsl"

layout(local_size_x = RFPT_WORKGROUP_X, local_size_y = RFPT_WORKGROUP_Y) in;
layout(std430, binding = RFPT_REPROJECT_BINDING_ACCUM) buffer AccumBuffer { AccumPixel accum[]; };
layout(std430, binding = RFPT_REPROJECT_BINDING_AUX) buffer AuxBuffer { AuxPixel aux[]; };
layout(std430, binding = RFPT_REPROJECT_BINDING_STATS) buffer StatsBuffer { PixelStats stats[]; };
layout(std430, binding = RFPT_REPROJECT_BINDING_DIRECT_ACCUM) buffer DirectBuffer { AccumPixel direct_accum[]; };
layout(std430, binding = RFPT_REPROJECT_BINDING_HISTORY_ACCUM) readonly buffer HAccumBuffer { AccumPixel h_accum[]; };
layout(std430, binding = RFPT_REPROJECT_BINDING_HISTORY_AUX) readonly buffer HAuxBuffer { AuxPixel h_aux[]; };
layout(std430, binding = RFPT_REPROJECT_BINDING_HISTORY_STATS) readonly buffer HStatsBuffer { PixelStats h_stats[]; };
layout(std430, binding = RFPT_REPROJECT_BINDING_HISTORY_DIRECT_ACCUM) readonly buffer HDirectBuffer { AccumPixel h_direct[]; };
layout(std430, binding = RFPT_REPROJECT_BINDING_TEMPORAL) readonly buffer TemporalBuffer { TemporalConstants tc; };
layout(std430, binding = RFPT_REPROJECT_BINDING_AUX_HISTORY) buffer AuxHistoryBuffer { AuxPixel aux_history[]; };
layout(push_constant) uniform Push { uint mode; };

// Same surface, judged against this frame's 3x3 neighbourhood rather than its one sample: a pixel
// on an edge (a silhouette, a corner, the border of a light) accumulates samples of both sides, so
// its history is a mixture no single sample matches, and rejecting it would leave every edge at
// one sample per frame. A history pixel passes where its mean camera distance, normal and albedo
// lie within what the neighbourhood's samples span (within 1 % of the distance, ~25 degrees, 0.1):
// inside a surface that is as strict as a test of the sample itself, and at an edge it admits the
// mixtures of the surfaces meeting there, and nothing else.
const float DEPTH_REL = 0.01;
const float NORMAL_COS = 0.9;
const float ALBEDO_SLACK = 0.1;
const float EMISSION_REL = 0.05;

struct Neighbourhood {
  bool any_hit, any_background;
  float d_min, d_max;      // camera distances of the hits
  vec3 a_min, a_max;       // albedos of the hits
  float e_min, e_max;      // emitted luminance of the hits
  float cos_min;           // least cosine between the centre's normal and a hit's
  vec3 n;                  // the centre's normal (0 on the background)
  vec3 camera;
};

Neighbourhood neighbourhood(ivec2 pix) {
  Neighbourhood nb;
  nb.any_hit = nb.any_background = false;
  nb.d_min = 1e30;
  nb.d_max = 0.0;
  nb.a_min = vec3(1e30);
  nb.a_max = vec3(-1e30);
  nb.e_min = 1e30;
  nb.e_max = 0.0;
  nb.cos_min = 1.0;
  AuxPixel centre = aux[uint(pix.y) * tc.width + uint(pix.x)];
  nb.n = centre.normal.w > 0.5 ? normalize(centre.normal.xyz) : vec3(0.0);
  nb.camera = tc.current.position.xyz;
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      ivec2 t = clamp(pix + ivec2(dx, dy), ivec2(0), ivec2(tc.width - 1u, tc.height - 1u));
      AuxPixel a = aux[uint(t.y) * tc.width + uint(t.x)];  // this frame's sample alone
      if (a.normal.w > 0.5) {
        nb.any_hit = true;
        nb.d_min = min(nb.d_min, a.position.w);
        nb.d_max = max(nb.d_max, a.position.w);
        nb.a_min = min(nb.a_min, a.albedo.rgb);
        nb.a_max = max(nb.a_max, a.albedo.rgb);
        float e = luminance(a.emission.rgb);
        nb.e_min = min(nb.e_min, e);
        nb.e_max = max(nb.e_max, e);
        if (centre.normal.w > 0.5) nb.cos_min = min(nb.cos_min, dot(nb.n, normalize(a.normal.xyz)));
      } else {
        nb.any_background = true;
      }
    }
  return nb;
}

// Whether history pixel t saw what this pixel sees now. Either its means match this frame's sample
// (its depth within 1 % of the sample's tangent plane, normals within ~25 degrees, the same
// emission), or it is itself a mixture (it saw the background and a surface, two normals, an
// emitter's edge) and everything it holds lies within what the 3x3 neighbourhood sees now.
// Albedo is always judged against the neighbourhood's range: a textured surface varies within a
// pixel. (A mixture of depths along one normal is not detectable from the sums: such silhouette
// pixels restart, noisy but unbiased, rather than blend.)
bool same_surface(ivec2 t, Neighbourhood nb, bool hit, vec3 x, float e) {
  if (any(lessThan(t, ivec2(0))) || t.x >= int(tc.width) || t.y >= int(tc.height)) return false;
  AuxPixel o = h_aux[uint(t.y) * tc.width + uint(t.x)];
  float frames = o.albedo.w, hits = o.normal.w;
  if (!(frames > 0.0)) return false;
  float hit_fraction = hits / frames;
  if (!(hits > 0.0)) return !hit;
  vec3 xo = o.position.xyz / hits;
  vec3 ao = o.albedo.rgb / hits;
  float eo = luminance(o.emission.rgb) / hits;
  float e_var = max(o.emission.w / hits - eo * eo, 0.0);
  float n_len = length(o.normal.xyz) / hits;
  bool albedo_ok = all(greaterThanEqual(ao, nb.a_min - ALBEDO_SLACK)) && all(lessThanEqual(ao, nb.a_max + ALBEDO_SLACK));
  bool mixture = (hit_fraction > 0.05 && hit_fraction < 0.95) || n_len < 0.95 || e_var > 1e-4 * eo * eo + 1e-6;
  if (mixture) {
    if (!(nb.any_hit && nb.any_background) && (hit_fraction >= 0.5) != hit) return false;
    float d = distance(xo, nb.camera);
    bool depth_ok = d >= nb.d_min * (1.0 - DEPTH_REL) && d <= nb.d_max * (1.0 + DEPTH_REL);
    bool normal_ok = !hit || dot(nb.n, o.normal.xyz) >= (min(NORMAL_COS, nb.cos_min) - 0.05) * length(o.normal.xyz);
    bool emission_ok = eo >= nb.e_min * (1.0 - EMISSION_REL) && eo <= nb.e_max * (1.0 + EMISSION_REL) + 1e-3;
    return depth_ok && albedo_ok && normal_ok && emission_ok;
  }
  if (!hit) return false;
  bool on_plane = abs(dot(nb.n, xo - x)) <= DEPTH_REL * distance(x, nb.camera);
  bool aligned = dot(nb.n, o.normal.xyz) >= NORMAL_COS * length(o.normal.xyz);
  bool emission_ok = abs(eo - e) <= EMISSION_REL * max(eo, e) + 1e-3;
  return on_plane && aligned && emission_ok && albedo_ok;
}

struct History {
  vec4 sum, sum_sq;      // accum: rgb sums (compensation folded in), w count
  vec4 albedo, normal, position, emission;  // aux sums
  vec4 moments;          // stats
  vec4 d_sum, d_sum_sq;  // direct_accum
};

void add(inout History h, float w, uint q) {
  AccumPixel a = h_accum[q];
  h.sum += w * vec4(a.sum.rgb - a.comp.rgb, a.sum.w);
  h.sum_sq += w * a.sum_sq;
  AuxPixel x = h_aux[q];
  h.albedo += w * x.albedo;
  h.normal += w * x.normal;
  h.position += w * x.position;
  h.emission += w * x.emission;
  if ((tc.flags & RFPT_REPROJECT_STATS) != 0u) h.moments += w * h_stats[q].moments;
  if ((tc.flags & RFPT_REPROJECT_DIRECT_ACCUM) != 0u) {
    AccumPixel d = h_direct[q];
    h.d_sum += w * vec4(d.sum.rgb - d.comp.rgb, d.sum.w);
    h.d_sum_sq += w * d.sum_sq;
  }
}

void main() {
  uvec2 pix = gl_GlobalInvocationID.xy;
  if (pix.x >= tc.width || pix.y >= tc.height) return;
  uint index = pix.y * tc.width + pix.x;
  if (mode == RFPT_REPROJECT_MERGE) {
    AuxPixel a = aux[index], add = aux_history[index];
    aux[index].albedo = a.albedo + add.albedo;
    aux[index].normal = a.normal + add.normal;
    aux[index].position = a.position + add.position;
    aux[index].emission = a.emission + add.emission;
    return;
  }
  aux_history[index].albedo = aux_history[index].normal = aux_history[index].position = aux_history[index].emission = vec4(0.0);
  AuxPixel cur = aux[index];
  bool hit = cur.normal.w > 0.5;
  vec3 x = cur.position.xyz;
  // Where this frame saw it from the previous camera: the hit point, or, for the background, the
  // direction through the pixel's centre (at infinity the camera's position does not matter).
  vec2 ndc = (vec2(pix) + 0.5) / vec2(tc.width, tc.height) * 2.0 - 1.0;
  vec3 d = hit ? x - tc.previous.position.xyz : tc.current.forward.xyz + ndc.x * tc.current.right.xyz - ndc.y * tc.current.up.xyz;
  vec2 p;
  if (!project_direction(tc.previous, d, tc.width, tc.height, p)) return;
  Neighbourhood nb = neighbourhood(ivec2(pix));
  float e = luminance(cur.emission.rgb);
  vec2 q = p - 0.5;
  ivec2 q0 = ivec2(floor(q));
  vec2 f = q - vec2(q0);
  History h;
  h.sum = h.sum_sq = h.albedo = h.normal = h.position = h.emission = h.moments = h.d_sum = h.d_sum_sq = vec4(0.0);
  float wsum = 0.0;
  // Bilinear first; where every one of its taps fails (a silhouette pixel whose jittered samples
  // hit two surfaces has a history of neither), SVGF's fallback: the passing pixels of the 3x3
  // around it, equally weighted.
  for (int j = 0; j < 4; ++j) {
    ivec2 t = q0 + ivec2(j & 1, j >> 1);
    float w = ((j & 1) != 0 ? f.x : 1.0 - f.x) * ((j >> 1) != 0 ? f.y : 1.0 - f.y);
    if (w > 0.0 && same_surface(t, nb, hit, x, e)) {
      add(h, w, uint(t.y) * tc.width + uint(t.x));
      wsum += w;
    }
  }
  if (!(wsum > 1e-3)) {
    wsum = 0.0;
    ivec2 c = ivec2(floor(p));
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        ivec2 t = c + ivec2(dx, dy);
        if (same_surface(t, nb, hit, x, e)) {
          add(h, 1.0, uint(t.y) * tc.width + uint(t.x));
          wsum += 1.0;
        }
      }
  }
  if (!(wsum > 1e-3)) return;
  float inv = 1.0 / wsum;
  float count = h.sum.w * inv;
  if (!(count > 0.0)) return;
  // The weights of the taps and of the cap in one factor; the sums stay additive.
  float s = inv * min(1.0, max(tc.max_history - 1.0, 0.0) / count);
  if (!(s > 0.0)) return;
  AccumPixel a = accum[index];
  accum[index].sum = a.sum + s * h.sum;
  accum[index].sum_sq = a.sum_sq + s * h.sum_sq;
  aux_history[index].albedo = s * h.albedo;
  aux_history[index].normal = s * h.normal;
  aux_history[index].position = s * h.position;
  aux_history[index].emission = s * h.emission;
  if ((tc.flags & RFPT_REPROJECT_STATS) != 0u) stats[index].moments += s * h.moments;
  if ((tc.flags & RFPT_REPROJECT_DIRECT_ACCUM) != 0u) {
    AccumPixel dd = direct_accum[index];
    direct_accum[index].sum = dd.sum + s * h.d_sum;
    direct_accum[index].sum_sq = dd.sum_sq + s * h.d_sum_sq;
  }
}
