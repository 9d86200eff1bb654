#version 460
// Test variant of path_trace.comp (tests/test_deferred_shadows.cpp): no shadow ray deferred, every
// one traced where the path draws it (common/shadow_batch_inline.glsl), as before the deferral.
#extension GL_EXT_ray_query : require
#extension GL_EXT_nonuniform_qualifier : require
#extension GL_GOOGLE_include_directive : require

#include "shared.h"
#include "common/trace_query.glsl"
#include "common/path_trace_pixel.glsl"

layout(local_size_x = RFPT_WORKGROUP_X, local_size_y = RFPT_WORKGROUP_Y) in;

void main() { path_trace_pixel(gl_GlobalInvocationID.xy); }
