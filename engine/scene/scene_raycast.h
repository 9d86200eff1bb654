#pragma once
// Host-side ray casts against a Scene's world-space triangles, for what must be decided before
// anything is on the device (the thin lens's default focus distance). Every instance's
// primitives count, from both sides, in their pose: a skinned or morphed instance by its deformed
// positions (Scene::deformed_positions, what the device's deform pass computes); alpha masks and
// transmission are ignored (a glass pane or a cut-out leaf stops the ray). Brute force: each call visits every triangle once (tens of ms per
// million triangles), fine for a few rays per render.
#include <cstdint>
#include <limits>
#include <optional>

#include <glm/glm.hpp>

#include "scene/scene.h"

namespace rfpt {

struct RayHit {
  float distance = 0.0f;  // along `direction` in units of its length: origin + distance * direction is the hit
  uint32_t instance = 0, primitive = 0, triangle = 0;  // Scene::instances, that mesh's primitives, the triangle within it
};

// The nearest hit with distance in (t_min, t_max], or none.
std::optional<RayHit> raycast(const Scene& scene, glm::vec3 origin, glm::vec3 direction, float t_min = 0.0f,
                              float t_max = std::numeric_limits<float>::infinity());

}  // namespace rfpt
