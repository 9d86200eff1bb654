// Host ray casts (scene/scene_raycast.h) and what they decide: the thin lens's default focus
// distance, the primary hit at the image centre (apps/render_options.cpp with_lens), printed by
// `rfpt render`. And the lens's hard cases: an aperture that blurs the whole image into one, and
// the plane in focus at the lens.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include <glm/gtc/matrix_transform.hpp>

#include "gltf_test_writer.h"
#include "render/renderer.h"
#include "scene/animation.h"
#include "scene/scene_raycast.h"
#include "subprocess.h"
#include "test_support.h"

namespace rfpt::test {
namespace {

// Two grey quads facing +z: a small one at z = 0.5 left of the axis, a large one at z = -1;
// camera at z = 2 looking down -z. `centre_covered` false moves the large one off the axis.
std::string quads_file(const std::string& name, bool centre_covered) {
  GltfWriter w;
  w.material("{\"pbrMetallicRoughness\":{\"baseColorFactor\":[0.6,0.6,0.6,1]},\"emissiveFactor\":[1,1,1]}");
  add_node(w, quad_mesh(w, {-0.5f, 0.0f, 0.5f}, {0.2f, 0, 0}, {0, 0.2f, 0}, 0));
  const int big = quad_mesh(w, {0.0f, 0.0f, 0.0f}, {1.0f, 0, 0}, {0, 1.0f, 0}, 0);
  w.root(w.node("{\"mesh\":" + std::to_string(big) + ",\"translation\":[" + (centre_covered ? "0" : "3") + ",0,-1]}"));
  w.camera("{\"type\":\"perspective\",\"perspective\":{\"yfov\":0.8,\"znear\":0.01}}");
  w.root(w.node("{\"camera\":0,\"translation\":[0,0,2]}"));
  return w.write_gltf(name);
}

TEST(SceneRaycast, NearestHitInWorldUnits) {
  Scene scene = load_scene(quads_file("raycast_quads", true));
  ASSERT_EQ(scene.instances.size(), 2u);
  // Down the axis: the large quad, placed by its node 1 behind the origin.
  std::optional<RayHit> h = raycast(scene, {0, 0, 2}, {0, 0, -1});
  ASSERT_TRUE(h);
  EXPECT_NEAR(h->distance, 3.0f, 1e-5f);
  EXPECT_EQ(h->instance, 1u);
  // Through both: the near one wins, whichever instance comes first.
  h = raycast(scene, {-0.5f, 0.1f, 2}, {0, 0, -1});
  ASSERT_TRUE(h);
  EXPECT_NEAR(h->distance, 1.5f, 1e-5f);
  EXPECT_EQ(h->instance, 0u);
  // An unnormalised direction: the distance is in units of its length.
  h = raycast(scene, {-0.5f, 0.1f, 2}, {0, 0, -3});
  ASSERT_TRUE(h);
  EXPECT_NEAR(h->distance, 0.5f, 1e-5f);
  // t_min skips the near quad; t_max stops short of both; from behind, the back side counts.
  h = raycast(scene, {-0.5f, 0.1f, 2}, {0, 0, -1}, 1.6f);
  ASSERT_TRUE(h);
  EXPECT_NEAR(h->distance, 3.0f, 1e-5f);
  EXPECT_FALSE(raycast(scene, {-0.5f, 0.1f, 2}, {0, 0, -1}, 0.0f, 1.4f));
  h = raycast(scene, {0, 0, -3}, {0, 0, 1});
  ASSERT_TRUE(h);
  EXPECT_NEAR(h->distance, 2.0f, 1e-5f);
  // Beside everything, and away from it.
  EXPECT_FALSE(raycast(scene, {5, 5, 2}, {0, 0, -1}));
  EXPECT_FALSE(raycast(scene, {0, 0, 2}, {0, 0, 1}));
  // A moved instance moves its hits (update_world's transforms are what is cast against).
  scene.instances[1].transform = glm::translate(glm::mat4(1.0f), glm::vec3(0, 0, -2)) * glm::scale(glm::mat4(1.0f), glm::vec3(2.0f));
  h = raycast(scene, {1.5f, 0, 2}, {0, 0, -1});
  ASSERT_TRUE(h);
  EXPECT_NEAR(h->distance, 4.0f, 1e-5f);
  // A scale of 0 flattens an instance to nothing to hit, without NaN.
  scene.instances[1].transform = glm::scale(glm::mat4(1.0f), glm::vec3(0.0f));
  EXPECT_FALSE(raycast(scene, {0, 0, 2}, {0, 0, -1}));
}

// Skinned and morphed instances are cast against in their pose: rays from the camera over a
// grid of the image hit the source file posed at t where they hit the spec reference's baked file
// of that pose (tests/reference/posed/, written by tools/gltf_pose.py apart from the engine), at
// the same distances; silhouette rays may differ by float rounding, a few of them.
TEST(SceneRaycast, DeformedInstancesAreCastInTheirPose) {
  struct Case {
    const char* source;
    double time;
    const char* baked;
  };
  for (const Case c : {Case{"tests/data/khronos/RiggedSimple/RiggedSimple.gltf", 1.0, "RiggedSimple_t1"},
                       Case{"tests/data/khronos/SimpleMorph/SimpleMorph.gltf", 1.5, "SimpleMorph_t1.5"},
                       Case{"tests/data/animation/eight_influences.gltf", 1.2, "eight_influences_t1.2"}}) {
    Scene posed = load_scene(source_path(c.source));
    ASSERT_FALSE(posed.deformations.empty()) << c.source;
    Scene rest = posed;
    apply_animations(posed, AnimationSelection{}, c.time);
    const Scene baked = load_scene(source_path(std::string("tests/reference/posed/") + c.baked + ".gltf"));
    const Camera& cam = baked.camera;
    const glm::vec3 f = glm::normalize(cam.forward), r = glm::normalize(glm::cross(f, cam.up)), u = glm::cross(r, f);
    const float th = std::tan(0.5f * cam.yfov);
    int hits = 0, differ = 0, rest_differ = 0;
    const int n = 24;
    for (int y = 0; y < n; ++y)
      for (int x = 0; x < n; ++x) {
        const glm::vec3 d = f + th * ((2.0f * (x + 0.5f) / n - 1.0f) * r - (2.0f * (y + 0.5f) / n - 1.0f) * u);
        const std::optional<RayHit> a = raycast(posed, cam.position, d), b = raycast(baked, cam.position, d), z = raycast(rest, cam.position, d);
        hits += b.has_value();
        auto same = [&](const std::optional<RayHit>& p) {
          return p.has_value() == b.has_value() && (!p || std::fabs(p->distance - b->distance) <= 1e-3f * b->distance);
        };
        differ += !same(a);
        rest_differ += !same(z);
      }
    std::printf("[ raycast ] %s at t=%g: %d of %d rays hit; %d differ from the baked pose (%d at the rest pose)\n", c.source, c.time, hits, n * n,
                differ, rest_differ);
    EXPECT_GT(hits, n * n / 20) << c.source << ": the camera sees too little to test anything";
    EXPECT_LE(differ, n * n / 100 + 1) << c.source;
    EXPECT_GT(rest_differ, 3 * (n * n / 100 + 1)) << c.source << ": the rest pose casts as the pose at t does: the test sees no motion";
  }
}

TEST(LensDefaults, FocusIsThePrimaryHitAtTheImageCentreAndIsPrinted) {
  auto render = [](const std::string& file, const std::string& stem, std::vector<std::string> extra) {
    std::vector<std::string> a{"render", file, "--out", output_path(stem + ".exr"), "--size", "16x16", "--spp", "1", "--env", "none"};
    a.insert(a.end(), extra.begin(), extra.end());
    return run_rfpt(a);
  };
  RunResult hit = render(quads_file("focus_hit", true), "focus_hit", {"--aperture", "0.05"});
  ASSERT_EQ(hit.exit_code, 0) << hit;
  EXPECT_NE(hit.err.find("rfpt: focus distance 3 (primary hit at the image centre)\n"), std::string::npos) << hit;
  // Missing at the centre: the bounds' centre, along the axis (x of the bounds does not count):
  // the bounds span z from -1 to 0.5, so their centre lies 2.25 down the axis.
  RunResult miss = render(quads_file("focus_miss", false), "focus_miss", {"--aperture", "0.05"});
  ASSERT_EQ(miss.exit_code, 0) << miss;
  EXPECT_NE(miss.err.find("rfpt: focus distance 2.25 (the image centre's ray misses the scene: the centre of its bounds)\n"), std::string::npos)
      << miss;
  // A given focus distance, or a pinhole, prints none.
  RunResult given = render(quads_file("focus_given", true), "focus_given", {"--aperture", "0.05", "--focus-distance", "1.5"});
  ASSERT_EQ(given.exit_code, 0) << given;
  EXPECT_EQ(given.err.find("focus distance"), std::string::npos) << given;
  RunResult pinhole = render(quads_file("focus_pinhole", true), "focus_pinhole", {});
  ASSERT_EQ(pinhole.exit_code, 0) << pinhole;
  EXPECT_EQ(pinhole.err.find("focus distance"), std::string::npos) << pinhole;
}

class LensHardCases : public GpuTest {};

void expect_finite(const FrameImage& img, const char* label) {
  size_t bad = 0;
  for (float v : img.mean) bad += !std::isfinite(v);
  for (float v : img.variance) bad += !std::isfinite(v);
  EXPECT_EQ(bad, 0u) << label;
}

// builtin:cornell under a constant environment of 0.5, which every ray that leaves the box sees.
FrameImage render_lens(const vk::Context& ctx, float radius, float focus, RenderStats* stats) {
  LoadOptions lo;
  lo.environment.constant = true;
  lo.environment.color = glm::vec3(0.5f);
  Scene scene = load_scene("builtin:cornell", lo);
  scene.camera.aperture_radius = radius;
  scene.camera.focus_distance = focus;
  RenderSettings s;
  s.width = s.height = 24;
  s.sampler = Sampler::Independent;
  s.seed = 5;
  Renderer r(ctx, upload(ctx, scene), s);
  r.render(256);
  *stats = r.stats();
  return r.resolve();
}

// An aperture far wider than the box (radius 1000 against a box of 2): every pixel's circle of
// confusion covers the image many times over; its rays come from everywhere on the lens disk
// through its point on the plane in focus. Every sample must land, finite, and no pixel may
// exceed the brightest radiance in the scene (the light's, 18.4 in red).
TEST_F(LensHardCases, ApertureCoveringTheWholeImage) {
  RenderStats st;
  FrameImage img = render_lens(ctx(), 1000.0f, 3.9f, &st);
  expect_finite(img, "aperture 1000");
  EXPECT_EQ(st.dropped_samples, 0u);
  for (float c : img.count) ASSERT_EQ(c, 256.0f) << "a sample was lost";
  double mean = 0.0, se = 0.0;
  image_mean(img, &mean, &se);
  float hi = 0.0f;
  for (float v : img.mean) hi = std::max(hi, v);
  std::printf("[ lens ] aperture 1000: image mean %.4f (se %.2g), brightest value %.3f\n", mean, se, hi);
  EXPECT_GT(mean, 0.0);
  EXPECT_LE(hi, 18.39f);
}

// The plane in focus at the lens (focus distance 1e-3 and 1e-6, inside any near plane): every ray
// runs from its lens point through the one point in focus, nearly within the lens plane, past the
// box (2.9 units ahead) into the environment, so every pixel is exactly the environment, finite.
TEST_F(LensHardCases, FocusAtTheNearPlane) {
  for (float focus : {1e-3f, 1e-6f}) {
    RenderStats st;
    FrameImage img = render_lens(ctx(), 0.2f, focus, &st);
    expect_finite(img, "focus at the lens");
    EXPECT_EQ(st.dropped_samples, 0u);
    float lo = 1e30f, hi = -1e30f;
    for (float v : img.mean) lo = std::min(lo, v), hi = std::max(hi, v);
    std::printf("[ lens ] focus %g: pixel values in [%.6f, %.6f]\n", focus, lo, hi);
    EXPECT_NEAR(lo, 0.5f, 1e-5f) << focus;
    EXPECT_NEAR(hi, 0.5f, 1e-5f) << focus;
  }
}

}  // namespace
}  // namespace rfpt::test
