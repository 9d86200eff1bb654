#include "scene/gltf_lights.h"

#include <tiny_gltf.h>

#include <cmath>

#include "util/errors.h"

namespace rfpt {

void load_node_light(const tinygltf::Model& model, const tinygltf::Node& node, int node_index, const glm::mat4& world,
                     const std::string& source, float scene_scale, Scene& scene) {
  auto ext = node.extensions.find("KHR_lights_punctual");
  if (ext == node.extensions.end() || !ext->second.Has("light")) return;
  std::string what = source + ": node " + std::to_string(node_index);
  const tinygltf::Value& index_value = ext->second.Get("light");
  if (!index_value.IsNumber()) throw InputError(what + ": KHR_lights_punctual light index is not a number");
  double index = index_value.GetNumberAsDouble();
  if (!(index >= 0.0) || index >= (double)model.lights.size() || index != std::floor(index))
    throw InputError(what + ": KHR_lights_punctual light " + std::to_string((long long)index) + " out of range (" +
                     std::to_string(model.lights.size()) + " lights)");
  const tinygltf::Light& l = model.lights[(size_t)index];
  what += " light " + std::to_string((int)index) + (l.name.empty() ? "" : " '" + l.name + "'");

  glm::vec3 color(1.0f);
  if (!l.color.empty()) {
    if (l.color.size() != 3) throw InputError(what + ": color must be 3 numbers");
    for (int c = 0; c < 3; ++c) color[c] = (float)l.color[c];
  }
  for (int c = 0; c < 3; ++c)
    if (!std::isfinite(color[c]) || color[c] < 0.0f) throw InputError(what + ": color must be finite and non-negative");
  if (!std::isfinite(l.intensity) || l.intensity < 0.0) throw InputError(what + ": intensity must be finite and non-negative");
  if (!std::isfinite(l.range) || l.range < 0.0) throw InputError(what + ": range must be finite and positive");

  gpu::PunctualLight g{};
  // Lights point along the node's local -Z; the direction ignores scale and shear.
  glm::vec3 dir = glm::vec3(world * glm::vec4(0.0f, 0.0f, -1.0f, 0.0f));
  float len = glm::length(dir);
  if (!(len > 0.0f) || !std::isfinite(len)) throw InputError(what + ": the node's transform has no direction (zero scale?)");
  dir /= len;
  glm::vec3 pos = glm::vec3(world[3]);
  if (!std::isfinite(pos.x) || !std::isfinite(pos.y) || !std::isfinite(pos.z)) throw InputError(what + ": non-finite position");
  uint32_t type;
  if (l.type == "point") type = RFPT_LIGHT_POINT;
  else if (l.type == "spot") type = RFPT_LIGHT_SPOT;
  else if (l.type == "directional") type = RFPT_LIGHT_DIRECTIONAL;
  else throw InputError(what + ": unknown light type '" + l.type + "' (have: point, spot, directional)");
  g.position_range = glm::vec4(pos, type == RFPT_LIGHT_DIRECTIONAL ? 0.0f : (float)l.range);
  g.direction_type = glm::vec4(dir, (float)type);
  g.intensity = glm::vec4(color * (float)l.intensity, 0.0f);
  g.cone = glm::vec4(-1.0f, -1.0f, 0.0f, 0.0f);
  if (type == RFPT_LIGHT_SPOT) {
    double inner = l.spot.innerConeAngle, outer = l.spot.outerConeAngle;
    const double half_pi = 1.5707963267948966;
    if (!std::isfinite(inner) || !std::isfinite(outer) || inner < 0.0 || outer <= 0.0 || outer > half_pi + 1e-6 || inner >= outer)
      throw InputError(what + ": spot cone angles must satisfy 0 <= innerConeAngle < outerConeAngle <= pi/2");
    g.cone = glm::vec4((float)std::cos(outer), (float)std::cos(inner), 0.0f, 0.0f);
  }
  // --scale S scales every length: a point or spot light keeps its irradiance only with I * S^2.
  if (type != RFPT_LIGHT_DIRECTIONAL) {
    g.intensity *= glm::vec4(scene_scale * scene_scale);
    g.position_range.w *= scene_scale;
  }
  scene.punctual_lights.push_back(g);
}

}  // namespace rfpt
