// White furnace: a Lambertian sphere of albedo 0.5 inside an enclosure of radiance 1 that reflects
// nothing. Every sphere pixel is exactly 0.5, every other pixel exactly 1. Tolerances come from
// the measured standard error.
#include <gtest/gtest.h>

#include <cmath>

#include "test_support.h"

namespace rfpt::test {
namespace {

class Furnace : public GpuTest {};

// Which pixels lie wholly on the sphere or wholly off it, from the camera of assets/furnace.gltf
// (at (0,0,4) looking down -z, yfov 40 degrees, sphere radius 1 at the origin). Pixels whose
// footprint may touch the silhouette are excluded (edge pixels mix both values).
enum class Cover { Sphere, Background, Edge };
Cover classify(uint32_t x, uint32_t y, uint32_t w, uint32_t h) {
  const double tan_half = std::tan(20.0 * M_PI / 180.0);
  const double cam_z = 4.0;
  double inner = 0.99, outer = 1.0;  // the level-3 icosphere lies between these radii
  int inside = 0;
  for (int k = 0; k < 25; ++k) {
    double px = x + (k % 5) / 4.0, py = y + (k / 5) / 4.0;
    double nx = (2.0 * px / w - 1.0) * tan_half * double(w) / h, ny = (1.0 - 2.0 * py / h) * tan_half;
    // Distance of the ray from the sphere centre.
    double len = std::sqrt(nx * nx + ny * ny + 1.0);
    double d = cam_z * std::sqrt(nx * nx + ny * ny) / len;
    if (d < inner) ++inside;
    else if (d < outer + 0.02) return Cover::Edge;
  }
  return inside == 25 ? Cover::Sphere : (inside == 0 ? Cover::Background : Cover::Edge);
}

TEST_F(Furnace, SphereIsHalfAndEnclosureIsOne) {
  RenderSettings s;
  s.width = s.height = 32;
  s.seed = 7;
  s.sampler = Sampler::Independent;  // its tolerances come from the per-pixel variances
  RenderStats stats;
  FrameImage img = render_scene(ctx(), "builtin:furnace", s, 1024, {}, &stats);
  EXPECT_EQ(stats.dropped_samples, 0u);
  size_t n_sphere = 0, n_bg = 0, outliers = 0;
  double sum_dev = 0.0, sum_var = 0.0;
  for (uint32_t y = 0; y < s.height; ++y)
    for (uint32_t x = 0; x < s.width; ++x) {
      size_t i = y * s.width + x;
      Cover c = classify(x, y, s.width, s.height);
      for (int ch = 0; ch < 3; ++ch) {
        double m = img.mean[i * 3 + ch], v = img.variance[i * 3 + ch];
        if (c == Cover::Background) {
          EXPECT_NEAR(m, 1.0, 1e-6) << "background pixel " << x << "," << y;
          EXPECT_LT(v, 1e-10) << "background must be noise-free";
        } else if (c == Cover::Sphere) {
          sum_dev += m - 0.5;
          sum_var += v;
          if (std::fabs(m - 0.5) > 5.0 * std::sqrt(v)) ++outliers;
        }
      }
      n_sphere += c == Cover::Sphere;
      n_bg += c == Cover::Background;
    }
  ASSERT_GT(n_sphere, 100u);
  ASSERT_GT(n_bg, 100u);
  // The mean deviation over all sphere pixels must vanish within 4 standard errors.
  double n = 3.0 * n_sphere;
  double mean_dev = sum_dev / n, se = std::sqrt(sum_var) / n;
  std::printf("[ furnace ] sphere mean %.6f +- %.6f over %zu pixels, %zu outliers\n", 0.5 + mean_dev, se, n_sphere, outliers);
  EXPECT_LT(std::fabs(mean_dev), 4.0 * se);
  EXPECT_GT(se, 0.0);
  EXPECT_LE(outliers, 1u) << "pixels beyond 5 sigma";
}

}  // namespace
}  // namespace rfpt::test
