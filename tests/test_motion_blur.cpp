// Motion blur (render/shutter.h, RenderJob::shutter, Renderer::continue_exposure): a blurred
// render is the time integral of the scene over the shutter, so it must agree with the mean of
// many stills at stratified times within their standard errors; a shutter of zero length is the
// still at its instant, bit for bit, and one past the last key the still at the last key. The
// stills are rendered apart from the shutter's machinery: a Renderer per still over a GpuScene
// moved by GpuScene::update (tests/test_scene_update.cpp: equal to a fresh upload).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "gltf_test_writer.h"
#include "io/image_io.h"
#include "render/render_job.h"
#include "render/shutter.h"
#include "scene/animation.h"
#include "scene/gpu_scene.h"
#include "subprocess.h"
#include "test_support.h"
#include "util/errors.h"

namespace rfpt::test {
namespace {

// ---------------------------------------------------------------------------------------------
// The frames' instants

TEST(ShutterTime, EveryPowerOfTwoPrefixIsStratified) {
  const ShutterInterval sh{0.5, 2.5};
  for (uint32_t seed : {0u, 1u, 77u}) {
    for (uint32_t n = 1; n <= 1024; n *= 2) {
      std::set<uint32_t> slices;
      for (uint32_t i = 0; i < n; ++i) {
        const double t = shutter_time(sh, i, seed);
        ASSERT_GE(t, sh.open);
        ASSERT_LE(t, sh.close);
        // The shift rotates the slices too: count them from the shifted origin.
        const double u = std::fmod((t - sh.open) / sh.length() - shutter_fraction(0, seed) + 2.0, 1.0);
        slices.insert(uint32_t(std::llround(u * n)) % n);  // the instants of 2^k frames lie on the 1/2^k grid
      }
      EXPECT_EQ(slices.size(), n) << "the first " << n << " frames of seed " << seed << " are not one per slice";
    }
  }
  // Any prefix: N frames take N distinct instants, spread with a star discrepancy of O(log N / N).
  for (uint32_t n : {3u, 10u, 100u, 333u}) {
    std::vector<double> u;
    for (uint32_t i = 0; i < n; ++i) u.push_back(shutter_fraction(i, 5));
    std::sort(u.begin(), u.end());
    EXPECT_EQ(std::unique(u.begin(), u.end()), u.end());
    double worst_gap = 0.0;
    for (uint32_t i = 0; i + 1 < n; ++i) worst_gap = std::max(worst_gap, u[i + 1] - u[i]);
    EXPECT_LT(worst_gap, 2.0 / n) << n;
  }
  EXPECT_NE(shutter_fraction(0, 1), shutter_fraction(0, 2)) << "the seed does not shift the instants";
  EXPECT_EQ(shutter_time(ShutterInterval{1.25, 1.25}, 17, 3), 1.25);
}

// ---------------------------------------------------------------------------------------------
// Renders

class MotionBlur : public GpuTest {};

// The mean of `count` stills at jittered stratified instants over [open, close], each its own
// Renderer with its own seed (so their noise is independent) over one GpuScene moved by
// update(), from the posed scene's camera; the variance is that of the mean of the stills.
FrameImage mean_of_stills(const vk::Context& ctx, const Scene& source, RenderSettings s, double open, double close, int count, uint32_t spp) {
  Scene scene = source;
  auto gpu = std::make_shared<GpuScene>(ctx, scene);
  std::mt19937 rng(1234);
  std::uniform_real_distribution<double> jitter(0.0, 1.0);
  FrameImage sum;
  for (int k = 0; k < count; ++k) {
    apply_animations(scene, AnimationSelection{}, open + (close - open) * (k + jitter(rng)) / count);
    gpu->update(scene);
    s.seed = 1000 + k;
    Renderer r(ctx, gpu, s);
    r.set_camera(scene.camera);
    r.render(spp);
    FrameImage img = r.resolve();
    if (k == 0) {
      sum = img;
      std::fill(sum.mean.begin(), sum.mean.end(), 0.0f);
      std::fill(sum.variance.begin(), sum.variance.end(), 0.0f);
    }
    for (size_t i = 0; i < img.mean.size(); ++i) {
      sum.mean[i] += img.mean[i] / count;
      sum.variance[i] += img.variance[i] / (double(count) * count);
    }
  }
  return sum;
}

struct Agreement {
  double mean_z2 = 0.0, mean_a = 0.0, mean_b = 0.0, se = 0.0;
  size_t values = 0, outliers = 0;
};

Agreement compare(const FrameImage& a, const FrameImage& b) {
  Agreement g;
  double z2 = 0.0, var_sum = 0.0;
  for (size_t i = 0; i < a.mean.size(); ++i) {
    g.mean_a += a.mean[i];
    g.mean_b += b.mean[i];
    const double v = double(a.variance[i]) + b.variance[i];
    var_sum += v;
    if (!(v > 0.0)) continue;
    const double z = (a.mean[i] - b.mean[i]) / std::sqrt(v);
    z2 += z * z;
    g.outliers += std::fabs(z) > 5.0;
    ++g.values;
  }
  g.mean_z2 = z2 / std::max<size_t>(g.values, 1);
  g.mean_a /= a.mean.size();
  g.mean_b /= a.mean.size();
  g.se = std::sqrt(var_sum) / a.mean.size();
  return g;
}

JobResult render_blurred(const vk::Context& ctx, const Scene& scene, const RenderSettings& s, ShutterInterval shutter, uint32_t spp) {
  RenderSession session(ctx, scene);
  RenderJob job;
  job.settings = s;
  job.budget.spp = spp;
  job.shutter = shutter;
  return session.render(job);
}

RenderSettings small_independent(uint32_t size) {
  RenderSettings s;
  s.width = s.height = size;
  s.sampler = Sampler::Independent;  // unbiased per-pixel variances for the z-scores
  s.seed = 3;
  return s;
}

// The blurred render against the mean of stills: its per-pixel variance is the sample variance
// over frames at stratified instants, an upper bound on the stratified estimate's, so the mean z^2
// is held below (not around) 1 plus the slack of estimated variances; the image means within 4
// standard errors. The still at the shutter's middle must fail the same test (the blur shows).
void expect_blur_is_the_time_integral(const vk::Context& ctx, const Scene& scene, ShutterInterval shutter, const char* label) {
  const RenderSettings s = small_independent(32);
  JobResult blurred = render_blurred(ctx, scene, s, shutter, 768);
  EXPECT_EQ(blurred.stats.frames, 768u);
  EXPECT_EQ(blurred.stats.dropped_samples, 0u);
  FrameImage stills = mean_of_stills(ctx, scene, s, shutter.open, shutter.close, 24, 32);
  FrameImage middle = mean_of_stills(ctx, scene, s, 0.5 * (shutter.open + shutter.close), 0.5 * (shutter.open + shutter.close), 1, 768);
  const Agreement g = compare(blurred.image, stills), m = compare(blurred.image, middle);
  std::printf("[ motion blur %s ] image mean %.5f vs stills %.5f (se %.2g, %.2f sigma); mean z^2 %.3f over %zu values, %zu beyond 5 sigma; "
              "against the still at the middle: mean z^2 %.2f\n",
              label, g.mean_a, g.mean_b, g.se, (g.mean_a - g.mean_b) / g.se, g.mean_z2, g.values, g.outliers, m.mean_z2);
  EXPECT_LT(std::fabs(g.mean_a - g.mean_b), 4.0 * g.se) << label;
  EXPECT_LT(g.mean_z2, 1.15) << label;
  EXPECT_GT(g.mean_z2, 0.5) << label << ": the variances are far too large to test anything";
  EXPECT_LT(double(g.outliers), 1e-3 * g.values + 2.0) << label;
  EXPECT_GT(m.mean_z2, 2.0) << label << ": the blurred image equals the still at the middle of the shutter";
}

Scene motion_scene() { return load_scene(source_path("assets/motion_blur.gltf")); }

TEST_F(MotionBlur, RigidTranslationAndRotationEqualTheMeanOfStills) {
  Scene scene = motion_scene();
  ASSERT_EQ(scene.animations.size(), 1u);
  expect_blur_is_the_time_integral(ctx(), scene, ShutterInterval{0.0, 1.0}, "boxes");
}

// A camera node sliding sideways in front of a row of emissive quads: the camera's motion blurs.
std::string moving_camera_file() {
  GltfWriter w;
  for (int i = 0; i < 4; ++i) {
    const float c = 0.25f + 0.25f * i;
    w.material("{\"pbrMetallicRoughness\":{\"baseColorFactor\":[0.5,0.5,0.5,1]},\"emissiveFactor\":[" + std::to_string(c) + ",1," +
               std::to_string(1.0f - c) + "]}");
    add_node(w, quad_mesh(w, {-0.9f + 0.6f * i, 0.0f, 0.0f}, {0.2f, 0, 0}, {0, 0.6f, 0}, i));
  }
  w.camera("{\"type\":\"perspective\",\"perspective\":{\"yfov\":0.8,\"znear\":0.01}}");
  const int cam = w.node("{\"camera\":0,\"translation\":[-0.3,0,2]}");
  w.root(cam);
  std::vector<float> times{0.0f, 1.0f}, moves{-0.3f, 0.0f, 2.0f, 0.3f, 0.0f, 2.0f};
  const int in = w.accessor(w.view(times), kFloat, 2, "SCALAR"), out = w.accessor(w.view(moves), kFloat, 2, "VEC3");
  w.animations.push_back("{\"samplers\":[{\"input\":" + std::to_string(in) + ",\"output\":" + std::to_string(out) +
                         ",\"interpolation\":\"LINEAR\"}],\"channels\":[{\"sampler\":0,\"target\":{\"node\":" + std::to_string(cam) +
                         ",\"path\":\"translation\"}}]}");
  return w.write_gltf("motion_blur_camera");
}

TEST_F(MotionBlur, CameraMotionEqualsTheMeanOfStills) {
  Scene scene = load_scene(moving_camera_file());
  ASSERT_GE(scene.camera_node, 0);
  expect_blur_is_the_time_integral(ctx(), scene, ShutterInterval{0.0, 1.0}, "camera");
}

bool same_bits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

FrameImage render_still(const vk::Context& ctx, Scene scene, const RenderSettings& s, double t, uint32_t spp) {
  apply_animations(scene, AnimationSelection{}, t);
  RenderSession session(ctx, std::move(scene));
  RenderJob job;
  job.settings = s;
  job.budget.spp = spp;
  return session.render(job).image;
}

RenderSettings small_sobol() {
  RenderSettings s;
  s.width = s.height = 32;
  s.seed = 9;
  return s;
}

TEST_F(MotionBlur, ZeroLengthShutterIsTheStillBitForBit) {
  const Scene scene = motion_scene();  // at its rest pose: the shutter poses its own copy
  const RenderSettings s = small_sobol();
  FrameImage still = render_still(ctx(), scene, s, 0.3, 16);
  FrameImage zero = render_blurred(ctx(), scene, s, ShutterInterval{0.3, 0.3}, 16).image;
  EXPECT_TRUE(same_bits(zero.mean, still.mean)) << "a zero-length shutter differs from the still at its instant";
  FrameImage elsewhere = render_still(ctx(), scene, s, 0.6, 16);
  EXPECT_FALSE(same_bits(elsewhere.mean, still.mean)) << "the scene does not move between 0.3 and 0.6";
  // In tiles (each tile re-poses frame by frame) the image is the same too.
  RenderSession session(ctx(), scene);
  RenderJob job;
  job.settings = s;
  job.budget.spp = 16;
  job.shutter = ShutterInterval{0.3, 0.3};
  job.tile_width = job.tile_height = 16;
  JobResult tiled = session.render(job);
  ASSERT_TRUE(tiled.tiles.tiled());
  EXPECT_TRUE(same_bits(tiled.image.mean, still.mean));
}

TEST_F(MotionBlur, ShutterPastTheLastKeyIsTheStillAtTheLastKey) {
  const Scene scene = motion_scene();
  ASSERT_EQ(scene.animations[0].duration(), 1.0);
  const RenderSettings s = small_sobol();
  FrameImage last = render_still(ctx(), scene, s, 1.0, 16);
  FrameImage past = render_blurred(ctx(), scene, s, ShutterInterval{1.5, 4.0}, 16).image;
  EXPECT_TRUE(same_bits(past.mean, last.mean)) << "a shutter past the last key differs from the still at the last key";
  // A shutter across the last key is not that still.
  FrameImage across = render_blurred(ctx(), scene, s, ShutterInterval{0.5, 1.5}, 16).image;
  EXPECT_FALSE(same_bits(across.mean, last.mean));
}

// A tiled blurred render equals the untiled one: every tile poses frame i at frame i's instant.
TEST_F(MotionBlur, TiledEqualsUntiled) {
  const Scene scene = motion_scene();
  RenderSettings s = small_sobol();
  RenderSession session(ctx(), scene);
  RenderJob job;
  job.settings = s;
  job.budget.spp = 8;
  job.shutter = ShutterInterval{0.0, 1.0};
  FrameImage whole = session.render(job).image;
  job.tile_width = job.tile_height = 16;
  FrameImage tiled = session.render(job).image;
  EXPECT_TRUE(same_bits(whole.mean, tiled.mean));
}

TEST_F(MotionBlur, TemporalReuseIsRefused) {
  RenderSession session(ctx(), motion_scene());
  RenderJob job;
  job.settings = small_sobol();
  job.settings.temporal.enabled = true;
  job.budget.spp = 1;
  job.shutter = ShutterInterval{0.0, 1.0};
  EXPECT_THROW(session.plan(job), InputError);
  job.settings.temporal.enabled = false;
  job.shutter = ShutterInterval{1.0, 0.0};
  EXPECT_THROW(session.plan(job), InputError);
}

// ---------------------------------------------------------------------------------------------
// rfpt render --shutter

TEST(MotionBlurCli, ShutterRendersAndBadShutterExitsTwo) {
  const std::string scene = source_path("assets/motion_blur.gltf");
  auto render = [&](const std::string& stem, std::vector<std::string> extra) {
    std::vector<std::string> a{"render", scene, "--out", output_path(stem + ".exr"), "--size", "16x16", "--spp", "4", "--quiet"};
    a.insert(a.end(), extra.begin(), extra.end());
    return run_rfpt(a);
  };
  RunResult ok = render("mb_cli_ok", {"--shutter", "0,1"});
  ASSERT_EQ(ok.exit_code, 0) << ok;
  RgbImage img = read_exr(output_path("mb_cli_ok.exr"));
  EXPECT_EQ(img.width, 16);
  for (const char* bad : {"1,0", "a,1", "0,b", "0", "0,1,2", "nan,1", "0,inf", ",1", "0,"}) {
    const std::string stem = std::string("mb_cli_bad_") + std::to_string(std::hash<std::string>{}(bad) % 100000);
    RunResult r = render(stem, {"--shutter", bad});
    EXPECT_EQ(r.exit_code, 2) << bad << "\n" << r;
    EXPECT_EQ(r.err.rfind("rfpt: error: ", 0), 0u) << r;
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "not one line: " << r;
    EXPECT_NE(r.err.find("--shutter"), std::string::npos) << r;
    EXPECT_FALSE(std::filesystem::exists(output_path(stem + ".exr"))) << bad;
  }
  RunResult with_time = render("mb_cli_time", {"--shutter", "0,1", "--time", "0.5"});
  EXPECT_EQ(with_time.exit_code, 2) << with_time;
  RunResult help = run_rfpt({"render", "--help"});
  EXPECT_NE(help.out.find("--shutter OPEN,CLOSE"), std::string::npos);
}

}  // namespace
}  // namespace rfpt::test
