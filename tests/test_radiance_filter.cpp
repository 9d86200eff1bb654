// Radiance filtering (--method rf): equals path tracing when the kernel vanishes, beats it at
// equal spp on the Cornell box, stays consistent as spp grows, and its estimator is unbiased for
// constant incident radiance on a flat Lambertian surface.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "io/image_io.h"
#include "io/metrics.h"
#include "passes/filter_pass.h"
#include "test_support.h"

namespace rfpt::test {
namespace {

class RadianceFilter : public GpuTest {};

RenderSettings rf_settings(uint32_t size, uint32_t seed) {
  RenderSettings s;
  s.width = s.height = size;
  s.seed = seed;
  s.method = Method::RadianceFiltering;
  return s;
}

TEST_F(RadianceFilter, VanishingKernelEqualsPathTracing) {
  RenderSettings pt;
  pt.width = pt.height = 48;
  pt.seed = 5;
  RenderSettings rf = rf_settings(48, 5);
  rf.rf.threshold = 1e9f;  // needs one sample: the kernel is below a pixel footprint
  FrameImage a = render_scene(ctx(), "builtin:cornell", pt, 4);
  FrameImage b = render_scene(ctx(), "builtin:cornell", rf, 4);
  double worst = 0.0;
  for (size_t i = 0; i < a.mean.size(); ++i) worst = std::max(worst, std::fabs(a.mean[i] - b.mean[i]) / (std::fabs(a.mean[i]) + 1e-3));
  for (float r : b.rf_radius_px) ASSERT_LE(r, 1.0f);
  for (float g : b.rf_gathered) ASSERT_LE(g, 1.0f);
  std::printf("[ rf = pt ] worst relative difference %.3g\n", worst);
  EXPECT_LT(worst, 1e-4);
}

struct Reference {
  RgbImage mean;
};

// relMSE against the Mitsuba reference and the image mean, for one method at one spp.
struct Errors {
  double relmse, mean, ref_mean;
};
Errors errors(const FrameImage& img, const RgbImage& ref) {
  ImageMetrics m = compare_images(img.mean, ref.rgb);
  double a = 0, b = 0;
  for (size_t i = 0; i < ref.rgb.size(); ++i) {
    a += img.mean[i];
    b += ref.rgb[i];
  }
  return {m.relmse, a / ref.rgb.size(), b / ref.rgb.size()};
}

TEST_F(RadianceFilter, BeatsPathTracingAtEqualSppWithoutEnergyLoss) {
  RgbImage ref = read_exr(source_path("tests/reference/cornell_64.exr"));
  for (uint32_t spp : {1u, 4u, 16u}) {
    RenderSettings pt;
    pt.width = pt.height = 64;
    pt.seed = 21;
    FrameImage pt_img = render_scene(ctx(), "builtin:cornell", pt, spp);
    Errors ept = errors(pt_img, ref);
    double pt_mean, pt_se;
    image_mean(pt_img, &pt_mean, &pt_se);
    Errors erf = errors(render_scene(ctx(), "builtin:cornell", rf_settings(64, 21), spp), ref);
    std::printf("[ rf vs pt ] %2u spp: relMSE pt %.4f rf %.4f (x%.1f); mean pt %.4f rf %.4f ref %.4f\n", spp, ept.relmse, erf.relmse,
                ept.relmse / erf.relmse, ept.mean, erf.mean, erf.ref_mean);
    EXPECT_LT(erf.relmse, 0.5 * ept.relmse) << spp << " spp";
    // No energy lost or gained: against the path tracer's mean over the same paths (same seed),
    // and against the reference within a few percent plus the low-spp noise of that mean.
    EXPECT_NEAR(erf.mean / ept.mean, 1.0, 0.03) << spp << " spp: the filter lost or gained energy";
    EXPECT_NEAR(erf.mean / erf.ref_mean, 1.0, 0.03 + 4.0 * pt_se / pt_mean) << spp << " spp";
  }
}

TEST_F(RadianceFilter, ConsistentAsSppGrows) {
  RgbImage ref = read_exr(source_path("tests/reference/cornell_64.exr"));
  RenderSettings s = rf_settings(64, 8);
  Scene scene = load_scene("builtin:cornell");
  Renderer rf(ctx(), scene, s);
  RenderSettings p = s;
  p.method = Method::PathTracing;
  Renderer pt(ctx(), scene, p);
  double previous = 1e30;
  uint32_t done = 0;
  for (uint32_t spp : {4u, 16u, 64u, 256u}) {
    rf.render(spp - done);
    pt.render(spp - done);
    done = spp;
    FrameImage a = rf.resolve(), b = pt.resolve();
    double e_rf = compare_images(a.mean, ref.rgb).relmse, e_pt = compare_images(b.mean, ref.rgb).relmse;
    double mean_radius = 0;
    for (float r : a.rf_radius_px) mean_radius += r;
    mean_radius /= a.rf_radius_px.size();
    std::printf("[ consistency ] %3u spp: relMSE rf %.5f pt %.5f, mean kernel radius %.2f px\n", spp, e_rf, e_pt, mean_radius);
    EXPECT_LT(e_rf, previous) << "error must fall as spp grows";
    previous = e_rf;
    if (spp == 256u) {
      // "No worse than PT beyond noise": the relMSE of ~12k values has a relative spread of
      // about sqrt(2/12288) ~ 1.3 %; allow 4 of those.
      EXPECT_LT(e_rf, e_pt * (1.0 + 4.0 * std::sqrt(2.0 / a.mean.size())));
    }
  }
}

// Constant incident radiance L = 1 on a flat Lambertian plane of albedo a: every radiance sample
// gives f L cos / p = a on average; the filtered estimate must be unbiased. With uniform
// hemisphere samples (p = 1 / 2 pi) each sample is noisy (variance a^2 / 3) and the copy estimator
// must be unbiased within the standard error; with cosine samples (the BSDF's own pdf, which the
// MIS mode assumes) the noise comes from the radiance instead, L = 2u with u uniform (mean 1,
// variance 1/3), so both modes must again be unbiased within the standard error.
struct FlatCase {
  uint32_t mode;
  bool uniform;
  const char* name;
};
class FlatFurnace : public GpuTest, public ::testing::WithParamInterface<FlatCase> {};
TEST_P(FlatFurnace, FilteredEstimateIsUnbiased) {
  const FlatCase c = GetParam();
  const uint32_t W = 64, H = 64, frames = 64;
  const float albedo = 0.5f, spacing = 0.01f;
  size_t n = size_t(W) * H;
  const VkBufferUsageFlags sb = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
  vk::Buffer gbuffer(ctx(), n * sizeof(gpu::GBufferTexel), sb, true);
  vk::Buffer samples(ctx(), n * sizeof(gpu::RadianceSample), sb, true);
  vk::Buffer direct(ctx(), n * sizeof(glm::vec4), sb, true);
  vk::Buffer stats(ctx(), n * sizeof(gpu::PixelStats), sb, true);
  vk::Buffer accum(ctx(), n * sizeof(gpu::AccumPixel), sb, true);
  vk::Buffer counters(ctx(), sizeof(gpu::Counters), sb, true);
  vk::Buffer aov(ctx(), n * sizeof(gpu::FilterAov), sb, true);
  std::memset(stats.mapped(), 0, n * sizeof(gpu::PixelStats));
  std::memset(accum.mapped(), 0, n * sizeof(gpu::AccumPixel));
  std::memset(counters.mapped(), 0, sizeof(gpu::Counters));
  std::memset(direct.mapped(), 0, n * sizeof(glm::vec4));
  auto* g = static_cast<gpu::GBufferTexel*>(gbuffer.mapped());
  glm::vec3 cam(0.32f, 1.0f, 0.32f);
  for (uint32_t y = 0; y < H; ++y)
    for (uint32_t x = 0; x < W; ++x) {
      glm::vec3 p(x * spacing, 0.0f, y * spacing);
      gpu::GBufferTexel& t = g[y * W + x];
      t.position = glm::vec4(p, spacing * spacing);
      t.normal = glm::vec4(0, 1, 0, 0.0f);
      t.shading = glm::vec4(0, 1, 0, 1.0f);
      t.base_color = glm::vec4(albedo, albedo, albedo, 0.0f);
      t.specular = glm::vec4(1, 1, 1, float(RFPT_GBUFFER_FILTER));
      t.wo = glm::vec4(glm::normalize(cam - p), 0.0f);
    }
  FilterPass pass(ctx(), FilterBuffers{gbuffer, samples, direct, stats, accum, counters, aov});
  std::mt19937 rng(1234);
  std::uniform_real_distribution<float> u01(0.0f, 1.0f);
  auto* rs = static_cast<gpu::RadianceSample*>(samples.mapped());
  for (uint32_t f = 0; f < frames; ++f) {
    for (size_t i = 0; i < n; ++i) {
      float u = u01(rng), phi = 6.2831853f * u01(rng);
      float z = c.uniform ? u : std::sqrt(u), r = std::sqrt(std::max(0.0f, 1 - z * z));
      float pdf = c.uniform ? 1.0f / 6.2831853f : z / 3.14159265f;
      if (!(pdf > 0.0f)) z = 1.0f, r = 0.0f, pdf = 1.0f / 3.14159265f;
      rs[i].direction_pdf = glm::vec4(r * std::cos(phi), z, r * std::sin(phi), pdf);
      float L = c.uniform ? 1.0f : 2.0f * u01(rng);
      rs[i].radiance = glm::vec4(L, L, L, 1);
    }
    gpu::FilterConstants pc{};
    pc.width = W;
    pc.height = H;
    pc.frame = f;
    pc.mode = c.mode;
    pc.threshold = 0.002f;  // demands many samples: the kernel stays wide
    pc.max_window = 6.0f;
    pc.alpha = 2.0f / 3.0f;
    pc.seed = 3;
    vk::submit_now(ctx(), [&](VkCommandBuffer cmd) {
      pass.record(cmd, pc);
      vk::buffer_barrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_WRITE_BIT, VK_PIPELINE_STAGE_HOST_BIT,
                         VK_ACCESS_HOST_READ_BIT);
    });
  }
  auto* a = static_cast<gpu::AccumPixel*>(accum.mapped());
  auto* av = static_cast<gpu::FilterAov*>(aov.mapped());
  double sum = 0.0, gathered = 0.0;
  for (size_t i = 0; i < n; ++i) {
    sum += (double(a[i].sum.x) - a[i].comp.x) / a[i].sum.w;
    gathered += av[i].values.y;
  }
  double mean = sum / n;
  gathered /= n;
  // Filtering correlates neighbours, so count one independent value per kernel window: the
  // standard error is that of frames * n / window-area independent samples of variance a^2/3.
  double window_area = std::pow(2.0 * 6.0 + 1.0, 2.0);
  double se = albedo / std::sqrt(3.0) / std::sqrt(frames * n / window_area);  // both cases: variance a^2/3 per sample
  std::printf("[ flat furnace %s ] mean %.6f (expected %.5f, se %.5f), %.1f samples gathered per pixel\n", c.name, mean, albedo, se,
              gathered);
  EXPECT_GT(gathered, 4.0) << "the kernel did not gather neighbours";
  EXPECT_LT(std::fabs(mean - albedo), 4.0 * se);
}
INSTANTIATE_TEST_SUITE_P(Modes, FlatFurnace,
                         ::testing::Values(FlatCase{RFPT_RF_MODE_COPY, true, "copy_uniform"}, FlatCase{RFPT_RF_MODE_COPY, false, "copy_cosine"},
                                           FlatCase{RFPT_RF_MODE_MIS, false, "mis_cosine"}),
                         [](const auto& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace rfpt::test
