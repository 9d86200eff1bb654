// The radiance filter's compact view of a pixel, written by the trace pass, read by every
// neighbour's filter taps. Shared by C++ (GLM) and GLSL: the octahedral packing below compiles in
// both, so the host (tests) and the shaders pack identically.
//
// Why a second copy of the G-buffer and the radiance sample: each of the up to 48 neighbour taps
// of every pixel reads it, and on a CPU device (lavapipe) every load a tap makes is a gather
// across the SIMD lanes. Two 16-byte texels (position + normal, L/p + direction) replace the
// 96-byte G-buffer texel and the 32-byte RadianceSample; the float32 RadianceSample stays the
// record of what was traced (and what MIS mode and the pixel's own estimate use).
#ifndef RFPT_GATHER_RECORD_H
#define RFPT_GATHER_RECORD_H

#ifdef __cplusplus
#include <glm/gtc/packing.hpp>
#include <glm/integer.hpp>
namespace rfpt::gpu {
using glm::bitfieldExtract;
using glm::clamp;
using glm::round;
using ivec3 = glm::ivec3;
using glm::abs;
using glm::max;
using glm::dot;
using glm::normalize;
using glm::packSnorm2x16;
using glm::unpackSnorm2x16;
using vec3 = glm::vec3;
#define RFPT_INLINE inline
#else
#define RFPT_INLINE
#endif

// A record no neighbour may gather (background, pass-through, invalid sample, the apron): the
// normal word of a real record (normal_pack10 of a unit vector) is never 0, and 0 unpacks to the
// zero vector, which fails the normal test. All-zero words, so a buffer fill clears the apron.
#define RFPT_GATHER_NONE 0u

// The records of a W x H image lie in a (W + 2A) x (H + 2A) grid whose border of A empty records
// lets the filter's taps (within A pixels) run without bounds tests.
#define RFPT_GATHER_APRON 4
RFPT_INLINE uint gather_index(uint x, uint y, uint width) {
  return (y + uint(RFPT_GATHER_APRON)) * (width + 2u * uint(RFPT_GATHER_APRON)) + x + uint(RFPT_GATHER_APRON);
}
RFPT_INLINE uint gather_record_count(uint width, uint height) {
  return (width + 2u * uint(RFPT_GATHER_APRON)) * (height + 2u * uint(RFPT_GATHER_APRON));
}

struct GatherRecord {
  uvec4 position_normal;      // xyz: float bits of the world position; w: geometric normal (normal_pack10)
  uvec4 throughput_direction; // xyz: float bits of L_j / p_j (0 if the path ended); w: octahedral w_j
};

// With --rf-direct, a second record per pixel in its own buffer (the same grid and apron): the
// primary hit's NEE sample, shaded by each receiver with its own BSDF as the GatherRecord's
// sample is. A zero record (no light sample) carries zero radiance; a pixel that keeps its direct
// light per pixel (a smooth surface, RFPT_RF_DIRECT_MIN_ROUGHNESS) writes RFPT_DIRECT_NONE in x,
// a negative radiance, which no receiver counts.
#define RFPT_DIRECT_NONE 0xbf800000u  // float bits of -1
struct DirectRecord {
  uvec4 light_direction;  // xyz: float bits of the light's radiance over its density (visibility and MIS weight applied); w: octahedral direction
};

// Octahedral unit-vector encoding (Cigolle et al. 2014) in two snorm16: ~3e-5 rad worst error.
RFPT_INLINE uint oct_pack(vec3 n) {
  float s = abs(n.x) + abs(n.y) + abs(n.z);
  vec2 p = vec2(n.x / s, n.y / s);
  if (n.z < 0.0f) {
    vec2 q = vec2(1.0f - abs(p.y), 1.0f - abs(p.x));
    p = vec2(p.x >= 0.0f ? q.x : -q.x, p.y >= 0.0f ? q.y : -q.y);
  }
  return packSnorm2x16(p);
}
// The decoded direction before normalisation: its length lies in [1/sqrt(3), 1]. The snorm
// decode is written out as a product: unpackSnorm2x16 divides, which a CPU device pays per lane.
// oct_pack never writes -32768, so the snorm decode needs no clamp.
RFPT_INLINE vec3 oct_unpack_unnormalized(uint bits) {
  vec2 p = vec2(float(int(bits << 16) >> 16), float(int(bits) >> 16)) * (1.0f / 32767.0f);
  vec3 n = vec3(p.x, p.y, 1.0f - abs(p.x) - abs(p.y));
  float t = max(-n.z, 0.0f);
  n.x += n.x >= 0.0f ? -t : t;
  n.y += n.y >= 0.0f ? -t : t;
  return n;
}

// The geometric normal only feeds the normal test (cos > 0.9), so three 10-bit snorms suffice
// and the test needs no decode beyond a sign extension: dot(n, normal_unpack10(b)) ~ 511 cos.
RFPT_INLINE uint normal_pack10(vec3 n) {
  ivec3 q = ivec3(round(clamp(n, -1.0f, 1.0f) * 511.0f));
  return (uint(q.x) & 0x3ffu) | ((uint(q.y) & 0x3ffu) << 10) | ((uint(q.z) & 0x3ffu) << 20);
}
RFPT_INLINE vec3 normal_unpack10(uint bits) {  // scaled by 511
  int b = int(bits);
  return vec3(float(bitfieldExtract(b, 0, 10)), float(bitfieldExtract(b, 10, 10)), float(bitfieldExtract(b, 20, 10)));
}

#ifdef __cplusplus
static_assert(sizeof(GatherRecord) == 32);
static_assert(sizeof(DirectRecord) == 16);
}  // namespace rfpt::gpu
#endif
#undef RFPT_INLINE
#endif
