#ifndef RFPT_BSDF_GLSL
#define RFPT_BSDF_GLSL
// glTF metallic-roughness BSDF with KHR_materials_specular: Lambert diffuse + GGX specular,
// height-correlated Smith masking-shadowing, Schlick Fresnel. Directions are in the local shading
// frame (z = shading normal). eval() returns f * cos(theta_i); sample() draws GGX by visible
// normals (Dupuy & Benyoub 2023) or the cosine lobe, and reports the pdf of the mixture, so
// sample, eval and pdf agree by construction.
#include "common/sampling.glsl"

struct BsdfParams {
  vec3 base_color;
  float metallic;
  float alpha;        // GGX alpha = roughness^2, clamped away from 0
  vec3 specular_color;
  float specular;     // specularFactor
};

const float BSDF_MIN_ALPHA = 1e-3;

BsdfParams make_bsdf(vec3 base_color, float metallic, float roughness, vec3 specular_color, float specular) {
  BsdfParams p;
  p.base_color = clamp(base_color, 0.0, 1.0);
  p.metallic = clamp(metallic, 0.0, 1.0);
  float r = clamp(roughness, 0.0, 1.0);
  p.alpha = max(r * r, BSDF_MIN_ALPHA);
  p.specular_color = max(specular_color, vec3(0.0));
  p.specular = clamp(specular, 0.0, 1.0);
  return p;
}

// Both take local unit vectors and use x^2 + y^2 for sin^2: 1 - cos^2 cancels catastrophically
// in float near the normal, which for small alpha puts percent-level errors into D at its peak.
float ggx_d(vec3 h, float a2) {
  float d = dot(h.xy, h.xy) + h.z * h.z * a2;
  return a2 / (PI * d * d);
}
float smith_lambda(vec3 w, float a2) {
  return 0.5 * (sqrt(1.0 + a2 * dot(w.xy, w.xy) / (w.z * w.z)) - 1.0);
}
vec3 schlick(vec3 f0, float cos_theta) {
  float m = clamp(1.0 - cos_theta, 0.0, 1.0);
  float m2 = m * m;
  return f0 + (1.0 - f0) * (m2 * m2 * m);
}
vec3 dielectric_f0(BsdfParams p) { return min(vec3(0.04) * p.specular_color, vec3(1.0)); }

// Probability of choosing the specular lobe, from the lobes' albedo estimates at this wo.
bool bsdf_is_lambertian(BsdfParams p) { return p.metallic == 0.0 && p.specular == 0.0; }

float specular_probability(BsdfParams p, vec3 wo) {
  if (bsdf_is_lambertian(p)) return 0.0;
  float c = max(wo.z, 0.0);
  vec3 fr = schlick(dielectric_f0(p), c);
  float spec = luminance(mix(p.specular * fr, schlick(p.base_color, c), p.metallic));
  float diff = (1.0 - p.metallic) * (1.0 - p.specular * max3(fr)) * luminance(p.base_color);
  if (spec + diff <= 0.0) return 0.5;
  return clamp(spec / (spec + diff), 0.0, 1.0);
}

vec3 bsdf_eval(BsdfParams p, vec3 wo, vec3 wi) {
  if (wo.z <= 0.0 || wi.z <= 0.0) return vec3(0.0);
  if (bsdf_is_lambertian(p)) return p.base_color * (INV_PI * wi.z);
  vec3 h = normalize(wo + wi);
  float voh = clamp(dot(wo, h), 0.0, 1.0);
  float a2 = p.alpha * p.alpha;
  float d = ggx_d(h, a2);
  float g2 = 1.0 / (1.0 + smith_lambda(wo, a2) + smith_lambda(wi, a2));
  float spec = d * g2 / (4.0 * wo.z * wi.z);
  vec3 fr = schlick(dielectric_f0(p), voh);
  vec3 dielectric = (1.0 - p.specular * max3(fr)) * p.base_color * INV_PI + p.specular * fr * spec;
  vec3 metal = schlick(p.base_color, voh) * spec;
  return mix(dielectric, metal, p.metallic) * wi.z;
}

// Density of the visible-normal reflection: D(h) G1(wo) / (4 wo.z).
float ggx_reflection_pdf(BsdfParams p, vec3 wo, vec3 wi) {
  vec3 h = normalize(wo + wi);
  float a2 = p.alpha * p.alpha;
  float g1 = 1.0 / (1.0 + smith_lambda(wo, a2));
  return ggx_d(h, a2) * g1 / (4.0 * wo.z);
}

// ps = specular_probability(p, wo), passed in where the caller already has it.
float bsdf_pdf_lobes(BsdfParams p, vec3 wo, vec3 wi, float ps) {
  if (wo.z <= 0.0 || wi.z <= 0.0) return 0.0;
  float diffuse = (1.0 - ps) * wi.z * INV_PI;
  return ps > 0.0 ? ps * ggx_reflection_pdf(p, wo, wi) + diffuse : diffuse;
}
float bsdf_pdf(BsdfParams p, vec3 wo, vec3 wi) { return bsdf_pdf_lobes(p, wo, wi, specular_probability(p, wo)); }

vec3 sample_ggx_vndf(vec3 wo, float alpha, vec2 u) {
  vec3 v = normalize(vec3(wo.xy * alpha, wo.z));
  float phi = 2.0 * PI * u.x;
  float z = (1.0 - u.y) * (1.0 + v.z) - v.z;
  float s = sqrt(clamp(1.0 - z * z, 0.0, 1.0));
  vec3 h = vec3(s * cos(phi), s * sin(phi), z) + v;
  return normalize(vec3(h.xy * alpha, max(h.z, 0.0)));
}

struct BsdfSample {
  vec3 wi;
  vec3 weight;  // f * cos / pdf
  float pdf;
  bool valid;
};

BsdfSample bsdf_sample(BsdfParams p, vec3 wo, vec3 u) {
  BsdfSample s;
  s.valid = false;
  s.weight = vec3(0.0);
  s.pdf = 0.0;
  s.wi = vec3(0.0, 0.0, 1.0);
  if (wo.z <= 0.0) return s;
  float ps = specular_probability(p, wo);
  if (u.z < ps) {
    vec3 h = sample_ggx_vndf(wo, p.alpha, u.xy);
    s.wi = reflect(-wo, h);
  } else {
    s.wi = sample_cosine_hemisphere(u.xy);
  }
  if (s.wi.z <= 0.0) return s;
  s.pdf = bsdf_pdf_lobes(p, wo, s.wi, ps);
  if (!(s.pdf > 0.0)) return s;
  s.weight = bsdf_eval(p, wo, s.wi) / s.pdf;
  s.valid = is_finite(s.weight);
  return s;
}
#endif
