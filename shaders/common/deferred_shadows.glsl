#ifndef RFPT_DEFERRED_SHADOWS_GLSL
#define RFPT_DEFERRED_SHADOWS_GLSL
// NEE shadow rays traced after the path instead of where it draws them. A path keeps
// up to RFPT_DEFERRED_SHADOWS of its shadow rays (the rest it traces in place), each with what it
// adds to the path's result if nothing blocks it, and the trace pass's entry shader traces them
// once the path has ended: path_trace.comp for the whole workgroup at once
// (common/shadow_batch_workgroup.glsl), path_trace.rgen one by one (shadow_batch_inline.glsl).
// Why: on lavapipe a SIMD group's traversal costs nearly as much with one live lane as with all
// eight, and a NEE shadow ray is drawn by few lanes of a group at a time (on a surface facing away
// from the light there is none), so traced in place each cost several bounce rays
// (notes/measurements.md, "Deferred shadow rays"). Either way the same rays are traced and their
// contributions go to the same sums, only later (float rounding aside, the same samples), and
// both backends add them in the same order.
// Included by common/path.glsl after PathResult.

#ifndef RFPT_DEFERRED_SHADOWS
#define RFPT_DEFERRED_SHADOWS 8u
#endif
// Where a visible shadow ray's contribution goes (path.glsl's split of the result).
#define RFPT_SHADOW_DIRECT 0u
#define RFPT_SHADOW_INCIDENT 1u
#define RFPT_SHADOW_CAUSTIC 2u
#define RFPT_SHADOW_NEE0 3u  // the primary hit's light sample kept apart (filter_direct): zeroed if blocked

struct DeferredShadow {
  vec4 origin_tmax;
  vec4 direction_bucket;  // w: RFPT_SHADOW_* as a float
  vec3 contribution;      // added to the bucket if the ray is not blocked (final: camera transmittance applied)
};
DeferredShadow deferred_shadows[RFPT_DEFERRED_SHADOWS > 0u ? RFPT_DEFERRED_SHADOWS : 1u];
uint deferred_shadow_count = 0u;

// false when the list is full: the caller traces the ray itself.
bool defer_shadow(vec3 o, vec3 d, float tmax, vec3 contribution, uint bucket) {
  if (deferred_shadow_count >= RFPT_DEFERRED_SHADOWS) return false;
  deferred_shadows[deferred_shadow_count] = DeferredShadow(vec4(o, tmax), vec4(d, float(bucket)), contribution);
  deferred_shadow_count += 1u;
  return true;
}

// A light sample's contribution c into its part of the result (not RFPT_SHADOW_NEE0, which is
// the sample itself, kept in r.nee0).
void add_light_sample(inout PathResult r, uint bucket, vec3 c) {
  if (bucket == RFPT_SHADOW_DIRECT) r.direct += c;
  else if (bucket == RFPT_SHADOW_CAUSTIC) r.caustic += c;
  else r.incident += c;
}

void apply_deferred_shadow(inout PathResult r, uint k, bool visible) {
  uint bucket = uint(deferred_shadows[k].direction_bucket.w);
  if (bucket == RFPT_SHADOW_NEE0) {
    if (!visible) r.nee0.lp = vec3(0.0);
  } else if (visible) {
    add_light_sample(r, bucket, deferred_shadows[k].contribution);
  }
}
#endif
