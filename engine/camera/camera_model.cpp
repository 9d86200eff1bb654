#include "camera/camera_model.h"

#include <algorithm>
#include <cmath>

namespace rfpt {

gpu::ViewCamera view_camera(const Camera& cam, uint32_t film_width, uint32_t film_height) {
  glm::vec3 f = glm::normalize(cam.forward);
  glm::vec3 r = glm::cross(f, cam.up);
  if (glm::length(r) < 1e-6f) r = glm::cross(f, std::fabs(f.y) < 0.9f ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0));
  r = glm::normalize(r);
  glm::vec3 u = glm::cross(r, f);
  float th = std::tan(0.5f * cam.yfov);
  float aspect = float(film_width) / float(film_height);
  gpu::ViewCamera v;
  v.position = glm::vec4(cam.position, 0.0f);
  v.right = glm::vec4(r * th * aspect, 0.0f);
  v.up = glm::vec4(u * th, 0.0f);
  v.forward = glm::vec4(f, 0.0f);
  return v;
}

gpu::CameraParameters camera_parameters(const Camera& cam, uint32_t film_width, uint32_t film_height) {
  gpu::CameraParameters c{};  // a shutter interval of zero length
  c.view = view_camera(cam, film_width, film_height);
  c.type = cam.aperture_radius > 0.0f ? RFPT_CAMERA_THIN_LENS : RFPT_CAMERA_PINHOLE;
  c.film_width = film_width;
  c.film_height = film_height;
  if (c.type == RFPT_CAMERA_THIN_LENS) {
    c.lens_radius = cam.aperture_radius;
    c.focus_distance = cam.focus_distance;
  }
  return c;
}

glm::vec2 concentric_disk(glm::vec2 u) {
  glm::vec2 o = 2.0f * u - 1.0f;
  if (o.x == 0.0f && o.y == 0.0f) return glm::vec2(0.0f);
  const float quarter_pi = 0.78539816339744831f;
  float r, phi;
  if (std::fabs(o.x) > std::fabs(o.y)) {
    r = o.x;
    phi = quarter_pi * (o.y / o.x);
  } else {
    r = o.y;
    phi = 2.0f * quarter_pi - quarter_pi * (o.x / o.y);
  }
  return r * glm::vec2(std::cos(phi), std::sin(phi));
}

glm::vec3 unproject_direction(const gpu::ViewCamera& c, glm::vec2 p, glm::uvec2 film) {
  glm::vec2 ndc = p / glm::vec2(film) * 2.0f - 1.0f;
  return glm::vec3(c.forward) + ndc.x * glm::vec3(c.right) - ndc.y * glm::vec3(c.up);
}

CameraRay generate_ray(const gpu::CameraParameters& c, glm::uvec2 pixel, glm::vec2 film_sample, glm::vec2 lens_sample, float) {
  glm::vec3 d = unproject_direction(c.view, glm::vec2(pixel) + film_sample, film_size(c));
  glm::vec3 position(c.view.position);
  if (c.type == RFPT_CAMERA_THIN_LENS) {
    glm::vec3 focus = position + d * c.focus_distance;
    glm::vec2 a = c.lens_radius * concentric_disk(lens_sample);
    glm::vec3 origin = position + a.x * glm::normalize(glm::vec3(c.view.right)) + a.y * glm::normalize(glm::vec3(c.view.up));
    return {origin, glm::normalize(focus - origin)};
  }
  return {position, glm::normalize(d)};
}

bool project_direction(const gpu::ViewCamera& c, glm::vec3 d, glm::uvec2 film, glm::vec2* p) {
  glm::vec3 r(c.right), u(c.up);
  float z = glm::dot(d, glm::vec3(c.forward));
  if (!(z > 0.0f)) return false;
  glm::vec2 ndc = glm::vec2(glm::dot(d, r) / glm::dot(r, r), -glm::dot(d, u) / glm::dot(u, u)) / z;
  *p = (ndc * 0.5f + 0.5f) * glm::vec2(film);
  return p->x >= 0.0f && p->y >= 0.0f && p->x < float(film.x) && p->y < float(film.y);
}

bool project_point(const gpu::ViewCamera& c, glm::vec3 x, glm::uvec2 film, glm::vec2* p) {
  return project_direction(c, x - glm::vec3(c.position), film, p);
}

float pixel_footprint_area(const gpu::CameraParameters& c, glm::vec3 dir, glm::vec3 x, glm::vec3 ng) {
  float cos_cam = glm::dot(dir, glm::vec3(c.view.forward));
  float omega = 4.0f * glm::length(glm::vec3(c.view.right)) * glm::length(glm::vec3(c.view.up)) / (float(c.film_width) * float(c.film_height)) *
                cos_cam * cos_cam * cos_cam;
  glm::vec3 d = x - glm::vec3(c.view.position);
  return omega * glm::dot(d, d) / std::max(std::fabs(glm::dot(dir, ng)), 1e-3f);
}

}  // namespace rfpt
