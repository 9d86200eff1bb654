#pragma once
// Image error metrics shared by the CI image diffs, `rfpt diff` and the comparison tooling
// (tools/rfpt_compare.py reads them from `rfpt diff`, so every number comes from this file).
// Non-finite values in either image are counted and excluded, never propagated.
#include <string>
#include <vector>

namespace rfpt {

struct ImageMetrics {
  double mse = 0.0;
  double relmse = 0.0;   // mean((x - y)^2 / (y^2 + eps)), eps = 0.01, y the reference
  double smape = 0.0;    // mean(|x - y| / (|x| + |y|)), 0 where both are 0
  double flip = -1.0;    // mean HDR-FLIP (io/flip.h) of RGB images; -1 when not computed
  size_t nonfinite = 0;  // values skipped because either side was NaN/Inf
  size_t count = 0;      // values compared
  size_t flip_pixels = 0;  // pixels in the FLIP mean (those with all six values finite)
};

// a is the test image, b the reference; both interleaved with the same size and channel count.
// Per-value metrics only (flip stays -1).
ImageMetrics compare_images(const std::vector<float>& a, const std::vector<float>& b, double relmse_eps = 0.01);

// Interleaved RGB images of width x height: the per-value metrics and HDR-FLIP. For FLIP, a pixel
// with any non-finite value in either image is set to black in both and left out of the mean, and
// negative values are clamped to 0 (FLIP's tone mapping expects non-negative radiance).
// flip_map, when given, receives the per-pixel FLIP error (0 at the excluded pixels).
ImageMetrics compare_images(const std::vector<float>& a, const std::vector<float>& b, int width, int height,
                            std::vector<float>* flip_map = nullptr, double relmse_eps = 0.01);

// Per-pixel absolute difference (a - b), for diff images.
std::vector<float> difference_image(const std::vector<float>& a, const std::vector<float>& b);

// "mse", "relmse", "smape", "flip" (the last one only when computed); InputError otherwise.
double metric_value(const ImageMetrics& m, const std::string& name);
const char* metric_names();  // "relmse, mse, smape, flip"
bool known_metric(const std::string& name);

}  // namespace rfpt
