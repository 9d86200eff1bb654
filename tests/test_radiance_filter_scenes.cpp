// Radiance filtering stays consistent on the real-content scenes (punctual lights, an environment,
// glass, a transformed texture): against each scene's Mitsuba reference, RF's error falls as spp
// grows and at 256 spp is no worse than PT's beyond the spread of a relMSE estimate.
//
// With --rf-direct the direct light's kernel shrinks only as the SPPM bound lets it where NEE is
// noisy, and its bias at hard shadow edges (the sun texels' shadows in env_sun) and at the
// one-sided kernels along a lit plane's silhouette (tex_transform) stays above PT's stratified
// direct light at 256 spp (measured: env_sun 0.0020 against PT's 0.0003, tex_transform 3.9e-5
// against 0.9e-5): there the test asserts consistency alone (the error falls at every step),
// which is why --rf-direct is off by default (docs/radiance-filtering.md). Punctual lights' samples are never shared
// (their NEE is exact but for visibility): on the punctual scenes --rf-direct renders exactly
// plain RF's image, which PunctualLightsAreNotShared checks.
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

INSTANTIATE_TEST_SUITE_P(RealContent, RadianceFilterScenes,
                         ::testing::Values(SceneCase{"point_light", ""}, SceneCase{"spot_light", ""}, SceneCase{"sun_light", ""},
                                           SceneCase{"env_sun", "env_sun.hdr"}, SceneCase{"tex_transform", ""},
                                           SceneCase{"glass", ""}, SceneCase{"env_sun", "env_sun.hdr", true, false},
                                           SceneCase{"tex_transform", "", true, false}),
                         [](const ::testing::TestParamInfo<SceneCase>& i) {
                           return std::string(i.param.name) + (i.param.filter_direct ? "_rf_direct" : "");
                         });

class RfDirectPunctual : public GpuTest, public ::testing::WithParamInterface<const char*> {};

TEST_P(RfDirectPunctual, PunctualLightsAreNotShared) {
  Scene scene = load_scene(source_path(std::string("assets/") + GetParam() + ".gltf"));
  RenderSettings s;
  s.width = s.height = 48;
  s.seed = 3;
  s.method = Method::RadianceFiltering;
  Renderer plain(ctx(), upload(ctx(), scene), s);
  s.rf.filter_direct = true;
  Renderer direct(ctx(), upload(ctx(), scene), s);
  plain.render(20);  // past the 16 frames of 3x3 moment pooling, with the bias test running
  direct.render(20);
  FrameImage a = plain.resolve(), b = direct.resolve();
  ASSERT_EQ(a.mean.size(), b.mean.size());
  size_t differ = 0;
  for (size_t i = 0; i < a.mean.size(); ++i) differ += a.mean[i] != b.mean[i];
  EXPECT_EQ(differ, 0u) << GetParam() << ": --rf-direct changed " << differ << " values of a scene lit by punctual lights alone";
}

INSTANTIATE_TEST_SUITE_P(Punctual, RfDirectPunctual, ::testing::Values("point_light", "spot_light", "sun_light"));

}  // namespace
}  // namespace rfpt::test
