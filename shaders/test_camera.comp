#version 460
// Test-only: common/camera.glsl for one CameraTestCase per invocation, with the camera pushed (the
// trace pass reads the same block from a uniform buffer), against the C++ camera model.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"
#include "common/camera.glsl"

layout(local_size_x = RFPT_TEST_WORKGROUP) in;
layout(push_constant) uniform Push { CameraParameters camera; };
layout(std430, binding = RFPT_TEST_BINDING_OUT) writeonly buffer Out { CameraTestRecord records[]; };
layout(std430, binding = RFPT_TEST_BINDING_IN) readonly buffer In { CameraTestCase cases[]; };

void main() {
  uint i = gl_GlobalInvocationID.x;
  if (i >= uint(cases.length())) return;
  CameraTestCase c = cases[i];
  uvec2 pixel = uvec2(c.pixel_film.xy);
  CameraRay r = generate_ray(camera, pixel, c.pixel_film.zw, c.lens_time.xy, c.lens_time.z);
  vec3 hit = r.origin + c.point.w * r.direction;
  records[i].origin = vec4(r.origin, pixel_footprint_area(camera, r.direction, hit, -r.direction));
  records[i].direction = vec4(r.direction, 0.0);
  vec2 p = vec2(0.0);
  bool inside = project_point(camera.view, c.point.xyz, uvec2(camera.film_width, camera.film_height), p);
  records[i].projected = vec4(p, inside ? 1.0 : 0.0, 0.0);
  records[i].unprojected = vec4(unproject_direction(camera.view, vec2(pixel) + c.pixel_film.zw, uvec2(camera.film_width, camera.film_height)), 0.0);
}
