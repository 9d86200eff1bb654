// Radiance filtering (--method rf): equals path tracing when the kernel vanishes, beats it at
// equal spp on the Cornell box, stays consistent as spp grows, and its estimator is unbiased for
// constant incident radiance on a flat Lambertian surface.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <memory>
#include <random>
#include <vector>

#include "camera/camera_model.h"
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

// The tap budget is spent in whole rings of equal pixel distance (an isotropic disk): a budget
// between two ring sizes rounds down, and the full budget is the disk of radius RFPT_GATHER_APRON.
TEST(TapRings, BudgetRoundsDownToWholeRings) {
  EXPECT_EQ(tap_count_within(0), 1u);
  EXPECT_EQ(tap_count_within(1), 5u);
  EXPECT_EQ(tap_count_within(2), 9u);
  EXPECT_EQ(tap_count_within(16), RFPT_RF_MAX_TAPS);
  EXPECT_EQ(tap_radius2_for_budget(RFPT_RF_MAX_TAPS), 16u);
  EXPECT_EQ(tap_radius2_for_budget(48), 15u);  // 45 taps: the ring at d^2 = 16 would make 49
  EXPECT_EQ(tap_radius2_for_budget(21), 7u);   // d^2 <= 5 holds 21, no pixel lies at 6 or 7
  EXPECT_EQ(tap_radius2_for_budget(20), 4u);   // 13 taps
  EXPECT_EQ(tap_radius2_for_budget(1), 0u);    // the pixel alone
  for (uint32_t budget = 1; budget <= RFPT_RF_MAX_TAPS; ++budget) {
    uint32_t r2 = tap_radius2_for_budget(budget);
    EXPECT_LE(tap_count_within(r2), budget);
    if (r2 < 16) EXPECT_GT(tap_count_within(r2 + 1), budget);
  }
}

// With --rf-direct the pixel's own NEE sample comes back from its DirectRecord, whose direction
// is octahedral-packed (at most ~3e-5 rad off): its cosine is then off by up to 3e-5 tan(theta)
// relative, 4.3e-4 at a grazing 86 degrees, the bound used there. A lost or doubled term (the
// emission its BSDF sample found, the light sample itself) would be off by percents.
TEST_F(RadianceFilter, VanishingKernelEqualsPathTracing) {
  RenderSettings pt;
  pt.width = pt.height = 48;
  pt.seed = 5;
  FrameImage a = render_scene(ctx(), "builtin:cornell", pt, 4);
  for (bool filter_direct : {false, true}) {
    RenderSettings rf = rf_settings(48, 5);
    rf.rf.threshold = 1e9f;  // needs one sample: the kernel is below a pixel footprint
    rf.rf.filter_direct = filter_direct;
    FrameImage b = render_scene(ctx(), "builtin:cornell", rf, 4);
    double worst = 0.0;
    for (size_t i = 0; i < a.mean.size(); ++i) worst = std::max(worst, std::fabs(a.mean[i] - b.mean[i]) / (std::fabs(a.mean[i]) + 1e-3));
    for (float r : b.rf_radius_px) ASSERT_LE(r, 1.0f);
    for (float g : b.rf_gathered) ASSERT_LE(g, 1.0f);
    std::printf("[ rf = pt ] %s: worst relative difference %.3g\n", filter_direct ? "rf-direct" : "rf", worst);
    EXPECT_LT(worst, filter_direct ? 3e-5 * std::tan(86.0 * M_PI / 180.0) : 1e-4) << (filter_direct ? "--rf-direct" : "rf");
  }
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
    // Standard error of the image mean from PT's own per-pixel deviations from the reference:
    // unlike the variance layer it exists at 1 spp, and it holds for stratified samples too.
    double pt_mean = ept.mean, dev2 = 0.0;
    for (size_t i = 0; i < ref.rgb.size(); ++i) dev2 += double(pt_img.mean[i] - ref.rgb[i]) * (pt_img.mean[i] - ref.rgb[i]);
    double pt_se = std::sqrt(dev2) / ref.rgb.size();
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

// --rf-direct shares the primary hit's light sample (and the emission its BSDF sample found, its
// MIS partner) with the neighbours. At 1 spp, where the Cornell box's soft shadows and the
// grazing light on the walls are what per-pixel direct light leaves noisy, that must lower the
// error against the Mitsuba reference beyond the seed-to-seed spread, and keep the energy: the
// image mean equals the path tracer's over the same paths.
TEST_F(RadianceFilter, FilteringDirectLightCutsOneSampleNoise) {
  RgbImage ref = read_exr(source_path("tests/reference/cornell_64.exr"));
  const int seeds = 6;
  std::vector<double> e_rf, e_direct;
  for (int k = 0; k < seeds; ++k) {
    RenderSettings s = rf_settings(64, 300 + k);
    Errors a = errors(render_scene(ctx(), "builtin:cornell", s, 1), ref);
    s.rf.filter_direct = true;
    FrameImage img = render_scene(ctx(), "builtin:cornell", s, 1);
    Errors b = errors(img, ref);
    RenderSettings pt = s;
    pt.method = Method::PathTracing;
    Errors c = errors(render_scene(ctx(), "builtin:cornell", pt, 1), ref);
    EXPECT_NEAR(b.mean / c.mean, 1.0, 0.03) << "seed " << 300 + k << ": --rf-direct lost or gained energy";
    e_rf.push_back(a.relmse);
    e_direct.push_back(b.relmse);
  }
  auto mean_se = [](const std::vector<double>& v, double* se) {
    double m = 0, q = 0;
    for (double x : v) m += x;
    m /= v.size();
    for (double x : v) q += (x - m) * (x - m);
    *se = std::sqrt(q / (v.size() - 1) / v.size());
    return m;
  };
  double se_rf, se_direct;
  double m_rf = mean_se(e_rf, &se_rf), m_direct = mean_se(e_direct, &se_direct);
  std::printf("[ rf-direct ] 1 spp relMSE: rf %.4f +- %.4f, rf-direct %.4f +- %.4f (%d seeds)\n", m_rf, se_rf, m_direct, se_direct, seeds);
  EXPECT_LT(m_direct + 3.0 * std::sqrt(se_rf * se_rf + se_direct * se_direct), m_rf);
}

TEST_F(RadianceFilter, ConsistentAsSppGrows) {
  RgbImage ref = read_exr(source_path("tests/reference/cornell_64.exr"));
  expect_rf_consistent(ctx(), load_scene("builtin:cornell"), rf_settings(64, 8), ref.rgb, "cornell");
}

TEST_F(RadianceFilter, ConsistentAsSppGrowsWithDirectLightFiltered) {
  RgbImage ref = read_exr(source_path("tests/reference/cornell_64.exr"));
  RenderSettings s = rf_settings(64, 8);
  s.rf.filter_direct = true;
  expect_rf_consistent(ctx(), load_scene("builtin:cornell"), s, ref.rgb, "cornell, --rf-direct");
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
// A flat Lambertian plane seen from above, one pixel per spacing^2, fed with synthetic radiance
// samples frame by frame straight into the filter pass: incident radiance L(pixel) * 2u (or 1),
// directions uniform or cosine. The trace pass's moments and gather records are written as the
// trace pass would (the records by the shaders' own packing code).
struct FlatPlane {
  static constexpr uint32_t W = 64, H = 64;
  static constexpr float albedo = 0.5f, spacing = 0.01f;
  size_t n = size_t(W) * H;
  std::vector<gpu::GBufferTexel> g;  // the G-buffer, stored split as the trace pass stores it
  vk::Buffer gbuffer_geometry, gbuffer_material, samples, direct, stats, accum, counters, aov, records, record_history, temporal;
  std::unique_ptr<FilterPass> pass;
  std::mt19937 rng{1234};
  FlatPlane(const vk::Context& ctx) {
    const VkBufferUsageFlags sb = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
    const VkBufferUsageFlags tb = sb | VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT;
    gbuffer_geometry = vk::Buffer(ctx, n * sizeof(gpu::GBufferGeometry), tb, true);
    gbuffer_material = vk::Buffer(ctx, n * sizeof(gpu::GBufferMaterial), tb, true);
    samples = vk::Buffer(ctx, n * sizeof(gpu::RadianceSample), tb, true);
    direct = vk::Buffer(ctx, n * sizeof(glm::vec4), tb, true);
    stats = vk::Buffer(ctx, n * sizeof(gpu::PixelStats), tb, true);
    accum = vk::Buffer(ctx, n * sizeof(gpu::AccumPixel), sb, true);
    counters = vk::Buffer(ctx, sizeof(gpu::Counters), sb, true);
    aov = vk::Buffer(ctx, n * sizeof(gpu::FilterAov), sb, true);
    size_t nr = gpu::gather_record_count(W, H);
    records = vk::Buffer(ctx, nr * sizeof(gpu::GatherRecord), tb, true);
    record_history = vk::Buffer(ctx, sizeof(gpu::GatherRecord), tb, true);  // read only under motion (RFPT_RF_FLAG_TEMPORAL)
    temporal = vk::Buffer(ctx, sizeof(gpu::TemporalConstants), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true);
    std::memset(records.mapped(), 0, nr * sizeof(gpu::GatherRecord));  // the apron: empty records
    std::memset(stats.mapped(), 0, n * sizeof(gpu::PixelStats));
    std::memset(accum.mapped(), 0, n * sizeof(gpu::AccumPixel));
    std::memset(counters.mapped(), 0, sizeof(gpu::Counters));
    std::memset(direct.mapped(), 0, n * sizeof(glm::vec4));
    g.resize(n);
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
    auto* geometry = static_cast<gpu::GBufferGeometry*>(gbuffer_geometry.mapped());
    auto* material = static_cast<gpu::GBufferMaterial*>(gbuffer_material.mapped());
    for (size_t i = 0; i < n; ++i) {
      geometry[i] = {g[i].position, g[i].normal, g[i].shading};
      material[i] = {g[i].base_color, g[i].specular, g[i].wo};
    }
    pass = std::make_unique<FilterPass>(ctx, FilterBuffers{gbuffer_geometry, gbuffer_material, samples, direct, stats, accum, counters, aov, records, record_history, temporal, records, record_history});
  }
  // One frame: radiance scale(i) per pixel, then the filter pass with these constants.
  template <class Scale>
  void frame(const vk::Context& ctx, gpu::FilterConstants pc, bool uniform, Scale scale) {
    std::uniform_real_distribution<float> u01(0.0f, 1.0f);
    auto* rs = static_cast<gpu::RadianceSample*>(samples.mapped());
    auto* st = static_cast<gpu::PixelStats*>(stats.mapped());
    auto* rec = static_cast<gpu::GatherRecord*>(records.mapped());
    for (size_t i = 0; i < n; ++i) {
      float u = u01(rng), phi = 6.2831853f * u01(rng);
      float z = uniform ? u : std::sqrt(u), r = std::sqrt(std::max(0.0f, 1 - z * z));
      float pdf = uniform ? 1.0f / 6.2831853f : z / 3.14159265f;
      if (!(pdf > 0.0f)) z = 1.0f, r = 0.0f, pdf = 1.0f / 3.14159265f;
      rs[i].direction_pdf = glm::vec4(r * std::cos(phi), z, r * std::sin(phi), pdf);
      float L = scale(i) * (uniform ? 1.0f : 2.0f * u01(rng));
      rs[i].radiance = glm::vec4(L, L, L, 1);
      glm::vec3 wj(rs[i].direction_pdf), pos(g[i].position), lp(L / pdf);
      gpu::GatherRecord& record = rec[gpu::gather_index(uint32_t(i % W), uint32_t(i / W), W)];
      record.position_normal = glm::uvec4(glm::floatBitsToUint(pos), gpu::normal_pack10(glm::vec3(g[i].normal)));
      record.throughput_direction = glm::uvec4(glm::floatBitsToUint(lp), gpu::oct_pack(wj));
      // The trace pass keeps these moments (f cos / p * L, its square, direct, frames).
      float y = albedo / 3.14159265f * z / pdf * L;
      st[i].moments += glm::vec4(y, y * y, 0.0f, 1.0f);
    }
    pc.width = W;
    pc.height = H;
    vk::submit_now(ctx, [&](VkCommandBuffer cmd) {
      pass->record(cmd, pc);
      vk::buffer_barrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_WRITE_BIT, VK_PIPELINE_STAGE_HOST_BIT,
                         VK_ACCESS_HOST_READ_BIT);
    });
  }
  double mean_of(size_t i) const {
    auto* a = static_cast<const gpu::AccumPixel*>(accum.mapped());
    return (double(a[i].sum.x) - a[i].comp.x) / a[i].sum.w;
  }
};

gpu::FilterConstants wide_kernel(uint32_t frame, uint32_t mode) {
  gpu::FilterConstants pc{};
  pc.frame = frame;
  pc.mode = mode;
  pc.threshold = 0.002f;  // demands many samples: the kernel stays wide
  pc.max_window = 6.0f;
  pc.alpha = 2.0f / 3.0f;
  pc.tap_radius2 = 16;  // all 49 taps
  return pc;
}

TEST_P(FlatFurnace, FilteredEstimateIsUnbiased) {
  const FlatCase c = GetParam();
  const uint32_t frames = 64;
  FlatPlane plane(ctx());
  for (uint32_t f = 0; f < frames; ++f) plane.frame(ctx(), wide_kernel(f, c.mode), c.uniform, [](size_t) { return 1.0f; });
  auto* av = static_cast<gpu::FilterAov*>(plane.aov.mapped());
  double sum = 0.0, gathered = 0.0;
  for (size_t i = 0; i < plane.n; ++i) {
    sum += plane.mean_of(i);
    gathered += av[i].values.y;
  }
  const double albedo = FlatPlane::albedo;
  double mean = sum / plane.n;
  gathered /= plane.n;
  // Filtering correlates neighbours, so count one independent value per kernel window (the tap
  // budget's disk of 49 pixels): the standard error is that of frames * n / 49 independent
  // samples of variance a^2/3.
  double se = albedo / std::sqrt(3.0) / std::sqrt(frames * plane.n / 49.0);  // both cases: variance a^2/3 per sample
  std::printf("[ flat furnace %s ] mean %.6f (expected %.5f, se %.5f), %.1f samples gathered per pixel\n", c.name, mean, albedo, se,
              gathered);
  EXPECT_GT(gathered, 4.0) << "the kernel did not gather neighbours";
  EXPECT_LT(std::fabs(mean - albedo), 4.0 * se);
}

// A shadowed strip (a tenth of the light) across the lit plane: the world-space kernel averages
// the lit neighbours into it, the bias no kernel of a few pixels avoids at a shadow edge. The bias
// test (the filtered mean drifting from the pixel's own unfiltered mean by more than 3 standard
// errors) must shrink the kernel there and remove most of that bias, while the open plane keeps
// its wide kernel.
TEST_F(RadianceFilter, BiasTestShrinksKernelsAtShadowEdges) {
  const uint32_t frames = 96;
  auto shade = [](size_t i) { uint32_t y = uint32_t(i / FlatPlane::W); return (y >= 30 && y < 34) ? 0.1f : 1.0f; };
  double strip_bias[2], open_radius[2], strip_radius[2];
  for (int with = 0; with < 2; ++with) {
    FlatPlane plane(ctx());
    for (uint32_t f = 0; f < frames; ++f) {
      gpu::FilterConstants pc = wide_kernel(f, RFPT_RF_MODE_COPY);
      pc.flags = with ? 0u : RFPT_RF_FLAG_NO_BIAS_TEST;
      plane.frame(ctx(), pc, false, shade);
    }
    auto* av = static_cast<gpu::FilterAov*>(plane.aov.mapped());
    double bias = 0, r_open = 0, r_strip = 0;
    size_t n_strip = 0, n_open = 0;
    for (uint32_t y = 8; y < FlatPlane::H - 8; ++y)
      for (uint32_t x = 8; x < FlatPlane::W - 8; ++x) {
        size_t i = size_t(y) * FlatPlane::W + x;
        if (shade(i) < 1.0f) bias += plane.mean_of(i) - FlatPlane::albedo * 0.1, r_strip += av[i].values.x, ++n_strip;
        else if (y < 20 || y >= 44) r_open += av[i].values.x, ++n_open;
      }
    strip_bias[with] = bias / n_strip;
    strip_radius[with] = r_strip / n_strip;
    open_radius[with] = r_open / n_open;
  }
  std::printf("[ bias test ] strip bias %.5f without, %.5f with; kernel radius strip %.2f -> %.2f px, open plane %.2f -> %.2f px\n",
              strip_bias[0], strip_bias[1], strip_radius[0], strip_radius[1], open_radius[0], open_radius[1]);
  // Noise of the strip's mean bias: per-sample variance (0.05)^2/3 over frames x 128 pixels, each
  // correlated over a 49-pixel kernel at worst.
  double se = 0.05 / std::sqrt(3.0) / std::sqrt(frames * 128.0 / 49.0);
  EXPECT_GT(strip_bias[0], 10.0 * se) << "the kernel should leak light into the strip without the test";
  EXPECT_LT(std::fabs(strip_bias[1]), 0.25 * strip_bias[0]) << "the bias test left most of the leak";
  EXPECT_LT(strip_radius[1], 0.75 * strip_radius[0]);
  EXPECT_GT(open_radius[1], 0.9 * open_radius[0]) << "the test must not shrink kernels on the open plane";
}

INSTANTIATE_TEST_SUITE_P(Modes, FlatFurnace,
                         ::testing::Values(FlatCase{RFPT_RF_MODE_COPY, true, "copy_uniform"}, FlatCase{RFPT_RF_MODE_COPY, false, "copy_cosine"},
                                           FlatCase{RFPT_RF_MODE_MIS, false, "mis_cosine"}),
                         [](const auto& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace rfpt::test

namespace rfpt::test {
namespace {

// The textured floor of assets/checker.gltf: which checker square a camera ray hits, from the
// scene's own camera and the floor primitive's vertices (an affine map from world x, z to uv).
struct CheckerFloor {
  gpu::CameraParameters cam;
  glm::dvec3 p0;
  glm::dmat2 to_uv;
  glm::dvec2 uv0;
  double y;
  int squares = 16;
  CheckerFloor(const Scene& scene, uint32_t w, uint32_t h) {
    cam = camera_parameters(scene.camera, w, h);
    for (auto& inst : scene.instances)
      for (auto& p : scene.meshes[inst.mesh].primitives) {
        if (scene.materials[p.material].base_color_tex == RFPT_NO_TEXTURE) continue;
        glm::dvec3 q[3];
        glm::dvec2 t[3];
        for (int k = 0; k < 3; ++k) {
          const gpu::Vertex& v = scene.vertices[p.vertex_offset + scene.indices[p.first_index + k]];
          q[k] = glm::dvec3(inst.transform * glm::vec4(glm::vec3(v.position_u), 1.0f));
          t[k] = glm::dvec2(v.position_u.w, v.normal_v.w);
        }
        y = q[0].y;
        p0 = q[0];
        uv0 = t[0];
        glm::dmat2 dxz(q[1].x - q[0].x, q[1].z - q[0].z, q[2].x - q[0].x, q[2].z - q[0].z);
        glm::dmat2 duv(t[1] - t[0], t[2] - t[0]);
        to_uv = duv * glm::inverse(dxz);
      }
  }
  // Square id hit through image point (px, py), or -1 off the floor.
  int square(double px, double py) const {
    glm::dvec2 ndc(px / cam.film_width * 2.0 - 1.0, py / cam.film_height * 2.0 - 1.0);
    glm::dvec3 d = glm::dvec3(cam.view.forward) + ndc.x * glm::dvec3(cam.view.right) - ndc.y * glm::dvec3(cam.view.up);
    glm::dvec3 o(cam.view.position);
    if (d.y >= 0.0) return -1;
    double t = (y - o.y) / d.y;
    glm::dvec3 p = o + t * d;
    glm::dvec2 uv = uv0 + to_uv * glm::dvec2(p.x - p0.x, p.z - p0.z);
    if (uv.x < 0 || uv.y < 0 || uv.x >= 1 || uv.y >= 1) return -1;
    return int(uv.y * squares) * squares + int(uv.x * squares);
  }
};

TEST_F(RadianceFilter, CheckerboardKeepsContrastWithLessNoise) {
  const uint32_t size = 64;
  const std::string scene_path = source_path("assets/checker.gltf");
  Scene scene = load_scene(scene_path);
  CheckerFloor floor(scene, size, size);
  RenderSettings pt;
  pt.width = pt.height = size;
  pt.seed = 2;
  RenderSettings ref_settings = pt;
  ref_settings.seed = 99;
  FrameImage ref = render_scene(ctx(), scene_path, ref_settings, 512);
  FrameImage a = render_scene(ctx(), scene_path, pt, 4);
  FrameImage b = render_scene(ctx(), scene_path, rf_settings(size, 2), 4);
  // Pixels wholly inside one square (all four corners and the centre agree).
  std::map<int, std::vector<size_t>> pixels;
  for (uint32_t y = 0; y < size; ++y)
    for (uint32_t x = 0; x < size; ++x) {
      int s = floor.square(x + 0.5, y + 0.5);
      if (s < 0) continue;
      bool pure = true;
      for (int c = 0; c < 4; ++c) pure = pure && floor.square(x + (c & 1), y + (c >> 1)) == s;
      if (pure) pixels[s].push_back(y * size + x);
    }
  auto lum = [](const FrameImage& img, size_t i) { return (img.mean[i * 3] + img.mean[i * 3 + 1] + img.mean[i * 3 + 2]) / 3.0; };
  double err_pt = 0, err_rf = 0, bright_ref = 0, dark_ref = 0, bright_rf = 0, dark_rf = 0;
  int n_squares = 0, n_bright = 0, n_dark = 0;
  std::vector<double> ref_means;
  for (auto& [s, px] : pixels) {
    if (px.size() < 3) continue;
    double r = 0, p = 0, f = 0;
    for (size_t i : px) {
      r += lum(ref, i);
      p += lum(a, i);
      f += lum(b, i);
    }
    r /= px.size();
    p /= px.size();
    f /= px.size();
    err_pt += std::fabs(p - r) / r;
    err_rf += std::fabs(f - r) / r;
    bool bright = ((s / floor.squares) + (s % floor.squares)) % 2 == 0;
    (bright ? bright_ref : dark_ref) += r;
    (bright ? bright_rf : dark_rf) += f;
    (bright ? n_bright : n_dark)++;
    ++n_squares;
  }
  ASSERT_GT(n_bright, 10);
  ASSERT_GT(n_dark, 10);
  double contrast_ref = (bright_ref / n_bright) / (dark_ref / n_dark);
  double contrast_rf = (bright_rf / n_bright) / (dark_rf / n_dark);
  if (contrast_ref < 1.0) {
    contrast_ref = 1.0 / contrast_ref;
    contrast_rf = 1.0 / contrast_rf;
  }
  // Noise: per-pixel relMSE against the reference over the floor's pure pixels.
  double noise_pt = 0, noise_rf = 0;
  size_t n = 0;
  for (auto& [s, px] : pixels)
    for (size_t i : px) {
      double r = lum(ref, i);
      noise_pt += (lum(a, i) - r) * (lum(a, i) - r) / (r * r + 0.01);
      noise_rf += (lum(b, i) - r) * (lum(b, i) - r) / (r * r + 0.01);
      ++n;
    }
  std::printf("[ checker ] %d squares: contrast ref %.2f rf %.2f; per-square error pt %.3f rf %.3f; floor relMSE pt %.4f rf %.4f\n",
              n_squares, contrast_ref, contrast_rf, err_pt / n_squares, err_rf / n_squares, noise_pt / n, noise_rf / n);
  EXPECT_GT(contrast_ref, 4.0) << "the scene does not show its checkerboard";
  EXPECT_NEAR(contrast_rf / contrast_ref, 1.0, 0.1) << "radiance filtering blurred the texture";
  EXPECT_LT(err_rf, err_pt) << "per-square means";
  EXPECT_LT(noise_rf, 0.5 * noise_pt) << "radiance filtering must lower the noise";
}

}  // namespace
}  // namespace rfpt::test

namespace rfpt::test {
namespace {

// Thin walls: in assets/thin_shelf.gltf a lit shelf top lies 0.1 above the floor it shadows. A
// world-space kernel wider than the gap leaks the top's light onto the shadowed floor; the
// plane-distance and normal tests must stop that while keeping the variance reduction. Regions
// (64x64): shelf top rows 50..53, the shadowed gap row 55, columns 21..43 (tools/make_assets.py).
TEST_F(RadianceFilter, ThinShelfLeakIsReduced) {
  const std::string scene_path = source_path("assets/thin_shelf.gltf");
  RenderSettings pt;
  pt.width = pt.height = 64;
  pt.seed = 4;
  RenderSettings ref_settings = pt;
  ref_settings.seed = 98;
  FrameImage ref = render_scene(ctx(), scene_path, ref_settings, 1024);
  RenderSettings with = rf_settings(64, 4), without = rf_settings(64, 4);
  without.rf.surface_tests = false;
  FrameImage a = render_scene(ctx(), scene_path, pt, 4);
  FrameImage b = render_scene(ctx(), scene_path, with, 4);
  FrameImage c = render_scene(ctx(), scene_path, without, 4);
  auto region = [](const FrameImage& img, int y0, int y1) {
    double s = 0;
    int n = 0;
    for (int y = y0; y <= y1; ++y)
      for (int x = 21; x <= 43; ++x, ++n)
        for (int k = 0; k < 3; ++k) s += img.mean[(y * 64 + x) * 3 + k] / 3.0;
    return s / n;
  };
  double top = region(ref, 50, 53), gap_ref = region(ref, 55, 55);
  double gap_with = region(b, 55, 55), gap_without = region(c, 55, 55), gap_pt = region(a, 55, 55);
  double e_pt = compare_images(a.mean, ref.mean).relmse, e_with = compare_images(b.mean, ref.mean).relmse,
         e_without = compare_images(c.mean, ref.mean).relmse;
  std::printf("[ thin shelf ] top %.4f, gap: reference %.4f, pt %.4f, rf %.4f, rf without surface tests %.4f; "
              "relMSE pt %.4f rf %.4f rf-without %.4f\n", top, gap_ref, gap_pt, gap_with, gap_without, e_pt, e_with, e_without);
  ASSERT_GT(top, 4.0 * gap_ref) << "the scene lost its shadowed gap";
  double leak_without = gap_without - gap_ref, leak_with = gap_with - gap_ref;
  EXPECT_GT(leak_without, 0.5 * gap_ref) << "without the tests the kernel should leak (else this test shows nothing)";
  EXPECT_LT(std::fabs(leak_with), 0.5 * leak_without) << "the surface tests must at least halve the leak";
  EXPECT_LT(e_with, 0.5 * e_pt) << "and keep the variance reduction";
}

}  // namespace
}  // namespace rfpt::test

namespace rfpt::test {
namespace {

// A glass block in front of diffuse walls: builtin:cornell with its large box made of smooth
// glass (ior 1.5, a closed volume) and then of rough glass (roughness 0.3). Smooth glass passes
// through the filter (its own path-traced estimate), rough glass is filtered with its own BSDF
// (its samples from inside the block pass only transmissive receivers' hemisphere test), and no
// pixel may take light across the interface: per region (the glass pixels, the wall and floor pixels within 3
// pixels of the glass, all the other pixels) RF's mean must agree with PT's at equal spp within
// the standard errors (from the per-pixel variances with i.i.d. samples; RF's filtered pixels are
// correlated over the kernel, so there one independent value per 49-pixel tap window counts, as
// in FlatFurnace; its smooth glass pixels pass through and are independent like PT's).
class GlassInFrontOfWall : public GpuTest, public ::testing::WithParamInterface<float> {};
TEST_P(GlassInFrontOfWall, NoLeakAcrossTheInterface) {
  Scene scene = load_scene("builtin:cornell");
  const glm::vec3 tint(0.95f, 0.97f, 0.99f);  // marks the glass in the albedo AOV
  gpu::Material glass{};
  glass.normal_scale = 1.0f;
  glass.alpha_cutoff = 0.5f;
  glass.base_color_tex = glass.metallic_roughness_tex = glass.normal_tex = glass.emissive_tex = RFPT_NO_TEXTURE;
  glass.specular_tex = glass.specular_color_tex = glass.transmission_tex = RFPT_NO_TEXTURE;
  glass.base_color = glm::vec4(tint, 1.0f);
  glass.specular = glm::vec4(1.0f);
  glass.metallic = 0.0f;
  glass.roughness = GetParam();
  glass.transmission = 1.0f;
  glass.ior = 1.5f;
  glass.thickness = 1.0f;
  scene.materials.push_back(glass);
  // The large box: of the instances sharing the box mesh, the one with the larger volume.
  int large = -1;
  float best = 0.0f;
  for (size_t i = 0; i < scene.instances.size(); ++i) {
    float det = std::fabs(glm::determinant(glm::mat3(scene.instances[i].transform)));
    if (scene.meshes[scene.instances[i].mesh].name.find("box") != std::string::npos && det > best) best = det, large = int(i);
  }
  ASSERT_GE(large, 0);
  Mesh m = scene.meshes[scene.instances[large].mesh];
  for (auto& p : m.primitives) p.material = uint32_t(scene.materials.size() - 1);
  scene.meshes.push_back(m);
  scene.instances[large].mesh = uint32_t(scene.meshes.size() - 1);
  ASSERT_TRUE(scene.features() & RFPT_FEATURE_TRANSMISSION);

  const uint32_t size = 64, spp = 64;
  RenderSettings pt;
  pt.width = pt.height = size;
  pt.seed = 31;
  pt.sampler = Sampler::Independent;
  RenderSettings rf = rf_settings(size, 32);
  rf.sampler = Sampler::Independent;
  auto render = [&](const RenderSettings& s, RenderStats* st) {
    Renderer r(ctx(), upload(ctx(), scene), s);
    for (uint32_t done = 0; done < spp; done += 8) r.render(8);
    *st = r.stats();
    return r.resolve();
  };
  RenderStats spt, srf;
  FrameImage a = render(pt, &spt), b = render(rf, &srf);
  EXPECT_EQ(spt.dropped_samples, 0u);
  EXPECT_EQ(srf.dropped_samples, 0u);
  std::vector<int> region(size * size, 2);
  auto is_glass = [&](int i) { return glm::length(glm::vec3(a.albedo[i * 3], a.albedo[i * 3 + 1], a.albedo[i * 3 + 2]) - tint) < 1e-4f; };
  for (int i = 0; i < int(size * size); ++i)
    if (is_glass(i)) region[i] = 0;
  for (int y = 0; y < int(size); ++y)
    for (int x = 0; x < int(size); ++x) {
      if (region[y * size + x] == 0) continue;
      for (int dy = -3; dy <= 3; ++dy)
        for (int dx = -3; dx <= 3; ++dx) {
          int u = x + dx, v = y + dy;
          if (u >= 0 && v >= 0 && u < int(size) && v < int(size) && region[v * size + u] == 0) region[y * size + x] = 1;
        }
    }
  const char* names[3] = {"glass", "wall near glass", "elsewhere"};
  for (int k = 0; k < 3; ++k) {
    double sa = 0, sb = 0, va = 0, vb = 0;
    size_t n = 0;
    for (size_t i = 0; i < size * size; ++i) {
      if (region[i] != k) continue;
      for (int c = 0; c < 3; ++c) {
        sa += a.mean[i * 3 + c];
        sb += b.mean[i * 3 + c];
        va += a.variance[i * 3 + c];
        vb += b.variance[i * 3 + c];
      }
      n += 3;
    }
    ASSERT_GT(n, 30u) << names[k];
    double ma = sa / n, mb = sb / n, se_a = std::sqrt(va) / n, se_b = std::sqrt(vb * (k == 0 && GetParam() < 0.1f ? 1.0 : double(RFPT_RF_MAX_TAPS))) / n;
    double se = std::hypot(se_a, se_b);
    std::printf("[ glass r=%.2f ] %-16s %4zu px: PT %.5f +- %.5f, RF %.5f +- %.5f, z %.2f\n", GetParam(), names[k], n / 3, ma, se_a, mb, se_b,
                (mb - ma) / se);
    EXPECT_LT(std::fabs(mb - ma), 4.0 * se) << names[k];
  }
  // Smooth glass passes through (its own sample only); rough glass is filtered with its own BSDF.
  double gathered = 0.0;
  size_t n_glass = 0;
  for (size_t i = 0; i < size * size; ++i)
    if (region[i] == 0) gathered += b.rf_gathered[i], ++n_glass;
  gathered /= n_glass;
  std::printf("[ glass r=%.2f ] %.1f samples gathered per glass pixel\n", GetParam(), gathered);
  if (GetParam() < 0.1f) EXPECT_LE(gathered, 1.0);
  else EXPECT_GT(gathered, 2.0) << "rough glass should be filtered";
}
INSTANTIATE_TEST_SUITE_P(Roughness, GlassInFrontOfWall, ::testing::Values(0.0f, 0.3f),
                         [](const auto& info) { return info.param == 0.0f ? std::string("smooth") : std::string("rough"); });

}  // namespace
}  // namespace rfpt::test
