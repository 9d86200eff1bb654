#version 460
// Closest-hit shader of the ray-tracing-pipeline backend: hands the hit to the ray generation
// shader as a HitRecord (what common/trace_query.glsl reads from a committed ray query).
#extension GL_EXT_ray_tracing : require
#extension GL_GOOGLE_include_directive : require

#include "shared.h"
#include "common/hit_record.glsl"

layout(location = RFPT_PAYLOAD_HIT) rayPayloadInEXT HitRecord payload;
hitAttributeEXT vec2 bary;

void main() {
  payload.object_to_world = gl_ObjectToWorldEXT;
  payload.world_to_object = gl_WorldToObjectEXT;
  payload.bary = bary;
  payload.t = gl_HitTEXT;
  payload.gi = uint(gl_InstanceCustomIndexEXT + gl_GeometryIndexEXT);
  payload.prim = uint(gl_PrimitiveID);
  payload.hit = 1u;
}
