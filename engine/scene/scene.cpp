#include "scene/scene.h"

#include <cmath>
#include <stdexcept>

#include <glm/gtc/matrix_transform.hpp>

#include "util/errors.h"

namespace rfpt {

size_t Scene::triangle_count() const {
  size_t n = 0;
  for (auto& inst : instances)
    for (auto& p : meshes[inst.mesh].primitives) n += p.index_count / 3;
  return n;
}

uint32_t Scene::features() const {
  uint32_t f = 0;
  for (const auto& inst : instances)
    for (const auto& p : meshes[inst.mesh].primitives) {
      const gpu::Material& m = materials[p.material];
      if (m.emission.x > 0.0f || m.emission.y > 0.0f || m.emission.z > 0.0f) f |= RFPT_FEATURE_EMISSIVE;
      if (m.transmission > 0.0f || m.transmission_tex != RFPT_NO_TEXTURE) f |= RFPT_FEATURE_TRANSMISSION;
      // Metallic and specular are factor x texture: a zero factor is zero whatever the texture.
      if (m.metallic > 0.0f || m.specular.w > 0.0f || (f & RFPT_FEATURE_TRANSMISSION)) f |= RFPT_FEATURE_GLOSSY;
      if (m.thickness > 0.0f && m.attenuation.w > 0.0f) f |= RFPT_FEATURE_VOLUME;
      if (m.alpha_mode != RFPT_ALPHA_OPAQUE) f |= RFPT_FEATURE_ALPHA;
      if (m.specular_tex != RFPT_NO_TEXTURE || m.specular_color_tex != RFPT_NO_TEXTURE) f |= RFPT_FEATURE_SPECULAR_TEXTURES;
      for (int slot : {m.base_color_tex, m.metallic_roughness_tex, m.normal_tex, m.emissive_tex, m.specular_tex, m.specular_color_tex,
                       m.transmission_tex})
        if (slot != RFPT_NO_TEXTURE) f |= RFPT_FEATURE_TEXTURES;
    }
  for (const TextureBinding& t : textures)
    if (t.has_transform()) f |= RFPT_FEATURE_TEXTURE_TRANSFORM;
  if (!punctual_lights.empty()) f |= RFPT_FEATURE_PUNCTUAL;
  if (environment.present) f |= RFPT_FEATURE_ENVIRONMENT;
  return f;
}

glm::mat4 NodeTransform::to_matrix() const {
  if (has_matrix) return matrix;
  // Identity parts multiply exactly, so a node without some of T, R, S gets the matrix it would
  // without their factors.
  glm::mat4 m = glm::translate(glm::mat4(1.0f), translation);
  m = m * glm::mat4_cast(rotation);
  return glm::scale(m, scale);
}

static bool finite(const glm::vec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

gpu::PunctualLight LightSource::place(const glm::mat4& world, float scene_scale, const std::string& source) const {
  const std::string what = source + ": " + label;
  // Lights point along the node's local -Z; the direction ignores scale and shear.
  glm::vec3 dir = glm::vec3(world * glm::vec4(0.0f, 0.0f, -1.0f, 0.0f));
  float len = glm::length(dir);
  if (!(len > 0.0f) || !std::isfinite(len)) throw InputError(what + ": the node's transform has no direction (zero scale?)");
  dir /= len;
  glm::vec3 pos = glm::vec3(world[3]);
  if (!finite(pos)) throw InputError(what + ": non-finite position");
  gpu::PunctualLight g{};
  g.position_range = glm::vec4(pos, type == RFPT_LIGHT_DIRECTIONAL ? 0.0f : range);
  g.direction_type = glm::vec4(dir, (float)type);
  g.intensity = glm::vec4(intensity, 0.0f);
  g.cone = glm::vec4(cone, 0.0f, 0.0f);
  // --scale S scales every length: a point or spot light keeps its irradiance only with I * S^2.
  if (type != RFPT_LIGHT_DIRECTIONAL) {
    g.intensity *= glm::vec4(scene_scale * scene_scale);
    g.position_range.w *= scene_scale;
  }
  return g;
}

std::vector<glm::mat4> Scene::joint_matrices(const Deformation& d) const {
  std::vector<glm::mat4> out;
  if (d.skin < 0) return out;
  const Skin& skin = skins.at(d.skin);
  out.reserve(skin.joints.size());
  for (size_t j = 0; j < skin.joints.size(); ++j) out.push_back(nodes.at(skin.joints[j]).world * skin.inverse_bind[j]);
  return out;
}

std::vector<glm::vec3> Scene::deformed_positions(const Deformation& d) const {
  std::vector<glm::vec3> out(d.vertex_count);
  const std::vector<glm::mat4> joints = joint_matrices(d);
  const std::vector<float>* w = d.node >= 0 ? &nodes.at(d.node).weights : nullptr;
  for (uint32_t v = 0; v < d.vertex_count; ++v) {
    glm::vec3 p(vertices[d.first_vertex + v].position_u);
    for (uint32_t t = 0; t < d.target_count && w && t < w->size(); ++t) p += (*w)[t] * glm::vec3(d.deltas[(size_t(v) * d.target_count + t) * 3]);
    if (d.skin >= 0) {
      glm::mat4 m(0.0f);
      for (uint32_t s = 0; s < d.influence_sets; ++s) {
        const size_t k = size_t(v) * d.influence_sets + s;
        for (int c = 0; c < 4; ++c)
          if (d.weights[k][c] != 0.0f) m += d.weights[k][c] * joints[d.joints[k][c]];
      }
      p = glm::vec3(m * glm::vec4(p, 1.0f));
    }
    out[v] = p;
  }
  return out;
}

void Scene::update_world() {
  if (!nodes.empty()) {
    // Depth first from the roots with an explicit stack: parents before their children.
    const glm::mat4 root = glm::scale(glm::mat4(1.0f), glm::vec3(root_scale));
    std::vector<bool> reached(nodes.size(), false);
    std::vector<std::pair<uint32_t, const glm::mat4*>> todo;
    for (auto r = roots.rbegin(); r != roots.rend(); ++r) todo.push_back({*r, &root});
    while (!todo.empty()) {
      auto [index, parent] = todo.back();
      todo.pop_back();
      if (index >= nodes.size() || reached[index])
        throw std::logic_error("Scene::update_world: node " + std::to_string(index) + " is out of range or reached twice");
      reached[index] = true;
      Node& n = nodes[index];
      n.world = *parent * n.local.to_matrix();
      for (auto c = n.children.rbegin(); c != n.children.rend(); ++c) todo.push_back({*c, &n.world});
    }
  }
  auto node_world = [&](int node, const char* what) -> const glm::mat4& {
    if (node < 0 || size_t(node) >= nodes.size())
      throw std::logic_error(std::string("Scene::update_world: ") + what + " names node " + std::to_string(node) + " of " +
                             std::to_string(nodes.size()));
    return nodes[node].world;
  };
  for (Instance& inst : instances)
    if (inst.node >= 0) inst.transform = node_world(inst.node, "an instance");
  // A skin's joint matrices carry its vertices to world space (the mesh node's own transform is ignored).
  std::vector<int> deformation_of(instances.size(), -1);
  for (size_t d = 0; d < deformations.size(); ++d) {
    const Deformation& def = deformations[d];
    if (def.instance >= instances.size()) throw std::logic_error("Scene::update_world: a deformation names instance " + std::to_string(def.instance));
    deformation_of[def.instance] = int(d);
    if (def.skin >= 0) instances[def.instance].transform = glm::mat4(1.0f);
  }
  if (!light_sources.empty()) {
    if (light_sources.size() != punctual_lights.size())
      throw std::logic_error("Scene::update_world: " + std::to_string(light_sources.size()) + " light sources for " +
                             std::to_string(punctual_lights.size()) + " punctual lights");
    for (size_t i = 0; i < light_sources.size(); ++i)
      if (light_sources[i].node >= 0) punctual_lights[i] = light_sources[i].place(node_world(light_sources[i].node, "a light"), root_scale, source);
  }

  bounds_min = glm::vec3(1e30f);
  bounds_max = glm::vec3(-1e30f);
  auto grow = [&](const Instance& inst, const glm::vec3& object) {
    glm::vec3 w = glm::vec3(inst.transform * glm::vec4(object, 1.0f));
    if (!finite(w)) throw InputError(source + ": mesh '" + meshes[inst.mesh].name + "' has a non-finite world-space position");
    bounds_min = glm::min(bounds_min, w);
    bounds_max = glm::max(bounds_max, w);
  };
  for (size_t ii = 0; ii < instances.size(); ++ii) {
    const Instance& inst = instances[ii];
    if (deformation_of[ii] >= 0) {
      for (const glm::vec3& x : deformed_positions(deformations[deformation_of[ii]])) grow(inst, x);
      continue;
    }
    for (const Primitive& p : meshes[inst.mesh].primitives)
      for (uint32_t i = 0; i < p.vertex_count; ++i) grow(inst, glm::vec3(vertices[p.vertex_offset + i].position_u));
  }

  if (camera_node >= 0) {
    const glm::mat4& world = node_world(camera_node, "the camera");
    camera.position = glm::vec3(world[3]);
    camera.forward = glm::normalize(-glm::vec3(world[2]));
    camera.up = glm::normalize(glm::vec3(world[1]));
    const Camera& c = camera;
    if (!(c.yfov > 0.0f && c.yfov < 3.14159f) || !std::isfinite(glm::dot(c.position + c.forward + c.up, glm::vec3(1.0f))))
      throw InputError(source + ": camera " + (c.name.empty() ? "" : "'" + c.name + "' ") + "(node " + std::to_string(camera_node) +
                       ") has a yfov outside (0, pi) or a degenerate or non-finite transform");
  } else if (!nodes.empty()) {
    camera = frame_bounds(bounds_min, bounds_max, 0.7853982f);
  }
}

}  // namespace rfpt
