// The trace shader is specialised for what a scene uses (RFPT_FEATURE_* bits, Scene::features()):
// code behind a feature the scene lacks folds away, and must change no pixel. Here the glossy and
// texture bits: a scene of untextured Lambertian materials only (the Cornell box, specularFactor
// 0) renders with the microfacet lobes and the texture lookups compiled out, and gives the same
// pixels as the shader with every feature on.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "gltf_test_writer.h"
#include "render/renderer.h"
#include "scene/scene.h"
#include "test_support.h"

namespace rfpt::test {
namespace {

class Specialisation : public GpuTest {};

TEST_F(Specialisation, GlossyBitFollowsTheMaterials) {
  EXPECT_FALSE(load_scene(source_path("assets/cornell.gltf")).features() & RFPT_FEATURE_GLOSSY);
  EXPECT_TRUE(load_scene(source_path("assets/glossy.gltf")).features() & RFPT_FEATURE_GLOSSY);
  EXPECT_TRUE(load_scene(source_path("assets/glass.gltf")).features() & RFPT_FEATURE_GLOSSY);
  // glTF's default material is a dielectric with specular 1 (F0 0.04): glossy.
  GltfWriter w;
  int m = w.material(R"({"pbrMetallicRoughness":{"baseColorFactor":[0.5,0.5,0.5,1],"metallicFactor":0}})");
  add_node(w, quad_mesh(w, {0, 0, 0}, {1, 0, 0}, {0, 0, 1}, m));
  EXPECT_TRUE(load_scene(w.write_gltf("spec_default_material")).features() & RFPT_FEATURE_GLOSSY);
}

TEST_F(Specialisation, TextureBitFollowsTheMaterials) {
  EXPECT_FALSE(load_scene(source_path("assets/cornell.gltf")).features() & RFPT_FEATURE_TEXTURES);
  EXPECT_TRUE(load_scene(source_path("assets/checker.gltf")).features() & RFPT_FEATURE_TEXTURES);
  EXPECT_TRUE(load_scene(source_path("assets/tex_transform.gltf")).features() & RFPT_FEATURE_TEXTURES);
  // Any one slot is enough: here only an emissive texture.
  GltfWriter w;
  int img = w.image_data_uri(png_bytes(2, 1, 4, {255, 255, 255, 255, 0, 0, 0, 255}));
  int tex = w.texture("{\"source\":" + std::to_string(img) + "}");
  int m = w.material(R"({"emissiveFactor":[1,1,1],"emissiveTexture":{"index":)" + std::to_string(tex) + "}}");
  add_node(w, quad_mesh(w, {0, 0, 0}, {1, 0, 0}, {0, 0, 1}, m));
  EXPECT_TRUE(load_scene(w.write_gltf("spec_emissive_texture")).features() & RFPT_FEATURE_TEXTURES);
}

// The Renderer compiles the trace pipeline for Scene::features() while the GpuScene is built, and
// again where the GpuScene drops a bit: here an emissive material on a zero-area quad, which gives
// no emitter, so the emissive bit goes.
TEST_F(Specialisation, TracePipelineFollowsTheFeaturesTheGpuSceneKeeps) {
  GltfWriter w;
  int lit = w.material(R"({"emissiveFactor":[1,1,1]})");
  int grey = w.material(R"({"pbrMetallicRoughness":{"baseColorFactor":[0.5,0.5,0.5,1],"metallicFactor":0},
                            "extensions":{"KHR_materials_specular":{"specularFactor":0}}})");
  w.extensions_used.push_back("KHR_materials_specular");
  {
    glm::vec3 p(0, 1, 0), n(0, -1, 0);  // two triangles with all corners at one point
    int pos = w.vec3s({p, p, p, p}), nrm = w.vec3s({n, n, n, n});
    add_node(w, w.mesh(primitive({{"POSITION", pos}, {"NORMAL", nrm}}, w.indices({0, 1, 2, 0, 2, 3}), lit)));
  }
  add_node(w, quad_mesh(w, {-1, 0, -1}, {2, 0, 0}, {0, 0, 2}, grey));
  Scene scene = load_scene(w.write_gltf("spec_zero_area_emitter"));
  ASSERT_TRUE(scene.features() & RFPT_FEATURE_EMISSIVE);
  RenderSettings s;
  s.width = s.height = 16;
  Renderer r(ctx(), upload(ctx(), scene), s);
  EXPECT_FALSE(r.gpu_scene().features() & RFPT_FEATURE_EMISSIVE);
  EXPECT_EQ(r.trace_features(), r.gpu_scene().features());
  r.render(1);
  FrameImage img = r.resolve();
  EXPECT_EQ(*std::max_element(img.mean.begin(), img.mean.end()), 0.0f) << "no light reaches the plane";
  // A scene whose features the GpuScene keeps uses the pipeline compiled beside it.
  Scene cornell = load_scene(source_path("assets/cornell.gltf"));
  std::unique_ptr<Renderer> rc = make_renderer(ctx(), cornell, s);
  EXPECT_EQ(rc->trace_features(), cornell.features());
}

TEST_F(Specialisation, LambertianSceneRendersTheSamePixelsAsTheFullShader) {
  Scene scene = load_scene(source_path("assets/cornell.gltf"));
  ASSERT_FALSE(scene.features() & RFPT_FEATURE_GLOSSY);
  ASSERT_FALSE(scene.features() & RFPT_FEATURE_TEXTURES);
  for (Method method : {Method::PathTracing, Method::RadianceFiltering}) {
    FrameImage img[2];
    for (int k = 0; k < 2; ++k) {
      RenderSettings s;
      s.width = s.height = 48;
      s.method = method;
      s.seed = 7;
      BenchHooks hooks;
      hooks.shader_features = k == 0 ? 0u : RFPT_FEATURES_ALL;
      Renderer r(ctx(), upload(ctx(), scene), s, hooks);
      r.render(4);
      img[k] = r.resolve();
    }
    ASSERT_EQ(img[0].mean.size(), img[1].mean.size());
    double sum = 0.0, max_diff = 0.0;
    for (size_t i = 0; i < img[0].mean.size(); ++i) {
      sum += img[0].mean[i];
      max_diff = std::max(max_diff, double(std::fabs(img[0].mean[i] - img[1].mean[i])));
    }
    std::printf("[ specialisation ] %s: mean %.5f, max |specialised - full| %.3g\n", method == Method::PathTracing ? "pt" : "rf",
                sum / img[0].mean.size(), max_diff);
    EXPECT_GT(sum, 0.0) << "a black image proves nothing";
    EXPECT_EQ(max_diff, 0.0);
  }
}

}  // namespace
}  // namespace rfpt::test
