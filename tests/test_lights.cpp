// Lights against closed forms: a Lambertian plane seen straight down by the camera, so every
// pixel's footprint is an exact square on it, lit by one light at a time. Point lights: a pixel's
// mean is rho I Omega / (pi A), Omega the solid angle of its footprint from the light. Directional
// lights: rho E cos / pi. Environments: rho / pi times the texels' cosine-weighted solid angles,
// exact for the piecewise-constant map. Spot lights: the spec's falloff integrated over the
// footprint numerically. Plus the environment's mapping (a marked image) and the hard cases of
// real content (a 1e5 sun of 1e-5 sr, one lit texel, a point light 1e-4 above the surface). Every
// tolerance comes from the render's own per-pixel variances.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "scene/environment.h"
#include "test_support.h"

namespace rfpt::test {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr float kAlbedo = 0.6f;
constexpr float kCameraHeight = 2.0f, kHalfPlane = 20.0f;
constexpr float kFov = 0.6f;  // radians
constexpr uint32_t kSize = 24;


// The plane y = 0 (front face up), the camera at height kCameraHeight looking straight down.
Scene plane_scene() {
  Scene s;
  s.source = "test:plane";
  const float h = kHalfPlane;
  glm::vec3 p[4] = {{-h, 0, -h}, {-h, 0, h}, {h, 0, h}, {h, 0, -h}};
  for (auto& q : p) {
    gpu::Vertex v{};
    v.position_u = glm::vec4(q, 0.0f);
    v.normal_v = glm::vec4(0, 1, 0, 0);
    s.vertices.push_back(v);
    s.bounds_min = glm::min(s.bounds_min, q);
    s.bounds_max = glm::max(s.bounds_max, q);
  }
  s.indices = {0, 1, 2, 0, 2, 3};
  s.materials.push_back(lambertian_material(kAlbedo));
  Mesh mesh;
  mesh.name = "plane";
  Primitive prim;
  prim.index_count = 6;
  prim.vertex_count = 4;
  mesh.primitives.push_back(prim);
  s.meshes.push_back(mesh);
  s.instances.push_back(Instance{});
  s.camera.position = glm::vec3(0, kCameraHeight, 0);
  s.camera.forward = glm::vec3(0, -1, 0);
  s.camera.up = glm::vec3(0, 0, -1);
  s.camera.yfov = kFov;
  return s;
}

// The footprint of pixel (x, y) on the plane: [x0, x1] x [z0, z1].
struct Footprint {
  double x0, x1, z0, z1;
};
Footprint footprint(uint32_t x, uint32_t y) {
  double th = std::tan(0.5 * kFov) * kCameraHeight;
  return {th * (2.0 * x / kSize - 1.0), th * (2.0 * (x + 1) / kSize - 1.0), th * (2.0 * y / kSize - 1.0), th * (2.0 * (y + 1) / kSize - 1.0)};
}

// Solid angle of the rectangle [0, a] x [0, b] seen from height h above its corner.
double corner_solid_angle(double a, double b, double h) { return std::atan(a * b / (h * std::sqrt(a * a + b * b + h * h))); }
// ... of [x0, x1] x [z0, z1] seen from (lx, h, lz); signed corners make it exact anywhere.
double rectangle_solid_angle(const Footprint& f, double lx, double lz, double h) {
  auto F = [&](double x, double z) { return corner_solid_angle(x - lx, z - lz, h); };
  return F(f.x1, f.z1) - F(f.x0, f.z1) - F(f.x1, f.z0) + F(f.x0, f.z0);
}

struct Agreement {
  double mean_z2 = 0.0, mean_render = 0.0, mean_expected = 0.0, se = 0.0;
  size_t n = 0, outliers = 0;
};

// Per-pixel z-scores of the render against expected(x, y), which returns a negative value for
// pixels to leave out. The scenes are grey, so the three channels are one value, not three
// independent ones: only the first is tested.
Agreement compare(const FrameImage& img, const std::function<double(uint32_t, uint32_t)>& expected) {
  Agreement a;
  double var_sum = 0.0, count = 0.0;
  for (uint32_t y = 0; y < img.height; ++y)
    for (uint32_t x = 0; x < img.width; ++x) {
      double e = expected(x, y);
      if (e < 0.0) continue;
      for (int c = 0; c < 1; ++c) {
        size_t i = (size_t(y) * img.width + x) * 3 + c;
        count += 1.0;
        double v = img.variance[i], d = img.mean[i] - e;
        a.mean_render += img.mean[i];
        a.mean_expected += e;
        var_sum += v;
        if (!(v > 0.0)) {
          EXPECT_NEAR(img.mean[i], e, 1e-5 * std::max(1.0, e)) << "noise-free pixel " << x << "," << y;
          continue;
        }
        double z = d / std::sqrt(v);
        a.mean_z2 += z * z;
        a.outliers += std::fabs(z) > 5.0;
        ++a.n;
      }
    }
  double total = count;
  a.mean_render /= total;
  a.mean_expected /= total;
  a.se = std::sqrt(var_sum) / total;
  if (a.n) a.mean_z2 /= a.n;
  std::printf("[ lights ] mean %.6g vs expected %.6g (se %.2g, %.2f sigma); mean z^2 %.3f over %zu values, %zu beyond 5 sigma\n", a.mean_render,
              a.mean_expected, a.se, (a.mean_render - a.mean_expected) / a.se, a.mean_z2, a.n, a.outliers);
  return a;
}

void expect_agreement(const Agreement& a) {
  EXPECT_LT(std::fabs(a.mean_render - a.mean_expected), 4.0 * a.se) << "image means disagree";
  // z^2 averages to 1 when the render agrees; the variances are estimates themselves (see
  // test_reference.cpp for the 15 %).
  if (a.n > 0) EXPECT_NEAR(a.mean_z2, 1.0, 0.15);
  EXPECT_LT(double(a.outliers), 1e-3 * a.n + 2.0);
}

class Lights : public GpuTest {
 protected:
  FrameImage render(const Scene& scene, uint32_t spp, RenderStats* stats, Method method = Method::PathTracing) {
    RenderSettings s;
    s.method = method;
    s.width = s.height = kSize;
    s.seed = 5;
    s.sampler = Sampler::Independent;  // the z-tests need unbiased per-pixel variances
    Renderer r(ctx(), upload(ctx(), scene), s);
    for (uint32_t done = 0; done < spp; done += 32) r.render(std::min<uint32_t>(32, spp - done));
    *stats = r.stats();
    return r.resolve();
  }
};

gpu::PunctualLight point_light(glm::vec3 pos, float intensity, float range = 0.0f) {
  gpu::PunctualLight l{};
  l.position_range = glm::vec4(pos, range);
  l.direction_type = glm::vec4(0, -1, 0, float(RFPT_LIGHT_POINT));
  l.intensity = glm::vec4(glm::vec3(intensity), 0.0f);
  l.cone = glm::vec4(-1.0f);
  return l;
}

TEST_F(Lights, PointLightMatchesTheFootprintSolidAngle) {
  Scene scene = plane_scene();
  const double lx = 0.3, lz = -0.2, h = 0.8, intensity = 2.5;
  scene.punctual_lights.push_back(point_light(glm::vec3(lx, h, lz), (float)intensity));
  RenderStats st;
  FrameImage img = render(scene, 256, &st);
  EXPECT_EQ(st.dropped_samples, 0u);
  expect_agreement(compare(img, [&](uint32_t x, uint32_t y) {
    Footprint f = footprint(x, y);
    return kAlbedo / kPi * intensity * rectangle_solid_angle(f, lx, lz, h) / ((f.x1 - f.x0) * (f.z1 - f.z0));
  }));
}

// Hard case: a point light 1e-4 above the surface, less than 10 offsets of a ray origin. Half its
// light lands within 2e-4 of its foot, inside one pixel whose mean no camera sampling resolves
// (all finite is what that pixel must show); every other pixel sees grazing light, whose cosine
// must come from the surface point itself, not from the offset origin of the shadow ray.
TEST_F(Lights, PointLightAlmostOnTheSurface) {
  Scene scene = plane_scene();
  const double lx = 0.01, lz = 0.02, h = 1e-4, intensity = 1e-3;
  scene.punctual_lights.push_back(point_light(glm::vec3(lx, h, lz), (float)intensity));
  RenderStats st;
  FrameImage img = render(scene, 128, &st);
  EXPECT_EQ(st.dropped_samples, 0u);
  for (float v : img.mean) ASSERT_TRUE(std::isfinite(v));
  expect_agreement(compare(img, [&](uint32_t x, uint32_t y) {
    Footprint f = footprint(x, y);
    if (std::abs(int(x) - 12) <= 1 && std::abs(int(y) - 12) <= 1) return -1.0;  // around the light's foot
    return kAlbedo / kPi * intensity * rectangle_solid_angle(f, lx, lz, h) / ((f.x1 - f.x0) * (f.z1 - f.z0));
  }));
}

TEST_F(Lights, PointLightRangeFollowsTheSpecWindow) {
  Scene scene = plane_scene();
  const double h = 0.5, range = 1.2, intensity = 3.0;
  scene.punctual_lights.push_back(point_light(glm::vec3(0, h, 0), (float)intensity, (float)range));
  RenderStats st;
  FrameImage img = render(scene, 256, &st);
  const int n = 24;  // midpoint rule per footprint: the window is smooth
  expect_agreement(compare(img, [&](uint32_t x, uint32_t y) {
    Footprint f = footprint(x, y);
    double sum = 0.0;
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        double px = f.x0 + (f.x1 - f.x0) * (i + 0.5) / n, pz = f.z0 + (f.z1 - f.z0) * (j + 0.5) / n;
        double d2 = px * px + pz * pz + h * h, d = std::sqrt(d2);
        double q = std::pow(d / range, 4.0), window = std::pow(std::clamp(1.0 - q, 0.0, 1.0), 2.0);
        sum += intensity * window / d2 * (h / d);
      }
    return kAlbedo / kPi * sum / (n * n);
  }));
}

TEST_F(Lights, SpotLightFollowsTheSpecFalloff) {
  Scene scene = plane_scene();
  const double h = 1.0, intensity = 4.0, inner = 0.15, outer = 0.4;
  gpu::PunctualLight l = point_light(glm::vec3(0, h, 0), (float)intensity);
  glm::vec3 axis = glm::normalize(glm::vec3(0.2f, -1.0f, 0.1f));
  l.direction_type = glm::vec4(axis, float(RFPT_LIGHT_SPOT));
  l.cone = glm::vec4((float)std::cos(outer), (float)std::cos(inner), 0.0f, 0.0f);
  scene.punctual_lights.push_back(l);
  RenderStats st;
  FrameImage img = render(scene, 256, &st);
  const int n = 32;
  const double co = std::cos(outer), ci = std::cos(inner);
  expect_agreement(compare(img, [&](uint32_t x, uint32_t y) {
    Footprint f = footprint(x, y);
    double sum = 0.0;
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) {
        glm::dvec3 p(f.x0 + (f.x1 - f.x0) * (i + 0.5) / n, 0.0, f.z0 + (f.z1 - f.z0) * (j + 0.5) / n);
        glm::dvec3 to_p = p - glm::dvec3(0, h, 0);
        double d = glm::length(to_p);
        double s = std::clamp((glm::dot(glm::dvec3(axis), to_p / d) - co) / std::max(ci - co, 1e-9), 0.0, 1.0);
        sum += intensity * s * s / (d * d) * (h / d);
      }
    return kAlbedo / kPi * sum / (n * n);
  }));
}

TEST_F(Lights, DirectionalLightGivesIrradianceTimesCosine) {
  Scene scene = plane_scene();
  const double e = 1.7;
  glm::vec3 dir = glm::normalize(glm::vec3(0.4f, -1.0f, 0.3f));
  gpu::PunctualLight l{};
  l.direction_type = glm::vec4(dir, float(RFPT_LIGHT_DIRECTIONAL));
  l.intensity = glm::vec4(glm::vec3((float)e), 0.0f);
  scene.punctual_lights.push_back(l);
  RenderStats st;
  FrameImage img = render(scene, 16, &st);
  double expected = kAlbedo / kPi * e * -dir.y;
  for (size_t i = 0; i < img.mean.size(); ++i) ASSERT_NEAR(img.mean[i], expected, 1e-5 * expected) << "value " << i;
}

// Expected radiance of the plane under a piecewise-constant environment: rho / pi times each
// texel's radiance times the integral of cos(theta) over the part of the texel above the horizon.
double plane_under_environment(const Environment& env) {
  double sum = 0.0;
  for (uint32_t y = 0; y < env.height; ++y) {
    double t0 = kPi * y / env.height, t1 = std::min(kPi * (y + 1) / env.height, kPi / 2);
    if (t0 >= kPi / 2) break;
    double cos_weight = (2.0 * kPi / env.width) * 0.5 * (std::pow(std::sin(t1), 2) - std::pow(std::sin(t0), 2));
    for (uint32_t x = 0; x < env.width; ++x) {
      size_t i = (size_t(y) * env.width + x) * 3;
      double l = (env.rgb[i] + env.rgb[i + 1] + env.rgb[i + 2]) / 3.0;  // grey maps
      sum += l * cos_weight;
    }
  }
  return kAlbedo / kPi * sum;
}

Environment grey_environment(uint32_t w, uint32_t h, const std::function<float(uint32_t, uint32_t)>& radiance) {
  Environment e;
  e.present = true;
  e.width = w;
  e.height = h;
  e.rgb.resize(size_t(w) * h * 3);
  for (uint32_t y = 0; y < h; ++y)
    for (uint32_t x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) e.rgb[(size_t(y) * w + x) * 3 + c] = radiance(x, y);
  e.source = "test";
  e.visible = false;  // the camera sees only the plane anyway
  return e;
}

TEST_F(Lights, ConstantEnvironmentIsAFurnace) {
  Scene scene = plane_scene();
  scene.environment = constant_environment(glm::vec3(1.0f));
  RenderStats st;
  FrameImage img = render(scene, 128, &st);
  EXPECT_EQ(st.dropped_samples, 0u);
  expect_agreement(compare(img, [](uint32_t, uint32_t) { return double(kAlbedo); }));
}

// Hard case: a sun of radiance 1e5 over ~1e-5 sr above a dim sky. Importance sampling must find
// it (otherwise the variance explodes and the z-test's variance estimates with it).
TEST_F(Lights, SmallBrightSunAboveDimSky) {
  Scene scene = plane_scene();
  const uint32_t w = 1600, h = 1024;
  Environment env = grey_environment(w, h, [&](uint32_t x, uint32_t y) { return (x == 600 && y == 300) ? 1e5f : 0.2f; });
  double sun_sr = (2.0 * kPi / w) * (kPi / h) * std::sin(kPi * 300.5 / h);
  ASSERT_NEAR(sun_sr, 1e-5, 0.2e-5);
  double expected = plane_under_environment(env);
  scene.environment = std::move(env);
  RenderStats st;
  FrameImage img = render(scene, 64, &st);
  EXPECT_EQ(st.dropped_samples, 0u);
  Agreement a = compare(img, [&](uint32_t, uint32_t) { return expected; });
  expect_agreement(a);
  // The sun carries ~97 % of the light: with it importance-sampled the relative noise per pixel
  // and sample stays near that of a smooth sky (a missed sun would show up as fireflies).
  EXPECT_LT(a.se * std::sqrt(double(img.mean.size())) / expected, 0.2);
}

TEST_F(Lights, EnvironmentBlackExceptOneTexel) {
  Scene scene = plane_scene();
  Environment env = grey_environment(64, 32, [](uint32_t x, uint32_t y) { return (x == 40 && y == 6) ? 50.0f : 0.0f; });
  double expected = plane_under_environment(env);
  scene.environment = std::move(env);
  RenderStats st;
  FrameImage img = render(scene, 64, &st);
  EXPECT_EQ(st.dropped_samples, 0u);
  expect_agreement(compare(img, [&](uint32_t, uint32_t) { return expected; }));
}

// The mapping of notes/environment-and-materials-design.md: a 9x5 map whose texel (x, y) has radiance (x + 1, y + 1,
// 0.5); a narrow camera looking along a direction sees the texel that direction names.
TEST_F(Lights, EnvironmentMappingMatchesTheDocumentedConvention) {
  const uint32_t w = 9, h = 5;
  auto look = [&](glm::vec3 dir, float rotate_degrees) {
    Scene scene = plane_scene();
    // The plane stays out of view: far below a camera that never looks down in these cases.
    for (auto& v : scene.vertices) v.position_u.y = -1000.0f;
    Environment env;
    env.present = true;
    env.width = w;
    env.height = h;
    for (uint32_t y = 0; y < h; ++y)
      for (uint32_t x = 0; x < w; ++x) env.rgb.insert(env.rgb.end(), {float(x + 1), float(y + 1), 0.5f});
    env.rotate_degrees = rotate_degrees;
    env.source = "marked";
    scene.environment = env;
    scene.camera.position = glm::vec3(0.0f);
    scene.camera.forward = dir;
    scene.camera.up = std::fabs(dir.y) > 0.9f ? glm::vec3(0, 0, 1) : glm::vec3(0, 1, 0);
    scene.camera.yfov = 0.01f;
    RenderSettings s;
    s.width = s.height = 4;
    Renderer r(ctx(), upload(ctx(), scene), s);
    r.render(1);
    FrameImage img = r.resolve();
    return glm::ivec2(int(std::lround(img.mean[0])) - 1, int(std::lround(img.mean[1])) - 1);
  };
  // Named directions: u = 0.5 looks along +Z, u = 0.75 along -X, u = 0.25 along +X, the top row is +Y.
  const float k = 0.2f;  // slightly above the horizon: row 2 spans 72..108 degrees from +Y
  EXPECT_EQ(look(glm::normalize(glm::vec3(0, k, 1)), 0.0f), glm::ivec2(4, 2));   // u 0.5
  EXPECT_EQ(look(glm::normalize(glm::vec3(-1, k, 0)), 0.0f), glm::ivec2(6, 2));  // u 0.75 -> x 6.75
  EXPECT_EQ(look(glm::normalize(glm::vec3(1, k, 0)), 0.0f), glm::ivec2(2, 2));   // u 0.25 -> x 2.25
  EXPECT_EQ(look(glm::normalize(glm::vec3(0.1f, 1, 0.1f)), 0.0f).y, 0);          // zenith: row 0
  EXPECT_EQ(look(glm::normalize(glm::vec3(0.1f, -1, 0.1f)), 0.0f).y, 4);         // nadir: bottom row
  // --env-rotate 90: the map's +Z column now looks along world +X.
  EXPECT_EQ(look(glm::normalize(glm::vec3(1, k, 0)), 90.0f), glm::ivec2(4, 2));
  // Every texel centre, by the inverse formula.
  for (uint32_t y = 1; y + 1 < h; ++y)
    for (uint32_t x = 0; x < w; ++x) {
      double u = (x + 0.5) / w, v = (y + 0.5) / h, phi = 2.0 * kPi * u, theta = kPi * v;
      glm::vec3 d((float)(std::sin(theta) * std::sin(phi)), (float)std::cos(theta), (float)(-std::sin(theta) * std::cos(phi)));
      EXPECT_EQ(look(d, 0.0f), glm::ivec2(x, y)) << "texel " << x << "," << y;
    }
}

// Radiance filtering on an environment-lit plane converges to the same closed form. Filtered
// pixels share samples, so the standard error of the image mean comes from the spread of
// independent renders (seeds), not from per-pixel variances.
TEST_F(Lights, RadianceFilteringUnderAnEnvironmentStaysUnbiased) {
  Scene scene = plane_scene();
  Environment env = grey_environment(128, 64, [](uint32_t x, uint32_t y) { return 0.3f + 4.0f * float((x / 16 + y / 8) % 2); });
  double expected = plane_under_environment(env);
  scene.environment = std::move(env);
  const int seeds = 6;
  double sum = 0.0, sum2 = 0.0;
  for (int k = 0; k < seeds; ++k) {
    RenderSettings s;
    s.method = Method::RadianceFiltering;
    s.width = s.height = kSize;
    s.seed = 100 + k;
    Renderer r(ctx(), upload(ctx(), scene), s);
    r.render(32);
    FrameImage img = r.resolve();
    double m = 0.0;
    for (size_t i = 0; i < img.mean.size(); i += 3) m += img.mean[i];
    m /= img.mean.size() / 3;
    sum += m;
    sum2 += m * m;
  }
  double mean = sum / seeds, sd = std::sqrt(std::max(0.0, (sum2 - seeds * mean * mean) / (seeds - 1))), se = sd / std::sqrt(seeds);
  std::printf("[ lights ] RF plane under a checkered sky: %.6f vs %.6f (se %.2g over %d seeds)\n", mean, expected, se, seeds);
  // Student t with 5 degrees of freedom: 4.03 is its two-sided 1 % point.
  EXPECT_LT(std::fabs(mean - expected), 4.03 * se);
}

}  // namespace
}  // namespace rfpt::test
