#include "scene/scene_raycast.h"

#include <cmath>
#include <vector>

namespace rfpt {

std::optional<RayHit> raycast(const Scene& scene, glm::vec3 origin, glm::vec3 direction, float t_min, float t_max) {
  std::optional<RayHit> best;
  float nearest = t_max;
  std::vector<int> deformation_of(scene.instances.size(), -1);
  for (size_t k = 0; k < scene.deformations.size(); ++k)
    if (scene.deformations[k].instance < deformation_of.size()) deformation_of[scene.deformations[k].instance] = int(k);
  for (uint32_t ii = 0; ii < scene.instances.size(); ++ii) {
    const Instance& inst = scene.instances[ii];
    if (inst.mesh >= scene.meshes.size()) continue;
    // A deformed instance: its posed vertices, consecutive from first_vertex.
    std::vector<glm::vec3> posed;
    uint32_t posed_first = 0;
    if (deformation_of[ii] >= 0) {
      const Deformation& d = scene.deformations[deformation_of[ii]];
      posed = scene.deformed_positions(d);
      posed_first = d.first_vertex;
    }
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
          const uint32_t v = p.vertex_offset + scene.indices[p.first_index + k + j];
          if (!posed.empty() && v >= posed_first && v - posed_first < posed.size()) return glm::dvec3(posed[v - posed_first]);
          return glm::dvec3(glm::vec3(scene.vertices[v].position_u));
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
