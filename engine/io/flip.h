#pragma once
// FLIP, NVIDIA's perceptual image-difference metric (Andersson et al., "FLIP: A Difference
// Evaluator for Alternating Images", HPG 2020) and its HDR extension (Andersson et al.,
// "Visualizing Errors in Rendered High Dynamic Range Images", Eurographics 2021).
//
// This is a port written for rfpt, validated against the `flip-evaluator` Python package 1.7
// (tests/test_metrics.cpp, data from tools/make_flip_testdata.py). `hdr_flip` matches
// `flip_evaluator.evaluate(reference, test, "HDR")` with the package's defaults: 67.02 pixels
// per degree (0.7 m from a 0.7 m wide, 3840-pixel display), the ACES tone mapper, and the start
// and stop exposures and their count derived from the reference's luminance (max and median).
// HDR-FLIP tone-maps both images at every exposure, evaluates LDR-FLIP on each pair and keeps
// the per-pixel maximum.
//
// Differences from the package, only where its result is undefined: when the reference is all
// black (infinite start exposure) the exposures come from the test image, and when more than half
// of the reference's pixels are black (infinite stop exposure) the median of the non-black
// pixels is used. Inputs must be finite and non-negative (metrics.cpp sanitizes them).
#include <vector>

namespace rfpt {

struct FlipOptions {
  float ppd = 0.0f;  // pixels per degree; 0 = the package default, 0.7 * 3840 / 0.7 * pi / 180
  // HDR only; NaN = derived from the reference as the package does.
  float start_exposure;
  float stop_exposure;
  int num_exposures = -1;  // -1 = max(2, ceil(stop - start))
  FlipOptions();
};

struct FlipResult {
  double mean = 0.0;            // mean of the error map
  std::vector<float> error_map;  // width * height, each in [0, 1]
  float start_exposure = 0.0f, stop_exposure = 0.0f;  // HDR: the exposures used
  int num_exposures = 0;
};

float flip_default_ppd();

// Interleaved linear RGB, width * height * 3 floats each. `reference` decides the exposures.
FlipResult hdr_flip(const float* reference, const float* test, int width, int height, const FlipOptions& options = {});

// LDR-FLIP of linear RGB images in [0, 1] (values outside are clamped).
FlipResult ldr_flip(const float* reference, const float* test, int width, int height, float ppd = 0.0f);

}  // namespace rfpt
