// A scene whose vertex table is larger than one storage buffer may span (maxStorageBufferRange:
// 128 MiB on lavapipe, 2.8M vertices). The trace shaders read the scene tables by buffer device
// address, so nothing binds them whole: a million-triangle plane with unshared vertices renders,
// and gives the pixels the same plane as two triangles gives.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "test_support.h"

namespace rfpt::test {
namespace {

// The square [-1, 1]^2 of the plane y = 0 (front face up) as n x n quads, six vertices each (no
// vertex shared), lit by a point light, seen from above.
Scene tessellated_plane(uint32_t n) {
  Scene s;
  s.source = "test:plane" + std::to_string(n);
  s.vertices.reserve(size_t(6) * n * n);
  s.indices.reserve(size_t(6) * n * n);
  auto vertex = [&](float x, float z) {
    gpu::Vertex v{};
    v.position_u = glm::vec4(x, 0.0f, z, 0.0f);
    v.normal_v = glm::vec4(0, 1, 0, 0);
    s.indices.push_back(uint32_t(s.vertices.size()));
    s.vertices.push_back(v);
  };
  for (uint32_t j = 0; j < n; ++j)
    for (uint32_t i = 0; i < n; ++i) {
      float x0 = -1.0f + 2.0f * i / n, x1 = -1.0f + 2.0f * (i + 1) / n;
      float z0 = -1.0f + 2.0f * j / n, z1 = -1.0f + 2.0f * (j + 1) / n;
      vertex(x0, z0), vertex(x0, z1), vertex(x1, z1);
      vertex(x0, z0), vertex(x1, z1), vertex(x1, z0);
    }
  s.bounds_min = glm::vec3(-1, 0, -1);
  s.bounds_max = glm::vec3(1, 0, 1);
  s.materials.push_back(lambertian_material(0.7f));
  Mesh mesh;
  mesh.name = "plane";
  Primitive prim;
  prim.index_count = uint32_t(s.indices.size());
  prim.vertex_count = uint32_t(s.vertices.size());
  mesh.primitives.push_back(prim);
  s.meshes.push_back(mesh);
  s.instances.push_back(Instance{});
  gpu::PunctualLight l{};
  l.position_range = glm::vec4(0.2f, 0.7f, -0.1f, 0.0f);
  l.direction_type = glm::vec4(0, -1, 0, float(RFPT_LIGHT_POINT));
  l.intensity = glm::vec4(2.0f, 2.0f, 2.0f, 0.0f);
  l.cone = glm::vec4(-1.0f);
  s.punctual_lights.push_back(l);
  s.camera.position = glm::vec3(0, 1.5f, 0);
  s.camera.forward = glm::vec3(0, -1, 0);
  s.camera.up = glm::vec3(0, 0, -1);
  s.camera.yfov = 0.9f;
  return s;
}

class LargeScene : public GpuTest {};

TEST_F(LargeScene, VertexTableLargerThanAStorageBufferRenders) {
  const VkDeviceSize limit = ctx().properties().limits.maxStorageBufferRange;
  if (limit > (VkDeviceSize(512) << 20))
    GTEST_SKIP() << "maxStorageBufferRange is " << (limit >> 20) << " MiB: a vertex table above it would not fit this test's memory";
  // Enough quads that 6 n^2 vertices of 48 bytes pass the limit.
  uint32_t n = uint32_t(std::ceil(std::sqrt(double(limit) / (6.0 * sizeof(gpu::Vertex))))) + 1;
  Scene big = tessellated_plane(n);
  ASSERT_GT(big.vertices.size() * sizeof(gpu::Vertex), limit);
  Scene small = tessellated_plane(1);
  RenderSettings s;
  s.width = s.height = 24;
  s.method = Method::PathTracing;
  s.seed = 3;
  FrameImage img[2];
  const Scene* scenes[2] = {&small, &big};
  for (int k = 0; k < 2; ++k) {
    Renderer r(ctx(), upload(ctx(), *scenes[k]), s);
    r.render(4);
    EXPECT_EQ(r.stats().dropped_samples, 0u);
    img[k] = r.resolve();
  }
  ASSERT_EQ(img[0].mean.size(), img[1].mean.size());
  double max_rel = 0.0, sum = 0.0;
  for (size_t i = 0; i < img[0].mean.size(); ++i) {
    double a = img[0].mean[i], b = img[1].mean[i];
    sum += a;
    double scale = std::max(std::fabs(a), std::fabs(b));
    if (scale > 0.0) max_rel = std::max(max_rel, std::fabs(a - b) / scale);
  }
  std::printf("[ large scene ] %u x %u quads, %zu vertices (%.0f MiB; limit %llu MiB): mean %.5f, max rel diff to 2 triangles %.3g\n", n, n,
              big.vertices.size(), big.vertices.size() * sizeof(gpu::Vertex) / 1048576.0, (unsigned long long)(limit >> 20),
              sum / img[0].mean.size(), max_rel);
  EXPECT_GT(sum, 0.0) << "a black image proves nothing";
  // The same camera rays meet the same plane: only the rounding of each hit point differs.
  EXPECT_LT(max_rel, 1e-4);
}

}  // namespace
}  // namespace rfpt::test
