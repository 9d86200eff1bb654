#pragma once
// Motion blur's exposure: a shutter interval in animation seconds and the instant each frame
// (one path per pixel) is posed at. Frame i takes t_i = open + (close - open) * frac(v(i) + s):
// v is base 2's radical inverse (van der Corput) of the frame index and s a random shift of the
// seed (Cranley-Patterson rotation). Each t_i alone is uniform over the interval, so the image is
// the time integral in expectation, for rigid and deforming motion alike (the scene is posed
// exactly at t_i, no time slices); and any prefix of frames is stratified over it: the first 2^k
// frames take one instant in each of 2^k equal slices, so N spp integrate N distinct times.
// The instants do not correlate with a pixel's own samples though both follow the frame index:
// each of the pixel's Sobol pairs shuffles the index by a per-pixel seed first (an Owen scramble
// of the index, shaders/common/sobol.glsl), which pairs the strata of time with those of the
// jitter and the light sample at random; the independent sampler draws from its own RNG.
#include <cstdint>

namespace rfpt {

struct ShutterInterval {
  double open = 0.0, close = 0.0;  // animation seconds, open <= close
  double length() const { return close - open; }
};

// The frame's point in [0, 1) of the shutter: frac(radical_inverse_2(frame) + shift(seed)).
double shutter_fraction(uint32_t frame, uint32_t seed);
// The instant frame `frame` of a render with `seed` is posed at; exactly `open` for a shutter of
// zero length.
double shutter_time(const ShutterInterval& shutter, uint32_t frame, uint32_t seed);

}  // namespace rfpt
