#ifndef RFPT_LIGHTS_GLSL
#define RFPT_LIGHTS_GLSL
// Every light a scene can have, sampled by next-event estimation: emissive triangles (chosen by
// power), KHR_lights_punctual lights (delta lights: NEE only) and an equirectangular environment
// (importance-sampled by luminance x sin(theta), MIS with BSDF sampling). One choice among the
// three kinds, in proportion to their estimated power (LightInfo.category_cdf), precedes the
// choice within a kind. Conventions: notes/environment-and-materials-design.md.
#include "common/bsdf.glsl"
#include "common/offset_ray.glsl"
#include "common/scene.glsl"

layout(std430, set = 0, binding = RFPT_BINDING_LIGHT_INFO) readonly buffer LightInfoBuffer { LightInfo light_info; };
layout(std430, set = 0, binding = RFPT_BINDING_PUNCTUAL_LIGHTS) readonly buffer PunctualLightBuffer { PunctualLight punctual_lights[]; };
layout(std430, set = 0, binding = RFPT_BINDING_ENV_TEXELS) readonly buffer EnvTexelBuffer { vec4 env_texels[]; };
layout(std430, set = 0, binding = RFPT_BINDING_ENV_CDF) readonly buffer EnvCdfBuffer { float env_cdf[]; };

const float ONE_MINUS_EPSILON = 0.99999994;

// Probabilities of choosing each kind of light.
float triangle_light_probability() { return light_info.category_cdf.x; }
float punctual_light_probability() { return light_info.category_cdf.y - light_info.category_cdf.x; }
float environment_light_probability() { return light_info.category_cdf.z - light_info.category_cdf.y; }

bool has_environment() { return has_feature(RFPT_FEATURE_ENVIRONMENT) && light_info.env_width > 0u; }

// The largest i in [0, n) with cdf[base + i] <= u, for a CDF with cdf[base] = 0, cdf[base + n] = 1:
// empty bins (equal neighbours) are never returned for u in [0, 1).
uint env_cdf_search(uint base, uint n, float u) {
  uint lo = 0u, hi = n - 1u;
  while (lo < hi) {
    uint mid = (lo + hi + 1u) >> 1u;
    if (env_cdf[base + mid] <= u) lo = mid; else hi = mid - 1u;
  }
  return lo;
}

// Rotation about +Y by the environment's angle (sign +1: environment to world, -1: world to environment).
vec3 env_rotate(vec3 d, float sign) {
  float c = light_info.env_rotation.x, s = sign * light_info.env_rotation.y;
  return vec3(c * d.x + s * d.z, d.y, -s * d.x + c * d.z);
}

// Texel index of a world direction, and sin(theta) of the direction in the environment's frame.
uint env_texel(vec3 world_dir, out float sin_theta) {
  vec3 v = env_rotate(world_dir, -1.0);
  float u = atan(v.x, -v.z) * (0.5 * INV_PI);
  u -= floor(u);
  float cos_theta = clamp(v.y, -1.0, 1.0);
  sin_theta = sqrt(max(0.0, 1.0 - cos_theta * cos_theta));
  float t = acos(cos_theta) * INV_PI;
  uint w = light_info.env_width, h = light_info.env_height;
  uint x = min(uint(u * float(w)), w - 1u), y = min(uint(t * float(h)), h - 1u);
  return y * w + x;
}

vec3 environment_radiance(vec3 world_dir) {
  if (!has_environment()) return vec3(0.0);
  float sin_theta;
  return env_texels[env_texel(world_dir, sin_theta)].rgb * light_info.env_tint.rgb;
}

// Solid-angle density of environment NEE toward world_dir, including the choice of the environment.
float environment_pdf(vec3 world_dir) {
  if (!has_environment()) return 0.0;
  float sin_theta;
  uint i = env_texel(world_dir, sin_theta);
  if (!(sin_theta > 0.0)) return 0.0;
  float texels = float(light_info.env_width) * float(light_info.env_height);
  return environment_light_probability() * env_texels[i].w * texels / (2.0 * PI * PI * sin_theta);
}

// Radiance along a sampled direction; pdf includes the choice of the environment.
vec3 sample_environment(vec2 u, out vec3 wi, out float pdf) {
  uint w = light_info.env_width, h = light_info.env_height;
  uint y = env_cdf_search(0u, h, u.y);
  float c0 = env_cdf[y], c1 = env_cdf[y + 1u];
  float fy = (float(y) + clamp((u.y - c0) / max(c1 - c0, 1e-30), 0.0, ONE_MINUS_EPSILON)) / float(h);
  uint base = h + 1u + y * (w + 1u);
  uint x = env_cdf_search(base, w, u.x);
  float d0 = env_cdf[base + x], d1 = env_cdf[base + x + 1u];
  float fx = (float(x) + clamp((u.x - d0) / max(d1 - d0, 1e-30), 0.0, ONE_MINUS_EPSILON)) / float(w);
  float theta = PI * fy, phi = 2.0 * PI * fx;
  float sin_theta = sin(theta);
  wi = env_rotate(vec3(sin_theta * sin(phi), cos(theta), -sin_theta * cos(phi)), 1.0);
  vec4 texel = env_texels[y * w + x];
  pdf = sin_theta > 0.0 ? environment_light_probability() * texel.w * float(w) * float(h) / (2.0 * PI * PI * sin_theta) : 0.0;
  return texel.rgb * light_info.env_tint.rgb;
}

// Density of triangle-light NEE at `to` on emitter `emitter`, seen from `from` (solid angle),
// including the choice of the triangles as a kind.
float light_pdf(uint emitter, vec3 from, vec3 to, vec3 light_ng) {
  EmissiveTriangle e = scene_emitter(emitter);
  float area = e.p0.w;
  float pmf = e.p1.w * triangle_light_probability();
  if (!(area > 0.0) || !(pmf > 0.0)) return 0.0;
  vec3 d = to - from;
  float dist2 = dot(d, d);
  float c = abs(dot(normalize(d), light_ng));
  if (!(c > 0.0)) return 0.0;
  return pmf / area * dist2 / c;
}

// The BSDF (times the cosine) toward a light direction wi. Directions below the geometric surface
// get nothing.
vec3 shade_light(SurfaceHit h, vec3 wo_l, BsdfParams bp, vec3 t, vec3 b, vec3 wi) {
  if (dot(wi, h.ng) <= 0.0) return vec3(0.0);
  return bsdf_eval(bp, wo_l, vec3(dot(wi, t), dot(wi, b), dot(wi, h.ns)));
}

// One NEE sample: direction wi, lp = the incident radiance over the light's density with the
// visibility and the MIS weight applied, and f = this surface's BSDF times cosine toward wi. The
// estimate is f * lp. lp alone is a radiance sample other pixels can shade with their own BSDF
// (--rf-direct): its MIS weight pairs it with this pixel's own BSDF sample, so the pair estimates
// the direct light at this point for any receiver's BSDF.
// The sample does not trace its shadow ray (sampling and visibility stay apart, so the caller
// decides when to trace it): lp is the unoccluded value, and shadow_tmax > 0 asks the caller to
// trace shadow_o + t shadow_d, 0 <= t <= shadow_tmax, and to zero lp where it is blocked.
struct LightSample {
  vec3 wi;
  vec3 lp;
  vec3 f;
  bool delta;  // a punctual light: its NEE is exact but for visibility, nothing to share
  vec3 shadow_o;
  vec3 shadow_d;
  float shadow_tmax;  // 0: no shadow ray to trace
};
LightSample no_light() { return LightSample(vec3(0.0), vec3(0.0), vec3(0.0), false, vec3(0.0), vec3(0.0), 0.0); }

// The shadow ray between two offset points (none where they coincide: nothing can block it).
void shadow_ray_between(inout LightSample ls, vec3 from, vec3 to) {
  vec3 d = to - from;
  float len = length(d);
  if (!(len > 0.0)) return;
  ls.shadow_o = from;
  ls.shadow_d = d / len;
  ls.shadow_tmax = len;
}
// A shadow ray of length tmax (1e30: to infinity) from an offset origin.
void shadow_ray_along(inout LightSample ls, vec3 from, vec3 dir, float tmax) {
  ls.shadow_o = from;
  ls.shadow_d = dir;
  ls.shadow_tmax = tmax;
}
// Whether a shadow ray is worth tracing: where this surface's BSDF is zero its own estimate is, but a
// radiance sample (keep_record) still lights receivers whose BSDF is not; below the geometric
// surface (shade_light's zero) it is dropped either way, a bias that vanishes with the kernel.
bool worth_tracing(vec3 f, vec3 wi, SurfaceHit h, bool keep_record) { return max3(f) > 0.0 || (keep_record && dot(wi, h.ng) > 0.0); }

LightSample sample_triangle_light(SurfaceHit h, vec3 wo_l, BsdfParams bp, vec3 t, vec3 b, uint emitter_count, vec2 u, bool keep_record) {
  uint lo = 0u, hi = emitter_count - 1u;
  while (lo < hi) {
    uint mid = (lo + hi) >> 1u;
    if (scene_emitter(mid).p2.w <= u.x) lo = mid + 1u; else hi = mid;
  }
  EmissiveTriangle e = scene_emitter(lo);
  if (!(e.p1.w > 0.0) || !(e.p0.w > 0.0)) return no_light();
  float cdf_hi = e.p2.w, cdf_lo = cdf_hi - e.p1.w;
  float ux = clamp((u.x - cdf_lo) / e.p1.w, 0.0, ONE_MINUS_EPSILON);
  vec2 bb = sample_triangle(vec2(ux, u.y));
  vec3 lpos = e.p0.xyz * (1.0 - bb.x - bb.y) + e.p1.xyz * bb.x + e.p2.xyz * bb.y;
  vec3 ln = cross(e.p1.xyz - e.p0.xyz, e.p2.xyz - e.p0.xyz) * e.uv2.w;
  float ll = length(ln);
  if (!(ll > 0.0) || isinf(ll)) return no_light();
  ln /= ll;
  vec3 d = lpos - h.p;
  float dist2 = dot(d, d);
  if (!(dist2 > 0.0)) return no_light();
  vec3 wi = d * inversesqrt(dist2);
  float cos_l = -dot(wi, ln);
  Material m = scene_material(floatBitsToUint(e.uv2.z));
  if (cos_l <= 0.0 && m.double_sided == 0u) return no_light();
  cos_l = abs(cos_l);
  if (!(cos_l > 0.0)) return no_light();
  LightSample ls = no_light();
  ls.wi = wi;
  ls.f = shade_light(h, wo_l, bp, t, b, wi);
  if (!worth_tracing(ls.f, wi, h, keep_record)) return ls;
  vec2 uv = e.uv01.xy * (1.0 - bb.x - bb.y) + e.uv01.zw * bb.x + e.uv2.xy * bb.y;
  vec3 le = m.emission.rgb * sample_texture(m.emissive_tex, uv).rgb;
  float pdf_l = e.p1.w * triangle_light_probability() / e.p0.w * dist2 / cos_l;
  float w = power_heuristic(pdf_l, bsdf_pdf(bp, wo_l, vec3(dot(wi, t), dot(wi, b), dot(wi, h.ns))));
  ls.lp = le * (w / pdf_l);
  shadow_ray_between(ls, offset_ray(h.p, h.ng), offset_ray(lpos, dot(ln, wi) < 0.0 ? ln : -ln));
  return ls;
}

// KHR_lights_punctual: the spec's spot falloff and its recommended range window.
// Never a shared record (--rf-direct keeps punctual samples per pixel: path.glsl), so the shadow ray
// is asked for only where this surface's BSDF is not zero.
LightSample sample_punctual_light(SurfaceHit h, vec3 wo_l, BsdfParams bp, vec3 t, vec3 b, float u) {
  uint n = light_info.punctual_count;
  uint lo = 0u, hi = n - 1u;
  while (lo < hi) {
    uint mid = (lo + hi) >> 1u;
    if (punctual_lights[mid].cone.z <= u) lo = mid + 1u; else hi = mid;
  }
  PunctualLight l = punctual_lights[lo];
  float pmf = l.intensity.w * punctual_light_probability();
  if (!(pmf > 0.0)) return no_light();
  uint type = uint(l.direction_type.w);
  LightSample ls = no_light();
  ls.delta = true;
  vec3 from = offset_ray(h.p, h.ng);
  vec3 wi, li = l.intensity.rgb;
  float dist;
  if (type == RFPT_LIGHT_DIRECTIONAL) {
    wi = -l.direction_type.xyz;
    dist = 1e30;
  } else {
    // Direction and distance from the surface point itself: with the light closer to the
    // surface than a few ray offsets, the offset origin would get the cosine wrong.
    vec3 d = l.position_range.xyz - h.p;
    float dist2 = dot(d, d);
    if (!(dist2 > 0.0)) return no_light();
    dist = sqrt(dist2);
    wi = d / dist;
    li /= dist2;
    float range = l.position_range.w;
    if (range > 0.0) {
      float q = dist / range;
      q *= q;
      float window = clamp(1.0 - q * q, 0.0, 1.0);
      li *= window * window;
    }
    if (type == RFPT_LIGHT_SPOT) {
      float cd = dot(l.direction_type.xyz, -wi);
      // The spec's sample code floors the denominator at 1e-3, which for a narrow band (inner =
      // outer - 0.001 rad at 30 degrees spans 5e-4 in cos) moves the edge inward; the floor here
      // only keeps inner == outer (a hard edge) from dividing by zero.
      float s = clamp((cd - l.cone.x) / max(l.cone.y - l.cone.x, 1e-9), 0.0, 1.0);
      li *= s * s;
    }
  }
  ls.wi = wi;
  if (max3(li) <= 0.0) return ls;
  ls.f = shade_light(h, wo_l, bp, t, b, wi);
  if (max3(ls.f) <= 0.0) return ls;
  ls.lp = li / pmf;
  shadow_ray_along(ls, from, wi, dist);
  return ls;
}

LightSample sample_environment_light(SurfaceHit h, vec3 wo_l, BsdfParams bp, vec3 t, vec3 b, vec2 u, bool keep_record) {
  LightSample ls = no_light();
  float pdf;
  vec3 le = sample_environment(u, ls.wi, pdf);
  vec3 wi = ls.wi;
  if (!(pdf > 0.0) || max3(le) <= 0.0) return ls;
  ls.f = shade_light(h, wo_l, bp, t, b, wi);
  if (!worth_tracing(ls.f, wi, h, keep_record)) return ls;
  float w = power_heuristic(pdf, bsdf_pdf(bp, wo_l, vec3(dot(wi, t), dot(wi, b), dot(wi, h.ns))));
  ls.lp = le * (w / pdf);
  shadow_ray_along(ls, offset_ray(h.p, h.ng), wi, 1e30);
  return ls;
}

// NEE at a surface point: one light of any kind. u is one 2D point: u.x picks the kind and then,
// rescaled within the kind's share, the light within it, so a stratified u stays stratified.
// keep_record: the sample is also a radiance sample for other pixels (see LightSample).
LightSample sample_direct(SurfaceHit h, vec3 wo_l, BsdfParams bp, vec3 t, vec3 b, uint emitter_count, vec2 u, bool keep_record) {
  vec4 cdf = light_info.category_cdf;
  if (!(cdf.z > 0.0)) return no_light();
  if (u.x < cdf.x) {
    if (!has_feature(RFPT_FEATURE_EMISSIVE) || emitter_count == 0u) return no_light();
    u.x = min(u.x / cdf.x, ONE_MINUS_EPSILON);
    return sample_triangle_light(h, wo_l, bp, t, b, emitter_count, u, keep_record);
  }
  if (u.x < cdf.y) {
    if (!has_feature(RFPT_FEATURE_PUNCTUAL) || light_info.punctual_count == 0u) return no_light();
    return sample_punctual_light(h, wo_l, bp, t, b, min((u.x - cdf.x) / (cdf.y - cdf.x), ONE_MINUS_EPSILON));
  }
  if (!has_environment()) return no_light();
  u.x = min((u.x - cdf.y) / (cdf.z - cdf.y), ONE_MINUS_EPSILON);
  return sample_environment_light(h, wo_l, bp, t, b, u, keep_record);
}
#endif
