#version 460
// Miss shader of the ray-tracing-pipeline backend's shadow rays: nothing was in the way.
#extension GL_EXT_ray_tracing : require
#extension GL_GOOGLE_include_directive : require

#include "shared.h"

layout(location = RFPT_PAYLOAD_SHADOW) rayPayloadInEXT uint unblocked;

void main() { unblocked = 1u; }
