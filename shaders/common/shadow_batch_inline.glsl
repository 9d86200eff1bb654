#ifndef RFPT_SHADOW_BATCH
#define RFPT_SHADOW_BATCH
// The deferred shadow rays of one path (common/deferred_shadows.glsl), traced one by one after it:
// the ray-tracing pipeline's ray generation shader has no workgroup to share them with. Deferring
// them all the same, its sums take their terms in the ray-query pass's order: both backends
// give the same image bit for bit (a tiled render through one equals an untiled one through the
// other, tests/test_render_cli.cpp).
void resolve_deferred_shadows(inout PathResult r, bool has_path) {
  if (!has_path) return;
  for (uint k = 0u; k < deferred_shadow_count; ++k)
    apply_deferred_shadow(r, k, trace_visible(deferred_shadows[k].origin_tmax.xyz, deferred_shadows[k].direction_bucket.xyz,
                                              deferred_shadows[k].origin_tmax.w));
}
#endif
