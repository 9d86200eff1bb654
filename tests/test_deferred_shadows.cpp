// NEE shadow rays are traced after the path that draws them, with the rest of its workgroup's
// (common/deferred_shadows.glsl): the same rays, their contributions added to the same sums later.
// So the trace shader as shipped (up to 8 deferred per path), a variant whose list holds two (the
// rest traced in place: the full list's fallback) and one that traces every shadow ray in place
// (as before the deferral) give the same image to float rounding and trace the same number of
// rays, at a size that leaves workgroups part-empty (their idle invocations still meet the
// barriers). Each contribution kind is covered: direct light at the primary hit, the indirect
// light of deeper vertices, caustics behind glass, the primary hit's light sample that radiance
// filtering shares (--rf-direct), an environment light.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "test_support.h"

namespace rfpt::test {
namespace {

struct Rendered {
  FrameImage image;
  RenderStats stats;
};

class DeferredShadows : public GpuTest {
 protected:
  Rendered render(const Scene& scene, RenderSettings s, const char* shader, uint32_t spp) {
    BenchHooks hooks;
    hooks.trace_shader = shader;
    Renderer r(ctx(), upload(ctx(), scene), s, hooks);
    r.render(spp);
    return {r.resolve(), r.stats()};
  }

  void expect_same(const Scene& scene, const RenderSettings& s, uint32_t spp, const char* label) {
    Rendered in_place = render(scene, s, "test_trace_in_place", spp);
    double mean = 0.0;
    for (float v : in_place.image.mean) mean += v;
    mean /= double(std::max<size_t>(in_place.image.mean.size(), 1));
    EXPECT_GT(mean, 0.0) << label << ": a black image proves nothing";
    EXPECT_EQ(in_place.stats.dropped_samples, 0u) << label;
    for (const char* shader : {"path_trace", "test_trace_defer2"}) {
      Rendered d = render(scene, s, shader, spp);
      ASSERT_EQ(d.image.mean.size(), in_place.image.mean.size());
      double max_abs = 0.0, max_rel = 0.0;
      for (size_t i = 0; i < d.image.mean.size(); ++i) {
        double a = d.image.mean[i], b = in_place.image.mean[i];
        double diff = std::fabs(a - b), scale = std::max(std::fabs(a), std::fabs(b));
        max_abs = std::max(max_abs, diff);
        if (scale > 0.0) max_rel = std::max(max_rel, diff / scale);
      }
      std::printf("[ deferred ] %s, %s vs in place: mean %.5f, max |diff| %.3g, max rel %.3g, rays %llu vs %llu\n", label, shader, mean,
                  max_abs, max_rel, (unsigned long long)d.stats.rays, (unsigned long long)in_place.stats.rays);
      EXPECT_EQ(d.stats.rays, in_place.stats.rays) << label << ", " << shader << ": not the same rays";
      EXPECT_EQ(d.stats.dropped_samples, 0u) << label << ", " << shader;
      EXPECT_LE(max_rel, 1e-5) << label << ", " << shader;
      EXPECT_EQ(d.image.albedo, in_place.image.albedo) << label << ", " << shader << ": first hits differ";
    }
  }
};

RenderSettings odd_size(Method m, uint32_t seed) {
  RenderSettings s;
  s.width = 30;  // 8x8 workgroups: the last column and row part-empty
  s.height = 21;
  s.method = m;
  s.seed = seed;
  return s;
}

TEST_F(DeferredShadows, CornellSameImageAndRays) {
  Scene scene = load_scene("builtin:cornell");
  expect_same(scene, odd_size(Method::PathTracing, 11), 4, "cornell pt");
  RenderSettings rf = odd_size(Method::RadianceFiltering, 11);
  rf.rf.filter_direct = true;
  expect_same(scene, rf, 4, "cornell rf --rf-direct");
}

TEST_F(DeferredShadows, GlassAndEnvironmentSameImageAndRays) {
  expect_same(load_scene(source_path("assets/glass.gltf")), odd_size(Method::PathTracing, 13), 4, "glass pt");
  LoadOptions lo;
  lo.environment.file = source_path("assets/env_sun.hdr");
  expect_same(load_scene(source_path("assets/env_sun.gltf"), lo), odd_size(Method::PathTracing, 13), 4, "env_sun pt");
}

}  // namespace
}  // namespace rfpt::test
