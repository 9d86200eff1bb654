#include "io/metrics.h"

#include <cmath>
#include <stdexcept>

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

std::vector<float> difference_image(const std::vector<float>& a, const std::vector<float>& b) {
  std::vector<float> d(a.size());
  for (size_t i = 0; i < a.size(); ++i) d[i] = std::fabs(a[i] - b[i]);
  return d;
}

double metric_value(const ImageMetrics& m, const std::string& name) {
  if (name == "mse") return m.mse;
  if (name == "relmse") return m.relmse;
  if (name == "smape") return m.smape;
  throw InputError("unknown metric '" + name + "' (have: relmse, mse, smape)");
}

}  // namespace rfpt
