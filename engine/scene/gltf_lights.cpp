#include "scene/gltf_lights.h"

#include <tiny_gltf.h>

#include <cmath>

#include "util/errors.h"

namespace rfpt {

void load_node_light(const tinygltf::Model& model, const tinygltf::Node& node, int node_index, const glm::mat4& world,
                     const std::string& source, float scene_scale, Scene& scene) {
  auto ext = node.extensions.find("KHR_lights_punctual");
  if (ext == node.extensions.end() || !ext->second.Has("light")) return;
  std::string label = "node " + std::to_string(node_index);
  std::string what = source + ": " + label;
  const tinygltf::Value& index_value = ext->second.Get("light");
  if (!index_value.IsNumber()) throw InputError(what + ": KHR_lights_punctual light index is not a number");
  double index = index_value.GetNumberAsDouble();
  if (!(index >= 0.0) || index >= (double)model.lights.size() || index != std::floor(index))
    throw InputError(what + ": KHR_lights_punctual light " + std::to_string((long long)index) + " out of range (" +
                     std::to_string(model.lights.size()) + " lights)");
  const tinygltf::Light& l = model.lights[(size_t)index];
  label += " light " + std::to_string((int)index) + (l.name.empty() ? "" : " '" + l.name + "'");
  what = source + ": " + label;

  glm::vec3 color(1.0f);
  if (!l.color.empty()) {
    if (l.color.size() != 3) throw InputError(what + ": color must be 3 numbers");
    for (int c = 0; c < 3; ++c) color[c] = (float)l.color[c];
  }
  for (int c = 0; c < 3; ++c)
    if (!std::isfinite(color[c]) || color[c] < 0.0f) throw InputError(what + ": color must be finite and non-negative");
  if (!std::isfinite(l.intensity) || l.intensity < 0.0) throw InputError(what + ": intensity must be finite and non-negative");
  if (!std::isfinite(l.range) || l.range < 0.0) throw InputError(what + ": range must be finite and positive");

  LightSource light;
  light.node = node_index;
  light.label = label;
  if (l.type == "point") light.type = RFPT_LIGHT_POINT;
  else if (l.type == "spot") light.type = RFPT_LIGHT_SPOT;
  else if (l.type == "directional") light.type = RFPT_LIGHT_DIRECTIONAL;
  else throw InputError(what + ": unknown light type '" + l.type + "' (have: point, spot, directional)");
  light.intensity = color * (float)l.intensity;
  light.range = (float)l.range;
  if (light.type == RFPT_LIGHT_SPOT) {
    double inner = l.spot.innerConeAngle, outer = l.spot.outerConeAngle;
    const double half_pi = 1.5707963267948966;
    if (!std::isfinite(inner) || !std::isfinite(outer) || inner < 0.0 || outer <= 0.0 || outer > half_pi + 1e-6 || inner >= outer)
      throw InputError(what + ": spot cone angles must satisfy 0 <= innerConeAngle < outerConeAngle <= pi/2");
    light.cone = glm::vec2((float)std::cos(outer), (float)std::cos(inner));
  }
  // Placed now so a transform without a direction fails the load; Scene::update_world places it again.
  gpu::PunctualLight placed = light.place(world, scene_scale, source);
  if (node_index >= 0 && size_t(node_index) < scene.nodes.size()) scene.nodes[node_index].light = (int)scene.light_sources.size();
  scene.light_sources.push_back(std::move(light));
  scene.punctual_lights.push_back(placed);
}

}  // namespace rfpt
