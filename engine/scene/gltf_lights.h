#pragma once
// KHR_lights_punctual: the light a node carries, kept as its definition (Scene::light_sources) and
// placed by the node's world matrix (Scene::punctual_lights).
#include <string>

#include <glm/glm.hpp>

#include "scene/scene.h"

namespace tinygltf {
class Model;
struct Node;
}  // namespace tinygltf

namespace rfpt {

// Appends the node's KHR_lights_punctual light (if any) to scene.light_sources and, placed by
// `world`, to scene.punctual_lights, and records it in scene.nodes[node_index].light. Throws
// InputError ("SOURCE: node N light L: cause") for an out-of-range index, an unknown type, or a
// negative or non-finite colour, intensity, range or cone angle. scene_scale: LoadOptions::scale.
void load_node_light(const tinygltf::Model& model, const tinygltf::Node& node, int node_index, const glm::mat4& world,
                     const std::string& source, float scene_scale, Scene& scene);

}  // namespace rfpt
