// Radiance filtering stays consistent on the issue-10 scenes (punctual lights, an environment,
// glass, a transformed texture): against each scene's Mitsuba reference, RF's error falls as spp
// grows and at 256 spp is no worse than PT's beyond the spread of a relMSE estimate.
#include <gtest/gtest.h>

#include <cmath>

#include "io/image_io.h"
#include "io/metrics.h"
#include "test_support.h"

namespace rfpt::test {
namespace {

struct SceneCase {
  const char* name;
  const char* env;  // environment file under assets/, or ""
};

class RadianceFilterScenes : public GpuTest, public ::testing::WithParamInterface<SceneCase> {};

TEST_P(RadianceFilterScenes, ConsistentAsSppGrows) {
  const SceneCase c = GetParam();
  RgbImage ref = read_exr(source_path(std::string("tests/reference/") + c.name + "_64.exr"));
  LoadOptions lo;
  if (*c.env) lo.environment.file = source_path(std::string("assets/") + c.env);
  Scene scene = load_scene(source_path(std::string("assets/") + c.name + ".gltf"), lo);
  RenderSettings s;
  s.width = s.height = 64;
  s.seed = 21;
  s.method = Method::RadianceFiltering;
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
    std::printf("[ consistency ] %s %3u spp: relMSE rf %.5f pt %.5f\n", c.name, spp, e_rf, e_pt);
    EXPECT_LT(e_rf, previous) << spp << " spp: the error must fall as spp grows";
    previous = e_rf;
    // The relMSE of n values has a relative spread of about sqrt(2 / n); allow 4 of those.
    if (spp == 256u) EXPECT_LT(e_rf, e_pt * (1.0 + 4.0 * std::sqrt(2.0 / a.mean.size())));
  }
  EXPECT_EQ(rf.stats().dropped_samples, 0u);
}

INSTANTIATE_TEST_SUITE_P(Issue10, RadianceFilterScenes,
                         ::testing::Values(SceneCase{"point_light", ""}, SceneCase{"spot_light", ""}, SceneCase{"sun_light", ""},
                                           SceneCase{"env_sun", "env_sun.hdr"}, SceneCase{"tex_transform", ""},
                                           SceneCase{"glass", ""}),
                         [](const ::testing::TestParamInfo<SceneCase>& i) { return std::string(i.param.name); });

}  // namespace
}  // namespace rfpt::test
