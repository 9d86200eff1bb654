// Agreement with an independent renderer: builtin:cornell against a Mitsuba 3 (scalar_rgb)
// reference of the same glTF (tools/mitsuba_reference.py, tests/reference/cornell_64*). The
// tolerances come from the standard errors of both images: the per-pixel z-scores must look
// like unit-variance noise, and the image means must agree within 4 standard errors.
#include <gtest/gtest.h>

#include <cmath>

#include "io/image_io.h"
#include "test_support.h"

namespace rfpt::test {
namespace {

class MitsubaReference : public GpuTest {};

TEST_F(MitsubaReference, CornellAgreesWithMitsuba) {
  StoredReference ref = load_stored_reference("tests/reference/cornell_64");
  ASSERT_EQ(ref.width, 64);
  RenderSettings s;
  s.sampler = Sampler::Independent;  // the z-test needs unbiased per-pixel variances
  s.width = s.height = 64;
  s.seed = 11;
  RenderStats st;
  FrameImage img = render_scene(ctx(), "builtin:cornell", s, 1024, {}, &st);
  EXPECT_EQ(st.dropped_samples, 0u);
  double z2 = 0.0, sum_a = 0.0, sum_b = 0.0, var_sum = 0.0;
  size_t n = 0, outliers = 0;
  for (size_t i = 0; i < img.mean.size(); ++i) {
    double v = img.variance[i] + ref.variance[i];
    double d = img.mean[i] - ref.mean[i];
    sum_a += img.mean[i];
    sum_b += ref.mean[i];
    var_sum += v;
    if (v <= 0.0) {
      // Noise-free in both (the light seen head-on): must agree to float precision.
      EXPECT_NEAR(img.mean[i], ref.mean[i], 1e-4 * std::max(1.0f, ref.mean[i])) << "pixel value " << i;
      continue;
    }
    double z = d / std::sqrt(v);
    z2 += z * z;
    outliers += std::fabs(z) > 5.0;
    ++n;
  }
  double mean_z2 = z2 / n;
  double total = double(img.mean.size());
  double mean_a = sum_a / total, mean_b = sum_b / total, se = std::sqrt(var_sum) / total;
  std::printf("[ mitsuba ] image mean %.6f vs reference %.6f (se %.2g, %.2f sigma); mean z^2 %.3f over %zu values, %zu beyond 5 sigma\n",
              mean_a, mean_b, se, (mean_a - mean_b) / se, mean_z2, n, outliers);
  EXPECT_LT(std::fabs(mean_a - mean_b), 4.0 * se) << "image means disagree";
  // z^2 averages to 1 for agreeing images; the per-pixel variances are themselves estimates, so
  // allow 15 % (a 1 % radiance bias at this noise level already shifts it by more).
  EXPECT_NEAR(mean_z2, 1.0, 0.15);
  EXPECT_LT(double(outliers), 1e-3 * n + 2.0);
}

}  // namespace
}  // namespace rfpt::test
