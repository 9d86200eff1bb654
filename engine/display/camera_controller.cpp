#include "display/camera_controller.h"

#include <algorithm>
#include <cmath>

namespace rfpt {

namespace {
// Short of the poles, where "right" (forward x world up) degenerates.
const float kMaxPitch = 89.0f * 3.14159265f / 180.0f;
const glm::vec3 kWorldUp(0.0f, 1.0f, 0.0f);
}  // namespace

CameraController::CameraController(const Camera& home, const glm::vec3& bounds_min, const glm::vec3& bounds_max, CameraControls controls)
    : controls_(controls), home_(home) {
  bool empty = !(bounds_min.x <= bounds_max.x && bounds_min.y <= bounds_max.y && bounds_min.z <= bounds_max.z);
  center_ = empty ? home.position + home.forward : 0.5f * (bounds_min + bounds_max);
  radius_ = empty ? 1.0f : std::max(0.5f * glm::length(bounds_max - bounds_min), 1e-6f);
  this->home();
  version_ = 0;
}

void CameraController::set_viewport(uint32_t width, uint32_t height) {
  width_ = std::max(width, 1u);
  height_ = std::max(height, 1u);
}

glm::vec3 CameraController::forward() const {
  return glm::vec3(std::cos(pitch_) * std::sin(yaw_), std::sin(pitch_), -std::cos(pitch_) * std::cos(yaw_));
}
glm::vec3 CameraController::right() const { return glm::normalize(glm::cross(forward(), kWorldUp)); }
glm::vec3 CameraController::up() const { return glm::cross(right(), forward()); }

void CameraController::from_camera(const Camera& cam) {
  glm::vec3 f = glm::normalize(cam.forward);
  pitch_ = std::clamp(std::asin(std::clamp(f.y, -1.0f, 1.0f)), -kMaxPitch, kMaxPitch);
  yaw_ = std::atan2(f.x, -f.z);
  yfov_ = cam.yfov;
  // The pivot goes where the view ray passes the scene's centre, so orbiting turns about the scene.
  float d = glm::dot(center_ - cam.position, f);
  distance_ = d > 0.05f * radius_ ? d : radius_;
  pivot_ = cam.position + forward() * distance_;
}

Camera CameraController::camera() const {
  if (exact_) return *exact_;
  Camera c;
  c.name = "viewer";
  c.forward = forward();
  c.position = pivot_ - c.forward * distance_;
  c.up = kWorldUp;
  c.yfov = yfov_;
  return c;
}

void CameraController::mouse_button(MouseButton b, bool pressed, double x, double y) {
  buttons_[int(b)] = pressed;
  last_x_ = x;
  last_y_ = y;
}

void CameraController::cursor(double x, double y) {
  double dx = x - last_x_, dy = y - last_y_;
  last_x_ = x;
  last_y_ = y;
  if (dx == 0.0 && dy == 0.0) return;
  if (buttons_[int(MouseButton::Left)]) orbit(dx, dy);
  else if (buttons_[int(MouseButton::Middle)]) pan(dx, dy);
  else if (buttons_[int(MouseButton::Right)]) look(dx, dy);
}

void CameraController::scroll(double steps) { zoom(steps); }

void CameraController::key(FlyKey k, bool pressed) { keys_[int(k)] = pressed; }

void CameraController::update(double seconds) {
  if (!flying() || seconds <= 0.0) return;
  glm::vec3 dir(0.0f);
  if (keys_[int(FlyKey::Right)]) dir.x += 1.0f;
  if (keys_[int(FlyKey::Left)]) dir.x -= 1.0f;
  if (keys_[int(FlyKey::Up)]) dir.y += 1.0f;
  if (keys_[int(FlyKey::Down)]) dir.y -= 1.0f;
  if (keys_[int(FlyKey::Forward)]) dir.z += 1.0f;
  if (keys_[int(FlyKey::Back)]) dir.z -= 1.0f;
  if (dir == glm::vec3(0.0f)) return;
  fly(glm::normalize(dir) * (fast_ ? 4.0f : 1.0f), seconds);
}

void CameraController::orbit(double dx, double dy) {
  if (dx == 0.0 && dy == 0.0) return;
  // Dragging right carries the scene right (the eye circles left); dragging down shows it from above.
  yaw_ += float(dx) * controls_.orbit_rad_per_px;
  pitch_ = std::clamp(pitch_ - float(dy) * controls_.orbit_rad_per_px, -kMaxPitch, kMaxPitch);
  changed();
}

void CameraController::look(double dx, double dy) {
  if (dx == 0.0 && dy == 0.0) return;
  glm::vec3 eye = pivot_ - forward() * distance_;
  yaw_ += float(dx) * controls_.look_rad_per_px;
  pitch_ = std::clamp(pitch_ - float(dy) * controls_.look_rad_per_px, -kMaxPitch, kMaxPitch);
  pivot_ = eye + forward() * distance_;
  changed();
}

void CameraController::pan(double dx, double dy) {
  if (dx == 0.0 && dy == 0.0) return;
  // World size of one pixel at the pivot's depth: the point under the cursor follows it exactly.
  float s = 2.0f * distance_ * std::tan(0.5f * yfov_) / float(height_);
  pivot_ += (-right() * float(dx) + up() * float(dy)) * s;
  changed();
}

void CameraController::zoom(double steps) {
  if (steps == 0.0) return;
  distance_ = std::clamp(distance_ * std::pow(controls_.zoom_per_step, float(steps)), 1e-3f * radius_, 1e3f * radius_);
  changed();
}

void CameraController::fly(const glm::vec3& d, double seconds) {
  float step = controls_.fly_radii_per_s * radius_ * float(seconds);
  glm::vec3 delta = (right() * d.x + kWorldUp * d.y + forward() * d.z) * step;
  if (delta == glm::vec3(0.0f)) return;
  pivot_ += delta;
  changed();
}

void CameraController::frame_scene() {
  // The bounding sphere fits the narrower of the two fields of view.
  float aspect = float(width_) / float(height_);
  float half = std::min(0.5f * yfov_, std::atan(std::tan(0.5f * yfov_) * aspect));
  pivot_ = center_;
  distance_ = radius_ / std::sin(half);
  changed();
}

void CameraController::home() { set_camera(home_); }

void CameraController::set_camera(const Camera& cam) {
  from_camera(cam);
  exact_ = cam;
  ++version_;
}

}  // namespace rfpt
