#version 460
// Poses one skinned or morphing mesh (glTF 2.0 3.7.2.2 morph targets, 3.7.3 skins): the rest
// vertex plus the weighted morph deltas, then moved by the weighted blend of its joint matrices.
// Normals take the blend's cofactor matrix (its inverse transpose up to a positive scale, so a
// mirroring or non-uniform joint scale keeps them perpendicular, and a joint scaled to zero gives a
// zero normal, which shading replaces by the geometric one); tangents take the blend itself.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = RFPT_DEFORM_GROUP, local_size_y = 1) in;
layout(std430, binding = RFPT_DEFORM_BINDING_REST) readonly buffer RestBuffer { Vertex rest[]; };
layout(std430, binding = RFPT_DEFORM_BINDING_POSED) writeonly buffer PosedBuffer { Vertex posed[]; };
layout(std430, binding = RFPT_DEFORM_BINDING_INFLUENCES) readonly buffer InfluenceBuffer { DeformInfluence influences[]; };
layout(std430, binding = RFPT_DEFORM_BINDING_DELTAS) readonly buffer DeltaBuffer { vec4 deltas[]; };
layout(std430, binding = RFPT_DEFORM_BINDING_WEIGHTS) readonly buffer WeightBuffer { float weights[]; };
layout(std430, binding = RFPT_DEFORM_BINDING_JOINTS) readonly buffer JointBuffer { mat4 joints[]; };
layout(push_constant) uniform Push { DeformConstants pc; };

vec3 normalised_or_zero(vec3 v) {
  float len = length(v);
  return len > 0.0 && !isinf(len) && !isnan(len) ? v / len : vec3(0.0);
}

void main() {
  const uint v = gl_GlobalInvocationID.x;
  if (v >= pc.vertex_count) return;
  const Vertex r = rest[pc.rest_first + v];
  vec3 p = r.position_u.xyz, n = r.normal_v.xyz, t = r.tangent.xyz;
  for (uint k = 0; k < pc.target_count; ++k) {
    const float w = weights[pc.weight_first + k];
    if (w == 0.0) continue;
    const uint d = pc.delta_first + (v * pc.target_count + k) * 3u;
    p += w * deltas[d].xyz;
    n += w * deltas[d + 1u].xyz;
    t += w * deltas[d + 2u].xyz;
  }
  if (pc.influence_sets > 0u) {
    mat4 m = mat4(0.0);
    for (uint s = 0u; s < pc.influence_sets; ++s) {
      const DeformInfluence inf = influences[pc.influence_first + v * pc.influence_sets + s];
      for (int c = 0; c < 4; ++c)
        if (inf.weights[c] != 0.0) m += inf.weights[c] * joints[pc.joint_first + inf.joints[c]];
    }
    p = (m * vec4(p, 1.0)).xyz;
    const mat3 l = mat3(m);
    const mat3 cofactor = mat3(cross(l[1], l[2]), cross(l[2], l[0]), cross(l[0], l[1]));
    n = sign(determinant(l)) * (cofactor * n);
    t = l * t;
  }
  // A zero rest tangent (w 0) stands for "derive from texcoords" and stays zero.
  const vec4 tangent = r.tangent.w == 0.0 ? vec4(0.0) : vec4(normalised_or_zero(t), r.tangent.w);
  posed[pc.posed_first + v] = Vertex(vec4(p, r.position_u.w), vec4(normalised_or_zero(n), r.normal_v.w), tangent);
}
