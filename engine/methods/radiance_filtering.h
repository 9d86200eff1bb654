#pragma once
// Radiance filtering (the method of Schwenk & Drevensek): the trace pass stores at each primary hit
// a radiance sample of the first indirect bounce, and the filter pass (filter_indirect.comp) shades
// every pixel by applying its own BSDF to its neighbours' samples under a world-space Gaussian
// that adapts to a variance threshold and shrinks as frames accumulate.
#include <cstdint>

#include "shaders/shared.h"

namespace rfpt {

struct MethodInfo;

// Radiance filtering settings; defaults chosen by measurement (docs/radiance-filtering.md).
struct RfSettings {
  float threshold = 0.005f;          // relative standard error wanted of the accumulated pixel
  float max_window = 8.0f;           // kernel window half-size cap, pixels
  uint32_t mode = RFPT_RF_MODE_COPY; // or RFPT_RF_MODE_MIS
  float roughness_threshold = 0.1f;  // smoother non-Lambertian surfaces pass through unfiltered
  float alpha = 2.0f / 3.0f;         // SPPM shrink exponent of the radius bound
  uint32_t max_taps = 49;            // tap budget per pixel and frame, 1..RFPT_RF_MAX_TAPS: the nearest whole rings of pixels
  bool surface_tests = true;         // plane-distance and normal tests against thin-wall leaks
  bool bias_test = true;             // shrink kernels whose filtered mean drifts from the pixel's own
  // --rf-direct: also filter the direct light of the primary hit's NEE (with its MIS partner, the
  // emission its BSDF sample finds). Copy mode only. Off by default: see docs/radiance-filtering.md, "--rf-direct".
  bool filter_direct = false;
};

const MethodInfo& radiance_filtering_method();

// The filter's taps are the pixels within a squared distance r2 of the pixel (whole rings, up to
// RFPT_GATHER_APRON): how many that is, and the largest r2 a tap budget affords.
uint32_t tap_count_within(uint32_t r2);
uint32_t tap_radius2_for_budget(uint32_t max_taps);

}  // namespace rfpt
