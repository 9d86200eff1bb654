// The camera model (engine/camera/camera_model.h, shaders/common/camera.glsl): projection and its
// inverse agree with each other and with a computation from yfov and aspect alone, at the image's
// centre, edges and corners and for non-square images; the footprint matches the area the pixel's
// corner rays cut from a surface; and the shader's rays, projections and footprints are the host's.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "camera/camera_model.h"
#include "shader_runner.h"
#include "test_support.h"

namespace rfpt::test {
namespace {

struct Film {
  uint32_t w, h;
};
const Film kFilms[] = {{64, 64}, {200, 100}, {33, 77}, {1, 1}};

Camera make_camera(glm::vec3 position, glm::vec3 forward, glm::vec3 up, float yfov) {
  Camera c;
  c.position = position;
  c.forward = forward;
  c.up = up;
  c.yfov = yfov;
  return c;
}

// A camera in general position: off the origin, looking down and sideways, up not orthogonal.
Camera tilted_camera() { return make_camera({1.5f, 2.0f, -3.0f}, {0.3f, -0.4f, 0.85f}, {0.1f, 1.0f, 0.2f}, 0.9f); }

// The pixel coordinate of world point x from the camera's definition alone, in double: the film
// spans tan(yfov / 2) up and down and tan(yfov / 2) * w / h to the sides at unit distance, x right
// and y down.
glm::dvec2 expected_pixel(const Camera& c, Film f, glm::dvec3 x) {
  glm::dvec3 fw = glm::normalize(glm::dvec3(c.forward));
  glm::dvec3 right = glm::normalize(glm::cross(fw, glm::dvec3(c.up)));
  glm::dvec3 up = glm::cross(right, fw);
  glm::dvec3 d = x - glm::dvec3(c.position);
  double z = glm::dot(d, fw);
  double t = std::tan(0.5 * double(c.yfov)), aspect = double(f.w) / double(f.h);
  double sx = glm::dot(d, right) / (z * t * aspect), sy = glm::dot(d, up) / (z * t);
  return {(sx + 1.0) * 0.5 * f.w, (1.0 - sy) * 0.5 * f.h};
}

// Tolerance in pixels for float arithmetic over a film of this size.
float pixel_tolerance(Film f) { return 2e-6f * float(std::max(f.w, f.h)) + 1e-5f; }

TEST(CameraModel, UnprojectedPixelCentresProjectBackToTheirPixel) {
  for (const Camera& cam : {make_camera({0, 0, 1}, {0, 0, -1}, {0, 1, 0}, 0.785f), tilted_camera()})
    for (Film f : kFilms) {
      gpu::ViewCamera v = view_camera(cam, f.w, f.h);
      glm::uvec2 film(f.w, f.h);
      for (uint32_t y = 0; y < f.h; ++y)
        for (uint32_t x = 0; x < f.w; ++x) {
          glm::vec2 centre(x + 0.5f, y + 0.5f);
          glm::vec3 d = unproject_direction(v, centre, film);
          glm::vec2 p;
          ASSERT_TRUE(project_direction(v, d, film, &p)) << f.w << "x" << f.h << " pixel " << x << "," << y;
          EXPECT_NEAR(p.x, centre.x, pixel_tolerance(f));
          EXPECT_NEAR(p.y, centre.y, pixel_tolerance(f));
          // A point along the ray, at a distance unlike 1, lands there too.
          ASSERT_TRUE(project_point(v, glm::vec3(v.position) + 7.25f * glm::normalize(d), film, &p));
          EXPECT_EQ(glm::uvec2(p), glm::uvec2(x, y));
        }
    }
}

TEST(CameraModel, KnownPointsLandWhereYfovAndAspectSay) {
  // At the origin looking down -z, so a point at z = -1 is at unit distance.
  const Camera straight = make_camera({0, 0, 0}, {0, 0, -1}, {0, 1, 0}, 0.785f);
  for (Film f : {Film{200, 100}, Film{33, 77}, Film{64, 64}}) {
    gpu::ViewCamera v = view_camera(straight, f.w, f.h);
    glm::uvec2 film(f.w, f.h);
    double t = std::tan(0.5 * 0.785), aspect = double(f.w) / f.h;
    glm::vec2 p;
    // On the axis: the film's centre.
    ASSERT_TRUE(project_point(v, {0, 0, -4}, film, &p));
    EXPECT_NEAR(p.x, 0.5f * f.w, pixel_tolerance(f));
    EXPECT_NEAR(p.y, 0.5f * f.h, pixel_tolerance(f));
    // Half way to the top edge (world +y is up, pixel y is down) and three quarters to the left one.
    ASSERT_TRUE(project_point(v, {float(-0.75 * t * aspect), float(0.5 * t), -1.0f}, film, &p));
    EXPECT_NEAR(p.x, 0.125f * f.w, pixel_tolerance(f));
    EXPECT_NEAR(p.y, 0.25f * f.h, pixel_tolerance(f));
    // Just inside the vertical field of view's top and bottom, and the horizontal one's sides.
    double inside = 0.999;
    EXPECT_TRUE(project_point(v, {0, float(inside * t), -1}, film, &p));
    EXPECT_NEAR(p.y, 0.5 * (1.0 - inside) * f.h, pixel_tolerance(f));
    EXPECT_TRUE(project_point(v, {float(inside * t * aspect), 0, -1}, film, &p));
    EXPECT_NEAR(p.x, 0.5 * (1.0 + inside) * f.w, pixel_tolerance(f));
    // Just outside, and behind the camera.
    EXPECT_FALSE(project_point(v, {0, float(1.001 * t), -1}, film, &p));
    EXPECT_FALSE(project_point(v, {float(-1.001 * t * aspect), 0, -1}, film, &p));
    EXPECT_FALSE(project_point(v, {0, 0, 2}, film, &p));
    EXPECT_FALSE(project_direction(v, {1, 0, 0}, film, &p));  // in the camera's plane
  }
  // A camera in general position, at points all over its view.
  const Camera cam = tilted_camera();
  for (Film f : {Film{200, 100}, Film{33, 77}}) {
    gpu::ViewCamera v = view_camera(cam, f.w, f.h);
    for (float sx : {0.01f, 0.3f, 0.5f, 0.77f, 0.99f})
      for (float sy : {0.02f, 0.5f, 0.9f}) {
        // The world point seen at (sx, sy) of the film at distance 3, built from the definition.
        glm::dvec3 fw = glm::normalize(glm::dvec3(cam.forward)), right = glm::normalize(glm::cross(fw, glm::dvec3(cam.up)));
        glm::dvec3 up = glm::cross(right, fw);
        double t = std::tan(0.5 * double(cam.yfov)), aspect = double(f.w) / f.h;
        glm::dvec3 x = glm::dvec3(cam.position) + 3.0 * (fw + (2.0 * sx - 1.0) * t * aspect * right - (2.0 * sy - 1.0) * t * up);
        ASSERT_NEAR(expected_pixel(cam, f, x).x, double(sx) * f.w, 1e-9);
        glm::vec2 p;
        ASSERT_TRUE(project_point(v, glm::vec3(x), {f.w, f.h}, &p));
        EXPECT_NEAR(p.x, sx * f.w, 1e-4f * f.w);
        EXPECT_NEAR(p.y, sy * f.h, 1e-4f * f.h);
      }
  }
}

TEST(CameraModel, RoundTripsAtTheImageCorners) {
  for (const Camera& cam : {make_camera({0, 0, 1}, {0, 0, -1}, {0, 1, 0}, 1.2f), tilted_camera()})
    for (Film f : kFilms) {
      gpu::ViewCamera v = view_camera(cam, f.w, f.h);
      glm::uvec2 film(f.w, f.h);
      for (glm::vec2 corner : {glm::vec2(0.0f), glm::vec2(f.w, 0.0f), glm::vec2(0.0f, f.h), glm::vec2(f.w, f.h)}) {
        // The corner itself, and the centre of the corner pixel.
        glm::vec2 towards_centre = glm::sign(glm::vec2(0.5f * f.w, 0.5f * f.h) - corner);
        for (glm::vec2 q : {corner, corner + 0.5f * towards_centre}) {
          glm::vec2 p(-1.0f);
          glm::vec3 d = unproject_direction(v, q, film);
          bool inside = project_direction(v, d, film, &p);
          EXPECT_NEAR(p.x, q.x, pixel_tolerance(f)) << f.w << "x" << f.h;
          EXPECT_NEAR(p.y, q.y, pixel_tolerance(f)) << f.w << "x" << f.h;
          if (q != corner) EXPECT_TRUE(inside);
          // And from the definition of the camera.
          glm::dvec2 e = expected_pixel(cam, f, glm::dvec3(v.position) + 2.0 * glm::dvec3(glm::normalize(d)));
          EXPECT_NEAR(e.x, q.x, 1e-4 * f.w);
          EXPECT_NEAR(e.y, q.y, 1e-4 * f.h);
        }
      }
    }
}

// generate_ray is the unprojection of the sample's position, from the camera's position: a pinhole
// ignores the lens sample and the time, and the host makes only pinholes, which read neither.
TEST(CameraModel, PinholeRayIsTheUnprojectedSampleAndReadsNoLensOrTime) {
  const Camera cam = tilted_camera();
  gpu::CameraParameters c = camera_parameters(cam, 200, 100);
  EXPECT_EQ(c.type, RFPT_CAMERA_PINHOLE);
  EXPECT_EQ(c.lens_radius, 0.0f);
  EXPECT_EQ(c.shutter_open, c.shutter_close);
  EXPECT_EQ(c.film_width, 200u);
  EXPECT_EQ(c.film_height, 100u);
  CameraRay r = generate_ray(c, {17, 93}, {0.25f, 0.75f});
  CameraRay r2 = generate_ray(c, {17, 93}, {0.25f, 0.75f}, {0.9f, 0.1f}, 0.6f);
  EXPECT_EQ(r.origin, cam.position);
  EXPECT_EQ(r.direction, r2.direction);
  EXPECT_EQ(r.origin, r2.origin);
  EXPECT_NEAR(glm::length(r.direction), 1.0f, 1e-6f);
  glm::vec2 p;
  ASSERT_TRUE(project_point(c.view, r.origin + 5.0f * r.direction, film_size(c), &p));
  EXPECT_NEAR(p.x, 17.25f, 1e-3f);
  EXPECT_NEAR(p.y, 93.75f, 1e-3f);
}

// The footprint area against the area the pixel's four corner rays cut from a plane facing the
// ray at the hit (in double): the differential solid angle the model takes is the pixel's own.
TEST(CameraModel, FootprintIsTheAreaThePixelsCornerRaysCut) {
  const Camera cam = tilted_camera();
  for (Film f : {Film{64, 48}, Film{33, 77}}) {
    gpu::CameraParameters c = camera_parameters(cam, f.w, f.h);
    for (glm::uvec2 px : {glm::uvec2(0, 0), glm::uvec2(f.w / 2, f.h / 2), glm::uvec2(f.w - 1, 3), glm::uvec2(5, f.h - 1)}) {
      CameraRay r = generate_ray(c, px, glm::vec2(0.5f));
      const double dist = 4.0;
      glm::dvec3 o(r.origin), n = -glm::dvec3(r.direction), x = o + dist * glm::dvec3(r.direction);
      glm::dvec3 corners[4];
      const glm::vec2 offsets[4] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
      for (int k = 0; k < 4; ++k) {
        glm::dvec3 d(unproject_direction(c.view, glm::vec2(px) + offsets[k], film_size(c)));
        corners[k] = o + d * (glm::dot(x - o, n) / glm::dot(d, n));
      }
      double area = 0.5 * glm::length(glm::cross(corners[2] - corners[0], corners[3] - corners[1]));
      double model = pixel_footprint_area(c, r.direction, glm::vec3(x), glm::vec3(n));
      EXPECT_NEAR(model / area, 1.0, 1e-3) << f.w << "x" << f.h << " pixel " << px.x << "," << px.y;
    }
  }
}

class CameraModelShader : public GpuTest {};

// The shader's rays, projections, unprojections and footprints are the host's, for pixels all
// over a non-square film (the corners included) of a camera in general position.
TEST_F(CameraModelShader, GlslMatchesTheHostModel) {
  for (float aperture : {0.0f, 0.3f}) {
  SCOPED_TRACE(aperture > 0.0f ? "thin lens" : "pinhole");
  const Film f{200, 100};
  Camera cam = tilted_camera();
  cam.aperture_radius = aperture;
  cam.focus_distance = 3.5f;
  gpu::CameraParameters c = camera_parameters(cam, f.w, f.h);
  std::vector<gpu::CameraTestCase> cases;
  for (uint32_t y : {0u, 1u, 37u, 50u, 99u})
    for (uint32_t x : {0u, 13u, 100u, 150u, 199u})
      for (glm::vec2 s : {glm::vec2(0.0f), glm::vec2(0.5f), glm::vec2(0.999f, 0.123f)}) {
        gpu::CameraTestCase t;
        t.pixel_film = glm::vec4(float(x), float(y), s.x, s.y);
        // A point to project: along another pixel's ray (one in the image, some not).
        glm::vec3 d = unproject_direction(c.view, glm::vec2(float(f.w - 1 - x) + 0.25f + 0.5f * s.y, float(y) * 1.3f - 10.0f), film_size(c));
        t.point = glm::vec4(glm::vec3(c.view.position) + 2.5f * glm::normalize(d), 3.0f + 0.01f * float(x));
        t.lens_time = glm::vec4(0.5f + 0.45f * s.y, 0.9f - 0.8f * s.x, 0.0f, 0.0f);
        cases.push_back(t);
      }
  cases.push_back({glm::vec4(0.0f), glm::vec4(glm::vec3(c.view.position) - 2.0f * glm::vec3(c.view.forward), 1.0f), glm::vec4(0.0f)});  // behind
  auto out = run_test_shader<gpu::CameraParameters, gpu::CameraTestRecord, gpu::CameraTestCase>(ctx(), "test_camera", c, uint32_t(cases.size()),
                                                                                                 cases);
  ASSERT_EQ(out.size(), cases.size());
  int inside = 0;
  for (size_t i = 0; i < cases.size(); ++i) {
    const gpu::CameraTestCase& t = cases[i];
    const gpu::CameraTestRecord& g = out[i];
    glm::uvec2 px(glm::vec2(t.pixel_film));
    glm::vec2 s(t.pixel_film.z, t.pixel_film.w);
    CameraRay r = generate_ray(c, px, s, glm::vec2(t.lens_time));
    SCOPED_TRACE(::testing::Message() << "pixel " << px.x << "," << px.y << " sample " << s.x << "," << s.y);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(g.origin[k], r.origin[k], 1e-6f * (1.0f + std::fabs(r.origin[k])));
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(g.direction[k], r.direction[k], 1e-6f);
    glm::vec3 u = unproject_direction(c.view, glm::vec2(px) + s, film_size(c));
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(g.unprojected[k], u[k], 1e-6f * glm::length(u));
    glm::vec3 hit = r.origin + t.point.w * r.direction;
    float area = pixel_footprint_area(c, r.direction, hit, -r.direction);
    EXPECT_NEAR(g.origin.w / area, 1.0f, 1e-5f);
    glm::vec2 p(0.0f);
    bool in = project_point(c.view, glm::vec3(t.point), film_size(c), &p);
    inside += in;
    EXPECT_EQ(g.projected.z == 1.0f, in);
    if (in) {
      EXPECT_NEAR(g.projected.x, p.x, 1e-4f);
      EXPECT_NEAR(g.projected.y, p.y, 1e-4f);
    }
  }
  EXPECT_GT(inside, 20);
  EXPECT_LT(inside, int(cases.size()) - 10);
  }
}

// A thin lens: every lens sample's ray passes through the pinhole ray's point on the plane in
// focus, starts on the aperture disk (in the plane through the camera facing forward), and the
// lens points of a grid of samples cover the disk uniformly (the concentric map preserves area:
// the mean of |a|^2 over the disk is R^2 / 2, the mean point its centre).
TEST(CameraModel, ThinLensRaysMeetOnThePlaneInFocus) {
  Camera cam = tilted_camera();
  cam.aperture_radius = 0.25f;
  cam.focus_distance = 4.0f;
  gpu::CameraParameters c = camera_parameters(cam, 64, 48);
  EXPECT_EQ(c.type, RFPT_CAMERA_THIN_LENS);
  EXPECT_EQ(c.lens_radius, 0.25f);
  EXPECT_EQ(c.focus_distance, 4.0f);
  Camera pin = cam;
  pin.aperture_radius = 0.0f;
  gpu::CameraParameters p = camera_parameters(pin, 64, 48);
  EXPECT_EQ(p.type, RFPT_CAMERA_PINHOLE);
  const glm::vec3 f(c.view.forward), o(c.view.position);
  const int n = 32;
  for (glm::uvec2 px : {glm::uvec2(0, 0), glm::uvec2(31, 20), glm::uvec2(63, 47)}) {
    CameraRay pinhole = generate_ray(p, px, glm::vec2(0.3f, 0.6f));
    glm::vec3 focus = pinhole.origin + pinhole.direction * (4.0f / glm::dot(pinhole.direction, f));
    double r2 = 0.0;
    glm::dvec3 mean(0.0);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) {
        CameraRay r = generate_ray(c, px, glm::vec2(0.3f, 0.6f), glm::vec2((i + 0.5f) / n, (j + 0.5f) / n));
        glm::vec3 a = r.origin - o;
        EXPECT_NEAR(glm::dot(a, f), 0.0f, 1e-5f);
        EXPECT_LE(glm::length(a), 0.25f * (1.0f + 1e-5f));
        float t = glm::dot(focus - r.origin, f) / glm::dot(r.direction, f);
        glm::vec3 at = r.origin + t * r.direction;
        EXPECT_LT(glm::length(at - focus), 1e-4f) << "lens sample " << i << "," << j;
        r2 += glm::dot(a, a);
        mean += glm::dvec3(a);
      }
    EXPECT_NEAR(r2 / (n * n), 0.25 * 0.25 / 2.0, 0.002);
    EXPECT_LT(glm::length(mean / double(n * n)), 1e-3);
  }
}

}  // namespace
}  // namespace rfpt::test
