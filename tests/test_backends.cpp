// The two ways of tracing rays give the same image: the ray-query compute shader and the
// ray-tracing pipeline (raygen, closest-hit, miss and, with alpha-tested geometry, any-hit) run
// the same shading code, so on lavapipe, which has both, every method renders the same pixels
// with the same seed on either backend, alpha-masked and stochastically blended geometry included.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "gltf_test_writer.h"
#include "test_support.h"

namespace rfpt::test {
namespace {


// A floor under a small emitter, seen from above through two sheets between them: one MASK
// (a 4x4 checker of alpha 0 and 1, cutoff 0.5), one BLEND (alpha 0.4). Camera, bounce and shadow
// rays all meet alpha-tested candidates.
std::string alpha_scene() {
  GltfWriter w;
  std::vector<uint8_t> px;
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 4; ++i) px.insert(px.end(), {200, 120, 60, uint8_t((i + j) % 2 ? 255 : 0)});
  int img = w.image_data_uri(png_bytes(4, 4, 4, px));
  int smp = w.sampler(R"({"magFilter":9728,"minFilter":9728})");
  w.texture("{\"source\":" + std::to_string(img) + ",\"sampler\":" + std::to_string(smp) + "}");
  int floor = w.material(R"({"pbrMetallicRoughness":{"baseColorFactor":[0.8,0.8,0.8,1],"metallicFactor":0,"roughnessFactor":0.6}})");
  int light = w.material(R"({"pbrMetallicRoughness":{"baseColorFactor":[0,0,0,1]},"emissiveFactor":[8,8,8]})");
  int mask = w.material(R"({"alphaMode":"MASK","alphaCutoff":0.5,"doubleSided":true,
      "pbrMetallicRoughness":{"baseColorTexture":{"index":0},"metallicFactor":0,"roughnessFactor":0.5}})");
  int blend = w.material(R"({"alphaMode":"BLEND","doubleSided":true,
      "pbrMetallicRoughness":{"baseColorFactor":[0.2,0.5,0.9,0.4],"metallicFactor":0,"roughnessFactor":0.4}})");
  add_node(w, quad_mesh(w, {0, 0, 0}, {0, 0, 3}, {3, 0, 0}, floor));            // faces +y
  add_node(w, quad_mesh(w, {0, 2.5f, 0}, {0.6f, 0, 0}, {0, 0, 0.6f}, light));   // faces -y
  add_node(w, quad_mesh(w, {-0.6f, 1, 0}, {0.6f, 0, 0}, {0, 0, -1.2f}, mask));  // faces +y
  add_node(w, quad_mesh(w, {0.6f, 1.2f, 0}, {0.6f, 0, 0}, {0, 0, -1.2f}, blend));
  w.camera(R"({"type":"perspective","perspective":{"yfov":0.9,"znear":0.01}})");
  // At (0, 2.2, 2.2) looking at the origin: rotation of -45 degrees about +X.
  w.root(w.node("{\"camera\":0,\"translation\":[0,2.2,2.2],\"rotation\":[-0.38268343,0,0,0.92387953]}"));
  return w.write_embedded("backends_alpha");
}

struct Difference {
  double max_abs = 0.0, max_rel = 0.0, mean = 0.0;
};

Difference compare(const std::vector<float>& a, const std::vector<float>& b) {
  Difference d;
  EXPECT_EQ(a.size(), b.size());
  for (size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
    double diff = std::fabs(double(a[i]) - double(b[i]));
    double scale = std::max(std::fabs(double(a[i])), std::fabs(double(b[i])));
    d.max_abs = std::max(d.max_abs, diff);
    if (scale > 0.0) d.max_rel = std::max(d.max_rel, diff / scale);
    d.mean += b[i];
  }
  d.mean /= std::max<size_t>(b.size(), 1);
  return d;
}

class Backends : public GpuTest {
 protected:
  // Renders `scene` with both backends at the same seed and expects the same pixels (and, for
  // radiance filtering, the same kernel radii) to float tolerance.
  void expect_same_image(const Scene& scene, RenderSettings s, uint32_t spp, const char* label) {
    FrameImage img[2];
    const vk::TraceBackend backends[2] = {vk::TraceBackend::Query, vk::TraceBackend::Pipeline};
    for (int k = 0; k < 2; ++k) {
      s.backend = backends[k];
      Renderer r(ctx(), upload(ctx(), scene), s);
      ASSERT_EQ(r.backend(), backends[k]);
      r.render(spp);
      EXPECT_EQ(r.stats().dropped_samples, 0u);
      img[k] = r.resolve();
    }
    Difference d = compare(img[0].mean, img[1].mean);
    std::printf("[ backends ] %s: mean %.5f, pipeline vs query max |diff| %.3g, max rel %.3g\n", label, d.mean, d.max_abs, d.max_rel);
    EXPECT_GT(d.mean, 0.0) << label << ": a black image proves nothing";
    EXPECT_LE(d.max_abs, 1e-5 * std::max(1.0, d.mean * 10.0)) << label;
    EXPECT_LE(d.max_rel, 1e-5) << label;
    EXPECT_EQ(compare(img[0].albedo, img[1].albedo).max_abs, 0.0) << label << ": first hits differ";
    if (s.method == Method::RadianceFiltering) EXPECT_LE(compare(img[0].rf_radius_px, img[1].rf_radius_px).max_rel, 1e-5) << label;
  }
};

RenderSettings small(Method m, uint32_t seed) {
  RenderSettings s;
  s.width = s.height = 32;
  s.method = m;
  s.seed = seed;
  return s;
}

TEST_F(Backends, CornellSameImageWithEitherBackend) {
  Scene scene = load_scene("builtin:cornell");
  expect_same_image(scene, small(Method::PathTracing, 3), 4, "cornell pt");
  expect_same_image(scene, small(Method::RadianceFiltering, 3), 4, "cornell rf");
  expect_same_image(scene, small(Method::Atrous, 3), 4, "cornell atrous");
}

TEST_F(Backends, AlphaMaskAndBlendSameImageWithEitherBackend) {
  Scene scene = load_scene(alpha_scene());
  ASSERT_NE(scene.features() & RFPT_FEATURE_ALPHA, 0u);
  expect_same_image(scene, small(Method::PathTracing, 5), 4, "alpha pt");
  expect_same_image(scene, small(Method::RadianceFiltering, 5), 4, "alpha rf");
}

// Transmission and volumes, an environment light: the rest of the shading code on both backends.
TEST_F(Backends, GlassAndEnvironmentSameImageWithEitherBackend) {
  expect_same_image(load_scene(source_path("assets/glass.gltf")), small(Method::PathTracing, 7), 2, "glass pt");
  LoadOptions lo;
  lo.environment.file = source_path("assets/env_sun.hdr");
  expect_same_image(load_scene(source_path("assets/env_sun.gltf"), lo), small(Method::PathTracing, 7), 2, "env_sun pt");
}

}  // namespace
}  // namespace rfpt::test
