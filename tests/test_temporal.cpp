// Temporal reuse under camera motion (TemporalSettings, Renderer::set_camera):
//  - a camera that never moves renders bit for bit as with reuse off, for every method;
//  - a pan that drags a black box across a lit wall leaves no ghost: the wall it reveals is not
//    darker than a converged reference of the final camera beyond noise, and the box, whose every
//    sample is exactly 0, stays exactly 0;
//  - a pan across an emitter set into a dim wall does not turn the wall pixels on the light's
//    border into the light: their band is not brighter than a converged reference beyond noise;
//  - after the camera stops, the image converges to the still camera's answer.
// Every tolerance is a significance level applied to standard errors measured in the images
// themselves (Sampler::Independent, so the per-pixel variances are those of i.i.d. samples).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "camera/camera_model.h"
#include "gltf_test_writer.h"
#include "test_support.h"

namespace rfpt::test {
namespace {

class Temporal : public GpuTest {};

const char* method_name(Method m) { return m == Method::PathTracing ? "pt" : m == Method::RadianceFiltering ? "rf" : "atrous"; }

// One-sided standard normal quantile: the z with P(Z > z) = p (bisection on erfc).
double normal_quantile_upper(double p) {
  double lo = 0.0, hi = 40.0;
  for (int i = 0; i < 200; ++i) {
    double mid = 0.5 * (lo + hi);
    (0.5 * std::erfc(mid / std::sqrt(2.0)) > p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// The smallest k with P(Binomial(n, p) > k) <= alpha.
size_t binomial_upper(size_t n, double p, double alpha) {
  double term = std::pow(1.0 - p, double(n)), cdf = term;  // P(X = 0)
  size_t k = 0;
  while (1.0 - cdf > alpha && k < n) {
    term *= double(n - k) / double(k + 1) * p / (1.0 - p);
    ++k;
    cdf += term;
  }
  return k;
}

double lum(const std::vector<float>& rgb, size_t i) { return (double(rgb[i * 3]) + rgb[i * 3 + 1] + rgb[i * 3 + 2]) / 3.0; }

// ---------------------------------------------------------------------------------------------
// 1. A still camera: temporal on renders exactly as temporal off.

size_t differing_values(const std::vector<float>& a, const std::vector<float>& b, double* max_abs) {
  *max_abs = 0.0;
  if (a.size() != b.size()) return std::max(a.size(), b.size());
  size_t n = 0;
  for (size_t i = 0; i < a.size(); ++i)
    if (std::memcmp(&a[i], &b[i], sizeof(float)) != 0) {
      ++n;
      *max_abs = std::max(*max_abs, double(std::fabs(a[i] - b[i])));
    }
  return n;
}

TEST_F(Temporal, StillCameraIsBitIdenticalToTemporalOff) {
  Scene scene = load_scene("builtin:cornell");
  Camera moved = scene.camera;
  moved.position += glm::vec3(0.3f, 0.1f, 0.0f);
  for (Method m : {Method::PathTracing, Method::RadianceFiltering, Method::Atrous}) {
    // 18 frames: rf's bias test starts at 16 accumulated frames, a-trous' temporal variance after a few.
    for (bool camera_before_first_frame : {false, true}) {
      std::string label = std::string(method_name(m)) + (camera_before_first_frame ? ", set_camera before the first frame" : ", never moved");
      RenderSettings s;
      s.method = m;
      s.width = s.height = 32;
      s.seed = 5;
      FrameImage img[2];
      for (int on = 0; on < 2; ++on) {
        s.temporal.enabled = on == 1;
        Renderer r(ctx(), upload(ctx(), scene), s);
        if (camera_before_first_frame) r.set_camera(moved);
        r.render(7);  // temporal on: one submit per frame; off: one batch
        r.render(11);
        EXPECT_FALSE(r.temporal_active()) << label;
        EXPECT_EQ(r.stats().frames, 18u) << label;
        img[on] = r.resolve();
      }
      double max_abs = 0.0;
      size_t d = differing_values(img[0].mean, img[1].mean, &max_abs);
      EXPECT_EQ(d, 0u) << label << ": " << d << " of " << img[0].mean.size() << " mean values differ (max |diff| " << max_abs << ")";
      d = differing_values(img[0].variance, img[1].variance, &max_abs);
      EXPECT_EQ(d, 0u) << label << ": " << d << " variance values differ (max |diff| " << max_abs << ")";
      d = differing_values(img[0].count, img[1].count, &max_abs);
      EXPECT_EQ(d, 0u) << label << ": sample counts differ";
    }
  }
}

// ---------------------------------------------------------------------------------------------
// 2. Disocclusion: a black box in front of a lit white wall, the camera panning sideways.

constexpr float kWallAlbedo = 0.8f;
constexpr float kBoxZ = 1.6f, kBoxHalf = 0.3f;  // a cube centred at (0, 0, kBoxZ)
constexpr float kCameraZ = 4.0f, kPan = 0.5f;   // the camera looks down -z from x in [-kPan, kPan]

// The white wall (z = 0) fills the view; a black cube (albedo 0, no specular lobe, so every sample
// that lands on it is exactly 0) stands in front of it; an area light above the camera, out of view,
// lights the wall (noisy next-event estimates), and a white floor below the view adds indirect light.
Scene wall_and_box_scene() {
  GltfWriter w;
  w.extensions_used = {"KHR_materials_specular"};
  const std::string lambert = R"("metallicFactor":0,"roughnessFactor":1},"extensions":{"KHR_materials_specular":{"specularFactor":0}})";
  int white = w.material(R"({"pbrMetallicRoughness":{"baseColorFactor":[0.8,0.8,0.8,1],)" + lambert + "}");
  int black = w.material(R"({"pbrMetallicRoughness":{"baseColorFactor":[0,0,0,1],)" + lambert + "}");
  int light = w.material(R"({"emissiveFactor":[40,40,40],"pbrMetallicRoughness":{"baseColorFactor":[0,0,0,1],)" + lambert + "}");
  add_node(w, quad_mesh(w, {0, 0.7f, 0}, {4, 0, 0}, {0, 2.3f, 0}, white));       // wall, facing +z
  add_node(w, quad_mesh(w, {0, -1.6f, 2.25f}, {4, 0, 0}, {0, 0, -2.75f}, white));  // floor, facing +y
  const float h = kBoxHalf, z = kBoxZ;
  add_node(w, quad_mesh(w, {0, 0, z + h}, {h, 0, 0}, {0, h, 0}, black));  // +z
  add_node(w, quad_mesh(w, {0, 0, z - h}, {0, h, 0}, {h, 0, 0}, black));  // -z
  add_node(w, quad_mesh(w, {h, 0, z}, {0, h, 0}, {0, 0, h}, black));      // +x
  add_node(w, quad_mesh(w, {-h, 0, z}, {0, 0, h}, {0, h, 0}, black));     // -x
  add_node(w, quad_mesh(w, {0, h, z}, {0, 0, h}, {h, 0, 0}, black));      // +y
  add_node(w, quad_mesh(w, {0, -h, z}, {h, 0, 0}, {0, 0, h}, black));     // -y
  glm::vec3 n = glm::normalize(glm::vec3(0, -2.2f, -3.5f));               // the light faces the wall
  add_node(w, quad_mesh(w, {0, 2.2f, 3.5f}, {0.5f, 0, 0}, 0.5f * glm::cross(n, glm::vec3(1, 0, 0)), light));
  return load_scene(w.write_gltf("temporal_wall_box"));
}

Camera pan_camera(float x) {
  Camera c;
  c.position = {x, 0.0f, kCameraZ};
  c.forward = {0, 0, -1};
  c.up = {0, 1, 0};
  c.yfov = 0.7f;
  return c;
}

// Pixel (x, y) of a w x h image of camera c: where direction d (from the camera) lands; false
// behind the camera or outside the image.
bool project(const Camera& c, uint32_t w, uint32_t h, glm::vec3 d, int* px, int* py) {
  gpu::ViewCamera v = view_camera(c, w, h);
  glm::vec3 R(v.right), U(v.up), F(v.forward);
  float z = glm::dot(d, F);
  if (!(z > 0.0f)) return false;
  float nx = glm::dot(d, R) / (glm::dot(R, R) * z), ny = -glm::dot(d, U) / (glm::dot(U, U) * z);
  float fx = (nx + 1.0f) * 0.5f * float(w), fy = (ny + 1.0f) * 0.5f * float(h);
  *px = int(std::floor(fx));
  *py = int(std::floor(fy));
  return *px >= 0 && *py >= 0 && *px < int(w) && *py < int(h);
}

glm::vec3 pixel_direction(const Camera& c, uint32_t w, uint32_t h, int x, int y) {
  gpu::ViewCamera v = view_camera(c, w, h);
  float nx = (x + 0.5f) / w * 2.0f - 1.0f, ny = (y + 0.5f) / h * 2.0f - 1.0f;
  return glm::normalize(glm::vec3(v.forward) + nx * glm::vec3(v.right) - ny * glm::vec3(v.up));
}

// What a pixel's first hits were (from the albedo and normal AOVs): all wall, all box, or a mixture
// (silhouettes, the floor, the box's sides).
enum class Surface { Wall, Box, Other };
Surface surface_of(const FrameImage& img, size_t i) {
  float a = img.albedo[i * 3], nz = img.normal[i * 3 + 2];
  if (std::fabs(a - kWallAlbedo) < 1e-3f && nz > 0.999f && img.depth[i] > 0.0f) return Surface::Wall;
  if (a == 0.0f && img.albedo[i * 3 + 1] == 0.0f && img.albedo[i * 3 + 2] == 0.0f && img.depth[i] > 0.0f) return Surface::Box;
  return Surface::Other;
}
// Every pixel within `band` (Chebyshev distance) of (x, y) is of surface s: the pixel is no mixture.
bool pure(const FrameImage& img, int x, int y, int band, Surface s) {
  for (int dy = -band; dy <= band; ++dy)
    for (int dx = -band; dx <= band; ++dx) {
      int u = x + dx, v = y + dy;
      if (u < 0 || v < 0 || u >= int(img.width) || v >= int(img.height)) return false;
      if (surface_of(img, size_t(v) * img.width + u) != s) return false;
    }
  return true;
}

// One-sided "not darker than the reference beyond noise" over a set of pixels: the mean difference's
// z (its standard error from the per-pixel variances), and the number of pixels whose own z lies
// below -z_pixel against how many a fair image would have (binomial bound).
struct DarkTest {
  size_t n = 0, dark_pixels = 0, allowed_dark = 0;
  double mean_diff = 0.0, z_mean = 0.0, mean_ref = 0.0;
};
DarkTest dark_test(const FrameImage& t, const FrameImage& ref, const std::vector<size_t>& pixels, double z_pixel, double alpha) {
  DarkTest r;
  r.n = pixels.size();
  double sum = 0.0, var = 0.0, ref_sum = 0.0;
  for (size_t i : pixels) {
    double d = lum(t.mean, i) - lum(ref.mean, i);
    // Variance of the temporal pixel: that of the reference's samples over the temporal pixel's
    // count. A pixel reprojected from bilinear taps has a variance of at most this (its taps'
    // weights are <= 1), and a pixel with one or two samples has no usable estimate of its own.
    double per_sample = lum(ref.variance, i) * ref.count[i];
    double v_t = std::max(lum(t.variance, i), per_sample / std::max(double(t.count[i]), 1.0));
    double v = v_t + lum(ref.variance, i);
    sum += d;
    var += v;
    ref_sum += lum(ref.mean, i);
    if (d < -z_pixel * std::sqrt(v)) ++r.dark_pixels;
  }
  if (r.n == 0) return r;
  r.mean_diff = sum / r.n;
  r.mean_ref = ref_sum / r.n;
  r.z_mean = r.mean_diff / (std::sqrt(var) / r.n);
  r.allowed_dark = binomial_upper(r.n, 0.5 * std::erfc(z_pixel / std::sqrt(2.0)), alpha);
  return r;
}

TEST_F(Temporal, PanRevealsWallWithoutGhosting) {
  Scene scene = wall_and_box_scene();
  const uint32_t W = 48, H = 48, kFrames = 8;
  auto camera_at = [&](uint32_t f) { return pan_camera(-kPan + 2.0f * kPan * float(f) / float(kFrames - 1)); };
  const Camera first = camera_at(0), last = camera_at(kFrames - 1);

  // The reference of the final camera: path tracing, still, many frames, its own seed.
  RenderSettings rs;
  rs.method = Method::PathTracing;
  rs.sampler = Sampler::Independent;
  rs.width = W;
  rs.height = H;
  rs.seed = 1000;
  Renderer ref_r(ctx(), upload(ctx(), scene), rs);
  ref_r.set_camera(last);
  ref_r.render(256);
  FrameImage ref = ref_r.resolve();

  // The pixels: pure wall in the final view (a 2-pixel band around every other surface excluded);
  // revealed ones saw the pure box in the first frame (its 3x3 around where the wall point lay).
  std::vector<size_t> wall, revealed, box;
  FrameImage first_view;
  {
    RenderSettings fs = rs;
    Renderer r(ctx(), upload(ctx(), scene), fs);
    r.set_camera(first);
    r.render(4);
    first_view = r.resolve();
  }
  for (int y = 0; y < int(H); ++y)
    for (int x = 0; x < int(W); ++x) {
      size_t i = size_t(y) * W + x;
      if (pure(ref, x, y, 2, Surface::Box)) box.push_back(i);
      if (!pure(ref, x, y, 2, Surface::Wall)) continue;
      wall.push_back(i);
      glm::vec3 p = last.position + ref.depth[i] * pixel_direction(last, W, H, x, y);
      int u, v;
      if (project(first, W, H, p - first.position, &u, &v) && pure(first_view, u, v, 1, Surface::Box)) revealed.push_back(i);
    }
  std::printf("[ disocclusion ] %zux%zu: %zu pure wall pixels, %zu of them revealed by the pan, %zu pure box pixels\n", size_t(W),
              size_t(H), wall.size(), revealed.size(), box.size());
  // Enough pixels that a ghost (revealed pixels holding the box's zeros) could not hide in noise.
  ASSERT_GE(revealed.size(), 50u) << "the scene must reveal a region of wall";
  ASSERT_GE(box.size(), 30u);
  // Every box sample is exactly 0 in the reference too (black, no specular lobe, no emission).
  for (size_t i : box) ASSERT_EQ(lum(ref.mean, i), 0.0) << "pixel " << i;

  // Tests in this case: 2 methods x 2 pixel sets x 2 statistics, at an overall significance of 1e-3.
  const double alpha = 1e-3 / 8.0, z_crit = normal_quantile_upper(alpha), z_pixel = 3.0;
  for (Method m : {Method::PathTracing, Method::RadianceFiltering}) {
    RenderSettings s = rs;
    s.method = m;
    s.seed = 7;
    s.temporal.enabled = true;
    Renderer r(ctx(), upload(ctx(), scene), s);
    r.set_camera(first);
    r.render(1);
    for (uint32_t f = 1; f < kFrames; ++f) {
      r.set_camera(camera_at(f));
      r.render(1);
    }
    ASSERT_TRUE(r.temporal_active());
    FrameImage t = r.resolve();
    const char* name = method_name(m);

    // The box holds nothing but zeros: any light there came from the wall's history (a ghost).
    size_t lit = 0;
    double box_sum = 0.0, box_max = 0.0;
    for (size_t i : box) {
      double v = lum(t.mean, i);
      lit += v != 0.0;
      box_sum += v;
      box_max = std::max(box_max, v);
    }
    std::printf("[ disocclusion ] %s: box pixels: %zu of %zu non-zero, mean %.4g, max %.4g (wall reference mean %.4g)\n", name, lit,
                box.size(), box_sum / box.size(), box_max, dark_test(t, ref, wall, z_pixel, alpha).mean_ref);
    EXPECT_EQ(lit, 0u) << name << ": the black box shows light (ghosting of the wall it moved over): mean " << box_sum / box.size()
                       << ", max " << box_max;

    // Histories the reprojection kept: the revealed pixels must have restarted.
    double revealed_count = 0.0, wall_count = 0.0;
    for (size_t i : revealed) revealed_count += t.count[i];
    for (size_t i : wall) wall_count += t.count[i];
    std::printf("[ disocclusion ] %s: mean sample count %.2f on revealed wall, %.2f on all wall\n", name,
                revealed_count / revealed.size(), wall_count / wall.size());

    for (int set = 0; set < 2; ++set) {
      const std::vector<size_t>& px = set == 0 ? revealed : wall;
      const char* set_name = set == 0 ? "revealed wall" : "all wall";
      DarkTest d = dark_test(t, ref, px, z_pixel, alpha);
      std::printf("[ disocclusion ] %s, %s (%zu px): mean %.4f vs reference %.4f (z %.2f, limit -%.2f); %zu pixels below -%.0f sigma "
                  "(allowed %zu)\n",
                  name, set_name, d.n, d.mean_ref + d.mean_diff, d.mean_ref, d.z_mean, z_crit, d.dark_pixels, z_pixel, d.allowed_dark);
      EXPECT_GT(d.z_mean, -z_crit) << name << ", " << set_name << ": darker than the reference beyond noise (ghosting of the box)";
      EXPECT_LE(d.dark_pixels, d.allowed_dark) << name << ", " << set_name << ": too many pixels darker than the reference beyond noise";
    }
  }
}

// ---------------------------------------------------------------------------------------------
// 3. A light's border: an emitter set into a dim wall, the camera panning across it. A wall pixel
//    the light barely covers, whose jittered sample hit the light, must keep its own (wall)
//    history with that sample, not take its neighbours' pure-light history (reproject.comp,
//    kept_own): that turns it into the light for a frame.

constexpr float kLightStrength = 20.0f;           // the emitter's radiance (white, emissive strength)
constexpr float kLightHalfX = 0.45f, kLightHalfY = 0.3f, kLightZ = 1e-3f;  // the emitter, just in front of the wall

// A dim wall (z = 0, albedo 0.5) filling the view, lit by an area light above the camera, out of
// view; a bright emissive quad (black base colour, no specular lobe: its every sample is exactly
// its emission) lies 1e-3 in front of it, facing the camera.
Scene wall_light_scene() {
  GltfWriter w;
  w.extensions_used = {"KHR_materials_specular", "KHR_materials_emissive_strength"};
  const std::string lambert = R"("metallicFactor":0,"roughnessFactor":1},"extensions":{"KHR_materials_specular":{"specularFactor":0})";
  int wall = w.material(R"({"pbrMetallicRoughness":{"baseColorFactor":[0.5,0.5,0.5,1],)" + lambert + "}}");
  int fill = w.material(R"({"emissiveFactor":[4,4,4],"pbrMetallicRoughness":{"baseColorFactor":[0,0,0,1],)" + lambert + "}}");
  int light = w.material(R"({"emissiveFactor":[1,1,1],"pbrMetallicRoughness":{"baseColorFactor":[0,0,0,1],)" + lambert +
                         R"(,"KHR_materials_emissive_strength":{"emissiveStrength":)" + std::to_string(kLightStrength) + "}}}");
  add_node(w, quad_mesh(w, {0, 0, 0}, {4, 0, 0}, {0, 3, 0}, wall));  // facing +z
  add_node(w, quad_mesh(w, {0, 0, kLightZ}, {kLightHalfX, 0, 0}, {0, kLightHalfY, 0}, light));
  glm::vec3 n = glm::normalize(glm::vec3(0, -2.2f, -3.5f));  // the fill light faces the wall
  add_node(w, quad_mesh(w, {0, 2.2f, 3.5f}, {0.5f, 0, 0}, 0.5f * glm::cross(n, glm::vec3(1, 0, 0)), fill));
  return load_scene(w.write_gltf("temporal_wall_light"));
}

TEST_F(Temporal, LightBorderDoesNotTurnIntoTheLight) {
  Scene scene = wall_light_scene();
  const uint32_t W = 48, H = 48, kFrames = 12, kFirstChecked = 4, kRefFrames = 128;
  // A diagonal pan: the light's edges move ~0.7 px (x) and ~0.3 px (y) a frame, ~8 and ~3 px in all.
  auto camera_at = [&](uint32_t f) {
    float s = float(f) / float(kFrames - 1) * 2.0f - 1.0f;
    Camera c = pan_camera(0.25f * s + 0.013f);
    c.position.y = 0.1f * s;
    return c;
  };
  const double E = kLightStrength;
  RenderSettings rs;
  rs.method = Method::PathTracing;
  rs.sampler = Sampler::Independent;
  rs.width = W;
  rs.height = H;

  // Per checked frame: a still reference of its camera, its light pixels (covered by more than a
  // tenth: reference above E / 10) and the band of the wall pixels within 2 pixels of them, which
  // the light barely covers, if at all.
  struct Checked {
    FrameImage ref;
    std::vector<size_t> band;
    double band_max = 0.0;  // the brightest band pixel of the reference
  };
  std::vector<Checked> checked;
  for (uint32_t f = kFirstChecked; f < kFrames; ++f) {
    Checked c;
    RenderSettings s = rs;
    s.seed = 3000 + f;
    Renderer ref_r(ctx(), upload(ctx(), scene), s);
    ref_r.set_camera(camera_at(f));
    ref_r.render(kRefFrames);
    c.ref = ref_r.resolve();
    std::vector<char> light(W * H, 0);
    size_t n_light = 0;
    for (size_t i = 0; i < size_t(W) * H; ++i) n_light += light[i] = lum(c.ref.mean, i) > 0.1 * E;
    for (int y = 0; y < int(H); ++y)
      for (int x = 0; x < int(W); ++x) {
        size_t i = size_t(y) * W + x;
        if (light[i]) continue;
        bool near = false;
        for (int dy = -2; dy <= 2; ++dy)
          for (int dx = -2; dx <= 2; ++dx) {
            int u = x + dx, v = y + dy;
            near = near || (u >= 0 && v >= 0 && u < int(W) && v < int(H) && light[size_t(v) * W + u]);
          }
        if (!near) continue;
        c.band.push_back(i);
        c.band_max = std::max(c.band_max, lum(c.ref.mean, i));
      }
    std::printf("[ light border ] frame %u: %zu light pixels, %zu band pixels, reference band max %.3f (emission %.1f)\n", f, n_light,
                c.band.size(), c.band_max, E);
    ASSERT_GE(n_light, 60u);
    ASSERT_GE(c.band.size(), 60u);
    checked.push_back(std::move(c));
  }

  // Bonferroni over 2 methods x the checked frames (the per-pixel bound is no significance test).
  const double alpha = 1e-3 / (2.0 * checked.size()), z_crit = normal_quantile_upper(alpha);
  for (Method m : {Method::PathTracing, Method::RadianceFiltering}) {
    const char* name = method_name(m);
    RenderSettings s = rs;
    s.method = m;
    s.seed = 17;
    s.temporal.enabled = true;
    Renderer r(ctx(), upload(ctx(), scene), s);
    double worst_z = -1e30, worst_px = 0.0;
    for (uint32_t f = 0; f < kFrames; ++f) {
      r.set_camera(camera_at(f));
      r.render(1);
      if (f < kFirstChecked) continue;
      ASSERT_TRUE(r.temporal_active());
      FrameImage t = r.resolve();
      const Checked& c = checked[f - kFirstChecked];
      // The band's mean not brighter than the reference beyond noise: the variance of a temporal
      // pixel from the reference's per-sample variance over its count, plus the reference's own.
      double sum = 0.0, var = 0.0, pmax = 0.0;
      size_t pmax_i = 0;
      for (size_t i : c.band) {
        double per_sample = lum(c.ref.variance, i) * c.ref.count[i];
        sum += lum(t.mean, i) - lum(c.ref.mean, i);
        var += per_sample / std::max(double(t.count[i]), 1.0) + lum(c.ref.variance, i);
        if (lum(t.mean, i) > pmax) pmax = lum(t.mean, i), pmax_i = i;
      }
      double n = double(c.band.size()), mean_diff = sum / n, z = mean_diff / (std::sqrt(var) / n);
      // A band pixel is covered by a tenth of the light at most (its reference is at most band_max
      // <= E / 10); one that went more than half way from there to the light's radiance has turned into
      // the light.
      const double bound = 0.5 * (c.band_max + E);
      worst_z = std::max(worst_z, z);
      worst_px = std::max(worst_px, pmax);
      std::printf("[ light border ] %s, frame %u: band mean %+.4f vs reference (z %.2f, limit %.2f); brightest band pixel %.3f "
                  "(%zu, %zu; reference %.3f, count %.1f), bound %.3f\n",
                  name, f, mean_diff, z, z_crit, pmax, pmax_i % W, pmax_i / W, lum(c.ref.mean, pmax_i), double(t.count[pmax_i]), bound);
      EXPECT_LT(z, z_crit) << name << ", frame " << f << ": the light's border band is brighter than the reference beyond noise";
      EXPECT_LE(pmax, bound) << name << ", frame " << f << ": band pixel (" << pmax_i % W << ", " << pmax_i / W << ") turned into the light";
    }
    std::printf("[ light border ] %s: largest band z %.2f, brightest band pixel %.3f\n", name, worst_z, worst_px);
  }
}

// ---------------------------------------------------------------------------------------------
// 4. After the camera stops, the image converges to what a still camera renders.

TEST_F(Temporal, ConvergesToTheStillCameraAfterMotionStops) {
  Scene scene = load_scene("builtin:cornell");
  const uint32_t N = 64;
  const Camera home = scene.camera;
  auto moved = [&](int k) {
    Camera c = home;
    c.position += glm::vec3(0.08f * k, 0.03f * k, 0.0f);
    return c;
  };
  const Camera final_camera = moved(4);
  RenderSettings rs;
  rs.method = Method::PathTracing;
  rs.sampler = Sampler::Independent;
  rs.width = rs.height = 32;
  rs.seed = 2000;
  Renderer ref_r(ctx(), upload(ctx(), scene), rs);
  ref_r.set_camera(final_camera);
  ref_r.render(1024);
  FrameImage ref = ref_r.resolve();
  const size_t n = size_t(rs.width) * rs.height;

  // Bonferroni over the assertions below (pt: 2 paired tests, 2 tests of z^2; rf: 2 paired tests).
  const double alpha = 1e-3 / 6.0, z_crit = normal_quantile_upper(alpha);
  for (Method m : {Method::PathTracing, Method::RadianceFiltering}) {
    const char* name = method_name(m);
    RenderSettings s = rs;
    s.method = m;
    s.seed = 11;
    s.temporal.enabled = true;
    Renderer r(ctx(), upload(ctx(), scene), s);
    r.set_camera(home);
    r.render(2);
    for (int k = 1; k <= 4; ++k) {
      r.set_camera(moved(k));
      r.render(1);
    }
    ASSERT_TRUE(r.temporal_active());
    // The same camera rendered still from scratch (temporal off, its own seed): what the image
    // must become.
    RenderSettings os = s;
    os.temporal.enabled = false;
    os.seed = 12;
    Renderer still(ctx(), upload(ctx(), scene), os);
    still.set_camera(final_camera);

    FrameImage t[2], o[2];
    uint32_t done = 0;
    for (int step = 0; step < 2; ++step) {
      uint32_t frames = step == 0 ? N : 4 * N;
      r.render(frames - done);
      still.render(frames - done);
      done = frames;
      t[step] = r.resolve();
      o[step] = still.resolve();
      EXPECT_EQ(r.frames_since_move(), frames + 1);  // the frame after the last move counts
    }

    // Per step, pixel and channel: z = (image - reference) / sqrt(variance), from the reference's
    // per-sample variance (1024 samples, per channel) over a sample count: the few dozen samples of
    // one pixel mostly miss the scene's rare bright paths and underestimate their own variance. The
    // spread of z^2 over pixels is measured, not assumed chi-square: with rare bright paths it is
    // far wider than sqrt(2).
    //  - both methods, with the variance of a fresh still render (temporal off, its own seed) of the
    //    frames since the stop: E[z^2] is what that render reaches, and the temporal image must be
    //    no further from the answer (the paired difference z^2 - z_still^2 not above 0 beyond its
    //    standard error). A history that stops the error falling (stuck, or capped counts) or that
    //    the motion left biased fails it; the still render's error falls like 1/N, so must this.
    //  - pt, with the variance of its own count (reprojected taps' weights are <= 1, so a
    //    reprojected pixel's variance is at most that): E[z^2] = 1 for an unbiased image, the
    //    still camera's answer being the reference.
    double excess[2][2];
    for (int step = 0; step < 2; ++step) {
      const uint32_t frames = step == 0 ? N : 4 * N;
      double sum_d = 0, sum_d2 = 0, sum_t = 0, sum_t2 = 0, sum_o = 0, sq_t = 0, sq_o = 0, sq_r = 0;
      size_t m_px = 0;
      for (size_t i = 0; i < n; ++i) {
        double zt2 = 0, zo2 = 0, zs2 = 0;  // temporal and still against the still render's variance; temporal against its own
        bool ok = true;
        for (int c = 0; c < 3; ++c) {
          size_t k = i * 3 + c;
          double per_sample = double(ref.variance[k]) * ref.count[i], vr = ref.variance[k];
          double vt = per_sample / std::max(double(t[step].count[i]), 1.0) + vr, vo = per_sample / std::max(double(o[step].count[i]), 1.0) + vr;
          ok = ok && vt > 0.0 && vo > 0.0;
          if (!ok) break;
          double et = std::pow(t[step].mean[k] - ref.mean[k], 2), eo = std::pow(o[step].mean[k] - ref.mean[k], 2);
          zt2 += et / vo / 3.0;
          zo2 += eo / vo / 3.0;
          zs2 += et / vt / 3.0;
          sq_t += et;
          sq_o += eo;
          sq_r += vr;
        }
        if (!ok) continue;  // no noise at all (an emitter's interior): nothing to normalise by
        ++m_px;
        sum_d += zt2 - zo2;
        sum_d2 += (zt2 - zo2) * (zt2 - zo2);
        sum_t += zs2;
        sum_t2 += zs2 * zs2;
        sum_o += zo2;
      }
      ASSERT_GT(m_px, n / 2) << name;
      auto se = [&](double s1, double s2) { return std::sqrt(std::max(s2 / m_px - (s1 / m_px) * (s1 / m_px), 0.0) / (m_px - 1)); };
      double mean_d = sum_d / m_px, se_d = se(sum_d, sum_d2), mean_t = sum_t / m_px, se_t = se(sum_t, sum_t2);
      excess[step][0] = (sq_t - sq_r) / (3 * m_px);
      excess[step][1] = (sq_o - sq_r) / (3 * m_px);
      std::printf("[ after stop ] %s, %u still frames: squared error less the reference's variance: temporal %.3g, fresh still render "
                  "%.3g; mean z^2 - z_still^2 %.3f (z %.2f); mean z^2 against its own count %.3f +- %.3f (z %.2f); limit %.2f\n",
                  name, frames, excess[step][0], excess[step][1], mean_d, mean_d / std::max(se_d, 1e-30), mean_t, se_t,
                  (mean_t - 1.0) / std::max(se_t, 1e-30), z_crit);
      // No further from the answer than starting afresh at the stop: the history the motion left
      // must not hold the image back (a stuck or ghosted history keeps its error as the still
      // render's falls).
      EXPECT_LT(mean_d, z_crit * se_d) << name << ", " << frames << " still frames: further from the reference than a fresh still render";
      // Path tracing converges to the reference itself.
      if (m == Method::PathTracing)
        EXPECT_LT(mean_t - 1.0, z_crit * se_t) << name << ": after " << frames << " still frames the image differs from the still camera's "
                                               << "answer beyond noise";
    }
    // Reported: how the error fell from N to 4N still frames, against the still render's (1/N).
    std::printf("[ after stop ] %s: error ratio 4N/N temporal %.3f, still %.3f\n", name, excess[1][0] / excess[0][0],
                excess[1][1] / excess[0][1]);
  }
}

// ---------------------------------------------------------------------------------------------
// 5. Object motion: a card moving toward the camera (GpuScene::update between frames). Its points
// move off the plane the camera alone would test (0.1 a frame at ~2.7 away, beyond the 1 % depth
// tolerance), so only each hit's own instance motion finds their history: with it the card's
// pixels keep their samples through the motion, and the image stays the converged final pose's
// within noise.

TEST_F(Temporal, MovingObjectKeepsItsHistoryUnbiased) {
  GltfWriter w;
  const std::string lambert = R"("metallicFactor":0,"roughnessFactor":1})";
  int white = w.material(R"({"pbrMetallicRoughness":{"baseColorFactor":[0.8,0.8,0.8,1],)" + lambert + "}");
  int card_material = w.material(R"({"pbrMetallicRoughness":{"baseColorFactor":[0.5,0.3,0.2,1],)" + lambert + "}");
  add_node(w, quad_mesh(w, {0, 0, 0}, {3, 0, 0}, {0, 3, 0}, white));  // wall, facing +z
  int card = w.node("{\"mesh\":" + std::to_string(quad_mesh(w, {0, 0, 0}, {0.6f, 0, 0}, {0, 0.6f, 0}, card_material)) +
                    ",\"translation\":[0,0,1]}");
  w.root(card);
  const std::string file = w.write_gltf("temporal_moving_card");
  const uint32_t W = 48, H = 48, kFrames = 8;
  auto card_z = [](uint32_t f) { return 1.0f + 0.1f * float(f); };
  auto pose = [&](Scene& scene, uint32_t f) {
    scene.nodes[card].local.translation.z = card_z(f);
    scene.update_world();
  };
  const Camera cam = pan_camera(0.0f);
  RenderSettings rs;
  rs.method = Method::PathTracing;
  rs.sampler = Sampler::Independent;
  rs.width = W;
  rs.height = H;

  Scene final_pose = load_scene(file);
  pose(final_pose, kFrames - 1);
  RenderSettings refs = rs;
  refs.seed = 1000;
  Renderer ref_r(ctx(), upload(ctx(), final_pose), refs);
  ref_r.set_camera(cam);
  ref_r.render(128);
  FrameImage ref = ref_r.resolve();

  Scene scene = load_scene(file);
  pose(scene, 0);
  auto gpu = std::make_shared<GpuScene>(ctx(), scene);
  RenderSettings s = rs;
  s.seed = 7;
  s.temporal.enabled = true;
  Renderer r(ctx(), gpu, s);
  r.set_camera(cam);
  r.render(1);
  for (uint32_t f = 1; f < kFrames; ++f) {
    pose(scene, f);
    gpu->update(scene);
    r.render(1);
  }
  ASSERT_TRUE(r.temporal_active()) << "the scene's motion should have been reprojected, not restarted";
  FrameImage t = r.resolve();

  // The card's pixels in the final view, a pixel's band around its border left out.
  std::vector<size_t> pixels;
  auto is_card = [&](size_t i) { return std::fabs(ref.albedo[i * 3] - 0.5f) < 1e-3f && ref.normal[i * 3 + 2] > 0.999f; };
  for (int y = 1; y + 1 < int(H); ++y)
    for (int x = 1; x + 1 < int(W); ++x) {
      bool all = true;
      for (int dy = -1; dy <= 1 && all; ++dy)
        for (int dx = -1; dx <= 1 && all; ++dx) all = is_card(size_t(y + dy) * W + x + dx);
      if (all) pixels.push_back(size_t(y) * W + x);
    }
  ASSERT_GE(pixels.size(), 40u);
  double count = 0.0, diff = 0.0, var = 0.0, ref_mean = 0.0;
  for (size_t i : pixels) {
    count += t.count[i];
    diff += lum(t.mean, i) - lum(ref.mean, i);
    ref_mean += lum(ref.mean, i);
    double per_sample = lum(ref.variance, i) * ref.count[i];
    var += per_sample / std::max(double(t.count[i]), 1.0) + lum(ref.variance, i);
  }
  const double n = double(pixels.size()), z = diff / std::sqrt(var);
  std::printf("[ object motion ] %zu card pixels: mean sample count %.2f after %u frames; mean %.4g against the reference's %.4g (z %.2f)\n",
              pixels.size(), count / n, kFrames, (ref_mean + diff) / n, ref_mean / n, z);
  EXPECT_GE(count / n, 4.0) << "the moving card's pixels restarted instead of following its motion";
  EXPECT_LE(std::fabs(z), 4.0) << "the reused history is biased against the final pose";
}

}  // namespace
}  // namespace rfpt::test
