#ifndef RFPT_CAMERA_GLSL
#define RFPT_CAMERA_GLSL
// The camera model (CameraParameters, shared.h): the ray a pixel's sample starts, the pixel's
// footprint at its hit, and where a camera's pinhole frame sees a point, for reprojection and
// history records. engine/camera/camera_model.h is the same on the host; tests/test_camera_model.cpp
// holds the two to each other.
//
// Pixel coordinates are continuous, x right and y down: pixel i spans [i, i + 1), the film is
// film.x x film.y pixels (the whole image when a dispatch renders one tile of it).

struct CameraRay {
  vec3 origin;
  vec3 direction;  // unit length
};

// The unnormalised direction frame c sees through pixel coordinate p.
vec3 unproject_direction(ViewCamera c, vec2 p, uvec2 film) {
  vec2 ndc = p / vec2(film) * 2.0 - 1.0;
  return c.forward.xyz + ndc.x * c.right.xyz - ndc.y * c.up.xyz;
}

// The pixel coordinate at which frame c sees direction d from its position; false behind the
// camera or outside the film.
bool project_direction(ViewCamera c, vec3 d, uvec2 film, out vec2 p) {
  float z = dot(d, c.forward.xyz);
  if (!(z > 0.0)) return false;
  vec2 ndc = vec2(dot(d, c.right.xyz) / dot(c.right.xyz, c.right.xyz), -dot(d, c.up.xyz) / dot(c.up.xyz, c.up.xyz)) / z;
  p = (ndc * 0.5 + 0.5) * vec2(film);
  return all(greaterThanEqual(p, vec2(0.0))) && all(lessThan(p, vec2(film)));
}
bool project_point(ViewCamera c, vec3 x, uvec2 film, out vec2 p) { return project_direction(c, x - c.position.xyz, film, p); }

// Whether the camera reads a lens sample and a time: a pinhole reads neither, so the caller draws
// them only where these say (common/sobol.glsl reserves their dimensions after those of a pinhole,
// whose renders thus keep their sample sequence).
bool camera_reads_lens_sample(CameraParameters c) { return c.lens_radius > 0.0; }
bool camera_reads_time(CameraParameters c) { return c.shutter_close > c.shutter_open; }

// The ray through global pixel `pixel` at film_sample in [0, 1)^2 within it; lens_sample in
// [0, 1)^2 picks the point on the aperture and time in [0, 1) the instant within the shutter
// interval, for the camera types that read them (a pinhole reads neither).
// Shirley and Chiu's concentric map of [0, 1)^2 onto the unit disk, area-preserving and
// continuous, so stratified lens samples stay stratified (Mitsuba's thinlens uses the same).
vec2 concentric_disk(vec2 u) {
  vec2 o = 2.0 * u - 1.0;
  if (o.x == 0.0 && o.y == 0.0) return vec2(0.0);
  const float quarter_pi = 0.78539816339744831;
  float r, phi;
  if (abs(o.x) > abs(o.y)) {
    r = o.x;
    phi = quarter_pi * (o.y / o.x);
  } else {
    r = o.y;
    phi = 2.0 * quarter_pi - quarter_pi * (o.x / o.y);
  }
  return r * vec2(cos(phi), sin(phi));
}

CameraRay generate_ray(CameraParameters c, uvec2 pixel, vec2 film_sample, vec2 lens_sample, float time) {
  CameraRay r;
  vec3 d = unproject_direction(c.view, vec2(pixel) + film_sample, uvec2(c.film_width, c.film_height));
  if (c.type == RFPT_CAMERA_THIN_LENS) {
    // The pinhole ray's point on the plane in focus (d's component along forward is 1), seen from
    // a point of the aperture: every lens point sees it, so that plane stays sharp.
    vec3 focus = c.view.position.xyz + d * c.focus_distance;
    vec2 a = c.lens_radius * concentric_disk(lens_sample);
    r.origin = c.view.position.xyz + a.x * normalize(c.view.right.xyz) + a.y * normalize(c.view.up.xyz);
    r.direction = normalize(focus - r.origin);
    return r;
  }
  r.origin = c.view.position.xyz;
  r.direction = normalize(d);
  return r;
}

// The world-space area of the pixel's footprint at x, a point with geometric normal ng that the
// camera's ray along dir found: the pixel's solid angle in direction dir (its area on the film at
// unit distance, times the cube of dir's cosine to the axis) times the squared distance, over the
// cosine at the surface.
float pixel_footprint_area(CameraParameters c, vec3 dir, vec3 x, vec3 ng) {
  float cos_cam = dot(dir, c.view.forward.xyz);
  float omega = 4.0 * length(c.view.right.xyz) * length(c.view.up.xyz) / (float(c.film_width) * float(c.film_height)) * cos_cam * cos_cam * cos_cam;
  vec3 d = x - c.view.position.xyz;
  return omega * dot(d, d) / max(abs(dot(dir, ng)), 1e-3);
}

#endif
