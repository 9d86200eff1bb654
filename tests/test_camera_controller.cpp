// The viewer's input-to-camera mapping (orbit, pan, zoom, fly, frame, home), its camera-path
// format and its overlay text, all without a window or a device.
#include <gtest/gtest.h>

#include <cmath>

#include "camera/camera_model.h"
#include "camera/camera_path.h"
#include "display/camera_controller.h"
#include "display/overlay.h"
#include "render/renderer.h"
#include "util/errors.h"

namespace rfpt::test {
namespace {

const float kEps = 1e-4f;

Camera home_camera() {
  Camera c;
  c.name = "home";
  c.position = glm::vec3(0.0f, 0.0f, 3.9f);
  c.forward = glm::vec3(0.0f, 0.0f, -1.0f);
  c.up = glm::vec3(0.0f, 1.0f, 0.0f);
  c.yfov = 0.686f;
  return c;
}

CameraController make_controller() {
  CameraController c(home_camera(), glm::vec3(-1.0f), glm::vec3(1.0f));
  c.set_viewport(200, 100);
  return c;
}

// Pixel coordinates (x right, y down) of a world point, through the renderer's own camera model.
glm::vec2 project(const Camera& cam, glm::vec3 p, uint32_t w, uint32_t h) {
  gpu::ViewCamera v = view_camera(cam, w, h);
  glm::vec3 d = p - glm::vec3(v.position);
  glm::vec3 r(v.right), u(v.up), f(v.forward);
  float z = glm::dot(d, f);
  float sx = glm::dot(d, r) / glm::dot(r, r) / z;  // in [-1, 1] across the image
  float sy = glm::dot(d, u) / glm::dot(u, u) / z;
  return glm::vec2((sx * 0.5f + 0.5f) * w, (0.5f - sy * 0.5f) * h);
}

void expect_near(glm::vec3 a, glm::vec3 b, float eps = kEps) {
  EXPECT_NEAR(a.x, b.x, eps);
  EXPECT_NEAR(a.y, b.y, eps);
  EXPECT_NEAR(a.z, b.z, eps);
}

TEST(CameraController, StartsAtTheSceneCameraExactly) {
  CameraController c = make_controller();
  Camera cam = c.camera();
  EXPECT_EQ(cam.position, home_camera().position);
  EXPECT_EQ(cam.forward, home_camera().forward);
  EXPECT_EQ(cam.yfov, home_camera().yfov);
  expect_near(c.pivot(), glm::vec3(0.0f));  // the view ray passes the scene's centre
  EXPECT_NEAR(c.distance(), 3.9f, kEps);
  EXPECT_EQ(c.version(), 0u);
}

TEST(CameraController, LeftDragOrbitsAboutThePivot) {
  CameraController c = make_controller();
  c.mouse_button(MouseButton::Left, true, 100, 50);
  c.cursor(150, 50);  // 50 px right
  Camera cam = c.camera();
  EXPECT_GT(c.version(), 0u);
  expect_near(c.pivot(), glm::vec3(0.0f));
  EXPECT_NEAR(glm::length(cam.position - c.pivot()), 3.9f, 1e-3f);
  expect_near(cam.position + cam.forward * c.distance(), c.pivot(), 1e-3f);
  EXPECT_NEAR(c.yaw(), 50 * CameraControls{}.orbit_rad_per_px, 1e-6f);
  EXPECT_LT(cam.position.x, 0.0f);  // the eye circles left, so the scene turns right
  EXPECT_NEAR(cam.position.y, 0.0f, kEps);
  c.cursor(150, 80);  // 30 px down: seen from above
  EXPECT_GT(c.camera().position.y, 0.0f);
  c.mouse_button(MouseButton::Left, false, 150, 80);
  uint64_t v = c.version();
  c.cursor(10, 10);  // no button: nothing happens
  EXPECT_EQ(c.version(), v);
}

TEST(CameraController, PitchStopsShortOfThePoles) {
  CameraController c = make_controller();
  c.orbit(0, 1e6);
  EXPECT_NEAR(c.pitch(), -89.0f * 3.14159265f / 180.0f, 1e-5f);
  Camera cam = c.camera();
  EXPECT_TRUE(std::isfinite(cam.position.x) && std::isfinite(cam.forward.y));
  EXPECT_GT(glm::length(glm::cross(cam.forward, cam.up)), 1e-3f);
}

TEST(CameraController, MiddleDragPansSoThePivotFollowsTheCursor) {
  CameraController c = make_controller();
  glm::vec3 point = c.pivot();
  glm::vec2 before = project(c.camera(), point, 200, 100);
  c.mouse_button(MouseButton::Middle, true, 100, 50);
  c.cursor(120, 40);  // 20 px right, 10 px up
  glm::vec2 after = project(c.camera(), point, 200, 100);
  EXPECT_NEAR(after.x - before.x, 20.0f, 1e-2f);
  EXPECT_NEAR(after.y - before.y, -10.0f, 1e-2f);
  expect_near(c.camera().forward, home_camera().forward);  // panning does not turn
  EXPECT_NEAR(c.distance(), 3.9f, kEps);
}

TEST(CameraController, WheelZoomsTowardThePivot) {
  CameraController c = make_controller();
  c.scroll(2.0);
  EXPECT_NEAR(c.distance(), 3.9f * 0.85f * 0.85f, 1e-4f);
  expect_near(c.pivot(), glm::vec3(0.0f));
  expect_near(c.camera().forward, home_camera().forward);
  c.scroll(-2.0);
  EXPECT_NEAR(c.distance(), 3.9f, 1e-4f);
  c.zoom(1e4);  // clamped, never through the pivot
  EXPECT_GT(c.distance(), 0.0f);
}

TEST(CameraController, RightDragLooksAndFliesWithWasdQe) {
  CameraController c = make_controller();
  float speed = CameraControls{}.fly_radii_per_s * c.scene_radius();
  c.key(FlyKey::Forward, true);
  c.update(1.0);  // keys without the right button do nothing
  EXPECT_EQ(c.version(), 0u);
  c.mouse_button(MouseButton::Right, true, 10, 10);
  c.update(0.5);
  expect_near(c.camera().position, home_camera().position + glm::vec3(0, 0, -1) * speed * 0.5f, 1e-3f);
  expect_near(c.camera().forward, home_camera().forward);
  c.key(FlyKey::Forward, false);
  c.key(FlyKey::Up, true);
  glm::vec3 p0 = c.camera().position;
  c.update(1.0);
  expect_near(c.camera().position - p0, glm::vec3(0, speed, 0), 1e-3f);
  c.key(FlyKey::Up, false);
  c.key(FlyKey::Right, true);
  c.set_fast(true);
  p0 = c.camera().position;
  c.update(0.25);
  expect_near(c.camera().position - p0, glm::vec3(4.0f * speed * 0.25f, 0, 0), 1e-3f);
  c.key(FlyKey::Right, false);
  // Moving the mouse while the right button is held turns about the eye.
  p0 = c.camera().position;
  c.cursor(60, 10);
  expect_near(c.camera().position, p0, 1e-3f);
  EXPECT_GT(c.camera().forward.x, 0.0f);  // mouse right: look right
  c.mouse_button(MouseButton::Right, false, 60, 10);
  EXPECT_FALSE(c.flying());
}

TEST(CameraController, FrameFitsTheSceneAndHomeRestoresItExactly) {
  CameraController c = make_controller();
  c.orbit(300, -40);
  c.pan(30, 30);
  c.frame_scene();
  Camera cam = c.camera();
  expect_near(c.pivot(), glm::vec3(0.0f));
  // Every corner of the bounds lies inside the image.
  for (int i = 0; i < 8; ++i) {
    glm::vec3 corner(i & 1 ? 1.0f : -1.0f, i & 2 ? 1.0f : -1.0f, i & 4 ? 1.0f : -1.0f);
    glm::vec2 px = project(cam, corner, 200, 100);
    EXPECT_GE(px.x, 0.0f);
    EXPECT_LE(px.x, 200.0f);
    EXPECT_GE(px.y, 0.0f);
    EXPECT_LE(px.y, 100.0f);
  }
  uint64_t v = c.version();
  c.home();
  EXPECT_GT(c.version(), v);
  EXPECT_EQ(c.camera().position, home_camera().position);
  EXPECT_EQ(c.camera().forward, home_camera().forward);
  EXPECT_EQ(c.camera().up, home_camera().up);
}

TEST(CameraPath, ParsesKeysAndEventsAndInterpolates) {
  CameraPath p = parse_camera_path(
      "# a path\n"
      "0 home\n"
      "4 0 0 5  0 0 0\n"
      "8 4 0 5  4 0 0 60   # moves right, wider\n"
      "8 resize 96 72\n"
      "9 method rf\n"
      "9 view radius\n"
      "10 threshold 0.05\n"
      "11 exposure 2\n"
      "12 home\n",
      "test.path");
  ASSERT_EQ(p.keys.size(), 4u);
  ASSERT_EQ(p.events.size(), 5u);
  Camera home = home_camera();
  EXPECT_EQ(p.camera_at(2, home).position, home.position);
  Camera c4 = p.camera_at(4, home);
  expect_near(c4.position, glm::vec3(0, 0, 5));
  expect_near(c4.forward, glm::vec3(0, 0, -1));
  EXPECT_NEAR(c4.yfov, home.yfov, 1e-6f);
  Camera c6 = p.camera_at(6, home);
  expect_near(c6.position, glm::vec3(2, 0, 5));
  EXPECT_NEAR(c6.yfov, glm::radians(0.5f * (glm::degrees(home.yfov) + 60.0f)), 1e-5f);
  expect_near(p.camera_at(10, home).position, glm::vec3(4, 0, 5));  // held until the home entry
  EXPECT_EQ(p.camera_at(12, home).position, home.position);
  auto ev = p.events_at(9);
  ASSERT_EQ(ev.size(), 2u);
  EXPECT_EQ(ev[0].kind, PathEvent::Method);
  EXPECT_EQ(ev[0].word, "rf");
  EXPECT_EQ(ev[1].kind, PathEvent::View);
  EXPECT_EQ(p.events_at(8)[0].width, 96u);
  EXPECT_FLOAT_EQ(p.events_at(10)[0].value, 0.05f);
}

// Key and click events: a key by the code the window system gives it (its ASCII character, letters
// upper case), with shift or not; a click at window pixels.
TEST(CameraPath, KeyAndClickEvents) {
  CameraPath p = parse_camera_path("1 key space\n2 key ]\n2 key shift+[\n3 key x\n3 key .\n4 click 16 12.5\n", "keys.path");
  ASSERT_EQ(p.events.size(), 6u);
  EXPECT_EQ(p.events_at(1)[0].kind, PathEvent::Key);
  EXPECT_EQ(p.events_at(1)[0].key, ' ');
  EXPECT_EQ(p.events_at(2)[0].key, ']');
  EXPECT_FALSE(p.events_at(2)[0].shift);
  EXPECT_EQ(p.events_at(2)[1].key, '[');
  EXPECT_TRUE(p.events_at(2)[1].shift);
  EXPECT_EQ(p.events_at(3)[0].key, 'X');
  EXPECT_EQ(p.events_at(3)[1].key, '.');
  EXPECT_EQ(p.events_at(4)[0].kind, PathEvent::Click);
  EXPECT_FLOAT_EQ(p.events_at(4)[0].x, 16.0f);
  EXPECT_FLOAT_EQ(p.events_at(4)[0].y, 12.5f);
  EXPECT_TRUE(p.keys.empty());
}

TEST(CameraPath, MalformedLinesNameFileAndLine) {
  auto message = [](const std::string& text) {
    try {
      parse_camera_path(text, "p.txt");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message("0 home\n1 2 3\n").rfind("p.txt:2:", 0), 0u) << message("0 home\n1 2 3\n");
  EXPECT_NE(message("x home\n").find("p.txt:1: expected a frame number"), std::string::npos);
  EXPECT_NE(message("0 method mc\n").find("method must be pt, rf or atrous"), std::string::npos);
  EXPECT_NE(message("0 view colour\n").find("unknown view"), std::string::npos);
  EXPECT_NE(message("0 resize 0 10\n").find("resize needs"), std::string::npos);
  EXPECT_NE(message("0 1 1 1 1 1 1\n").find("coincide"), std::string::npos);
  EXPECT_NE(message("0 0 0 1 0 0 0 200\n").find("field of view"), std::string::npos);
  EXPECT_NE(message("3 home\n3 0 0 1 0 0 0\n").find("two camera entries at frame 3"), std::string::npos);
  EXPECT_NE(message("0 threshold -1\n").find("positive"), std::string::npos);
  EXPECT_NE(message("0 key escape\n").find("p.txt:1: key must be a letter"), std::string::npos) << message("0 key escape\n");
  EXPECT_NE(message("0 key shift+\n").find("key must be"), std::string::npos);
  EXPECT_NE(message("0 key a b\n").find("'key' takes 1 value(s)"), std::string::npos);
  EXPECT_NE(message("0 click -1 3\n").find("click needs X Y"), std::string::npos);
  EXPECT_NE(message("0 click 1\n").find("'click' takes 2 value(s)"), std::string::npos);
}

// The temporal benchmark paths (tools/make_camera_paths.py): 64 frames, the last 8 or more held, and
// orbit and pan stay in front of the open side (z > 1) so that they look into the box, and the
// fly-through stays within its walls.
TEST(CameraPath, BenchmarkPathsHoldTheirLastPose) {
  Camera home = home_camera();
  for (const char* name : {"orbit", "pan_reveal", "flythrough"}) {
    SCOPED_TRACE(name);
    CameraPath p = load_camera_path(std::string(RFPT_SOURCE_DIR "/assets/paths/") + name + ".path");
    ASSERT_FALSE(p.keys.empty());
    EXPECT_LE(p.keys.back().frame, 64u - 8u);
    Camera last = p.camera_at(63, home);
    for (uint32_t f = 56; f < 64; ++f) EXPECT_EQ(p.camera_at(f, home).position, last.position);
    for (uint32_t f = 0; f < 64; ++f) {
      glm::vec3 pos = p.camera_at(f, home).position;
      if (std::string(name) != "flythrough") EXPECT_GT(pos.z, 1.0f) << "frame " << f;
      if (pos.z < 1.0f)  // inside the box: within its walls
        EXPECT_TRUE(std::abs(pos.x) < 1.0f && std::abs(pos.y) < 1.0f && pos.z > -1.0f) << "frame " << f;
    }
  }
}

TEST(Overlay, RasterisesAndWrapsText) {
  OverlayMask wide = rasterize_overlay({{"RF t=0.02", "37 spp"}, {"12.3 fps"}}, 400, 100);
  ASSERT_GT(wide.width, 0u);
  EXPECT_EQ(wide.coverage.size(), size_t(wide.width) * wide.height);
  size_t covered = 0;
  for (uint8_t c : wide.coverage) covered += c == 255;
  EXPECT_GT(covered, 50u);
  OverlayMask narrow = rasterize_overlay({{"RF t=0.02", "37 spp"}, {"12.3 fps"}}, 64, 100);
  EXPECT_LE(narrow.width, 64u);
  EXPECT_GT(narrow.height, wide.height);  // the first line broke in two
  OverlayMask short_mask = rasterize_overlay({{"a"}, {"b"}, {"c"}}, 100, 20);
  EXPECT_LE(short_mask.height, 20u);  // lines that do not fit are dropped
}

}  // namespace
}  // namespace rfpt::test
