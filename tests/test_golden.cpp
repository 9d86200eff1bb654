// CI image diffs: every assets/ scene at 64x64, 16 spp, seed 1 against its committed golden image
// (tools/update_goldens.sh). The relMSE threshold is a tenth of the relMSE two independent renders
// would show, computed from the golden's own variance layer, so it adapts to each scene's noise.
#include <gtest/gtest.h>

#include <filesystem>

#include "io/image_io.h"
#include "io/metrics.h"
#include "test_support.h"

namespace rfpt::test {
namespace {

class GoldenImages : public GpuTest, public ::testing::WithParamInterface<std::string> {};

TEST_P(GoldenImages, MatchesGolden) {
  std::string name = GetParam();
  std::string golden_path = source_path("tests/golden/" + name + "_64.exr");
  // A scene added before the renderer has its features (the real-content scenes of
  // tests/test_reference_lights.cpp) has no golden yet: tools/update_goldens.sh writes it once
  // the scene renders as intended.
  ASSERT_TRUE(std::filesystem::exists(golden_path)) << "no golden for " << name << " (tools/update_goldens.sh writes one)";
  RgbImage golden = read_exr(golden_path);
  int w, h;
  std::vector<float> golden_var;
  for (const char* c : {"R", "G", "B"}) {
    auto ch = read_exr_channel(golden_path, std::string("variance.") + c, &w, &h);
    golden_var.resize(ch.size() * 3);
    for (size_t i = 0; i < ch.size(); ++i) golden_var[i * 3 + (c[0] == 'R' ? 0 : c[0] == 'G' ? 1 : 2)] = ch[i];
  }
  RenderSettings s;
  s.width = s.height = 64;
  s.seed = 1;
  FrameImage img = render_scene(ctx(), source_path("assets/" + name + ".gltf"), s, 16);
  ImageMetrics m = compare_images(img.mean, golden.rgb);
  double independent = 0.0;
  for (size_t i = 0; i < golden.rgb.size(); ++i) independent += 2.0 * golden_var[i] / (golden.rgb[i] * golden.rgb[i] + 0.01);
  independent /= golden.rgb.size();
  double threshold = 0.1 * independent;
  std::printf("[ golden %s ] relmse %.3g (threshold %.3g), mse %.3g, smape %.3g\n", name.c_str(), m.relmse, threshold, m.mse, m.smape);
  EXPECT_EQ(m.nonfinite, 0u);
  EXPECT_GT(threshold, 0.0);
  if (!(m.relmse <= threshold)) {
    std::string diff = output_path("golden_" + name + "_diff.exr");
    std::string got = output_path("golden_" + name + "_render.exr");
    std::vector<float> d = difference_image(img.mean, golden.rgb);
    write_exr(diff, s.width, s.height, {{"", {"R", "G", "B"}, d.data()}});
    write_exr(got, s.width, s.height, {{"", {"R", "G", "B"}, img.mean.data()}});
    ADD_FAILURE() << name << ": relMSE " << m.relmse << " above " << threshold << "; diff image " << diff << ", render " << got;
  }
}

std::vector<std::string> asset_scenes() {
  std::vector<std::string> names;
  for (auto& e : std::filesystem::directory_iterator(source_path("assets")))
    if (e.path().extension() == ".gltf") names.push_back(e.path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

INSTANTIATE_TEST_SUITE_P(Assets, GoldenImages, ::testing::ValuesIn(asset_scenes()),
                         [](const auto& info) { return info.param; });

}  // namespace
}  // namespace rfpt::test
