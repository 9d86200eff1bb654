#ifndef RFPT_BSDF_GLSL
#define RFPT_BSDF_GLSL
// The glTF 2.0 BSDF (Appendix B) with KHR_materials_specular, _ior and _transmission:
//   metal      = schlick(baseColor, VdotH) * specular_brdf(alpha)
//   dielectric = fresnel_mix(ior, base = mix(diffuse_brdf, specular_btdf(alpha) * baseColor, transmission),
//                            layer = specular_brdf(alpha), weight = specularFactor)
//              = (1 - specular * max3(F)) * base + specular * F * layer
//   f          = mix(dielectric, metal, metallic)
// with alpha = roughness^2, GGX D and height-correlated Smith G2 = 1 / (1 + Lambda(wo) + Lambda(wi))
// (V = G2 / (4 |n.l| |n.v|)). Directions are in the local shading frame (z = shading normal) and
// wo is always on the +z side: the path tracer turns the frame to the side the ray arrived from,
// and eta (the index of wi's side of the interface over wo's side) says which side that is.
//
// Fresnel: a material without transmission keeps Schlick's approximation, as the glTF spec
// writes it: F0 = min(((ior-1)/(ior+1))^2 * specularColor, 1), F90 = 1. A transmissive one
// (transmission > 0) uses the exact unpolarised dielectric Fresnel F_d(cos, eta), so total
// internal reflection is exact and a colourless one agrees with Mitsuba's dielectric and
// roughdielectric; KHR_materials_specular's specularColor rescales it keeping its shape:
//   F = F0' + (1 - F0') (F_d - F0) / (1 - F0),  F0 = ((eta-1)/(eta+1))^2,  F0' = min(F0 * specularColor, 1)
// (F = F_d for specularColor = 1, F = 1 under total internal reflection).
//
// Transmission: a closed volume (KHR_materials_volume thickness > 0) refracts by Walter et al.
// 2007 in radiance form, f_t = (1-F) |wi.h||wo.h| D G2 / (|wi.z| wo.z (wo.h + eta wi.h)^2), which
// carries the 1/eta^2 radiance scaling (as Mitsuba's radiance mode). Thin-walled (thickness 0):
// the transmitted direction is the reflected one mirrored through the surface plane, no bending,
// no scaling, f_t = (1-F) D G2 / (4 wo.z |wi.z|) at that mirrored direction (the spec's
// specular_btdf). eta within BSDF_MATCHED_ETA of 1 makes a volume's interface vanish: F = 0 and
// the transmission goes straight through as a delta lobe, whatever the roughness (this also
// avoids the 0/0 of the refraction half vector). For a thin wall with ior 1, F = 0 and the
// roughness still spreads the transmission, as the spec's thin-walled lobe does.
//
// Smooth surfaces (alpha < BSDF_DELTA_ALPHA, roughness < 0.01) have delta reflection and
// transmission lobes: eval() and pdf() leave them out (their value is 0 at every direction one
// could pass), sample() returns their weight with BsdfSample.delta set and pdf = the discrete
// probability of the lobe, and the caller skips MIS for that bounce (and NEE, if the whole BSDF
// is delta). eval() returns f * |cos theta_i|; sample() draws GGX by visible normals (Dupuy &
// Benyoub 2023), chooses reflection or transmission at the sampled microfacet in proportion to
// their weights (so under total internal reflection it always reflects), or the cosine lobe, and
// reports the pdf of the mixture, so sample, eval and pdf agree by construction.
#include "common/sampling.glsl"

struct BsdfParams {
  vec3 base_color;
  float metallic;
  float alpha;        // GGX alpha = roughness^2, at least BSDF_DELTA_ALPHA
  vec3 specular_color;
  float specular;     // specularFactor
  float transmission; // transmissionFactor (times the texture), 0 = opaque
  float eta;          // ior of wi's side / ior of wo's side (volume); ior (thin-walled)
  bool thin;          // thin-walled: transmission without bending or radiance scaling
  bool exact_fresnel; // transmissive: exact dielectric Fresnel
  bool delta;         // smooth: delta reflection and transmission lobes
  bool matched;       // eta ~ 1: the dielectric interface reflects nothing
};

const float BSDF_DELTA_ALPHA = 1e-4;   // roughness 0.01
const float BSDF_MATCHED_ETA = 1e-3;

// ior: KHR_materials_ior (>= 1); thin: no volume behind the surface; back_face: wo lies inside
// the volume (the ray arrived on the back face), so eta = 1 / ior.
BsdfParams make_bsdf_full(vec3 base_color, float metallic, float roughness, vec3 specular_color, float specular, float ior,
                          float transmission, bool thin, bool back_face) {
  BsdfParams p;
  p.base_color = clamp(base_color, 0.0, 1.0);
  p.metallic = clamp(metallic, 0.0, 1.0);
  float r = clamp(roughness, 0.0, 1.0);
  p.delta = r * r < BSDF_DELTA_ALPHA;
  p.alpha = max(r * r, BSDF_DELTA_ALPHA);
  p.specular_color = max(specular_color, vec3(0.0));
  p.specular = clamp(specular, 0.0, 1.0);
  p.transmission = clamp(transmission, 0.0, 1.0);
  float n = clamp(ior, 1.0, 100.0);  // NaN -> 1 as well
  p.thin = thin;
  p.eta = (thin || !back_face) ? n : 1.0 / n;
  p.exact_fresnel = p.transmission > 0.0;
  p.matched = abs(p.eta - 1.0) < BSDF_MATCHED_ETA;
  return p;
}
// An opaque material of ior 1.5 (the glTF default).
BsdfParams make_bsdf(vec3 base_color, float metallic, float roughness, vec3 specular_color, float specular) {
  return make_bsdf_full(base_color, metallic, roughness, specular_color, specular, 1.5, 0.0, true, false);
}

// The interface of a hit, one float for GBufferMaterial.wo.w: eta (negative when thin-walled)
// with transmission * 255 in its low 8 mantissa bits (eta keeps 15 bits, 3e-5 relative). Always a
// normal float, so no store or texel fetch can flush or canonicalise it. 0 (a record written
// without it) decodes to the glTF default: opaque, ior 1.5.
float pack_interface(BsdfParams p) {
  uint bits = floatBitsToUint(p.thin ? -p.eta : p.eta) & ~0xffu;
  return uintBitsToFloat(bits | uint(round(p.transmission * 255.0)));
}
BsdfParams make_bsdf_packed(vec3 base_color, float metallic, float roughness, vec3 specular_color, float specular, float iface) {
  if (iface == 0.0) return make_bsdf(base_color, metallic, roughness, specular_color, specular);
  uint bits = floatBitsToUint(iface);
  float eta = abs(uintBitsToFloat(bits & ~0xffu));
  float transmission = float(bits & 0xffu) / 255.0;
  bool back = eta < 1.0;
  return make_bsdf_full(base_color, metallic, roughness, specular_color, specular, back ? 1.0 / eta : eta, transmission, iface < 0.0, back);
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
// Unpolarised Fresnel reflectance of a dielectric interface; c = cosine on the incident side
// (>= 0), eta = ior of the far side / ior of the incident side.
float fresnel_dielectric(float c, float eta) {
  c = clamp(c, 0.0, 1.0);
  float s2t = (1.0 - c * c) / (eta * eta);
  if (s2t >= 1.0) return 1.0;  // total internal reflection
  float ct = sqrt(1.0 - s2t);
  float rs = (c - eta * ct) / (c + eta * ct);
  float rp = (eta * c - ct) / (eta * c + ct);
  return 0.5 * (rs * rs + rp * rp);
}
// The same from both cosines of a refraction pair (c on the incident side, ct = |wi.h| on the
// far side): near the critical angle ct = sqrt(1 - sin^2) loses most of its digits in float,
// while the pair's own ct is exact to rounding.
float fresnel_dielectric_pair(float c, float ct, float eta) {
  float rs = (c - eta * ct) / (c + eta * ct);
  float rp = (eta * c - ct) / (eta * c + ct);
  return 0.5 * (rs * rs + rp * rp);
}
float dielectric_f0_scalar(BsdfParams p) {
  float r = (p.eta - 1.0) / (p.eta + 1.0);
  return r * r;
}
vec3 dielectric_f0(BsdfParams p) { return min(vec3(dielectric_f0_scalar(p)) * p.specular_color, vec3(1.0)); }
// The exact Fresnel fe rescaled by KHR_materials_specular's specularColor (F0 -> F0c).
vec3 fresnel_tint(BsdfParams p, vec3 f0c, float fe) {
  float f0 = dielectric_f0_scalar(p);
  float shape = clamp((fe - f0) / (1.0 - f0), 0.0, 1.0);
  return clamp(f0c + (1.0 - f0c) * shape, 0.0, 1.0);
}
// The dielectric layer's Fresnel at the microfacet cosine c = wo.h.
vec3 dielectric_fresnel(BsdfParams p, float c) {
  vec3 f0c = dielectric_f0(p);
  if (!p.exact_fresnel) return schlick(f0c, c);
  if (p.matched) return vec3(0.0);
  return fresnel_tint(p, f0c, fresnel_dielectric(c, p.eta));
}
// A transmissive dielectric's Fresnel for a refraction pair (c = wo.h, ct = |wi.h|).
vec3 dielectric_fresnel_refraction(BsdfParams p, float c, float ct) {
  if (p.matched) return vec3(0.0);
  return fresnel_tint(p, dielectric_f0(p), fresnel_dielectric_pair(c, ct, p.eta));
}

bool bsdf_is_lambertian(BsdfParams p) { return p.metallic == 0.0 && p.specular == 0.0 && p.transmission == 0.0; }
bool bsdf_has_transmission(BsdfParams p) { return p.transmission > 0.0 && p.metallic < 1.0; }
// Every lobe is a delta (NEE and MIS are pointless): smooth, and no diffuse part.
bool bsdf_is_delta(BsdfParams p) { return p.delta && (p.metallic == 1.0 || p.transmission == 1.0); }
// The volume's transmission is a straight delta lobe (an index-matched interface).
bool bsdf_straight_transmission(BsdfParams p) { return p.matched && !p.thin; }

// Weights of the microfacet lobes at microfacet cosine c: reflection (dielectric layer + metal)
// and transmission, as luminances.
void microfacet_weights_f(BsdfParams p, float c, vec3 f, out float refl, out float trans) {
  refl = (1.0 - p.metallic) * p.specular * luminance(f) + p.metallic * luminance(schlick(p.base_color, c));
  trans = bsdf_has_transmission(p) ? (1.0 - p.metallic) * (1.0 - p.specular * max3(f)) * p.transmission * luminance(p.base_color) : 0.0;
}
float reflect_probability_f(BsdfParams p, float c, vec3 f) {
  float r, t;
  microfacet_weights_f(p, c, f, r, t);
  return r + t > 0.0 ? r / (r + t) : 1.0;
}
// Probability of reflecting rather than transmitting at microfacet h. A delta or straight
// transmission lobe has no microfacet of its own: then the choice is made at the normal.
float reflect_probability(BsdfParams p, vec3 wo, vec3 h) {
  float c = (p.delta || bsdf_straight_transmission(p)) ? wo.z : dot(wo, h);
  return reflect_probability_f(p, c, dielectric_fresnel(p, c));
}

// Probability of the microfacet lobes (reflection and transmission) against the diffuse lobe,
// from the lobes' albedo estimates at this wo.
float specular_probability(BsdfParams p, vec3 wo) {
  if (bsdf_is_lambertian(p)) return 0.0;
  float c = max(wo.z, 0.0);
  vec3 fr = dielectric_fresnel(p, c);
  float spec = luminance(mix(p.specular * fr, schlick(p.base_color, c), p.metallic));
  float base = (1.0 - p.metallic) * (1.0 - p.specular * max3(fr)) * luminance(p.base_color);
  float trans = bsdf_has_transmission(p) ? base * p.transmission : 0.0;
  float diff = base - trans;
  if (spec + trans + diff <= 0.0) return 0.5;
  return clamp((spec + trans) / (spec + trans + diff), 0.0, 1.0);
}

// Generalised half vector of a refraction (wo.z > 0 > wi.z), on wo's side; false when the pair
// cannot refract through one microfacet (back-facing microfacet).
bool refraction_half(BsdfParams p, vec3 wo, vec3 wi, out vec3 h) {
  h = wo + p.eta * wi;
  float l2 = dot(h, h);
  if (!(l2 > 0.0)) return false;
  h *= inversesqrt(l2);
  if (h.z < 0.0) h = -h;
  return dot(wo, h) > 0.0 && dot(wi, h) < 0.0 && h.z > 0.0;
}

vec3 bsdf_eval(BsdfParams p, vec3 wo, vec3 wi) {
  if (!(wo.z > 0.0) || wi.z == 0.0) return vec3(0.0);
  float a2 = p.alpha * p.alpha;
  if (wi.z > 0.0) {
    if (bsdf_is_lambertian(p)) return p.base_color * (INV_PI * wi.z);
    vec3 h = normalize(wo + wi);
    float voh = clamp(dot(wo, h), 0.0, 1.0);
    vec3 fr = dielectric_fresnel(p, voh);
    vec3 f = (1.0 - p.metallic) * (1.0 - p.specular * max3(fr)) * (1.0 - p.transmission) * p.base_color * INV_PI;
    if (!p.delta) {
      float spec = ggx_d(h, a2) / ((1.0 + smith_lambda(wo, a2) + smith_lambda(wi, a2)) * 4.0 * wo.z * wi.z);
      f += ((1.0 - p.metallic) * p.specular * fr + p.metallic * schlick(p.base_color, voh)) * spec;
    }
    return f * wi.z;
  }
  if (!bsdf_has_transmission(p) || p.delta || bsdf_straight_transmission(p)) return vec3(0.0);
  vec3 tint = (1.0 - p.metallic) * p.transmission * p.base_color;
  float g2 = 1.0 / (1.0 + smith_lambda(wo, a2) + smith_lambda(wi, a2));
  if (p.thin) {
    vec3 wr = vec3(wi.xy, -wi.z);
    vec3 h = normalize(wo + wr);
    vec3 fr = dielectric_fresnel(p, clamp(dot(wo, h), 0.0, 1.0));
    return tint * (1.0 - p.specular * max3(fr)) * (ggx_d(h, a2) * g2 / (4.0 * wo.z));
  }
  vec3 h;
  if (!refraction_half(p, wo, wi, h)) return vec3(0.0);
  float woh = dot(wo, h), wih = dot(wi, h);
  float denom = woh + p.eta * wih;
  vec3 fr = dielectric_fresnel_refraction(p, woh, -wih);
  return tint * (1.0 - p.specular * max3(fr)) * (abs(wih) * woh * ggx_d(h, a2) * g2 / (wo.z * denom * denom));
}

// Density of the visible-normal reflection: D(h) G1(wo) / (4 wo.z).
float ggx_reflection_pdf(BsdfParams p, vec3 wo, vec3 wi) {
  vec3 h = normalize(wo + wi);
  float a2 = p.alpha * p.alpha;
  float g1 = 1.0 / (1.0 + smith_lambda(wo, a2));
  return ggx_d(h, a2) * g1 / (4.0 * wo.z);
}

// ps = specular_probability(p, wo), passed in where the caller already has it. Delta lobes have
// no density and are left out.
float bsdf_pdf_lobes(BsdfParams p, vec3 wo, vec3 wi, float ps) {
  if (!(wo.z > 0.0) || wi.z == 0.0) return 0.0;
  if (wi.z > 0.0) {
    float diffuse = (1.0 - ps) * wi.z * INV_PI;
    if (!(ps > 0.0) || p.delta) return diffuse;
    return ps * reflect_probability(p, wo, normalize(wo + wi)) * ggx_reflection_pdf(p, wo, wi) + diffuse;
  }
  if (!bsdf_has_transmission(p) || p.delta || bsdf_straight_transmission(p) || !(ps > 0.0)) return 0.0;
  float a2 = p.alpha * p.alpha;
  float g1 = 1.0 / (1.0 + smith_lambda(wo, a2));
  if (p.thin) {
    vec3 wr = vec3(wi.xy, -wi.z);
    vec3 h = normalize(wo + wr);
    return ps * (1.0 - reflect_probability(p, wo, h)) * ggx_d(h, a2) * g1 / (4.0 * wo.z);
  }
  vec3 h;
  if (!refraction_half(p, wo, wi, h)) return 0.0;
  float woh = dot(wo, h), wih = dot(wi, h);
  float denom = woh + p.eta * wih;
  // Visible normals g1 (wo.h) D / wo.z times the Jacobian eta^2 |wi.h| / denom^2.
  float pr = reflect_probability_f(p, woh, dielectric_fresnel_refraction(p, woh, -wih));
  return ps * (1.0 - pr) * g1 * woh * ggx_d(h, a2) / wo.z * (p.eta * p.eta * abs(wih) / (denom * denom));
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
  vec3 weight;       // f * cos / pdf
  float pdf;         // density, or for a delta lobe the probability of choosing it
  bool valid;
  bool delta;        // a delta lobe: no MIS for this bounce
  bool transmitted;  // wi lies on the far side of the surface (wi.z < 0)
};

BsdfSample bsdf_sample(BsdfParams p, vec3 wo, vec3 u) {
  BsdfSample s;
  s.valid = false;
  s.delta = false;
  s.transmitted = false;
  s.weight = vec3(0.0);
  s.pdf = 0.0;
  s.wi = vec3(0.0, 0.0, 1.0);
  if (!(wo.z > 0.0)) return s;
  float ps = specular_probability(p, wo);
  if (u.z < ps) {
    float uz = u.z / ps;  // reused, rescaled, for the reflection / transmission choice
    vec3 h = p.delta ? vec3(0.0, 0.0, 1.0) : sample_ggx_vndf(wo, p.alpha, u.xy);
    float pr = reflect_probability(p, wo, h);
    bool refl = uz < pr;
    if (refl) {
      s.wi = reflect(-wo, h);
      s.delta = p.delta;
      if (!(s.wi.z > 0.0)) return s;
    } else {
      s.transmitted = true;
      if (bsdf_straight_transmission(p)) {
        s.wi = -wo;
        s.delta = true;
      } else if (p.thin) {
        vec3 wr = reflect(-wo, h);
        s.wi = vec3(wr.xy, -wr.z);
        s.delta = p.delta;
      } else {
        s.wi = refract(-wo, h, 1.0 / p.eta);
        s.delta = p.delta;
      }
      if (!(s.wi.z < 0.0)) return s;
    }
    if (s.delta) {
      // The chosen delta lobe's weight over its probability, at the normal.
      vec3 fr = dielectric_fresnel(p, wo.z);
      vec3 w;
      float prob;
      if (refl) {
        w = (1.0 - p.metallic) * p.specular * fr + p.metallic * schlick(p.base_color, wo.z);
        prob = ps * pr;
      } else {
        float scale = (p.thin || bsdf_straight_transmission(p)) ? 1.0 : 1.0 / (p.eta * p.eta);
        w = (1.0 - p.metallic) * (1.0 - p.specular * max3(fr)) * p.transmission * p.base_color * scale;
        prob = ps * (1.0 - pr);
      }
      if (!(prob > 0.0)) return s;
      s.pdf = prob;
      s.weight = w / prob;
      s.valid = is_finite(s.weight) && max3(w) > 0.0;
      return s;
    }
  } else {
    s.wi = sample_cosine_hemisphere(u.xy);
    if (!(s.wi.z > 0.0)) return s;
  }
  s.pdf = bsdf_pdf_lobes(p, wo, s.wi, ps);
  if (!(s.pdf > 0.0)) return s;
  s.weight = bsdf_eval(p, wo, s.wi) / s.pdf;
  s.valid = is_finite(s.weight);
  return s;
}
#endif
