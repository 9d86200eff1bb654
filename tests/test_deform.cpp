// Skinned and morphing meshes on the device: the deform pass poses them into the vertex buffer and
// GpuScene::update() refits their BLASes. A scene posed and updated to a time must render exactly
// as the file loaded and posed at that time, without building a BLAS (Khronos sample files).
#include <gtest/gtest.h>

#include <cstring>
#include <memory>
#include <string>

#include "render/renderer.h"
#include "scene/animation.h"
#include "scene/gpu_scene.h"
#include "test_support.h"
#include "vk/accel.h"

namespace rfpt::test {
namespace {

Scene load_posed(const std::string& file, double time) {
  Scene scene = load_scene(source_path(file));
  apply_animations(scene, AnimationSelection{}, time);
  return scene;
}

FrameImage render_frames(const vk::Context& ctx, const std::shared_ptr<const GpuScene>& gpu, const Camera& camera) {
  RenderSettings s;
  s.width = 40;
  s.height = 40;
  s.seed = 5;
  Renderer r(ctx, gpu, s);
  r.set_camera(camera);
  r.render(3);
  return r.resolve();
}

size_t differing(const std::vector<float>& a, const std::vector<float>& b) {
  if (a.size() != b.size()) return ~size_t(0);
  size_t n = 0;
  for (size_t i = 0; i < a.size(); ++i) n += std::memcmp(&a[i], &b[i], sizeof(float)) != 0;
  return n;
}

struct DeformCase {
  const char* name;
  const char* file;
  double from, to;
};

class DeformUpdate : public GpuTest, public ::testing::WithParamInterface<DeformCase> {};

TEST_P(DeformUpdate, UpdatedPoseRendersLikeLoadingPosedAtThatTime) {
  const DeformCase& c = GetParam();
  Scene scene = load_posed(c.file, c.from);
  ASSERT_FALSE(scene.deformations.empty()) << c.file << " should deform";
  auto gpu = std::make_shared<GpuScene>(ctx(), scene);
  // One camera for every render: a file without one frames its bounds, which the pose moves.
  Scene fresh = load_posed(c.file, c.to);
  const Camera camera = fresh.camera;
  FrameImage before = render_frames(ctx(), gpu, camera);

  const uint64_t blas_builds = vk::AccelerationStructure::blas_builds_so_far();
  const uint64_t refits = vk::AccelerationStructure::blas_refits_so_far();
  apply_animations(scene, AnimationSelection{}, c.to);
  gpu->update(scene);
  EXPECT_EQ(vk::AccelerationStructure::blas_builds_so_far(), blas_builds) << "a pose rebuilt a BLAS";
  EXPECT_GE(vk::AccelerationStructure::blas_refits_so_far(), refits + 1) << "no BLAS was refitted";
  EXPECT_EQ(gpu->deform_timing().refits, vk::AccelerationStructure::blas_refits_so_far() - refits);
  FrameImage updated = render_frames(ctx(), gpu, camera);

  auto fresh_gpu = upload(ctx(), fresh);
  FrameImage loaded = render_frames(ctx(), fresh_gpu, camera);
  EXPECT_GT(differing(before.mean, loaded.mean), 0u) << "the pose at " << c.to << " should differ from the one at " << c.from;
  // Refitted and freshly built trees give the same hits; the images agree to the bit.
  EXPECT_EQ(differing(updated.mean, loaded.mean), 0u);
  EXPECT_EQ(differing(updated.normal, loaded.normal), 0u);
}

INSTANTIATE_TEST_SUITE_P(Files, DeformUpdate,
                         ::testing::Values(DeformCase{"RiggedSimple", "tests/data/khronos/RiggedSimple/RiggedSimple.gltf", 0.2, 1.4},
                                           DeformCase{"SimpleMorph", "tests/data/khronos/SimpleMorph/SimpleMorph.gltf", 0.3, 2.2}),
                         [](const auto& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace rfpt::test
