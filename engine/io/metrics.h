#pragma once
// Image error metrics shared by the CI image diffs, `rfpt diff` and the comparison tooling.
// Non-finite values in either image are counted and excluded, never propagated.
#include <string>
#include <vector>

namespace rfpt {

struct ImageMetrics {
  double mse = 0.0;
  double relmse = 0.0;   // mean((x - y)^2 / (y^2 + eps)), eps = 0.01, y the reference
  double smape = 0.0;    // mean(|x - y| / (|x| + |y|)), 0 where both are 0
  size_t nonfinite = 0;  // values skipped because either side was NaN/Inf
  size_t count = 0;      // values compared
};

// a is the test image, b the reference; both interleaved with the same size and channel count.
ImageMetrics compare_images(const std::vector<float>& a, const std::vector<float>& b, double relmse_eps = 0.01);

// Per-pixel absolute difference (a - b), for diff images.
std::vector<float> difference_image(const std::vector<float>& a, const std::vector<float>& b);

double metric_value(const ImageMetrics& m, const std::string& name);  // "mse", "relmse", "smape"

}  // namespace rfpt
