// Agreement with an independent renderer: builtin:cornell against a Mitsuba 3 (scalar_rgb)
// reference of the same glTF (tools/mitsuba_reference.py, tests/reference/cornell_64*). The
// tolerances come from the standard errors of both images: the per-pixel z-scores must look
// like unit-variance noise, and the image means must agree within 4 standard errors.
#include <gtest/gtest.h>

#include <cmath>

#include "io/image_io.h"
#include "render/render_job.h"
#include "render/renderer.h"
#include "scene/animation.h"
#include "test_support.h"

namespace rfpt::test {
namespace {

class MitsubaReference : public GpuTest {};

// Per-pixel z-scores of `img` against a stored reference and the image means: they must look
// like unit-variance noise and agree within 4 standard errors, the image mean's taken as
// mean_se_scale times what the per-pixel variances give.
void expect_agrees(const FrameImage& img, const StoredReference& ref, const char* label, double mean_se_scale = 1.0) {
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
      EXPECT_NEAR(img.mean[i], ref.mean[i], 1e-4 * std::max(1.0f, ref.mean[i])) << label << ": pixel value " << i;
      continue;
    }
    double z = d / std::sqrt(v);
    z2 += z * z;
    outliers += std::fabs(z) > 5.0;
    ++n;
  }
  double mean_z2 = z2 / n;
  double total = double(img.mean.size());
  double mean_a = sum_a / total, mean_b = sum_b / total, se = mean_se_scale * std::sqrt(var_sum) / total;
  std::printf("[ mitsuba %s ] image mean %.6f vs reference %.6f (se %.2g, %.2f sigma); mean z^2 %.3f over %zu values, %zu beyond 5 sigma\n",
              label, mean_a, mean_b, se, (mean_a - mean_b) / se, mean_z2, n, outliers);
  EXPECT_LT(std::fabs(mean_a - mean_b), 4.0 * se) << label << ": image means disagree";
  // z^2 averages to 1 for agreeing images; the per-pixel variances are themselves estimates, so
  // allow 15 % (a 1 % radiance bias at this noise level already shifts it by more).
  EXPECT_NEAR(mean_z2, 1.0, 0.15) << label;
  EXPECT_LT(double(outliers), 1e-3 * n + 2.0) << label;
}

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
  expect_agrees(img, ref, "cornell");
}

// Depth of field against Mitsuba's thinlens sensor (tools/mitsuba_reference.py --aperture-radius
// 0.25 --focus-distance 3.9: the plane in focus through the box's centre, the back wall and the
// front edges blurred by 2-4 pixels), and against the pinhole: the lens must change the image.
TEST_F(MitsubaReference, ThinLensCornellAgreesWithMitsubaThinlens) {
  StoredReference ref = load_stored_reference("tests/reference/cornell_thinlens_64");
  StoredReference pinhole = load_stored_reference("tests/reference/cornell_64");
  ASSERT_EQ(ref.width, 64);
  Scene scene = load_scene("builtin:cornell");
  scene.camera.aperture_radius = 0.25f;
  scene.camera.focus_distance = 3.9f;
  RenderSettings s;
  s.sampler = Sampler::Independent;
  s.width = s.height = 64;
  s.seed = 21;
  Renderer r(ctx(), upload(ctx(), scene), s);
  r.render(1024);
  EXPECT_EQ(r.stats().dropped_samples, 0u);
  FrameImage img = r.resolve();
  // The independent sampler's image mean spreads 3.5x what the per-pixel variances give across
  // seeds on this scene, pinhole and lens alike (3 seeds each at 1024 spp, 2026-12-22: its pixels
  // are not independent of each other), so the mean is held to that measured spread.
  expect_agrees(img, ref, "cornell thin lens", 3.5);
  // The same z statistic against the pinhole reference must fail: the blur is visible.
  double z2 = 0.0;
  size_t n = 0;
  for (size_t i = 0; i < img.mean.size(); ++i) {
    double v = img.variance[i] + pinhole.variance[i];
    if (v > 0.0) z2 += (img.mean[i] - pinhole.mean[i]) * (img.mean[i] - pinhole.mean[i]) / v, ++n;
  }
  std::printf("[ mitsuba cornell thin lens ] mean z^2 against the pinhole reference %.2f\n", z2 / n);
  EXPECT_GT(z2 / n, 2.0) << "the thin lens rendered as a pinhole";
}

// Depth of field on a scene of rfpt's own (assets/dof.gltf: a checker floor receding from the
// camera, boxes at 1.55, 2.68 and 4.23 units along the view axis) against Mitsuba's thinlens
// (tools/mitsuba_reference.py --aperture-radius 0.2 --focus-distance 2.6759, the plane through the
// middle box's centre; circles of confusion of radius 4.8 pixels at the near box, 2.4 at the far
// box, about 3 at the floor's far end). Per pixel within the standard errors as above, the mean
// luminance within 2 %, and a pinhole render must fail the same z statistic.
TEST_F(MitsubaReference, ThinLensDofSceneAgreesWithMitsubaThinlens) {
  StoredReference ref = load_stored_reference("tests/reference/dof_thinlens_64");
  ASSERT_EQ(ref.width, 64);
  ASSERT_EQ(ref.height, 64);
  Scene scene = load_scene(source_path("assets/dof.gltf"));
  RenderSettings s;
  s.sampler = Sampler::Independent;
  s.width = s.height = 64;
  s.seed = 23;
  Scene lens = scene;
  lens.camera.aperture_radius = 0.2f;
  lens.camera.focus_distance = 2.6759f;
  Renderer r(ctx(), upload(ctx(), lens), s);
  r.render(1024);
  EXPECT_EQ(r.stats().dropped_samples, 0u);
  FrameImage img = r.resolve();
  // Five seeds at 1024 spp (2026-12-22) put the image mean 0.7 to 5.1 of the standard errors the
  // per-pixel variances give below the reference, 3.2 in RMS, with mean z^2 0.99-1.05: the
  // independent sampler's pixels are not independent (the Cornell tests measured a spread of 3.5x),
  // and all five lie low by 0.06 % of the mean, about what lavapipe's decoding of the checker's
  // sRGB bytes, 0.1-0.4 % off (assets/README.md, tex_transform.gltf), gives on the floor.
  expect_agrees(img, ref, "dof thin lens", 3.5);
  double lum_a = 0.0, lum_b = 0.0;
  for (size_t i = 0; i + 2 < img.mean.size(); i += 3) {
    lum_a += 0.2126 * img.mean[i] + 0.7152 * img.mean[i + 1] + 0.0722 * img.mean[i + 2];
    lum_b += 0.2126 * ref.mean[i] + 0.7152 * ref.mean[i + 1] + 0.0722 * ref.mean[i + 2];
  }
  std::printf("[ mitsuba dof thin lens ] mean luminance ratio %.4f\n", lum_a / lum_b);
  EXPECT_NEAR(lum_a / lum_b, 1.0, 0.02);

  Renderer pin(ctx(), upload(ctx(), scene), s);
  pin.render(256);
  FrameImage p = pin.resolve();
  double z2 = 0.0;
  size_t n = 0;
  for (size_t i = 0; i < p.mean.size(); ++i) {
    double v = p.variance[i] + ref.variance[i];
    if (v > 0.0) z2 += (p.mean[i] - ref.mean[i]) * (p.mean[i] - ref.mean[i]) / v, ++n;
  }
  std::printf("[ mitsuba dof thin lens ] pinhole: mean z^2 against the thin-lens reference %.2f\n", z2 / n);
  EXPECT_GT(z2 / n, 2.0) << "the pinhole render matches the thin-lens reference";
}

// Motion blur against Mitsuba: assets/motion_blur.gltf (a box sliding 0.9 along x and a tall box
// turning 90 degrees about y over [0, 1] s) blurred over that shutter, against the mean of Mitsuba
// stills over it (tools/mitsuba_reference.py --shutter 0,1, tests/reference/motion_blur_64.json:
// 16 passes of 8 stills at jittered stratified times, 96 spp each). The bars: excess MSE (the
// mean over values of the squared difference over the sum of both variances of the mean) at most
// 1.3 and the image's luminance within 2 %; and the still at the middle of the shutter fails the
// first (the blur is visible).
TEST_F(MitsubaReference, MotionBlurAgreesWithTheMeanOfMitsubaStills) {
  StoredReference ref = load_stored_reference("tests/reference/motion_blur_64");
  ASSERT_EQ(ref.width, 64);
  const Scene scene = load_scene(source_path("assets/motion_blur.gltf"));
  RenderSettings s;
  s.sampler = Sampler::Independent;
  s.width = s.height = 64;
  s.seed = 31;
  RenderSession session(ctx(), scene);
  RenderJob job;
  job.settings = s;
  job.budget.spp = 1024;
  job.shutter = ShutterInterval{0.0, 1.0};
  JobResult blurred = session.render(job);
  EXPECT_EQ(blurred.stats.dropped_samples, 0u);
  Scene middle_scene = scene;
  apply_animations(middle_scene, AnimationSelection{}, 0.5);
  RenderSession middle_session(ctx(), middle_scene);
  job.shutter.reset();
  job.budget.spp = 256;
  FrameImage middle = middle_session.render(job).image;

  auto excess_mse = [&](const FrameImage& img) {
    double sum = 0.0;
    size_t n = 0;
    for (size_t i = 0; i < img.mean.size(); ++i) {
      const double v = double(img.variance[i]) + ref.variance[i];
      if (!(v > 0.0)) continue;
      const double d = img.mean[i] - ref.mean[i];
      sum += d * d / v;
      ++n;
    }
    return sum / std::max<size_t>(n, 1);
  };
  auto luminance = [](const std::vector<float>& rgb) {
    double y = 0.0;
    for (size_t i = 0; i < rgb.size(); i += 3) y += 0.2126 * rgb[i] + 0.7152 * rgb[i + 1] + 0.0722 * rgb[i + 2];
    return y / (rgb.size() / 3);
  };
  const double e = excess_mse(blurred.image), e_middle = excess_mse(middle);
  const double y = luminance(blurred.image.mean), y_ref = luminance(ref.mean);
  std::printf("[ mitsuba motion blur ] excess MSE %.3f (the still at the middle: %.2f); luminance %.5f vs %.5f (%+.2f %%)\n", e, e_middle, y,
              y_ref, 100.0 * (y / y_ref - 1.0));
  EXPECT_LE(e, 1.3);
  EXPECT_NEAR(y / y_ref, 1.0, 0.02);
  EXPECT_GT(e_middle, 2.0) << "the still at the middle of the shutter agrees as well: the test sees no blur";
}

}  // namespace
}  // namespace rfpt::test
