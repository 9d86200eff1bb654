#pragma once
// Internal to the glTF loader: the Loader that the loader files share. gltf_loader.cpp reads
// accessors, meshes and the node hierarchy and drives the load; gltf_materials.cpp reads
// materials, textures and images. A file that reads something attached to nodes (lights, say)
// registers a NodeHook before the hierarchy is visited and gets every node with its world matrix.
#include <tiny_gltf.h>

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "scene/scene.h"

namespace rfpt::gltf {

// Called once per visited node (every instance of it in the hierarchy), parents before children,
// with the node's world matrix at load (LoadOptions::scale included); what a hook attaches to the
// node for a moving scene must be placed again by Scene::update_world(). Register hooks in Loader::run()
// before the hierarchy is visited, e.g. node_hooks.push_back(light_hook(*this)) from a
// gltf_lights.cpp that also reads model.extensions.
using NodeHook = std::function<void(int node_index, const tinygltf::Node& node, const glm::mat4& world)>;

struct Loader {
  Loader(const tinygltf::Model& m, std::string src, LoadOptions opt) : model(m), source(std::move(src)), options(std::move(opt)) {}

  const tinygltf::Model& model;
  std::string source;
  LoadOptions options;
  Scene scene;
  std::vector<NodeHook> node_hooks;

  // Throws one InputError line: "<source>: <what>".
  [[noreturn]] void fail(const std::string& what) const;
  void warn(const std::string& what) { scene.warnings.push_back(source + ": " + what); }

  void run();

  // --- geometry and nodes (gltf_loader.cpp) ---
  struct View {
    const uint8_t* data;
    size_t stride;
    size_t count;
    int component_type;
    int components;
    bool normalized;
  };
  View view(int accessor_index, const std::string& what) const;
  // Accessors without a bufferView (zeros) or with sparse substitutions, materialised tightly
  // packed by view() and kept for the loader's lifetime.
  mutable std::map<int, std::vector<uint8_t>> dense_accessors;
  mutable uint64_t dense_bytes = 0;
  std::vector<glm::vec4> read_floats(int accessor, int want_components, const std::string& what, bool allow_normalized_ints) const;
  std::vector<uint32_t> read_indices(int accessor, const std::string& what) const;
  std::vector<glm::uvec4> read_joints(int accessor, const std::string& what) const;  // JOINTS_n: unsigned byte or short VEC4
  std::vector<glm::mat4> read_matrices(int accessor, const std::string& what) const;  // float MAT4
  // source_vertices, if given, receives per vertex appended the file's vertex index it came from
  // (a primitive without normals gets three vertices per triangle).
  void load_primitive(const tinygltf::Primitive& p, const std::string& mesh_name, size_t prim_index, Mesh& mesh,
                      std::vector<uint32_t>* source_vertices = nullptr);
  uint32_t load_mesh(int index);
  // Links the node into scene.nodes under `parent` (-1: a root), loads what it carries, recurses.
  void visit(int node_index, int parent, const glm::mat4& parent_world, int depth);
  std::map<int, uint32_t> mesh_map;  // glTF mesh -> Scene mesh
  bool camera_found = false;
  // glTF nodes form disjoint trees: a node reached twice is a cycle or a shared child, and shared
  // children nested k deep would multiply into 2^k instances (a 2 KB file: 16 M instances).
  std::vector<bool> reached;

  // --- skins and morph targets (gltf_deform.cpp) ---
  // Reads the file's skins into scene.skins (before the hierarchy is visited).
  void load_skins();
  // Whether the node's mesh moves by a skin or morph targets, so that it needs a mesh of its own.
  bool deforms(const tinygltf::Node& n) const;
  // Loads the node's mesh as a new Scene mesh for it alone, to be shown by Scene instance
  // `instance`, and its Deformation (the node's weights set up too).
  uint32_t load_deforming_mesh(int node_index, uint32_t instance);

  // --- animations (gltf_animations.cpp) ---
  // Checks the file's animations against scene.nodes (filled by then) and keeps them in scene.animations.
  void load_animations();

  // --- materials, textures, images (gltf_materials.cpp) ---
  // Fills scene.materials (one per glTF material, then the default material) and scene.textures.
  void load_materials();
  // Decodes the images that some texture binding uses into scene.images (called after load_materials).
  void load_images();
  std::vector<bool> image_used;
};

}  // namespace rfpt::gltf
