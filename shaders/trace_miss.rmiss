#version 460
// Miss shader of the ray-tracing-pipeline backend's closest-hit rays: the ray escaped.
#extension GL_EXT_ray_tracing : require
#extension GL_GOOGLE_include_directive : require

#include "shared.h"
#include "common/hit_record.glsl"

layout(location = RFPT_PAYLOAD_HIT) rayPayloadInEXT HitRecord payload;

void main() { payload.hit = 0u; }
