#ifndef RFPT_SOBOL_GLSL
#define RFPT_SOBOL_GLSL
// Owen-scrambled 2D Sobol points (Burley 2020, "Practical Hash-based Owen Scrambling") for the
// dimensions that stay per pixel in radiance filtering: the pixel jitter and the light sample of
// the primary hit's NEE. Sample i of a pixel is point i of that pixel's own scrambled sequence,
// so every prefix of a pixel's frames is stratified (in 2D, to every power of two), which makes
// anti-aliasing and soft-shadow noise fall faster than 1/N. Each dimension pair shuffles the
// index with its own seed, so the pairs do not correlate with each other.
//
// A pixel's dimension pairs (path_trace_pixel.glsl), each scrambled by its own seed made from the
// pixel's seed: 0 the film sample (pixel jitter), seed pixel_seed; 1 the primary hit's light
// sample, pcg_hash(pixel_seed ^ RFPT_SOBOL_SALT_LIGHT); then, reserved after those so that a
// pinhole's renders keep their sequence, 2 the lens sample (RFPT_SOBOL_SALT_LENS) and 3 the time
// in the shutter interval (x of the pair scrambled by RFPT_SOBOL_SALT_TIME). A camera draws 2 and 3
// only where it reads them (camera_reads_lens_sample, camera_reads_time in common/camera.glsl); a
// pinhole reads neither. With independent samples the same draws come from the path's RNG in that
// order (film, light, lens, time), ahead of everything the path draws.
#define RFPT_SOBOL_SALT_LIGHT 0x02e5be93u
#define RFPT_SOBOL_SALT_LENS 0x7a1c4b2du
#define RFPT_SOBOL_SALT_TIME 0x3f9e61c5u
uint laine_karras_permutation(uint x, uint seed) {
  x += seed;
  x ^= x * 0x6c50b47cu;
  x ^= x * 0xb82f1e52u;
  x ^= x * 0xc7afe638u;
  x ^= x * 0x8d22f6e6u;
  return x;
}
uint nested_uniform_scramble(uint x, uint seed) {
  return bitfieldReverse(laine_karras_permutation(bitfieldReverse(x), seed));
}
// The first two Sobol dimensions: van der Corput and its (0,2)-sequence partner.
uvec2 sobol_2d(uint i) {
  uint x = bitfieldReverse(i);
  uint y = 0u;
  for (uint v = 0x80000000u; i != 0u; i >>= 1u, v ^= v >> 1u)
    if ((i & 1u) != 0u) y ^= v;
  return uvec2(x, y);
}
// seed: a per-pixel, per-dimension-pair hash.
vec2 sobol_owen_2d(uint index, uint seed) {
  uvec2 s = sobol_2d(nested_uniform_scramble(index, seed));
  s.x = nested_uniform_scramble(s.x, seed ^ 0xa511e9b3u);
  s.y = nested_uniform_scramble(s.y, seed ^ 0x63d83595u);
  // 24 bits, so the result is in [0, 1) as float (never rounds up to 1).
  return vec2(s >> 8u) * (1.0 / 16777216.0);
}
#endif
