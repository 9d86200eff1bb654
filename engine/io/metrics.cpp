#include "io/metrics.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "io/flip.h"
#include "util/errors.h"

namespace rfpt {

ImageMetrics compare_images(const std::vector<float>& a, const std::vector<float>& b, double eps) {
  if (a.size() != b.size()) throw InputError("images differ in size");
  ImageMetrics m;
  for (size_t i = 0; i < a.size(); ++i) {
    double x = a[i], y = b[i];
    if (!std::isfinite(x) || !std::isfinite(y)) {
      ++m.nonfinite;
      continue;
    }
    double d = x - y;
    m.mse += d * d;
    m.relmse += d * d / (y * y + eps);
    double den = std::fabs(x) + std::fabs(y);
    m.smape += den > 0.0 ? std::fabs(d) / den : 0.0;
    ++m.count;
  }
  if (m.count) {
    m.mse /= m.count;
    m.relmse /= m.count;
    m.smape /= m.count;
  }
  return m;
}

ImageMetrics compare_images(const std::vector<float>& a, const std::vector<float>& b, int width, int height,
                            std::vector<float>* flip_map, double eps) {
  if (width <= 0 || height <= 0 || a.size() != size_t(width) * height * 3)
    throw InputError("FLIP needs RGB images of " + std::to_string(width) + "x" + std::to_string(height));
  ImageMetrics m = compare_images(a, b, eps);
  size_t n = size_t(width) * height;
  std::vector<float> ta(a.size()), tb(b.size());
  std::vector<char> valid(n, 1);
  for (size_t p = 0; p < n; ++p) {
    for (int c = 0; c < 3; ++c)
      if (!std::isfinite(a[3 * p + c]) || !std::isfinite(b[3 * p + c])) valid[p] = 0;
    for (int c = 0; c < 3; ++c) {
      ta[3 * p + c] = valid[p] ? std::max(a[3 * p + c], 0.0f) : 0.0f;
      tb[3 * p + c] = valid[p] ? std::max(b[3 * p + c], 0.0f) : 0.0f;
    }
  }
  FlipResult f = hdr_flip(tb.data(), ta.data(), width, height);
  double sum = 0.0;
  for (size_t p = 0; p < n; ++p) {
    if (valid[p]) {
      sum += f.error_map[p];
      ++m.flip_pixels;
    } else {
      f.error_map[p] = 0.0f;
    }
  }
  m.flip = m.flip_pixels ? sum / double(m.flip_pixels) : 0.0;
  if (flip_map) *flip_map = std::move(f.error_map);
  return m;
}

std::vector<float> difference_image(const std::vector<float>& a, const std::vector<float>& b) {
  std::vector<float> d(a.size());
  for (size_t i = 0; i < a.size(); ++i) d[i] = std::fabs(a[i] - b[i]);
  return d;
}

const char* metric_names() { return "relmse, mse, smape, flip"; }

bool known_metric(const std::string& n) { return n == "mse" || n == "relmse" || n == "smape" || n == "flip"; }

double metric_value(const ImageMetrics& m, const std::string& name) {
  if (name == "mse") return m.mse;
  if (name == "relmse") return m.relmse;
  if (name == "smape") return m.smape;
  if (name == "flip") {
    if (m.flip < 0.0) throw InputError("metric 'flip' was not computed (it needs the RGB images' size)");
    return m.flip;
  }
  throw InputError("unknown metric '" + name + "' (have: " + metric_names() + ")");
}

}  // namespace rfpt
