#ifndef RFPT_HIT_RECORD_GLSL
#define RFPT_HIT_RECORD_GLSL
// What a traced ray found, the same from either backend (common/trace_query.glsl,
// common/trace_pipeline.glsl): enough for committed_hit() to rebuild the surface.
struct HitRecord {
  mat4x3 object_to_world;
  mat4x3 world_to_object;
  vec2 bary;   // barycentrics of vertices 1 and 2
  float t;     // ray parameter of the hit
  uint gi;     // geometry index: instance custom index + geometry index in its BLAS
  uint prim;   // primitive (triangle) index within the geometry
  uint hit;    // 1 when the ray hit something, 0 when it escaped
};
#endif
