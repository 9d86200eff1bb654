#include "render/shutter.h"

#include <cmath>

namespace rfpt {

namespace {

uint32_t reverse_bits(uint32_t v) {
  v = ((v >> 1) & 0x55555555u) | ((v & 0x55555555u) << 1);
  v = ((v >> 2) & 0x33333333u) | ((v & 0x33333333u) << 2);
  v = ((v >> 4) & 0x0f0f0f0fu) | ((v & 0x0f0f0f0fu) << 4);
  v = ((v >> 8) & 0x00ff00ffu) | ((v & 0x00ff00ffu) << 8);
  return (v >> 16) | (v << 16);
}

// A 32-bit mix (lowbias32) so that neighbouring seeds get unrelated shifts.
uint32_t hash(uint32_t x) {
  x ^= x >> 16;
  x *= 0x7feb352du;
  x ^= x >> 15;
  x *= 0x846ca68bu;
  x ^= x >> 16;
  return x;
}

}  // namespace

double shutter_fraction(uint32_t frame, uint32_t seed) {
  // In 32-bit fixed point the rotation mod 1 is an unsigned add that wraps.
  const uint32_t u = reverse_bits(frame) + hash(seed ^ 0x5bd1e995u);
  return double(u) * 0x1p-32;
}

double shutter_time(const ShutterInterval& shutter, uint32_t frame, uint32_t seed) {
  if (!(shutter.close > shutter.open)) return shutter.open;
  return std::fmin(shutter.open + shutter.length() * shutter_fraction(frame, seed), shutter.close);
}

}  // namespace rfpt
