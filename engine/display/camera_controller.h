#pragma once
// Maps viewer input to a camera: orbit, pan and zoom about a pivot, and first-person flying. It
// sees abstract events (buttons, cursor positions in window pixels with y down, wheel steps, fly
// keys), never GLFW, so the mapping is unit-tested without a window (tests/test_camera_controller.cpp).
#include <cstdint>
#include <optional>

#include <glm/glm.hpp>

#include "scene/scene.h"

namespace rfpt {

enum class MouseButton { Left, Middle, Right };     // orbit, pan, look (+ fly keys)
enum class FlyKey { Forward, Back, Left, Right, Down, Up, Count };  // W S A D Q E

struct CameraControls {
  float orbit_rad_per_px = 0.006f;  // left drag
  float look_rad_per_px = 0.003f;   // right drag: turns about the eye
  float zoom_per_step = 0.85f;      // wheel: distance to the pivot scales by this per step in
  float fly_radii_per_s = 0.5f;     // WASDQE: scene radii per second (4x with fast)
};

class CameraController {
 public:
  // home: the scene's camera (R returns to it exactly); bounds: the scene's, for F and speeds.
  CameraController(const Camera& home, const glm::vec3& bounds_min, const glm::vec3& bounds_max, CameraControls controls = {});

  // The viewport in pixels: pan moves the pivot so the scene follows the cursor, F frames by it.
  void set_viewport(uint32_t width, uint32_t height);

  // Input events. A drag starts on press, applies on cursor moves, ends on release.
  void mouse_button(MouseButton b, bool pressed, double x, double y);
  void cursor(double x, double y);
  void scroll(double steps);                      // > 0: wheel forward, toward the pivot
  void key(FlyKey k, bool pressed);               // acts only while the right button is held
  void set_fast(bool fast) { fast_ = fast; }      // shift
  void update(double seconds);                    // integrates flying

  // The operations themselves (the events call these; tests and camera paths may too).
  void orbit(double dx_px, double dy_px);
  void pan(double dx_px, double dy_px);
  void zoom(double steps);
  void look(double dx_px, double dy_px);
  void fly(const glm::vec3& direction, double seconds);  // x right, y world up, z forward
  void frame_scene();                             // F: whole scene in view, keeping the direction
  void home();                                    // R: the scene's camera, exactly
  void set_camera(const Camera& cam);             // e.g. from a camera path; returned exactly

  Camera camera() const;
  bool flying() const { return buttons_[int(MouseButton::Right)]; }
  // Counts every change of the camera, so the viewer can restart accumulation when it moves.
  uint64_t version() const { return version_; }
  glm::vec3 pivot() const { return pivot_; }
  float distance() const { return distance_; }
  float yaw() const { return yaw_; }
  float pitch() const { return pitch_; }
  glm::vec3 forward() const;
  glm::vec3 right() const;
  glm::vec3 up() const;
  float scene_radius() const { return radius_; }

 private:
  void from_camera(const Camera& cam);
  void changed() { exact_.reset(); ++version_; }

  CameraControls controls_;
  Camera home_;
  std::optional<Camera> exact_;  // returned as is until the first interactive change
  glm::vec3 center_{0.0f};
  float radius_ = 1.0f;
  glm::vec3 pivot_{0.0f};
  float distance_ = 1.0f;
  float yaw_ = 0.0f, pitch_ = 0.0f;  // forward = (cos p sin y, sin p, -cos p cos y); world up is +Y
  float yfov_ = 0.785398f;
  uint32_t width_ = 1, height_ = 1;
  bool buttons_[3] = {false, false, false};
  bool keys_[int(FlyKey::Count)] = {};
  bool fast_ = false;
  double last_x_ = 0.0, last_y_ = 0.0;
  uint64_t version_ = 0;
};

}  // namespace rfpt
