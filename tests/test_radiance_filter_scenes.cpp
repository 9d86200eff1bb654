// Radiance filtering stays consistent on the issue-10 scenes (punctual lights, an environment,
// glass, a transformed texture): against each scene's Mitsuba reference, RF's error falls as spp
// grows and at 256 spp is no worse than PT's beyond the spread of a relMSE estimate.
//
// With --rf-direct the direct light's kernel shrinks only as the SPPM bound lets it where NEE is
// noisy, and its bias at hard shadow edges (the spot light's cone, the sun's shadows) and at the
// one-sided kernels along a lit plane's silhouette (tex_transform) stays above PT's stratified
// direct light at 256 spp (measured: spot 0.0015 against PT's 0.0005, env_sun 0.0020 against
// 0.0003, tex_transform 3.9e-5 against 0.9e-5): there the test asserts consistency alone (the
// error falls at every step), which is why --rf-direct is off by default (README).
#include <gtest/gtest.h>

#include <cmath>

#include "io/image_io.h"
#include "test_support.h"

namespace rfpt::test {
namespace {

struct SceneCase {
  const char* name;
  const char* env;  // environment file under assets/, or ""
  bool filter_direct = false;  // --rf-direct
  bool match_pt = true;        // RF's error at 256 spp no worse than PT's (see above)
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
  s.rf.filter_direct = c.filter_direct;
  EXPECT_EQ(expect_rf_consistent(ctx(), scene, s, ref.rgb, std::string(c.name) + (c.filter_direct ? ", --rf-direct" : ""), c.match_pt).dropped_samples,
            0u);
}

INSTANTIATE_TEST_SUITE_P(Issue10, RadianceFilterScenes,
                         ::testing::Values(SceneCase{"point_light", ""}, SceneCase{"spot_light", ""}, SceneCase{"sun_light", ""},
                                           SceneCase{"env_sun", "env_sun.hdr"}, SceneCase{"tex_transform", ""},
                                           SceneCase{"glass", ""}, SceneCase{"point_light", "", true}, SceneCase{"spot_light", "", true, false},
                                           SceneCase{"env_sun", "env_sun.hdr", true, false}, SceneCase{"tex_transform", "", true, false}),
                         [](const ::testing::TestParamInfo<SceneCase>& i) {
                           return std::string(i.param.name) + (i.param.filter_direct ? "_rf_direct" : "");
                         });

}  // namespace
}  // namespace rfpt::test
