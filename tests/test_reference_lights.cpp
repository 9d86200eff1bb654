// Agreement with Mitsuba 3 on the real-content scenes (punctual lights, environment, glass, texture
// transform): each scene of assets/ against a Mitsuba 3.9 reference rendered by
// tools/mitsuba_reference.py (tests/reference/<scene>_64*; the exact commands are in each json and
// in tests/reference/README.md). Same design as CornellAgreesWithMitsuba: rfpt renders with the
// independent sampler, so its variance layer is an unbiased per-pixel variance of the mean; the
// per-pixel z-scores must then look like unit-variance noise, the image means must agree within
// 4 standard errors, and few values may lie beyond 5 sigma.
//
// Scenes that need only the glTF go through the library (render_scene, validation on). The
// environment scenes go through `rfpt render --env FILE` (or no --env: the default
// environment), the interface fixed by notes/environment-and-materials-design.md, and read the EXR it writes
// (main layer + "variance" AOV).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "io/image_io.h"
#include "io/metrics.h"
#include "subprocess.h"
#include "test_support.h"

namespace rfpt::test {
namespace {

constexpr uint32_t kSize = 64;
constexpr uint32_t kSpp = 1024;  // the references have 64-96x as many samples

std::string read_text(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// The number after the first `"key":` that follows `"section"` in a json text (enough for the
// reference jsons, which tools/mitsuba_reference.py writes); NaN when absent.
double json_number(const std::string& text, const std::string& section, const std::string& key) {
  size_t p = text.find("\"" + section + "\"");
  if (p == std::string::npos) return NAN;
  p = text.find("\"" + key + "\"", p);
  if (p == std::string::npos) return NAN;
  p = text.find(':', p);
  if (p == std::string::npos) return NAN;
  return std::strtod(text.c_str() + p + 1, nullptr);
}

// The per-pixel comparison of CornellAgreesWithMitsuba. Values without noise in both images (the
// background, a constant environment seen directly) must agree to float precision instead.
void expect_agrees(const char* what, const std::vector<float>& mean, const std::vector<float>& variance,
                   const StoredReference& ref) {
  ASSERT_EQ(mean.size(), ref.mean.size()) << what;
  ASSERT_EQ(variance.size(), ref.variance.size()) << what;
  double z2 = 0.0, sum_a = 0.0, sum_b = 0.0, var_sum = 0.0;
  size_t n = 0, outliers = 0, nonfinite = 0;
  for (size_t i = 0; i < mean.size(); ++i) {
    if (!std::isfinite(mean[i]) || !std::isfinite(variance[i])) {
      ++nonfinite;
      continue;
    }
    double a = mean[i], b = ref.mean[i];
    double v = double(variance[i]) + ref.variance[i];
    sum_a += a;
    sum_b += b;
    var_sum += v;
    // Mitsuba's pass variance of a constant is round-off (~1e-16 relative), not noise.
    if (v <= 1e-12 * std::max(1.0, b * b)) {
      EXPECT_NEAR(a, b, 1e-4 * std::max(1.0, b)) << what << ": noise-free value " << i;
      continue;
    }
    double z = (a - b) / std::sqrt(v);
    z2 += z * z;
    outliers += std::fabs(z) > 5.0;
    ++n;
  }
  EXPECT_EQ(nonfinite, 0u) << what << ": non-finite values in rfpt's image";
  ASSERT_GT(n, mean.size() / 4) << what << ": too few noisy values for the z-test";
  double mean_z2 = z2 / double(n);
  double total = double(mean.size());
  double mean_a = sum_a / total, mean_b = sum_b / total, se = std::sqrt(var_sum) / total;
  std::printf("[ mitsuba ] %s: image mean %.6f vs reference %.6f (se %.2g, %.2f sigma); mean z^2 %.3f over %zu values, "
              "%zu beyond 5 sigma\n",
              what, mean_a, mean_b, se, (mean_a - mean_b) / se, mean_z2, n, outliers);
  EXPECT_LT(std::fabs(mean_a - mean_b), 4.0 * se) << what << ": image means disagree";
  EXPECT_NEAR(mean_z2, 1.0, 0.15) << what << ": per-pixel z-scores are not unit-variance noise";
  EXPECT_LT(double(outliers), 1e-3 * double(n) + 2.0) << what << ": too many values beyond 5 sigma";
}

class MitsubaAgreement : public GpuTest {
 protected:
  // The glTF through the library: 64x64, independent sampler, kSpp frames.
  void check_library_scene(const char* asset, const char* reference) {
    StoredReference ref = load_stored_reference(reference);
    ASSERT_EQ(ref.width, int(kSize));
    ASSERT_EQ(ref.height, int(kSize));
    RenderSettings s;
    s.sampler = Sampler::Independent;  // the z-test needs unbiased per-pixel variances
    s.width = s.height = kSize;
    s.seed = 11;
    RenderStats st;
    FrameImage img = render_scene(ctx(), source_path(asset), s, kSpp, {}, &st);
    EXPECT_EQ(st.dropped_samples, 0u);
    expect_agrees(asset, img.mean, img.variance, ref);
  }
};

TEST_F(MitsubaAgreement, PointLightAgreesWithMitsuba) {
  check_library_scene("assets/point_light.gltf", "tests/reference/point_light_64");
}

TEST_F(MitsubaAgreement, SpotLightAgreesWithMitsuba) {
  // innerConeAngle = outerConeAngle - 0.001 rad: a hard edge in both renderers (their falloffs
  // differ only inside that band).
  check_library_scene("assets/spot_light.gltf", "tests/reference/spot_light_64");
}

TEST_F(MitsubaAgreement, DirectionalLightAgreesWithMitsuba) {
  check_library_scene("assets/sun_light.gltf", "tests/reference/sun_light_64");
}

TEST_F(MitsubaAgreement, TextureTransformAgreesWithMitsuba) {
  check_library_scene("assets/tex_transform.gltf", "tests/reference/tex_transform_64");
}

TEST_F(MitsubaAgreement, GlassAgreesWithMitsuba) {
  // Smooth dielectric sphere (IOR 1.5) and an absorbing slab (Beer-Lambert), lit by an emissive
  // quad: refraction, total internal reflection and caustics found by BSDF sampling.
  check_library_scene("assets/glass.gltf", "tests/reference/glass_64");
}

// ---------------------------------------------------------------------------------------------
// Environment scenes, through the CLI.

struct CliImage {
  RunResult run;
  RgbImage mean;
  std::vector<float> variance;
};

CliImage render_env(const std::string& env_file, uint32_t spp, uint32_t seed, const std::string& tag,
                    const std::vector<std::string>& extra = {}) {
  CliImage r;
  std::string out = output_path("mitsuba_env_" + tag + ".exr");
  std::remove(out.c_str());
  std::vector<std::string> args{"render",   source_path("assets/env_sun.gltf"),
                                "--size",   std::to_string(kSize) + "x" + std::to_string(kSize),
                                "--spp",    std::to_string(spp),
                                "--seed",   std::to_string(seed),
                                "--sampler", "independent",
                                "--aov",    "variance",
                                "--validate", "--out", out};
  if (!env_file.empty()) args.insert(args.end(), {"--env", source_path(env_file)});  // else: the default
  args.insert(args.end(), extra.begin(), extra.end());
  r.run = run_rfpt(args, {}, 600.0);
  if (r.run.exit_code != 0) return r;
  r.mean = read_exr(out);
  int w = 0, h = 0;
  std::vector<float> ch[3];
  const char* names[3] = {"variance.R", "variance.G", "variance.B"};
  for (int c = 0; c < 3; ++c) ch[c] = read_exr_channel(out, names[c], &w, &h);
  r.variance.resize(size_t(w) * h * 3);
  for (size_t i = 0; i < size_t(w) * h; ++i)
    for (int c = 0; c < 3; ++c) r.variance[i * 3 + c] = ch[c][i];
  return r;
}

TEST(MitsubaAgreementEnv, EnvironmentAgreesWithMitsuba) {
  // A 128x64 equirect sky with a small sun of 3x2 texels (radiance 600), Mitsuba's envmap
  // convention; the camera sees the environment's constant ground beyond the floor.
  StoredReference ref = load_stored_reference("tests/reference/env_sun_64");
  CliImage img = render_env("assets/env_sun.hdr", kSpp, 11, "hdr_1024");
  ASSERT_EQ(img.run.exit_code, 0) << img.run;
  ASSERT_EQ(img.mean.width, int(kSize));
  expect_agrees("env_sun.gltf --env env_sun.hdr", img.mean.rgb, img.variance, ref);
}

TEST(MitsubaAgreementEnv, RotatedEnvironmentAgreesWithMitsuba) {
  // --env-rotate 90 (about +Y, +Z turning toward +X: Mitsuba's to_world = rotate(+Y, 90)) moves
  // the sun from +X to -Z; --env-strength 0.5 is Mitsuba's envmap scale.
  StoredReference ref = load_stored_reference("tests/reference/env_sun_rot90_64");
  CliImage img = render_env("assets/env_sun.hdr", kSpp, 12, "hdr_rot90_1024",
                            {"--env-rotate", "90", "--env-strength", "0.5"});
  ASSERT_EQ(img.run.exit_code, 0) << img.run;
  ASSERT_EQ(img.mean.width, int(kSize));
  expect_agrees("env_sun.gltf --env env_sun.hdr --env-rotate 90 --env-strength 0.5", img.mean.rgb, img.variance, ref);
}

TEST(MitsubaAgreementEnv, DefaultEnvironmentAgreesWithMitsuba) {
  // env_sun.gltf has no light at all, so without --env rfpt uses its default environment, a
  // uniform white sky of radiance 1 (notes/environment-and-materials-design.md), and says so on stderr; Mitsuba's
  // reference is a `constant` emitter of radiance 1. The camera sees it beyond the floor: those
  // values are noise-free in both and must be exactly 1.
  StoredReference ref = load_stored_reference("tests/reference/env_sun_white_64");
  CliImage img = render_env("", kSpp, 13, "default_1024");
  ASSERT_EQ(img.run.exit_code, 0) << img.run;
  EXPECT_NE(img.run.err.find("environment"), std::string::npos) << "no stderr line about the default environment:\n"
                                                               << img.run.err;
  ASSERT_EQ(img.mean.width, int(kSize));
  expect_agrees("env_sun.gltf, default environment", img.mean.rgb, img.variance, ref);
}

TEST(MitsubaAgreementEnv, EnvironmentExrAndHdrRenderTheSame) {
  // assets/env_sun.exr holds exactly the values stb_image decodes from env_sun.hdr.
  CliImage a = render_env("assets/env_sun.hdr", 4, 3, "hdr_4");
  CliImage b = render_env("assets/env_sun.exr", 4, 3, "exr_4");
  ASSERT_EQ(a.run.exit_code, 0) << a.run;
  ASSERT_EQ(b.run.exit_code, 0) << b.run;
  ASSERT_EQ(a.mean.rgb.size(), b.mean.rgb.size());
  size_t differ = 0;
  for (size_t i = 0; i < a.mean.rgb.size(); ++i) differ += a.mean.rgb[i] != b.mean.rgb[i];
  EXPECT_EQ(differ, 0u) << "the .hdr and .exr environments give different images";
}

TEST(MitsubaAgreementEnv, EnvironmentSamplingNoiseWithinMitsubas) {
  // Importance sampling of the environment: at 16 spp, rfpt PT's relMSE on the sun scene is within
  // 1.5x of Mitsuba's at 16 spp. Mitsuba's figure (the mean over 16 seeds, against the same
  // high-spp reference) is stored in env_sun_64.json; both sides use i.i.d. samples.
  StoredReference ref = load_stored_reference("tests/reference/env_sun_64");
  std::string js = read_text(source_path("tests/reference/env_sun_64.json"));
  double mitsuba = json_number(js, "relmse", "mean");
  double mitsuba_spp = json_number(js, "relmse", "spp");
  ASSERT_TRUE(std::isfinite(mitsuba)) << "env_sun_64.json has no relmse.mean";
  ASSERT_EQ(mitsuba_spp, 16.0);
  const uint32_t seeds[] = {101, 202, 303, 404};
  double sum = 0.0;
  for (uint32_t seed : seeds) {
    CliImage img = render_env("assets/env_sun.hdr", 16, seed, "hdr_16_" + std::to_string(seed));
    ASSERT_EQ(img.run.exit_code, 0) << img.run;
    ImageMetrics m = compare_images(img.mean.rgb, ref.mean);
    EXPECT_EQ(m.nonfinite, 0u);
    std::printf("[ mitsuba ] env_sun 16 spp seed %u: relMSE %.5f\n", seed, m.relmse);
    sum += m.relmse;
  }
  double rfpt = sum / double(std::size(seeds));
  std::printf("[ mitsuba ] env_sun 16 spp: rfpt relMSE %.5f (mean of %zu seeds), Mitsuba %.5f, ratio %.3f\n", rfpt,
              std::size(seeds), mitsuba, rfpt / mitsuba);
  EXPECT_LT(rfpt, 1.5 * mitsuba) << "environment importance sampling is noisier than Mitsuba's by more than 1.5x";
}

}  // namespace
}  // namespace rfpt::test
