#include "scene/scene_raycast.h"

#include <cmath>

namespace rfpt {

std::optional<RayHit> raycast(const Scene& scene, glm::vec3 origin, glm::vec3 direction, float t_min, float t_max) {
  std::optional<RayHit> best;
  float nearest = t_max;
  for (uint32_t ii = 0; ii < scene.instances.size(); ++ii) {
    const Instance& inst = scene.instances[ii];
    if (inst.mesh >= scene.meshes.size()) continue;
    // The ray goes into object space instead of every vertex into world space; an affine map
    // keeps the ray parameter, so distances stay world-space ones. Double precision keeps a
    // nearly singular transform (a scale of 0 on some axis) from turning into NaN hits.
    const glm::dmat4 inv = glm::inverse(glm::dmat4(inst.transform));
    const glm::dvec3 o = glm::dvec3(inv * glm::dvec4(glm::dvec3(origin), 1.0));
    const glm::dvec3 d = glm::dvec3(inv * glm::dvec4(glm::dvec3(direction), 0.0));
    if (!std::isfinite(o.x + o.y + o.z + d.x + d.y + d.z)) continue;  // a degenerate transform: nothing to hit
    const Mesh& mesh = scene.meshes[inst.mesh];
    for (uint32_t pi = 0; pi < mesh.primitives.size(); ++pi) {
      const Primitive& p = mesh.primitives[pi];
      for (uint32_t k = 0; k + 2 < p.index_count; k += 3) {
        auto vertex = [&](uint32_t j) {
          return glm::dvec3(glm::vec3(scene.vertices[p.vertex_offset + scene.indices[p.first_index + k + j]].position_u));
        };
        // Moller-Trumbore.
        const glm::dvec3 v0 = vertex(0), e1 = vertex(1) - v0, e2 = vertex(2) - v0;
        const glm::dvec3 pv = glm::cross(d, e2);
        const double det = glm::dot(e1, pv);
        if (det == 0.0 || !std::isfinite(det)) continue;
        const double inv_det = 1.0 / det;
        const glm::dvec3 tv = o - v0;
        const double u = glm::dot(tv, pv) * inv_det;
        if (u < 0.0 || u > 1.0) continue;
        const glm::dvec3 qv = glm::cross(tv, e1);
        const double v = glm::dot(d, qv) * inv_det;
        if (v < 0.0 || u + v > 1.0) continue;
        const double t = glm::dot(e2, qv) * inv_det;
        if (!(t > t_min) || !(t <= nearest)) continue;
        nearest = float(t);
        best = RayHit{nearest, ii, pi, k / 3};
      }
    }
  }
  return best;
}

}  // namespace rfpt
