#ifndef RFPT_VIEW_PROJECTION_GLSL
#define RFPT_VIEW_PROJECTION_GLSL
// Where another frame's camera saw a direction: the inverse of tile.glsl's camera_ray(). Used to
// find a point's pixel in earlier frames (reprojection, history records).

// The continuous pixel coordinate (pixel i spans [i, i + 1)) at which camera c, rendering a
// width x height image, sees direction d from its position; false behind the camera.
bool project_direction(ViewCamera c, vec3 d, uint width, uint height, out vec2 p) {
  float z = dot(d, c.forward.xyz);
  if (!(z > 0.0)) return false;
  vec2 ndc = vec2(dot(d, c.right.xyz) / dot(c.right.xyz, c.right.xyz), -dot(d, c.up.xyz) / dot(c.up.xyz, c.up.xyz)) / z;
  p = (ndc * 0.5 + 0.5) * vec2(width, height);
  return all(greaterThanEqual(p, vec2(0.0))) && all(lessThan(p, vec2(width, height)));
}
bool project_point(ViewCamera c, vec3 x, uint width, uint height, out vec2 p) {
  return project_direction(c, x - c.position.xyz, width, height, p);
}

#endif
