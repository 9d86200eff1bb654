// glTF skins (spec 3.7.3) and morph targets (3.7.2.2): read and checked here into Scene::skins and
// one Scene::deformations entry per node whose mesh they move; the device poses them
// (engine/scene/deform_pass.*). The first problem is one InputError line naming the skin or mesh.
#include <algorithm>
#include <cmath>

#include "scene/gltf_internal.h"

namespace rfpt::gltf {

namespace {

std::string skin_label(const tinygltf::Model& model, int index) {
  const std::string& name = model.skins[index].name;
  return "skin " + std::to_string(index) + (name.empty() ? "" : " '" + name + "'");
}

size_t target_count(const tinygltf::Mesh& mesh) { return mesh.primitives.empty() ? 0 : mesh.primitives[0].targets.size(); }

}  // namespace

void Loader::load_skins() {
  for (size_t s = 0; s < model.skins.size(); ++s) {
    const tinygltf::Skin& in = model.skins[s];
    Skin skin;
    skin.name = in.name;
    skin.label = skin_label(model, int(s));
    if (in.joints.empty()) fail(skin.label + " has no joints");
    for (int j : in.joints) {
      if (j < 0 || j >= (int)model.nodes.size())
        fail(skin.label + ": joint node " + std::to_string(j) + " does not exist (" + std::to_string(model.nodes.size()) + " nodes)");
      skin.joints.push_back(uint32_t(j));
    }
    if (in.inverseBindMatrices >= 0) {
      skin.inverse_bind = read_matrices(in.inverseBindMatrices, skin.label + " inverseBindMatrices");
      if (skin.inverse_bind.size() < skin.joints.size())
        fail(skin.label + ": " + std::to_string(skin.inverse_bind.size()) + " inverse bind matrices for " + std::to_string(skin.joints.size()) +
             " joints");
      skin.inverse_bind.resize(skin.joints.size());
    } else {
      skin.inverse_bind.assign(skin.joints.size(), glm::mat4(1.0f));
    }
    scene.skins.push_back(std::move(skin));
  }
}

bool Loader::deforms(const tinygltf::Node& n) const {
  if (n.mesh < 0 || n.mesh >= (int)model.meshes.size()) return false;
  if (n.skin >= 0) return true;
  return target_count(model.meshes[n.mesh]) > 0;
}

uint32_t Loader::load_deforming_mesh(int node_index, uint32_t instance) {
  const tinygltf::Node& n = model.nodes[node_index];
  const tinygltf::Mesh& m = model.meshes[n.mesh];
  const std::string name = m.name.empty() ? "#" + std::to_string(n.mesh) : m.name;
  const std::string what = "node " + std::to_string(node_index) + " mesh '" + name + "'";
  if (n.skin >= (int)model.skins.size()) fail(what + ": skin " + std::to_string(n.skin) + " does not exist (" + std::to_string(model.skins.size()) + " skins)");

  Deformation d;
  d.instance = instance;
  d.node = node_index;
  d.skin = n.skin;
  d.first_vertex = uint32_t(scene.vertices.size());
  const size_t targets = target_count(m);
  d.target_count = uint32_t(targets);
  for (size_t p = 0; p < m.primitives.size(); ++p) {
    if (m.primitives[p].targets.size() != targets)
      fail(what + " primitive " + std::to_string(p) + " has " + std::to_string(m.primitives[p].targets.size()) + " morph targets, primitive 0 has " +
           std::to_string(targets) + " (glTF requires the same number)");
    const auto& attrs = m.primitives[p].attributes;
    uint32_t sets = 0;
    while (attrs.count("JOINTS_" + std::to_string(sets)) && attrs.count("WEIGHTS_" + std::to_string(sets))) ++sets;
    d.influence_sets = std::max(d.influence_sets, sets);
  }
  if (d.skin >= 0 && d.influence_sets == 0) {
    warn(what + " has " + skin_label(model, d.skin) + " but no JOINTS_0/WEIGHTS_0: it is not skinned");
    d.skin = -1;
  }
  if (d.skin < 0) d.influence_sets = 0;

  Mesh mesh;
  mesh.name = name;
  for (size_t p = 0; p < m.primitives.size(); ++p) {
    const tinygltf::Primitive& prim = m.primitives[p];
    std::vector<uint32_t> source;
    const size_t before = mesh.primitives.size();
    load_primitive(prim, name, p, mesh, &source);
    if (mesh.primitives.size() == before) continue;  // skipped (not triangles)
    const std::string pw = what + " primitive " + std::to_string(p);
    d.flat_primitive.push_back(prim.attributes.count("NORMAL") ? 0 : 1);
    const size_t nv = source.size();
    // Influences: every set the mesh has, zero weights for sets this primitive lacks.
    const size_t base_influence = d.joints.size();
    d.joints.resize(base_influence + nv * d.influence_sets, glm::uvec4(0));
    d.weights.resize(base_influence + nv * d.influence_sets, glm::vec4(0.0f));
    for (uint32_t s = 0; s < d.influence_sets; ++s) {
      const std::string js = "JOINTS_" + std::to_string(s), ws = "WEIGHTS_" + std::to_string(s);
      if (!prim.attributes.count(js) || !prim.attributes.count(ws)) continue;
      std::vector<glm::uvec4> joints = read_joints(prim.attributes.at(js), pw + " " + js);
      std::vector<glm::vec4> weights = read_floats(prim.attributes.at(ws), 4, pw + " " + ws, true);
      const size_t joint_count = scene.skins[d.skin].joints.size();
      for (size_t v = 0; v < nv; ++v) {
        const uint32_t src = source[v];
        if (src >= joints.size() || src >= weights.size()) fail(pw + " " + js + "/" + ws + " count differs from POSITION count");
        for (int c = 0; c < 4; ++c) {
          if (!std::isfinite(weights[src][c]) || weights[src][c] < 0.0f) fail(pw + " " + ws + " has a negative or non-finite weight");
          if (weights[src][c] != 0.0f && joints[src][c] >= joint_count)
            fail(pw + " " + js + " vertex " + std::to_string(src) + " names joint " + std::to_string(joints[src][c]) + " of " +
                 skin_label(model, d.skin) + ", which has " + std::to_string(joint_count));
          if (weights[src][c] == 0.0f) joints[src][c] = 0;  // unused: any index is valid
        }
        d.joints[base_influence + v * d.influence_sets + s] = joints[src];
        d.weights[base_influence + v * d.influence_sets + s] = weights[src];
      }
    }
    // Morph target deltas, zeros for an attribute a target does not move.
    const size_t base_delta = d.deltas.size();
    d.deltas.resize(base_delta + nv * targets * 3, glm::vec4(0.0f));
    for (size_t t = 0; t < targets; ++t) {
      const char* names[3] = {"POSITION", "NORMAL", "TANGENT"};
      for (int k = 0; k < 3; ++k) {
        auto it = prim.targets[t].find(names[k]);
        if (it == prim.targets[t].end()) continue;
        const std::string tw = pw + " target " + std::to_string(t) + " " + names[k];
        std::vector<glm::vec4> delta = read_floats(it->second, 3, tw, true);
        for (size_t v = 0; v < nv; ++v) {
          const uint32_t src = source[v];
          if (src >= delta.size()) fail(tw + " count differs from POSITION count");
          const glm::vec4& x = delta[src];
          if (!std::isfinite(x.x) || !std::isfinite(x.y) || !std::isfinite(x.z)) fail(tw + " has a non-finite value");
          d.deltas[base_delta + (v * targets + t) * 3 + k] = glm::vec4(glm::vec3(x), 0.0f);
        }
      }
    }
  }
  d.vertex_count = uint32_t(scene.vertices.size()) - d.first_vertex;
  for (const Primitive& p : mesh.primitives) {
    const glm::vec4& e = scene.materials[p.material].emission;
    if (e.x > 0.0f || e.y > 0.0f || e.z > 0.0f) {
      warn(what + " emits light and deforms: next-event estimation samples its rest shape");
      break;
    }
  }

  // Morph weights: the node's, else the mesh's, else zeros (spec 3.7.2.2).
  Node& node = scene.nodes[node_index];
  if (!n.weights.empty() && n.weights.size() != targets)
    fail("node " + std::to_string(node_index) + " has " + std::to_string(n.weights.size()) + " weights for mesh '" + name + "' of " +
         std::to_string(targets) + " morph targets");
  if (n.weights.empty() && !m.weights.empty() && m.weights.size() != targets)
    fail("mesh '" + name + "' has " + std::to_string(m.weights.size()) + " weights for " + std::to_string(targets) + " morph targets");
  const std::vector<double>& given = !n.weights.empty() ? n.weights : m.weights;
  node.rest_weights.assign(targets, 0.0f);
  for (size_t t = 0; t < given.size() && t < targets; ++t) {
    if (!std::isfinite(given[t])) fail(what + ": a morph weight is not finite");
    node.rest_weights[t] = float(given[t]);
  }
  node.weights = node.rest_weights;
  node.skin = d.skin;

  const uint32_t id = uint32_t(scene.meshes.size());
  scene.meshes.push_back(std::move(mesh));
  if (d.vertex_count > 0) scene.deformations.push_back(std::move(d));
  return id;
}

}  // namespace rfpt::gltf
