// Numerical hard cases: scale invariance of the self-intersection offsets, the running mean past
// 10^6 samples, and NaN/Inf samples dropped and counted.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include <cmath>

#include "shader_runner.h"
#include "test_support.h"

namespace rfpt::test {
namespace {

class Numerics : public GpuTest {};

// The same PCG stream as shaders/common/random.glsl, on the CPU.
uint32_t pcg_hash(uint32_t v) {
  uint32_t state = v * 747796405u + 2891336453u;
  uint32_t word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
  return (word >> 22u) ^ word;
}
float rng_next(uint32_t& state) {
  state = state * 747796405u + 2891336453u;
  uint32_t word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
  word = (word >> 22u) ^ word;
  return float(word >> 8u) * (1.0f / 16777216.0f);
}

TEST_F(Numerics, RunningMeanStaysAccuratePastAMillionSamples) {
  const uint32_t kValues = 1000000, kStreams = 16;
  gpu::AccumTestConstants pc{kValues, 99u, kStreams, 0};
  std::vector<glm::vec4> naive;
  auto results = run_test_shader<gpu::AccumTestConstants, gpu::AccumPixel, glm::vec4>(ctx(), "test_accumulate", pc, kStreams,
                                                                                        std::vector<glm::vec4>{}, kStreams);
  double worst = 0.0;
  for (uint32_t i = 0; i < kStreams; ++i) {
    uint32_t rng = pcg_hash(i ^ pcg_hash(0u ^ pcg_hash(99u + 0x9e3779b9u)));
    double exact[3] = {0, 0, 0};
    for (uint32_t k = 0; k < kValues; ++k) {
      float u = rng_next(rng);
      float x[3] = {u, 10.0f * u * u, 0.1f + u};
      for (int c = 0; c < 3; ++c) exact[c] += x[c];
    }
    const gpu::AccumPixel& a = results[i];
    ASSERT_EQ(a.sum.w, float(kValues));
    for (int c = 0; c < 3; ++c) {
      double e = exact[c] / kValues;
      double got = (double(a.sum[c]) - double(a.comp[c])) / a.sum.w;
      worst = std::max(worst, std::fabs(got - e) / e);
    }
  }
  std::printf("[ accumulate ] worst relative error of the mean after %u samples: %.3g\n", kValues, worst);
  EXPECT_LT(worst, 1e-5);
}

// The path tracer's per-pixel sample points (shaders/common/sobol.glsl, run on the device): every
// power-of-two prefix of every pixel's sequence must be a (0,k,2)-net, one point in each cell of
// every 2^a x 2^(k-a) grid, which Owen scrambling preserves; and the scrambles must differ
// between pixels (else all pixels would share one pattern).
TEST_F(Numerics, SobolPointsAreStratifiedPerPixel) {
  const uint32_t kPoints = 256, kSequences = 16;
  gpu::AccumTestConstants pc{kPoints, 7u, kPoints * kSequences, 0};
  auto pts = run_test_shader<gpu::AccumTestConstants, glm::vec4, glm::vec4>(ctx(), "test_sobol", pc, kPoints * kSequences,
                                                                            std::vector<glm::vec4>{}, 1);
  size_t bad_nets = 0, nets = 0;
  for (uint32_t s = 0; s < kSequences; ++s)
    for (uint32_t k = 0; (1u << k) <= kPoints; ++k)
      for (uint32_t a = 0; a <= k; ++a) {
        uint32_t nx = 1u << a, ny = 1u << (k - a);
        std::vector<int> cells(size_t(nx) * ny, 0);
        for (uint32_t i = 0; i < (1u << k); ++i) {
          glm::vec4 p = pts[s * kPoints + i];
          ASSERT_TRUE(p.x >= 0.0f && p.x < 1.0f && p.y >= 0.0f && p.y < 1.0f) << p.x << " " << p.y;
          ++cells[size_t(std::min(uint32_t(p.y * ny), ny - 1)) * nx + std::min(uint32_t(p.x * nx), nx - 1)];
        }
        ++nets;
        bad_nets += std::any_of(cells.begin(), cells.end(), [](int c) { return c != 1; });
      }
  std::set<float> first;
  for (uint32_t s = 0; s < kSequences; ++s) first.insert(pts[s * kPoints].x);
  std::printf("[ sobol ] %zu of %zu prefix nets stratified; %zu distinct first points over %u pixels\n", nets - bad_nets, nets,
              first.size(), kSequences);
  EXPECT_EQ(bad_nets, 0u);
  EXPECT_EQ(first.size(), size_t(kSequences));
}

double relative_difference_z2(const FrameImage& a, const FrameImage& b) {
  double sum = 0.0;
  size_t n = 0;
  for (size_t i = 0; i < a.mean.size(); ++i) {
    double v = a.variance[i] + b.variance[i];
    if (v <= 0.0) continue;
    double d = a.mean[i] - b.mean[i];
    sum += d * d / v;
    ++n;
  }
  return n ? sum / n : 0.0;
}

// builtin:cornell at 10^-3 and 10^4 must render the same image as at scale 1: self-intersection
// or light leaks at either scale would darken or brighten it far beyond the noise.
class NumericsScale : public GpuTest, public ::testing::WithParamInterface<float> {};
TEST_P(NumericsScale, CornellIsScaleInvariant) {
  RenderSettings s;
  s.width = s.height = 32;
  s.seed = 3;
  s.sampler = Sampler::Independent;  // the z-test needs unbiased per-pixel variances
  FrameImage ref = render_scene(ctx(), "builtin:cornell", s, 64);
  LoadOptions lo;
  lo.scale = GetParam();
  s.seed = 4;  // independent noise, so the variances add
  RenderStats st;
  FrameImage scaled = render_scene(ctx(), "builtin:cornell", s, 64, lo, &st);
  EXPECT_EQ(st.dropped_samples, 0u);
  double m0, se0, m1, se1;
  image_mean(ref, &m0, &se0);
  image_mean(scaled, &m1, &se1);
  double z2 = relative_difference_z2(ref, scaled);
  std::printf("[ scale %g ] mean %.5f vs %.5f (se %.5f), mean z^2 %.3f\n", GetParam(), m1, m0, std::hypot(se0, se1), z2);
  EXPECT_LT(std::fabs(m1 - m0), 4.0 * std::hypot(se0, se1));
  // Independent noise gives E[z^2] = 1; allow for the noisy per-pixel variance estimates.
  EXPECT_LT(z2, 1.5);
}
INSTANTIATE_TEST_SUITE_P(Scales, NumericsScale, ::testing::Values(1e-3f, 1e4f),
                         [](const auto& info) { return info.param < 1.0f ? std::string("milli") : std::string("ten_thousand"); });

TEST_F(Numerics, NanSamplesAreDroppedAndCounted) {
  RenderSettings s;
  s.width = s.height = 16;
  BenchHooks hooks;
  hooks.debug_flags = RFPT_FLAG_INJECT_NAN;
  Renderer r(ctx(), upload(ctx(), load_scene("builtin:cornell")), s, hooks);
  r.render(8);
  const RenderStats& st = r.stats();
  FrameImage img = r.resolve();
  EXPECT_EQ(st.dropped_samples, 8u);
  EXPECT_EQ(img.count[0], 0.0f);
  EXPECT_EQ(img.count[1], 8.0f);
  for (float v : img.mean) ASSERT_TRUE(std::isfinite(v));
}

}  // namespace
}  // namespace rfpt::test
