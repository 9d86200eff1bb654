#ifndef RFPT_SHADOW_BATCH
#define RFPT_SHADOW_BATCH
// The deferred shadow rays of a whole workgroup's paths (common/deferred_shadows.glsl), traced
// together once every path of the group has ended: each invocation traces every
// (workgroup size)-th ray of the batch, so a SIMD group's lanes all trace one, where in place
// only the few lanes whose vertex drew one did. The batch lists the rays vertex by vertex (the
// first shadow ray of every path of a SIMD group, then the second, ...), so the lanes of a SIMD
// group trace neighbouring pixels' rays of one depth, as coherent as in place.
// Deferring only the shadow rays of vertices where few lanes of the SIMD group draw one measured
// the same as deferring all (notes/measurements.md).
// Every invocation of the workgroup must call resolve_deferred_shadows() (it has barriers); those
// without a pixel pass has_path = false.
#define RFPT_SHADOW_BATCH_GROUP (RFPT_WORKGROUP_X * RFPT_WORKGROUP_Y)
#define RFPT_SHADOW_BATCH_SIZE (RFPT_SHADOW_BATCH_GROUP * RFPT_DEFERRED_SHADOWS)
shared vec4 shadow_batch_origin_tmax[RFPT_SHADOW_BATCH_SIZE];
shared vec4 shadow_batch_direction[RFPT_SHADOW_BATCH_SIZE];
shared uint shadow_batch_visible[RFPT_SHADOW_BATCH_SIZE];
shared uint shadow_batch_count;

void resolve_deferred_shadows(inout PathResult r, bool has_path) {
  if (gl_LocalInvocationIndex == 0u) shadow_batch_count = 0u;
  barrier();
  uint n = has_path ? deferred_shadow_count : 0u;
  uint slot[RFPT_DEFERRED_SHADOWS];
  for (uint k = 0u; k < n; ++k) {
    uint i = atomicAdd(shadow_batch_count, 1u);  // at most RFPT_DEFERRED_SHADOWS per invocation: always fits
    slot[k] = i;
    shadow_batch_origin_tmax[i] = deferred_shadows[k].origin_tmax;
    shadow_batch_direction[i] = vec4(deferred_shadows[k].direction_bucket.xyz, 0.0);
  }
  memoryBarrierShared();
  barrier();
  uint total = shadow_batch_count;
  for (uint i = gl_LocalInvocationIndex; i < total; i += RFPT_SHADOW_BATCH_GROUP)
    shadow_batch_visible[i] = trace_visible(shadow_batch_origin_tmax[i].xyz, shadow_batch_direction[i].xyz, shadow_batch_origin_tmax[i].w) ? 1u : 0u;
  memoryBarrierShared();
  barrier();
  for (uint k = 0u; k < n; ++k) apply_deferred_shadow(r, k, shadow_batch_visible[slot[k]] != 0u);
}
#endif
