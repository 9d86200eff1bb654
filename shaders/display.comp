#version 460
// The viewer's display pass: turns the accumulation (or an AOV) into display pixels in an rgba8
// image of our own, which the viewer then blits to the swapchain (swapchain images need not
// support storage). The colour view reproduces rfpt::tonemap_channel (engine/io/image_io.cpp)
// so that a screenshot equals `rfpt render --png`; values are rounded to the 8-bit grid here so
// the driver's float-to-unorm rounding cannot differ from the CPU's lround.
#extension GL_GOOGLE_include_directive : require

#include "shared.h"
#include "../engine/display/display_shared.h"

layout(local_size_x = RFPT_WORKGROUP_X, local_size_y = RFPT_WORKGROUP_Y) in;
layout(push_constant) uniform Push { DisplayConstants pc; };
layout(std430, binding = RFPT_DISPLAY_BINDING_ACCUM) readonly buffer AccumBuffer { AccumPixel accum[]; };
layout(std430, binding = RFPT_DISPLAY_BINDING_AUX) readonly buffer AuxBuffer { AuxPixel aux[]; };
layout(std430, binding = RFPT_DISPLAY_BINDING_AOV) readonly buffer AovBuffer { FilterAov aov[]; };
layout(std430, binding = RFPT_DISPLAY_BINDING_FILTERED) readonly buffer FilteredBuffer { vec4 filtered[]; };
layout(std430, binding = RFPT_DISPLAY_BINDING_HUD) readonly buffer HudBuffer { uint hud[]; };
layout(rgba8, binding = RFPT_DISPLAY_BINDING_OUT) writeonly uniform image2D out_image;

// Narkowicz's ACES fit and the sRGB transfer function, as tonemap_channel.
float tonemap(float linear) {
  float x = linear * pc.exposure * 0.6;
  if (isnan(x) || isinf(x) || x < 0.0) x = 0.0;
  float y = (x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14);
  y = clamp(y, 0.0, 1.0);
  return y <= 0.0031308 ? 12.92 * y : 1.055 * pow(y, 1.0 / 2.4) - 0.055;
}

float srgb_encode(float y) {
  y = clamp(y, 0.0, 1.0);
  return y <= 0.0031308 ? 12.92 * y : 1.055 * pow(y, 1.0 / 2.4) - 0.055;
}

float srgb_decode(float v) { return v <= 0.04045 ? v / 12.92 : pow((v + 0.055) / 1.055, 2.4); }

// Polynomial fit of Google's Turbo colour map (Ruofei Du); returns display (sRGB) values.
vec3 turbo(float x) {
  const vec4 kr4 = vec4(0.13572138, 4.61539260, -42.66032258, 132.13108234);
  const vec4 kg4 = vec4(0.09140261, 2.19418839, 4.84296658, -14.18503333);
  const vec4 kb4 = vec4(0.10667330, 12.64194608, -60.58204836, 110.36276771);
  const vec2 kr2 = vec2(-152.94239396, 59.28637943);
  const vec2 kg2 = vec2(4.27729857, 2.82956604);
  const vec2 kb2 = vec2(-89.90310912, 27.34824973);
  x = clamp(x, 0.0, 1.0);
  vec4 v4 = vec4(1.0, x, x * x, x * x * x);
  vec2 v2 = v4.zw * v4.z;
  return clamp(vec3(dot(v4, kr4) + dot(v2, kr2), dot(v4, kg4) + dot(v2, kg2), dot(v4, kb4) + dot(v2, kb2)), 0.0, 1.0);
}

vec3 mean_of(uint i) {
  if ((pc.flags & RFPT_DISPLAY_FLAG_FILTERED) != 0u) return filtered[i].rgb;
  AccumPixel a = accum[i];
  return a.sum.w > 0.0 ? (a.sum.rgb - a.comp.rgb) / a.sum.w : vec3(0.0);
}

void main() {
  uvec2 p = gl_GlobalInvocationID.xy;
  if (p.x >= pc.width || p.y >= pc.height) return;
  uint i = p.y * pc.width + p.x;
  vec3 c = vec3(0.0);
  if (pc.view == RFPT_VIEW_COLOR) {
    vec3 m = mean_of(i);
    c = vec3(tonemap(m.r), tonemap(m.g), tonemap(m.b));
  } else if (pc.view == RFPT_VIEW_RADIUS) {
    // Without radiance filtering there is no kernel: a flat grey says so rather than "radius 0".
    c = (pc.flags & RFPT_DISPLAY_FLAG_HAS_AOV) != 0u ? turbo(aov[i].values.x / max(pc.heat_max, 1e-6)) : vec3(0.25);
  } else if (pc.view == RFPT_VIEW_VARIANCE) {
    AccumPixel a = accum[i];
    float n = a.sum.w;
    if (n > 1.0) {
      vec3 mean = (a.sum.rgb - a.comp.rgb) / n;
      vec3 var = max(vec3(0.0), (a.sum_sq.rgb - n * mean * mean) / (n - 1.0)) / n;
      float v = (var.r + var.g + var.b) / 3.0;
      c = v > 0.0 ? turbo((log(v) / log(10.0) + 6.0) / 6.0) : vec3(0.0);
    }
  } else if (pc.view == RFPT_VIEW_ALBEDO) {
    vec3 a = aux[i].albedo.rgb / max(aux[i].albedo.w, 1.0);
    c = vec3(srgb_encode(a.r), srgb_encode(a.g), srgb_encode(a.b));
  } else if (pc.view == RFPT_VIEW_HISTORY) {
    c = turbo(accum[i].sum.w / max(pc.history_max, 1.0));
  } else if (pc.view == RFPT_VIEW_NORMAL) {
    vec3 n = aux[i].normal.xyz;
    float len = length(n);
    c = len > 0.0 ? n / len * 0.5 + 0.5 : vec3(0.0);
  }
  if ((pc.flags & RFPT_DISPLAY_FLAG_HUD) != 0u && p.x >= pc.hud_x && p.y >= pc.hud_y && p.x < pc.hud_x + pc.hud_width &&
      p.y < pc.hud_y + pc.hud_height) {
    uint j = (p.y - pc.hud_y) * pc.hud_width + (p.x - pc.hud_x);
    float cover = float((hud[j >> 2] >> (8u * (j & 3u))) & 0xffu) / 255.0;
    c = mix(c * 0.35, vec3(1.0), cover);  // darkened backdrop keeps the text readable on white walls
  }
  c = round(clamp(c, 0.0, 1.0) * 255.0) / 255.0;
  if ((pc.flags & RFPT_DISPLAY_FLAG_LINEAR_OUT) != 0u) c = vec3(srgb_decode(c.r), srgb_decode(c.g), srgb_decode(c.b));
  imageStore(out_image, ivec2(p), vec4(c, 1.0));
}
