#ifndef RFPT_SAMPLING_GLSL
#define RFPT_SAMPLING_GLSL
const float PI = 3.14159265358979323846;
const float INV_PI = 0.31830988618379067154;

// Orthonormal basis around n (Duff et al. 2017, "Building an orthonormal basis, revisited").
void make_basis(vec3 n, out vec3 t, out vec3 b) {
  float s = n.z >= 0.0 ? 1.0 : -1.0;
  float a = -1.0 / (s + n.z);
  float c = n.x * n.y * a;
  t = vec3(1.0 + s * n.x * n.x * a, s * c, -s * n.x);
  b = vec3(c, s + n.y * n.y * a, -n.y);
}

vec3 sample_cosine_hemisphere(vec2 u) {
  float r = sqrt(u.x);
  float phi = 2.0 * PI * u.y;
  return vec3(r * cos(phi), r * sin(phi), sqrt(max(0.0, 1.0 - u.x)));
}

// Uniform barycentrics on a triangle (returns b1, b2).
vec2 sample_triangle(vec2 u) {
  float su = sqrt(u.x);
  return vec2(1.0 - su, u.y * su);
}

float max3(vec3 v) { return max(v.x, max(v.y, v.z)); }
float luminance(vec3 c) { return dot(c, vec3(0.2126, 0.7152, 0.0722)); }
float power_heuristic(float a, float b) {
  float a2 = a * a, b2 = b * b;
  return a2 + b2 > 0.0 ? a2 / (a2 + b2) : 0.0;
}
bool is_finite(vec3 v) { return !any(isnan(v)) && !any(isinf(v)); }
#endif
