// A scene built to provoke NaN and Inf: degenerate and zero-area triangles, a zero-area light, a
// normal map that bends the shading normal below the surface, a near-mirror GGX and grazing camera
// rays. Every such sample must be dropped and counted; the image must hold no NaN or Inf.
#include <gtest/gtest.h>

#include <cmath>

#include "gltf_test_writer.h"
#include "test_support.h"

namespace rfpt::test {
namespace {

// One file per method: ctest runs the instances as parallel processes.
std::string write_nan_scene(const std::string& tag) {
  GltfWriter g;
  // Floor (a near-mirror GGX: roughness 0.032 is alpha 1e-3, the narrowest lobe before roughness
  // 0.01 turns into a delta mirror that NEE skips): a big quad plus a collinear (degenerate) and a zero-area (repeated index) triangle.
  std::vector<glm::vec3> pos = {{-5, 0, -5}, {5, 0, -5}, {5, 0, 5}, {-5, 0, 5}, {0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  std::vector<glm::vec3> nrm(pos.size(), glm::vec3(0, 1, 0));
  std::vector<glm::vec2> uv = {{0, 0}, {8, 0}, {8, 8}, {0, 8}, {0, 0}, {1, 0}, {2, 0}};
  std::vector<uint32_t> idx = {0, 2, 1, 0, 3, 2, 4, 5, 6, 4, 4, 5};
  int p = g.vec3s(pos), n = g.vec3s(nrm), t = g.vec2s(uv), i = g.indices(idx);
  // Normal map texels pointing almost along the surface, some of them below it (z < 0).
  std::vector<uint8_t> texels;
  for (int k = 0; k < 16; ++k) {
    uint8_t tilt = k % 2 ? 255 : 0;
    texels.insert(texels.end(), {tilt, 128, uint8_t(k % 4 == 0 ? 0 : 140)});
  }
  int img = g.image_data_uri(png_bytes(4, 4, 3, texels));
  int smp = g.sampler("{\"magFilter\":9728,\"minFilter\":9728}");
  int tex = g.texture("{\"source\":" + std::to_string(img) + ",\"sampler\":" + std::to_string(smp) + "}");
  int floor_mat = g.material("{\"pbrMetallicRoughness\":{\"baseColorFactor\":[0.8,0.8,0.8,1],\"metallicFactor\":1,\"roughnessFactor\":0.032},"
                             "\"normalTexture\":{\"index\":" + std::to_string(tex) + ",\"scale\":4}}");
  int floor_mesh = g.mesh(primitive({{"POSITION", p}, {"NORMAL", n}, {"TEXCOORD_0", t}}, i, floor_mat), "floor");
  // Lights: a real quad and a zero-area triangle, both emissive.
  std::vector<glm::vec3> lpos = {{-1, 3, -1}, {1, 3, -1}, {1, 3, 1}, {-1, 3, 1}, {0, 2, 0}, {0, 2, 0}, {0, 2, 0}};
  std::vector<uint32_t> lidx = {0, 1, 2, 0, 2, 3, 4, 5, 6};
  int lp = g.vec3s(lpos), li = g.indices(lidx);
  int light_mat = g.material("{\"emissiveFactor\":[1,1,1],\"doubleSided\":true,\"pbrMetallicRoughness\":{\"baseColorFactor\":[0,0,0,1]}}");
  int light_mesh = g.mesh(primitive({{"POSITION", lp}}, li, light_mat), "lights");
  int cam = g.camera("{\"type\":\"perspective\",\"perspective\":{\"yfov\":0.8,\"znear\":0.001}}");
  int n_floor = g.node("{\"mesh\":" + std::to_string(floor_mesh) + "}");
  int n_light = g.node("{\"mesh\":" + std::to_string(light_mesh) + "}");
  // Camera 1 mm above the floor looking along it: rays graze the surface.
  int n_cam = g.node("{\"camera\":" + std::to_string(cam) + ",\"translation\":[0,0.001,4]}");
  g.root(n_floor);
  g.root(n_light);
  g.root(n_cam);
  return g.write_embedded("nan_scene_" + tag);
}

class NanScene : public GpuTest, public ::testing::WithParamInterface<Method> {};

TEST_P(NanScene, NoNanOrInfReachesTheImage) {
  std::string path = write_nan_scene(std::to_string(int(GetParam())));
  RenderSettings s;
  s.width = s.height = 32;
  s.method = GetParam();
  RenderStats st;
  FrameImage img = render_scene(ctx(), path, s, 16, {}, &st);
  size_t lit = 0;
  for (float v : img.mean) {
    ASSERT_TRUE(std::isfinite(v)) << "NaN or Inf in the image";
    lit += v > 0.0f;
  }
  for (float v : img.variance) ASSERT_TRUE(std::isfinite(v));
  std::printf("[ nan scene ] %llu samples dropped of %u, %zu lit values\n", (unsigned long long)st.dropped_samples,
              s.width * s.height * 16, lit);
  EXPECT_GT(lit, 0u) << "the scene rendered black: it tests nothing";
  // Every dropped sample is missing from its pixel's count.
  double counted = 0;
  for (float c : img.count) counted += c;
  EXPECT_EQ(counted + double(st.dropped_samples), double(s.width) * s.height * 16);
}
INSTANTIATE_TEST_SUITE_P(Methods, NanScene, ::testing::Values(Method::PathTracing, Method::RadianceFiltering, Method::Atrous),
                         [](const auto& info) {
                           return info.param == Method::PathTracing ? std::string("pt")
                                  : info.param == Method::RadianceFiltering ? std::string("rf") : std::string("atrous");
                         });

}  // namespace
}  // namespace rfpt::test
