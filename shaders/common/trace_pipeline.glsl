#ifndef RFPT_TRACE_BACKEND
#define RFPT_TRACE_BACKEND
// Tracing with a ray-tracing pipeline (GL_EXT_ray_tracing, the ray generation shader
// path_trace.rgen): trace_closest() and trace_visible() as in common/trace_query.glsl, through
// traceRayEXT. One hit group serves both kinds of ray: trace_closest.rchit fills the HitRecord
// payload, trace_miss.rmiss clears it; shadow rays skip the closest-hit shader, stop at the first
// hit and learn from trace_shadow.rmiss that nothing was in the way. Alpha-tested geometry goes
// through trace_alpha.rahit (only in scenes with RFPT_FEATURE_ALPHA).
#include "common/scene.glsl"

layout(location = RFPT_PAYLOAD_HIT) rayPayloadEXT HitRecord rfpt_hit_payload;
layout(location = RFPT_PAYLOAD_SHADOW) rayPayloadEXT uint rfpt_shadow_payload;

// As in trace_query.glsl: without alpha-tested geometry every ray may be opaque.
uint opaque_flag() { return has_feature(RFPT_FEATURE_ALPHA) ? gl_RayFlagsNoneEXT : gl_RayFlagsOpaqueEXT; }

bool trace_closest(vec3 o, vec3 d, float tmax, out HitRecord h) {
  traceRayEXT(tlas, opaque_flag(), 0xff, 0, 0, RFPT_MISS_HIT, o, 0.0, d, tmax, RFPT_PAYLOAD_HIT);
  h = rfpt_hit_payload;
  return h.hit != 0u;
}

bool trace_visible(vec3 o, vec3 d, float tmax) {
  rfpt_shadow_payload = 0u;  // blocked unless the miss shader runs
  traceRayEXT(tlas, gl_RayFlagsTerminateOnFirstHitEXT | gl_RayFlagsSkipClosestHitShaderEXT | opaque_flag(), 0xff, 0, 0, RFPT_MISS_SHADOW, o, 0.0, d,
              tmax, RFPT_PAYLOAD_SHADOW);
  return rfpt_shadow_payload != 0u;
}
#endif
