// Radiance filtering stays consistent on the issue-10 scenes (punctual lights, an environment,
// glass, a transformed texture): against each scene's Mitsuba reference, RF's error falls as spp
// grows and at 256 spp is no worse than PT's beyond the spread of a relMSE estimate.
#include <gtest/gtest.h>

#include <cmath>

#include "io/image_io.h"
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
  EXPECT_EQ(expect_rf_consistent(ctx(), scene, s, ref.rgb, c.name).dropped_samples, 0u);
}

INSTANTIATE_TEST_SUITE_P(Issue10, RadianceFilterScenes,
                         ::testing::Values(SceneCase{"point_light", ""}, SceneCase{"spot_light", ""}, SceneCase{"sun_light", ""},
                                           SceneCase{"env_sun", "env_sun.hdr"}, SceneCase{"tex_transform", ""},
                                           SceneCase{"glass", ""}),
                         [](const ::testing::TestParamInfo<SceneCase>& i) { return std::string(i.param.name); });

}  // namespace
}  // namespace rfpt::test
