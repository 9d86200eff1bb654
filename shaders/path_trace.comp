#version 460
// The trace pass with ray queries: one invocation per pixel (common/path_trace_pixel.glsl); the
// workgroup's NEE shadow rays are traced together after its paths (common/deferred_shadows.glsl).
// path_trace.rgen is the same pass for devices with a ray-tracing pipeline instead.
#extension GL_EXT_ray_query : require
#extension GL_EXT_nonuniform_qualifier : require
#extension GL_GOOGLE_include_directive : require

#include "shared.h"
#include "common/trace_query.glsl"
#include "common/path.glsl"
#include "common/shadow_batch_workgroup.glsl"  // the workgroup traces its paths' shadow rays together
#include "common/path_trace_pixel.glsl"

layout(local_size_x = RFPT_WORKGROUP_X, local_size_y = RFPT_WORKGROUP_Y) in;

void main() { path_trace_pixel(gl_GlobalInvocationID.xy); }
