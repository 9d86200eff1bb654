#version 460
// Test-only: exposes bsdf_sample / bsdf_eval / bsdf_pdf from common/bsdf.glsl to the chi-square
// and consistency tests, so they test the shader code the path tracer runs.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"
#include "common/random.glsl"
#include "common/bsdf.glsl"

layout(local_size_x = RFPT_TEST_WORKGROUP) in;
layout(push_constant) uniform Push { BsdfTestConstants pc; };
layout(std430, binding = RFPT_TEST_BINDING_OUT) writeonly buffer Out { BsdfTestRecord records[]; };
layout(std430, binding = RFPT_TEST_BINDING_IN) readonly buffer In { vec4 directions[]; };

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= pc.count) return;
  BsdfParams p = pc.ior == 0.0
      ? make_bsdf(pc.base_color.rgb, pc.metallic, pc.roughness, pc.specular.rgb, pc.specular.w)
      : make_bsdf_full(pc.base_color.rgb, pc.metallic, pc.roughness, pc.specular.rgb, pc.specular.w, pc.ior, pc.transmission,
                       (pc.flags & RFPT_BSDF_TEST_THIN) != 0u, (pc.flags & RFPT_BSDF_TEST_BACK_FACE) != 0u);
  vec3 wo = normalize(pc.wo.xyz);
  BsdfTestRecord r;
  if (pc.mode == 0u) {
    uint rng = rng_seed(i, 0u, pc.seed);
    BsdfSample s = bsdf_sample(p, wo, vec3(rng_next2(rng), rng_next(rng)));
    r.wi_pdf = vec4(s.wi, s.pdf);
    r.weight_pdf = vec4(s.weight, s.valid ? bsdf_pdf(p, wo, s.wi) : 0.0);
    // w: 0 invalid, 1 valid, 2 valid delta lobe (its pdf is a probability, eval and pdf are 0)
    r.f_eval = vec4(s.valid ? bsdf_eval(p, wo, s.wi) : vec3(0.0), s.valid ? (s.delta ? 2.0 : 1.0) : 0.0);
  } else {
    vec3 wi = directions[i].xyz;
    r.wi_pdf = vec4(wi, bsdf_pdf(p, wo, wi));
    r.weight_pdf = vec4(0.0);
    r.f_eval = vec4(bsdf_eval(p, wo, wi), 1.0);
  }
  records[i].wi_pdf = r.wi_pdf;
  records[i].weight_pdf = r.weight_pdf;
  records[i].f_eval = r.f_eval;
}
