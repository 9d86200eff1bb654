#ifndef RFPT_SCENE_GLSL
#define RFPT_SCENE_GLSL
// Scene buffers, hit reconstruction, material lookup and the alpha test. Tracing itself is the
// backend's (common/trace_query.glsl or common/trace_pipeline.glsl); this file needs neither.
#include "shared.h"
#include "common/hit_record.glsl"
#include "common/random.glsl"
#include "common/sampling.glsl"

#extension GL_EXT_buffer_reference : require
#extension GL_EXT_buffer_reference_uvec2 : require

layout(set = 0, binding = RFPT_BINDING_TLAS) uniform accelerationStructureEXT tlas;
// The per-hit tables, read through buffer references (SceneAddresses, shared.h, says why), 8 bytes
// per lane at a time: lavapipe on a CPU without fast gathers (AMD Zen) loads a buffer reference
// lane by lane and word by word, so a 64-bit word reads two 32-bit members for the price of one
// (a hit's 16-byte members in two loads instead of three or four; notes/measurements.md). The
// records keep their std430 layouts (shared.h); only the reads are split this way.
#extension GL_EXT_shader_explicit_arithmetic_types_int64 : require
layout(buffer_reference, std430, buffer_reference_align = 8) readonly buffer TableWords { uint64_t v[]; };
layout(std430, set = 0, binding = RFPT_BINDING_SCENE_ADDRESSES) readonly buffer SceneAddressBuffer { SceneAddresses scene_addresses; };
uvec2 table_pair(uvec2 table, uint pair) { return unpackUint2x32(TableWords(table).v[pair]); }
// The 16-byte member `quad` of a table of vec4-aligned records (record i of n quads: quad n * i + k).
uvec4 table_quad(uvec2 table, uint quad) { return uvec4(table_pair(table, 2u * quad), table_pair(table, 2u * quad + 1u)); }
vec4 table_vec4(uvec2 table, uint quad) { return uintBitsToFloat(table_quad(table, quad)); }

// The three indices from index b on, in two 64-bit loads whatever b's parity (the index buffer
// has one padding word at its end for the last triangle's second load).
uvec3 scene_indices3(uint b) {
  uvec2 t = scene_addresses.vertices_indices.zw;
  uvec2 a = table_pair(t, b >> 1u), c = table_pair(t, (b >> 1u) + 1u);
  return (b & 1u) == 0u ? uvec3(a, c.x) : uvec3(a.y, c);
}
GeometryInfo scene_geometry(uint i) {
  uvec4 q = table_quad(scene_addresses.geometries_materials.xy, i);
  return GeometryInfo(q.x, q.y, q.z, q.w);
}
Material scene_material(uint i) {
  uvec2 t = scene_addresses.geometries_materials.zw;
  uint k = 8u * i;  // sizeof(Material) = 8 quads
  Material m;
  m.base_color = table_vec4(t, k);
  m.emission = table_vec4(t, k + 1u);
  m.specular = table_vec4(t, k + 2u);
  m.attenuation = table_vec4(t, k + 3u);
  uvec4 q = table_quad(t, k + 4u);
  m.metallic = uintBitsToFloat(q.x);
  m.roughness = uintBitsToFloat(q.y);
  m.normal_scale = uintBitsToFloat(q.z);
  m.alpha_cutoff = uintBitsToFloat(q.w);
  ivec4 tex = ivec4(table_quad(t, k + 5u));
  m.base_color_tex = tex.x;
  m.metallic_roughness_tex = tex.y;
  m.normal_tex = tex.z;
  m.emissive_tex = tex.w;
  q = table_quad(t, k + 6u);
  m.alpha_mode = q.x;
  m.double_sided = q.y;
  m.specular_tex = int(q.z);
  m.specular_color_tex = int(q.w);
  q = table_quad(t, k + 7u);
  m.transmission = uintBitsToFloat(q.x);
  m.ior = uintBitsToFloat(q.y);
  m.thickness = uintBitsToFloat(q.z);
  m.transmission_tex = int(q.w);
  return m;
}
EmissiveTriangle scene_emitter(uint i) {
  uvec2 t = scene_addresses.emitters.xy;
  uint k = 5u * i;  // sizeof(EmissiveTriangle) = 5 quads
  return EmissiveTriangle(table_vec4(t, k), table_vec4(t, k + 1u), table_vec4(t, k + 2u), table_vec4(t, k + 3u), table_vec4(t, k + 4u));
}
// Vertex: 3 quads (position_u, normal_v, tangent).
vec3 vertex_position(uint i) { return table_vec4(scene_addresses.vertices_indices.xy, 3u * i).xyz; }
vec3 vertex_normal(uint i) { return table_vec4(scene_addresses.vertices_indices.xy, 3u * i + 1u).xyz; }
vec4 vertex_tangent(uint i) { return table_vec4(scene_addresses.vertices_indices.xy, 3u * i + 2u); }
vec2 vertex_uv(uint i) {
  uvec2 t = scene_addresses.vertices_indices.xy;
  return uintBitsToFloat(uvec2(table_pair(t, 6u * i + 1u).y, table_pair(t, 6u * i + 3u).y));
}
layout(std430, set = 0, binding = RFPT_BINDING_TEXTURE_TRANSFORMS) readonly buffer TextureTransformBuffer { TextureTransform texture_transforms[]; };
layout(set = 0, binding = RFPT_BINDING_TEXTURES) uniform sampler2D textures[];

// What the scene uses (RFPT_FEATURE_* bits), fixed when the pipeline is created: code behind a
// feature the scene lacks is folded away by the driver's compiler.
layout(constant_id = RFPT_SPEC_FEATURES) const uint RFPT_FEATURES = RFPT_FEATURES_ALL;
bool has_feature(uint f) { return (RFPT_FEATURES & f) != 0u; }

// Without textures in the scene the lookups fold to 1 (the value of an absent slot), and
// lavapipe's texture-sampling code leaves the loop body that every bounce runs.
vec4 sample_texture(int slot, vec2 uv) {
  if (!has_feature(RFPT_FEATURE_TEXTURES) || slot < 0) return vec4(1.0);
  if (has_feature(RFPT_FEATURE_TEXTURE_TRANSFORM)) {
    TextureTransform t = texture_transforms[slot];
    uv = vec2(dot(t.row0.xyz, vec3(uv, 1.0)), dot(t.row1.xyz, vec3(uv, 1.0)));
  }
  return textureLod(textures[nonuniformEXT(slot)], uv, 0.0);
}

uvec3 triangle_indices(GeometryInfo g, uint prim) { return scene_indices3(g.first_index + 3u * prim) + g.vertex_offset; }

uint geometry_material(GeometryInfo g) { return g.material & RFPT_GEOMETRY_MATERIAL_MASK; }

// A uniform number in [0, 1) for a candidate hit, from the ray (world origin and direction bits),
// the geometry and the primitive: the same every time this ray meets this triangle, independent
// across rays, so neighbouring pixels, frames and shadow rays all draw their own. Both backends
// pass the ray as traced, so they draw the same number.
float alpha_random(vec3 o, vec3 d, uint gi, uint prim) {
  uint h = pcg_hash(floatBitsToUint(o.x) ^ pcg_hash(floatBitsToUint(o.y) ^ pcg_hash(floatBitsToUint(o.z))));
  h = pcg_hash(h ^ floatBitsToUint(d.x)) ^ pcg_hash(floatBitsToUint(d.y) + 0x9e3779b9u * floatBitsToUint(d.z));
  h = pcg_hash(h ^ pcg_hash(gi * 0x2c1b3c6du + prim));
  return float(h >> 8u) * (1.0 / 16777216.0);
}

// Whether a candidate (non-opaque) triangle stops the ray of world origin o and direction d: MASK
// compares alpha with the cutoff, BLEND is stochastic opacity, accepted with probability alpha.
// Opaque materials never get here. The ray-query loop (common/trace_query.glsl) and the any-hit
// shader (trace_alpha.rahit) both decide with this, so camera, bounce and shadow rays see the same
// surfaces on either backend.
bool alpha_passes(vec3 o, vec3 d, GeometryInfo g, uint gi, uint prim, vec2 bary) {
  Material m = scene_material(geometry_material(g));
  if (m.alpha_mode == RFPT_ALPHA_OPAQUE) return true;
  uvec3 tri = triangle_indices(g, prim);
  vec2 uv = vertex_uv(tri.x) * (1.0 - bary.x - bary.y) + vertex_uv(tri.y) * bary.x + vertex_uv(tri.z) * bary.y;
  float a = m.base_color.a * sample_texture(m.base_color_tex, uv).a;
  if (m.alpha_mode == RFPT_ALPHA_MASK) return a >= m.alpha_cutoff;
  return alpha_random(o, d, gi, prim) < a;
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
  vec4 specular;       // KHR_materials_specular after texture lookup: rgb specularColor, w specularFactor
  float transmission;  // KHR_materials_transmission after texture lookup (0 without the feature)
};

// The surface a traced ray hit (r.hit == 1), seen along ray_dir.
SurfaceHit committed_hit(HitRecord r, vec3 ray_dir) {
  SurfaceHit h;
  uint gi = r.gi;
  uint prim = r.prim;
  vec2 bary = r.bary;
  mat4x3 o2w = r.object_to_world;
  mat4x3 w2o = r.world_to_object;
  GeometryInfo g = scene_geometry(gi);
  uvec3 tri = triangle_indices(g, prim);
  vec3 b = vec3(1.0 - bary.x - bary.y, bary.x, bary.y);
  vec3 p0 = o2w * vec4(vertex_position(tri.x), 1.0);
  vec3 p1 = o2w * vec4(vertex_position(tri.y), 1.0);
  vec3 p2 = o2w * vec4(vertex_position(tri.z), 1.0);
  h.p = p0 * b.x + p1 * b.y + p2 * b.z;
  float det_sign = determinant(mat3(o2w)) < 0.0 ? -1.0 : 1.0;
  vec3 ng = cross(p1 - p0, p2 - p0) * det_sign;
  float ng_len = length(ng);
  // Degenerate triangle: any normal facing the ray keeps the path sane.
  h.ng = ng_len > 0.0 && !isinf(ng_len) ? ng / ng_len : -ray_dir;
  h.front = dot(ray_dir, h.ng) < 0.0;
  h.uv = vertex_uv(tri.x) * b.x + vertex_uv(tri.y) * b.y + vertex_uv(tri.z) * b.z;
  vec3 ns = h.ng;
  if ((g.material & RFPT_GEOMETRY_FLAT_NORMALS) == 0u) {
    vec3 n_obj = vertex_normal(tri.x) * b.x + vertex_normal(tri.y) * b.y + vertex_normal(tri.z) * b.z;
    ns = n_obj * mat3(w2o);  // inverse transpose
    float ns_len = length(ns);
    ns = ns_len > 1e-20 && !isinf(ns_len) ? ns / ns_len : h.ng;
    if (dot(ns, h.ng) < 0.0) ns = -ns;  // vertex normals opposing the winding follow the winding
  }

  h.material = geometry_material(g);
  Material m = scene_material(h.material);
  vec4 bc = m.base_color * sample_texture(m.base_color_tex, h.uv);
  h.base_color = bc.rgb;
  vec4 mr = sample_texture(m.metallic_roughness_tex, h.uv);
  h.roughness = m.roughness * mr.g;
  h.metallic = m.metallic * mr.b;
  h.emitter = g.emitter_offset == RFPT_NO_EMITTER ? RFPT_NO_EMITTER : g.emitter_offset + prim;
  // Every emissive primitive is in the emitter table (build_emitter_table()): the others skip
  // the emission's words.
  h.emission = vec3(0.0);
  if (h.emitter != RFPT_NO_EMITTER) h.emission = m.emission.rgb * sample_texture(m.emissive_tex, h.uv).rgb;
  // Without a glossy material every surface is Lambertian: the constants let the compiler drop
  // the microfacet lobes from every BSDF evaluation and sample (the values are the same), and
  // the specular colour, which a Lambertian BSDF never reads, is not loaded.
  if (!has_feature(RFPT_FEATURE_GLOSSY)) {
    h.metallic = 0.0;
    h.specular = vec4(1.0, 1.0, 1.0, 0.0);
  } else {
    h.specular = m.specular;
    if (has_feature(RFPT_FEATURE_SPECULAR_TEXTURES)) {
      h.specular.rgb *= sample_texture(m.specular_color_tex, h.uv).rgb;  // sRGB texture: linear after the lookup
      h.specular.w *= sample_texture(m.specular_tex, h.uv).a;
    }
  }
  h.transmission = has_feature(RFPT_FEATURE_TRANSMISSION) ? m.transmission * sample_texture(m.transmission_tex, h.uv).r : 0.0;
  if (has_feature(RFPT_FEATURE_TEXTURES) && m.normal_tex >= 0) {
    vec4 t0 = vertex_tangent(tri.x);
    vec3 t_obj = t0.xyz * b.x + vertex_tangent(tri.y).xyz * b.y + vertex_tangent(tri.z).xyz * b.z;
    float tsign = t0.w;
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
  if (!h.front && scene_material(h.material).double_sided == 0u) return vec3(0.0);
  return h.emission;
}
#endif
