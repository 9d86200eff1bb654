// Transmission and the BSDF's hard cases in whole renders: the white furnace (builtin:furnace, an
// enclosure of radiance 1 that reflects nothing) with its sphere made of glass. A lossless smooth
// interface conserves energy exactly, so every pixel's mean is 1 (delta lobes carry their whole
// weight; the 1/eta^2 radiance scaling cancels between entry and exit); an index-matched sphere
// (ior 1) vanishes, every pixel exactly 1 with no noise at all. No NaN, no Inf, no dropped sample.
// Rough interfaces lose the energy of multiple scattering between microfacets (single-scattering
// GGX), so there the mean may only fall below 1. The sphere's rim is the grazing-incidence case.
#include <gtest/gtest.h>

#include <cmath>

#include "test_support.h"

namespace rfpt::test {
namespace {

struct GlassCase {
  const char* name;
  float roughness, ior, transmission, metallic;
  float thickness;    // 0: thin-walled
  bool lossless;      // the mean must be exactly 1 within the standard error
  bool noiseless;     // and every pixel exactly 1
};

class FurnaceGlass : public GpuTest, public ::testing::WithParamInterface<GlassCase> {};

Scene furnace_with(const GlassCase& c) {
  Scene scene = load_scene("builtin:furnace");
  bool found = false;
  for (auto& m : scene.materials) {
    if (m.emission.x > 0.0f) continue;  // the enclosure
    m.base_color = glm::vec4(1.0f);
    m.specular = glm::vec4(1.0f);  // the furnace's sphere is Lambertian (specularFactor 0)
    m.roughness = c.roughness;
    m.metallic = c.metallic;
    m.ior = c.ior;
    m.transmission = c.transmission;
    m.thickness = c.thickness;
    found = true;
  }
  EXPECT_TRUE(found);
  return scene;
}

TEST_P(FurnaceGlass, EnergyAndNoNaN) {
  const GlassCase& c = GetParam();
  Scene scene = furnace_with(c);
  ASSERT_TRUE(c.transmission == 0.0f || (scene.features() & RFPT_FEATURE_TRANSMISSION));
  RenderSettings s;
  s.width = s.height = 32;
  s.seed = 11;
  s.sampler = Sampler::Independent;
  // The default 64-bounce guard (the Mitsuba references' max_depth) truncates light trapped near
  // the critical angle at the rim: 0.24 % of the smooth ior-1.5 sphere's energy, 0.7 % at ior 2.4.
  // Energy conservation is a property of the BSDF and the path logic, so it is tested without it.
  s.max_depth = 1024;
  Renderer r(ctx(), upload(ctx(), scene), s);
  const uint32_t spp = 64;
  for (uint32_t done = 0; done < spp; done += 16) r.render(16);
  FrameImage img = r.resolve();
  const RenderStats& st = r.stats();
  double sum = 0.0, var = 0.0, worst = 0.0;
  size_t nonfinite = 0;
  for (size_t i = 0; i < img.mean.size(); ++i) {
    if (!std::isfinite(img.mean[i])) ++nonfinite;
    sum += img.mean[i];
    var += img.variance[i];
    worst = std::max(worst, std::fabs(double(img.mean[i]) - 1.0));
  }
  double n = double(img.mean.size());
  double mean = sum / n, se = std::sqrt(var) / n;
  uint64_t samples = uint64_t(s.width) * s.height * spp;
  std::printf("[ furnace %s ] mean %.6f +- %.6f, worst pixel |m - 1| %.3g, dropped %llu of %llu samples, %.2f rays per sample\n", c.name,
              mean, se, worst, (unsigned long long)st.dropped_samples, (unsigned long long)samples, double(st.rays) / samples);
  EXPECT_EQ(nonfinite, 0u);
  EXPECT_EQ(st.dropped_samples, 0u) << "NaN/Inf samples";
  if (c.noiseless) {
    EXPECT_LT(worst, 1e-5) << "the index-matched sphere must vanish";
  } else if (c.lossless) {
    // Paths still trapped at the 1024-bounce guard, or a refraction lost to rounding right at the
    // critical angle: at most 2e-4 of the energy (measured: 7e-5 at ior 2.4, 0 at 1.5).
    EXPECT_LT(std::fabs(mean - 1.0), 4.0 * se + 2e-4) << "a lossless interface must conserve energy";
  } else {
    // Rough GGX loses the energy of multiple scattering between microfacets, never gains.
    EXPECT_LT(mean, 1.0 + 4.0 * se);
    EXPECT_GT(mean, 0.5);
  }
}

const GlassCase kGlassCases[] = {
    {"ior1_volume_rough", 0.5f, 1.0f, 1.0f, 0.0f, 1.0f, true, true},
    {"ior1_volume_smooth", 0.0f, 1.0f, 1.0f, 0.0f, 1.0f, true, true},
    {"smooth_glass_ior15", 0.0f, 1.5f, 1.0f, 0.0f, 1.0f, true, false},
    {"smooth_glass_ior24", 0.0f, 2.4f, 1.0f, 0.0f, 1.0f, true, false},
    {"roughness_1e-4_glass", 1e-4f, 1.5f, 1.0f, 0.0f, 1.0f, true, false},
    {"roughness_1e-4_metal", 1e-4f, 1.5f, 0.0f, 1.0f, 0.0f, true, true},
    {"roughness_0.0101_glass", 0.0101f, 1.5f, 1.0f, 0.0f, 1.0f, false, false},
    {"roughness_0.0101_metal", 0.0101f, 1.5f, 0.0f, 1.0f, 0.0f, false, false},
    {"rough_glass_r03_ior15", 0.3f, 1.5f, 1.0f, 0.0f, 1.0f, false, false},
    {"rough_glass_r1_ior24", 1.0f, 2.4f, 1.0f, 0.0f, 1.0f, false, false},
    {"smooth_thin_ior15", 0.0f, 1.5f, 1.0f, 0.0f, 0.0f, true, false},
    {"rough_thin_r05", 0.5f, 1.5f, 1.0f, 0.0f, 0.0f, false, false},
};
INSTANTIATE_TEST_SUITE_P(Cases, FurnaceGlass, ::testing::ValuesIn(kGlassCases), [](const auto& info) {
  std::string n = info.param.name;
  for (char& ch : n)
    if (ch == '.' || ch == '-') ch = '_';
  return n;
});


// Beer-Lambert inside a volume: the furnace sphere index-matched (ior 1, so every camera ray goes
// straight through) with attenuationColor 0.5 at attenuationDistance 1. A pixel then sees
// 0.5^chord exactly, chord = 2 sqrt(R^2 - d^2) for the ray's distance d from the centre; the
// level-3 icosphere lies between R = 0.99 and 1, and the pixel's footprint spreads d, which
// bound each central pixel's value from both sides.
TEST_F(FurnaceGlass, BeerLambertAttenuatesByTheChord) {
  GlassCase c{"absorbing", 0.0f, 1.0f, 1.0f, 0.0f, 1.0f, false, false};
  Scene scene = furnace_with(c);
  for (auto& m : scene.materials)
    if (m.emission.x == 0.0f) m.attenuation = glm::vec4(0.5f, 0.5f, 0.5f, 1.0f);
  ASSERT_TRUE(scene.features() & RFPT_FEATURE_VOLUME);
  RenderSettings s;
  s.width = s.height = 32;
  s.seed = 5;
  Renderer r(ctx(), upload(ctx(), scene), s);
  r.render(16);
  FrameImage img = r.resolve();
  EXPECT_EQ(r.stats().dropped_samples, 0u);
  const double tan_half = std::tan(20.0 * M_PI / 180.0), cam_z = 4.0;
  auto dist = [&](double px, double py) {
    double nx = (2.0 * px / s.width - 1.0) * tan_half, ny = (1.0 - 2.0 * py / s.height) * tan_half;
    return cam_z * std::sqrt(nx * nx + ny * ny) / std::sqrt(nx * nx + ny * ny + 1.0);
  };
  size_t checked = 0;
  double worst = -1.0;
  for (uint32_t y = 10; y < 22; ++y)
    for (uint32_t x = 10; x < 22; ++x) {
      double dmin = 1e9, dmax = 0.0;
      for (int k = 0; k < 4; ++k) {
        double d = dist(x + (k & 1), y + (k >> 1));
        dmin = std::min(dmin, d), dmax = std::max(dmax, d);
      }
      if (x == 16 || y == 16) dmin = 0.0;  // the footprint straddles an axis
      if (dmax > 0.95) continue;
      double lo = std::pow(0.5, 2.0 * std::sqrt(1.0 - dmin * dmin)), hi = std::pow(0.5, 2.0 * std::sqrt(0.99 * 0.99 - dmax * dmax));
      for (int ch = 0; ch < 3; ++ch) {
        double v = img.mean[(y * s.width + x) * 3 + ch];
        EXPECT_GE(v, lo - 1e-4) << x << "," << y;
        EXPECT_LE(v, hi + 1e-4) << x << "," << y;
        worst = std::max(worst, std::max(lo - v, v - hi));
      }
      ++checked;
    }
  std::printf("[ beer-lambert ] %zu pixels within their chord bounds (largest signed excess %.3g)\n", checked, worst);
  EXPECT_GT(checked, 50u);
}

}  // namespace
}  // namespace rfpt::test
