#ifndef RFPT_RANDOM_GLSL
#define RFPT_RANDOM_GLSL
// PCG hash (Jarzynski & Olano 2020): one 32-bit state per path, seeded from pixel, frame and seed.
uint pcg_hash(uint v) {
  uint state = v * 747796405u + 2891336453u;
  uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
  return (word >> 22u) ^ word;
}
uint rng_seed(uint pixel, uint frame, uint seed) {
  return pcg_hash(pixel ^ pcg_hash(frame ^ pcg_hash(seed + 0x9e3779b9u)));
}
float rng_next(inout uint state) {
  state = state * 747796405u + 2891336453u;
  uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
  word = (word >> 22u) ^ word;
  // 24 random bits in [0, 1): never exactly 1.
  return float(word >> 8u) * (1.0 / 16777216.0);
}
vec2 rng_next2(inout uint state) { return vec2(rng_next(state), rng_next(state)); }
#endif
