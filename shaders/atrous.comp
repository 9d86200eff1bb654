#version 460
// Edge-avoiding a-trous wavelet filter (Dammertz et al. 2010) in the style of SVGF (Schied et al.
// 2017): the image-filtering baseline the radiance-filtering paper argues against. It filters the
// albedo-demodulated indirect light of the accumulated image with normal, camera-distance and
// luminance edge stops (the luminance stop scaled by the propagated standard deviation), then
// re-modulates and adds the unfiltered direct light. With fewer than 4 frames the variance comes from
// a 7x7 neighbourhood (SVGF's spatial estimate), so 1 spp is filtered too. Three modes: PREPARE
// (demodulate, variance), STEP (one B3-spline iteration with spacing `step`), COMPOSE.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"
#include "common/sampling.glsl"

layout(local_size_x = RFPT_WORKGROUP_X, local_size_y = RFPT_WORKGROUP_Y) in;
layout(push_constant) uniform Push { AtrousConstants pc; };
layout(std430, binding = RFPT_ATROUS_BINDING_ACCUM) readonly buffer AccumBuffer { AccumPixel accum[]; };
layout(std430, binding = RFPT_ATROUS_BINDING_DIRECT_ACCUM) readonly buffer DirectBuffer { AccumPixel direct_accum[]; };
layout(std430, binding = RFPT_ATROUS_BINDING_AUX) readonly buffer AuxBuffer { AuxPixel aux[]; };
layout(std430, binding = RFPT_ATROUS_BINDING_PING) buffer PingBuffer { vec4 ping[]; };
layout(std430, binding = RFPT_ATROUS_BINDING_PONG) buffer PongBuffer { vec4 pong[]; };
layout(std430, binding = RFPT_ATROUS_BINDING_OUTPUT) writeonly buffer OutBuffer { vec4 result[]; };

const float ALBEDO_EPS = 1e-3;

vec3 mean_of(AccumPixel a) { return a.sum.w > 0.0 ? (a.sum.rgb - a.comp.rgb) / a.sum.w : vec3(0.0); }
// Variance of the accumulated mean (luminance), from the running sums.
float variance_of_mean(AccumPixel a, vec3 mean) {
  float n = a.sum.w;
  if (n < 2.0) return 0.0;
  float m2 = luminance(a.sum_sq.rgb) / n;
  float m = luminance(mean);
  return max(0.0, m2 - m * m) / (n - 1.0);
}
vec3 albedo_of(uint i) { return aux[i].albedo.w > 0.0 ? aux[i].albedo.rgb / aux[i].albedo.w : vec3(0.0); }
vec3 demod(vec3 albedo) { return 1.0 / max(albedo, vec3(ALBEDO_EPS)); }
float distance_of(uint i) { return aux[i].albedo.w > 0.0 ? aux[i].position.w / aux[i].albedo.w : 0.0; }
vec3 normal_of(uint i) {
  vec3 n = aux[i].normal.xyz;
  float l = length(n);
  return l > 0.0 ? n / l : vec3(0.0);
}

// The demodulated indirect light of pixel i, as PREPARE writes it.
vec3 demod_indirect(uint i) { return (mean_of(accum[i]) - mean_of(direct_accum[i])) * demod(albedo_of(i)); }

// SVGF's spatial variance estimate: the luminance moments of the demodulated indirect light over a
// 7x7 neighbourhood, weighted by the normal and camera-distance edge stops of the filter (pixels
// without albedo, which are never demodulated, are left out). Each neighbour's value is a mean of as
// many samples as the centre's, so the spread of those means is the variance of the centre's mean
// (plus whatever signal the edge stops let through).
float spatial_variance(ivec2 pix, uint index) {
  vec3 n = normal_of(index);
  float z = distance_of(index);
  float m1 = 0.0, m2 = 0.0, wsum = 0.0;
  for (int dy = -3; dy <= 3; ++dy)
    for (int dx = -3; dx <= 3; ++dx) {
      ivec2 q = pix + ivec2(dx, dy);
      if (q.x < 0 || q.y < 0 || q.x >= int(pc.width) || q.y >= int(pc.height)) continue;
      uint qi = uint(q.y) * pc.width + uint(q.x);
      float w = 1.0;
      if (qi != index) {
        vec3 albedo = albedo_of(qi);
        if (max(albedo.r, max(albedo.g, albedo.b)) < ALBEDO_EPS) continue;
        w = pow(max(0.0, dot(n, normal_of(qi))), pc.phi_normal) *
            exp(-abs(z - distance_of(qi)) / (pc.phi_depth * max(z, 1e-6) * float(abs(dx) + abs(dy)) + 1e-12));
      }
      float l = luminance(demod_indirect(qi));
      m1 += w * l;
      m2 += w * l * l;
      wsum += w;
    }
  m1 /= wsum;
  return max(0.0, m2 / wsum - m1 * m1);
}

void main() {
  ivec2 pix = ivec2(gl_GlobalInvocationID.xy);
  if (pix.x >= int(pc.width) || pix.y >= int(pc.height)) return;
  uint index = uint(pix.y) * pc.width + uint(pix.x);

  if (pc.mode == RFPT_ATROUS_PREPARE) {
    AccumPixel a = accum[index];
    AccumPixel d = direct_accum[index];
    vec3 indirect = mean_of(a) - mean_of(d);
    vec3 k = demod(albedo_of(index));
    // The variance of the total stands in for the indirect part's (the direct part is the smoother);
    // while few frames exist it is estimated spatially.
    bool spatial = a.sum.w < float(RFPT_ATROUS_SPATIAL_VARIANCE_FRAMES);
    float v = spatial ? spatial_variance(pix, index) : variance_of_mean(a, mean_of(a)) * luminance(k) * luminance(k);
    ping[index] = vec4(indirect * k, v);
    return;
  }

  if (pc.mode == RFPT_ATROUS_STEP) {
    vec4 centre = pc.src_is_ping != 0u ? ping[index] : pong[index];
    vec3 n = normal_of(index);
    float z = distance_of(index);
    // SVGF prefilters the variance with a 3x3 Gaussian: a few samples give a noisy estimate.
    float var_blur = 0.0, var_w = 0.0;
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        ivec2 q = clamp(pix + ivec2(dx, dy), ivec2(0), ivec2(int(pc.width) - 1, int(pc.height) - 1));
        uint qi = uint(q.y) * pc.width + uint(q.x);
        float g = (dx == 0 ? 2.0 : 1.0) * (dy == 0 ? 2.0 : 1.0);
        var_blur += g * (pc.src_is_ping != 0u ? ping[qi].w : pong[qi].w);
        var_w += g;
      }
    float sigma = sqrt(max(var_blur / var_w, 0.0));
    const float kernel[3] = float[3](3.0 / 8.0, 1.0 / 4.0, 1.0 / 16.0);
    vec3 sum = vec3(0.0);
    float var_sum = 0.0, wsum = 0.0;
    for (int dy = -2; dy <= 2; ++dy)
      for (int dx = -2; dx <= 2; ++dx) {
        ivec2 q = pix + ivec2(dx, dy) * int(pc.step);
        if (q.x < 0 || q.y < 0 || q.x >= int(pc.width) || q.y >= int(pc.height)) continue;
        uint qi = uint(q.y) * pc.width + uint(q.x);
        vec4 s = pc.src_is_ping != 0u ? ping[qi] : pong[qi];
        float h = kernel[abs(dx)] * kernel[abs(dy)];
        float w = h;
        if (qi != index) {
          float wn = pow(max(0.0, dot(n, normal_of(qi))), pc.phi_normal);
          float wz = exp(-abs(z - distance_of(qi)) / (pc.phi_depth * max(z, 1e-6) * float(abs(dx) + abs(dy)) + 1e-12));
          float wl = exp(-abs(luminance(centre.rgb) - luminance(s.rgb)) / (pc.phi_color * sigma + 1e-10));
          w = h * wn * wz * wl;
        }
        sum += w * s.rgb;
        var_sum += w * w * s.w;
        wsum += w;
      }
    vec4 outv = wsum > 0.0 ? vec4(sum / wsum, var_sum / (wsum * wsum)) : centre;
    if (pc.src_is_ping != 0u) pong[index] = outv; else ping[index] = outv;
    return;
  }

  // COMPOSE: re-modulate the filtered indirect light and add the unfiltered direct part.
  vec3 filtered = (pc.src_is_ping != 0u ? ping[index] : pong[index]).rgb;
  vec3 albedo = albedo_of(index);
  vec3 direct_light = mean_of(direct_accum[index]);
  vec3 total = mean_of(accum[index]);
  // Where the albedo vanishes nothing was demodulated: keep the path-traced value.
  vec3 indirect = mix(total - direct_light, filtered * max(albedo, vec3(ALBEDO_EPS)), step(vec3(ALBEDO_EPS), albedo));
  result[index] = vec4(direct_light + indirect, 1.0);
}
