#ifndef RFPT_SHADOW_BATCH
#define RFPT_SHADOW_BATCH
// The ray-tracing pipeline's resolver of deferred shadow rays (common/deferred_shadows.glsl): its
// ray generation shader has no workgroup to share them with, so every shadow ray is traced where
// the path draws it and nothing is left to resolve.
bool shadow_deferral_pays(bool wants) { return false; }
void resolve_deferred_shadows(inout PathResult r, bool has_path) {}
#endif
