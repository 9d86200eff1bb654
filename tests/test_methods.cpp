// The method registry (engine/methods/): every method declares its name, options, trace flags,
// buffers and apron in one place, and the command line, the benches, the tiler and the Renderer
// read them from there.
#include <gtest/gtest.h>

#include <map>
#include <set>

#include "methods/method.h"
#include "render/renderer.h"
#include "render/tiled_render.h"
#include "test_support.h"
#include "util/errors.h"

namespace rfpt::test {
namespace {

// A command line of --name value pairs (value "" for a flag), as apply_method_options reads it.
auto given(const std::map<std::string, std::string>& options) {
  return [options](const char* name) -> std::optional<std::string> {
    auto it = options.find(name);
    if (it == options.end()) return std::nullopt;
    return it->second;
  };
}

std::string error_of(const std::map<std::string, std::string>& options, Method method, bool must_match = true) {
  RenderSettings s;
  s.method = method;
  try {
    apply_method_options(given(options), s, must_match);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(MethodRegistry, NamesAreUniqueAndFindable) {
  std::set<std::string> names, options;
  for (const MethodInfo* m : all_methods()) {
    EXPECT_TRUE(names.insert(m->name).second) << m->name;
    EXPECT_EQ(find_method(m->name), m);
    RenderSettings s;
    s.method = m->id;
    EXPECT_EQ(&method_info(s), m);
    for (const MethodOption& o : m->options) {
      EXPECT_TRUE(options.insert(o.name).second) << "option --" << o.name << " declared twice";
      EXPECT_EQ(std::string(o.name).rfind(std::string(m->name) + "-", 0), 0u) << "--" << o.name << " should start with its method's name";
      EXPECT_NE(method_options_usage().find(std::string("--") + o.name), std::string::npos) << o.name << " missing from --help";
    }
  }
  EXPECT_EQ(find_method("nope"), nullptr);
  EXPECT_EQ(method_choices(), "pt, rf or atrous");
}

TEST(MethodRegistry, OptionsParseIntoTheSettingsAndRejectBadValues) {
  RenderSettings s;
  s.method = Method::RadianceFiltering;
  apply_method_options(given({{"rf-threshold", "0.02"}, {"rf-mode", "mis"}, {"rf-taps", "21"}, {"rf-alpha", "0.5"}}), s, true);
  EXPECT_FLOAT_EQ(s.rf.threshold, 0.02f);
  EXPECT_EQ(s.rf.mode, RFPT_RF_MODE_MIS);
  EXPECT_EQ(s.rf.max_taps, 21u);
  EXPECT_FLOAT_EQ(s.rf.alpha, 0.5f);
  // A typo is an error, not the default (the benchmark once took "--rf-mode mls" for copy).
  EXPECT_NE(error_of({{"rf-mode", "mls"}}, Method::RadianceFiltering).find("--rf-mode must be copy or mis, got 'mls'"), std::string::npos);
  EXPECT_NE(error_of({{"rf-taps", "50"}}, Method::RadianceFiltering).find("--rf-taps must be an integer in [1, 49]"), std::string::npos);
  EXPECT_NE(error_of({{"rf-threshold", "x"}}, Method::RadianceFiltering).find("--rf-threshold must be a number"), std::string::npos);
  EXPECT_NE(error_of({{"rf-direct", ""}, {"rf-mode", "mis"}}, Method::RadianceFiltering).find("--rf-direct needs --rf-mode copy"),
            std::string::npos);
  EXPECT_NE(error_of({{"atrous-phi-color", "0"}}, Method::Atrous).find("--atrous-phi-* must be positive"), std::string::npos);
  // Another method's option does nothing, so render refuses it; the viewer keeps it for later.
  EXPECT_NE(error_of({{"rf-threshold", "0.02"}}, Method::PathTracing).find("--rf-* options need --method rf"), std::string::npos);
  EXPECT_NE(error_of({{"atrous-iterations", "3"}}, Method::RadianceFiltering).find("--atrous-* options need --method atrous"),
            std::string::npos);
  EXPECT_EQ(error_of({{"rf-threshold", "0.02"}}, Method::PathTracing, false), "");
}

TEST(MethodRegistry, DeviceBytesPerPixelFollowTheDeclaredBuffers) {
  RenderSettings s;
  s.width = s.height = 64;
  const uint64_t base = sizeof(gpu::AccumPixel) + sizeof(gpu::AuxPixel);
  EXPECT_EQ(device_bytes_per_pixel(s), base);
  s.method = Method::RadianceFiltering;
  const uint64_t rf = base + sizeof(gpu::GBufferGeometry) + sizeof(gpu::GBufferMaterial) + sizeof(gpu::RadianceSample) + sizeof(glm::vec4) +
                      sizeof(gpu::PixelStats) + sizeof(gpu::FilterAov) + sizeof(gpu::GatherRecord);
  EXPECT_EQ(device_bytes_per_pixel(s), rf);
  s.rf.filter_direct = true;
  EXPECT_EQ(device_bytes_per_pixel(s), rf + sizeof(gpu::DirectRecord));
  s.method = Method::Atrous;
  EXPECT_EQ(device_bytes_per_pixel(s), base + sizeof(gpu::AccumPixel) + 3 * sizeof(glm::vec4));
}

class Methods : public GpuTest, public ::testing::WithParamInterface<std::string> {};

// Every registered method renders through the Renderer without knowing it: finite, non-negative,
// the same mean as path tracing within the noise, and its trace outputs and AOVs where it says.
TEST_P(Methods, EveryRegisteredMethodRendersThroughTheRenderer) {
  const MethodInfo* m = find_method(GetParam());
  ASSERT_NE(m, nullptr);
  Scene scene = load_scene("builtin:cornell");
  auto gpu_scene = upload(ctx(), scene);
  RenderSettings s;
  s.width = s.height = 32;
  s.seed = 3;
  s.method = m->id;
  Renderer r(ctx(), gpu_scene, s);
  EXPECT_EQ(&r.method(), m);
  r.render(16);
  FrameImage img = r.resolve();
  RenderSettings p = s;
  p.method = Method::PathTracing;
  Renderer pt(ctx(), gpu_scene, p);
  pt.render(16);
  FrameImage ref = pt.resolve();
  double mean = 0.0, se = 0.0, ref_mean = 0.0, ref_se = 0.0;
  image_mean(img, &mean, &se);
  image_mean(ref, &ref_mean, &ref_se);
  for (float v : img.mean) ASSERT_TRUE(std::isfinite(v) && v >= 0.0f);
  std::printf("[ methods ] %s: image mean %.5f, pt %.5f +- %.5f\n", m->name, mean, ref_mean, ref_se);
  // A filter correlates pixels but keeps the mean: 6 standard errors of PT's image mean.
  EXPECT_NEAR(mean, ref_mean, 6.0 * ref_se + 0.02 * ref_mean) << m->name;
  EXPECT_EQ(!img.rf_radius_px.empty(), r.method_aov_buffer() != nullptr) << m->name;
  EXPECT_EQ(m->dependency_radius(s, 16), dependency_radius(s, 16));
}

std::vector<std::string> registered_methods() {
  std::vector<std::string> names;
  for (const MethodInfo* m : all_methods()) names.push_back(m->name);
  return names;
}

INSTANTIATE_TEST_SUITE_P(Registry, Methods, ::testing::ValuesIn(registered_methods()), [](const auto& info) { return info.param; });

}  // namespace
}  // namespace rfpt::test
