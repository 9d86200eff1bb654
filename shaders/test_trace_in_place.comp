#version 460
// Test variant of path_trace.comp (tests/test_deferred_shadows.cpp): no shadow ray deferred (a
// list of none), every one traced where the path draws it, as before the deferral.
#extension GL_EXT_ray_query : require
#extension GL_EXT_nonuniform_qualifier : require
#extension GL_GOOGLE_include_directive : require

#define RFPT_DEFERRED_SHADOWS 0u
#include "shared.h"
#include "common/trace_query.glsl"
#include "common/path_trace_pixel.glsl"

layout(local_size_x = RFPT_WORKGROUP_X, local_size_y = RFPT_WORKGROUP_Y) in;

void main() { path_trace_pixel(gl_GlobalInvocationID.xy); }
