#ifndef RFPT_SCENE_GLSL
#define RFPT_SCENE_GLSL
// Scene buffers, hit reconstruction, material lookup and alpha-tested ray queries.
#include "shared.h"
#include "common/sampling.glsl"

layout(set = 0, binding = RFPT_BINDING_TLAS) uniform accelerationStructureEXT tlas;
layout(std430, set = 0, binding = RFPT_BINDING_VERTICES) readonly buffer VertexBuffer { Vertex vertices[]; };
layout(std430, set = 0, binding = RFPT_BINDING_INDICES) readonly buffer IndexBuffer { uint indices[]; };
layout(std430, set = 0, binding = RFPT_BINDING_GEOMETRIES) readonly buffer GeometryBuffer { GeometryInfo geometries[]; };
layout(std430, set = 0, binding = RFPT_BINDING_MATERIALS) readonly buffer MaterialBuffer { Material materials[]; };
layout(std430, set = 0, binding = RFPT_BINDING_EMITTERS) readonly buffer EmitterBuffer { EmissiveTriangle emitters[]; };
layout(std430, set = 0, binding = RFPT_BINDING_TEXTURE_TRANSFORMS) readonly buffer TextureTransformBuffer { TextureTransform texture_transforms[]; };
layout(set = 0, binding = RFPT_BINDING_TEXTURES) uniform sampler2D textures[];

// What the scene uses (RFPT_FEATURE_* bits), fixed when the pipeline is created: code behind a
// feature the scene lacks is folded away by the driver's compiler.
layout(constant_id = RFPT_SPEC_FEATURES) const uint RFPT_FEATURES = RFPT_FEATURES_ALL;
bool has_feature(uint f) { return (RFPT_FEATURES & f) != 0u; }

vec4 sample_texture(int slot, vec2 uv) {
  if (slot < 0) return vec4(1.0);
  if (has_feature(RFPT_FEATURE_TEXTURE_TRANSFORM)) {
    TextureTransform t = texture_transforms[slot];
    uv = vec2(dot(t.row0.xyz, vec3(uv, 1.0)), dot(t.row1.xyz, vec3(uv, 1.0)));
  }
  return textureLod(textures[nonuniformEXT(slot)], uv, 0.0);
}

uvec3 triangle_indices(GeometryInfo g, uint prim) {
  uint b = g.first_index + 3u * prim;
  return uvec3(indices[b], indices[b + 1u], indices[b + 2u]) + g.vertex_offset;
}

vec2 vertex_uv(uint i) { return vec2(vertices[i].position_u.w, vertices[i].normal_v.w); }

// Alpha of a MASK material at barycentrics of a candidate triangle.
bool alpha_passes(GeometryInfo g, uint prim, vec2 bary) {
  Material m = materials[g.material];
  if (m.alpha_mode != RFPT_ALPHA_MASK) return true;
  uvec3 tri = triangle_indices(g, prim);
  vec2 uv = vertex_uv(tri.x) * (1.0 - bary.x - bary.y) + vertex_uv(tri.y) * bary.x + vertex_uv(tri.z) * bary.y;
  float a = m.base_color.a * sample_texture(m.base_color_tex, uv).a;
  return a >= m.alpha_cutoff;
}

// Runs a query to completion, confirming alpha-masked candidates that pass the test.
void trace_query(rayQueryEXT q) {
  while (rayQueryProceedEXT(q)) {
    if (rayQueryGetIntersectionTypeEXT(q, false) == gl_RayQueryCandidateIntersectionTriangleEXT) {
      uint gi = uint(rayQueryGetIntersectionInstanceCustomIndexEXT(q, false) + rayQueryGetIntersectionGeometryIndexEXT(q, false));
      uint prim = uint(rayQueryGetIntersectionPrimitiveIndexEXT(q, false));
      if (alpha_passes(geometries[gi], prim, rayQueryGetIntersectionBarycentricsEXT(q, false)))
        rayQueryConfirmIntersectionEXT(q);
    }
  }
}

bool visible(vec3 from, vec3 to) {
  vec3 d = to - from;
  float len = length(d);
  if (!(len > 0.0)) return true;
  rayQueryEXT q;
  rayQueryInitializeEXT(q, tlas, gl_RayFlagsTerminateOnFirstHitEXT, 0xff, from, 0.0, d / len, len);
  trace_query(q);
  return rayQueryGetIntersectionTypeEXT(q, true) == gl_RayQueryCommittedIntersectionNoneEXT;
}

struct SurfaceHit {
  vec3 p;           // world position, from barycentrics on world-space vertices
  vec3 ng;          // geometric normal of the front (counter-clockwise) face
  vec3 ns;          // shading normal (normal map applied), same side as ng
  vec2 uv;
  uint material;
  uint emitter;     // index into emitters[] or RFPT_NO_EMITTER
  bool front;       // the ray arrived on the front face
  vec3 base_color;
  float metallic;
  float roughness;
  vec3 emission;
};

SurfaceHit committed_hit(rayQueryEXT q, vec3 ray_dir) {
  SurfaceHit h;
  uint gi = uint(rayQueryGetIntersectionInstanceCustomIndexEXT(q, true) + rayQueryGetIntersectionGeometryIndexEXT(q, true));
  uint prim = uint(rayQueryGetIntersectionPrimitiveIndexEXT(q, true));
  vec2 bary = rayQueryGetIntersectionBarycentricsEXT(q, true);
  mat4x3 o2w = rayQueryGetIntersectionObjectToWorldEXT(q, true);
  mat4x3 w2o = rayQueryGetIntersectionWorldToObjectEXT(q, true);
  GeometryInfo g = geometries[gi];
  uvec3 tri = triangle_indices(g, prim);
  Vertex v0 = vertices[tri.x], v1 = vertices[tri.y], v2 = vertices[tri.z];
  vec3 b = vec3(1.0 - bary.x - bary.y, bary.x, bary.y);
  vec3 p0 = o2w * vec4(v0.position_u.xyz, 1.0);
  vec3 p1 = o2w * vec4(v1.position_u.xyz, 1.0);
  vec3 p2 = o2w * vec4(v2.position_u.xyz, 1.0);
  h.p = p0 * b.x + p1 * b.y + p2 * b.z;
  float det_sign = determinant(mat3(o2w)) < 0.0 ? -1.0 : 1.0;
  vec3 ng = cross(p1 - p0, p2 - p0) * det_sign;
  float ng_len = length(ng);
  // Degenerate triangle: any normal facing the ray keeps the path sane.
  h.ng = ng_len > 0.0 && !isinf(ng_len) ? ng / ng_len : -ray_dir;
  h.front = dot(ray_dir, h.ng) < 0.0;
  h.uv = vertex_uv(tri.x) * b.x + vertex_uv(tri.y) * b.y + vertex_uv(tri.z) * b.z;
  vec3 n_obj = v0.normal_v.xyz * b.x + v1.normal_v.xyz * b.y + v2.normal_v.xyz * b.z;
  vec3 ns = n_obj * mat3(w2o);  // inverse transpose
  float ns_len = length(ns);
  ns = ns_len > 1e-20 && !isinf(ns_len) ? ns / ns_len : h.ng;
  if (dot(ns, h.ng) < 0.0) ns = -ns;  // vertex normals opposing the winding follow the winding

  Material m = materials[g.material];
  h.material = g.material;
  vec4 bc = m.base_color * sample_texture(m.base_color_tex, h.uv);
  h.base_color = bc.rgb;
  vec4 mr = sample_texture(m.metallic_roughness_tex, h.uv);
  h.roughness = m.roughness * mr.g;
  h.metallic = m.metallic * mr.b;
  h.emission = m.emission.rgb * sample_texture(m.emissive_tex, h.uv).rgb;
  h.emitter = g.emitter_offset == RFPT_NO_EMITTER ? RFPT_NO_EMITTER : g.emitter_offset + prim;
  if (m.normal_tex >= 0) {
    vec3 t_obj = v0.tangent.xyz * b.x + v1.tangent.xyz * b.y + v2.tangent.xyz * b.z;
    float tsign = v0.tangent.w;
    vec3 t = mat3(o2w) * t_obj;
    t = t - ns * dot(ns, t);
    float tl = length(t);
    vec3 bt;
    if (tsign == 0.0 || !(tl > 1e-20)) {
      make_basis(ns, t, bt);
    } else {
      t /= tl;
      bt = cross(ns, t) * tsign * det_sign;
    }
    vec3 tn = sample_texture(m.normal_tex, h.uv).xyz * 2.0 - 1.0;
    tn.xy *= m.normal_scale;
    vec3 mapped = t * tn.x + bt * tn.y + ns * tn.z;
    float ml = length(mapped);
    if (ml > 1e-20 && !isinf(ml)) ns = mapped / ml;
  }
  h.ns = ns;
  return h;
}

// Emission leaving the surface toward -ray_dir: one-sided (front face) unless double-sided.
vec3 surface_emission(SurfaceHit h) {
  if (!h.front && materials[h.material].double_sided == 0u) return vec3(0.0);
  return h.emission;
}
#endif
