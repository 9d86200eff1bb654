#pragma once
// The camera model on the host: a scene Camera and the film it renders become the parameter block
// the trace shaders read (gpu::CameraParameters, RFPT_BINDING_CAMERA), and the same ray generation
// and projection as shaders/common/camera.glsl, operation for operation, for the tests and for
// whatever on the host must agree with the shaders about where a pixel looks.
#include <cstdint>

#include <glm/glm.hpp>

#include "scene/scene.h"
#include "shaders/shared.h"

namespace rfpt {

// The pinhole frame of `cam` for a film_width x film_height film: right and up scaled by the
// half-angle tangents (the film's aspect on right). An up parallel to forward takes world +Y, or +X
// for a camera looking along Y.
gpu::ViewCamera view_camera(const Camera& cam, uint32_t film_width, uint32_t film_height);

// The whole parameter block: a thin lens where cam.aperture_radius > 0, else a pinhole (a shutter
// interval of zero length either way).
gpu::CameraParameters camera_parameters(const Camera& cam, uint32_t film_width, uint32_t film_height);
// The concentric map of [0, 1)^2 onto the unit disk (camera.glsl's, for the lens).
glm::vec2 concentric_disk(glm::vec2 u);

struct CameraRay {
  glm::vec3 origin;
  glm::vec3 direction;  // unit length
};

// Pixel coordinates are continuous, x right and y down: pixel i spans [i, i + 1).
// The ray through `pixel` at film_sample in [0, 1)^2 within it (camera.glsl's generate_ray).
CameraRay generate_ray(const gpu::CameraParameters& c, glm::uvec2 pixel, glm::vec2 film_sample, glm::vec2 lens_sample = glm::vec2(0.0f),
                       float time = 0.0f);
// The unnormalised direction frame c sees through pixel coordinate p of a film of `film` pixels.
glm::vec3 unproject_direction(const gpu::ViewCamera& c, glm::vec2 p, glm::uvec2 film);
// The pixel coordinate at which frame c sees direction d (from its position) or point x; false
// behind the camera or outside the film (*p is then set only when in front).
bool project_direction(const gpu::ViewCamera& c, glm::vec3 d, glm::uvec2 film, glm::vec2* p);
bool project_point(const gpu::ViewCamera& c, glm::vec3 x, glm::uvec2 film, glm::vec2* p);
// The world-space area of the pixel footprint at x (geometric normal ng) that the ray along dir hit.
float pixel_footprint_area(const gpu::CameraParameters& c, glm::vec3 dir, glm::vec3 x, glm::vec3 ng);

inline glm::uvec2 film_size(const gpu::CameraParameters& c) { return {c.film_width, c.film_height}; }

}  // namespace rfpt
