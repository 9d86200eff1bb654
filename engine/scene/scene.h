#pragma once
// CPU-side scene: flattened vertex/index arrays, meshes of primitives, instances, materials and
// decoded texture images, ready for upload, and the node hierarchy they were placed by, so the
// scene can move (Scene::update_world). Loaders validate everything before it gets here.
#include <string>
#include <vector>

#include <glm/glm.hpp>
#include <glm/gtc/quaternion.hpp>

#include "scene/animation.h"
#include "shaders/shared.h"

namespace rfpt {

struct Image {
  uint32_t width = 0, height = 0;
  std::vector<uint8_t> rgba8;  // width*height*4
  std::string name;
};

// A sampled texture: an image, the colour space it is read in, and its wrap modes.
struct TextureBinding {
  uint32_t image = 0;
  bool srgb = false;
  bool repeat_u = true, repeat_v = true;
  bool nearest = false;  // glTF sampler magFilter NEAREST
  // KHR_texture_transform of the slot that reads it: uv' = (dot(row0, (u, v, 1)), dot(row1, (u, v, 1))).
  glm::vec3 row0{1, 0, 0}, row1{0, 1, 0};
  bool operator==(const TextureBinding& o) const {
    return image == o.image && srgb == o.srgb && repeat_u == o.repeat_u && repeat_v == o.repeat_v && nearest == o.nearest &&
           row0 == o.row0 && row1 == o.row1;
  }
  bool has_transform() const { return row0 != glm::vec3(1, 0, 0) || row1 != glm::vec3(0, 1, 0); }
};

struct Primitive {
  uint32_t first_index = 0;   // into Scene::indices
  uint32_t index_count = 0;   // multiple of 3
  uint32_t vertex_offset = 0; // into Scene::vertices; indices are relative to it
  uint32_t vertex_count = 0;
  uint32_t material = 0;
};

struct Mesh {
  std::string name;
  std::vector<Primitive> primitives;
};

struct Instance {
  uint32_t mesh = 0;
  glm::mat4 transform{1.0f};  // object to world
  int node = -1;              // the Scene::nodes entry that places it; -1: none, the transform is the scene's own
};

// A node's transform relative to its parent. glTF gives either translation, rotation and scale,
// kept apart because an animation channel writes each on its own, or a matrix (which glTF does
// not let animations target): with has_matrix, `matrix` is the whole transform and T, R, S are
// unused.
struct NodeTransform {
  glm::vec3 translation{0.0f};
  glm::quat rotation{1.0f, 0.0f, 0.0f, 0.0f};  // w, x, y, z
  glm::vec3 scale{1.0f};
  bool has_matrix = false;
  glm::mat4 matrix{1.0f};
  glm::mat4 to_matrix() const;  // T * R * S, or the matrix
};

// A node of the file's hierarchy. Scene::nodes holds every node of the file at the file's index
// (what glTF animation channels name); one that the chosen scene does not reach has no parent,
// children or attachments, and update_world() leaves it alone.
struct Node {
  std::string name;
  int parent = -1;  // index in Scene::nodes; -1: a root
  std::vector<uint32_t> children;
  NodeTransform local;
  NodeTransform rest;     // the local the file gives, which apply_animations() starts each pose from
  glm::mat4 world{1.0f};  // written by Scene::update_world(): the roots' parent transform times the locals down to here
  int mesh = -1;          // Scene::meshes; -1: none
  int camera = -1;        // the file's camera index; -1: none (Scene::camera_node says which one was chosen)
  int light = -1;         // Scene::light_sources; -1: none
  int skin = -1;          // Scene::skins, for the node's mesh; -1: none
  // Morph-target weights of the node's mesh (glTF: the node's, else the mesh's, else zeros), the
  // file's in rest_weights, which apply_animations() starts each pose from.
  std::vector<float> weights, rest_weights;
};

// A glTF skin (spec 3.7.3): joint j moves a vertex by nodes[joints[j]].world * inverse_bind[j].
struct Skin {
  std::string name;
  std::vector<uint32_t> joints;         // Scene::nodes
  std::vector<glm::mat4> inverse_bind;  // one per joint (identity where the file gives none)
  std::string label;                    // "skin 0 'Armature'", for messages
};

// A mesh that a skin or morph targets move, kept for one instance: its vertices in Scene::vertices
// (the mesh's primitives, consecutive from first_vertex) are the rest shape that every pose starts
// from. Each pose is: rest + the weighted morph deltas, then, with a skin, the weighted blend of
// the joint matrices, which places it in world space (the instance's own node transform is then
// ignored, as glTF says, and its Instance::transform is the identity).
struct Deformation {
  uint32_t instance = 0;  // Scene::instances; the only one showing its mesh
  int node = -1;          // the node that holds the mesh: its weights drive the morph targets
  int skin = -1;          // Scene::skins; -1: morph targets only (the node's transform applies)
  uint32_t first_vertex = 0, vertex_count = 0;
  uint32_t influence_sets = 0;  // JOINTS_n/WEIGHTS_n pairs per vertex (a primitive with fewer has zero weights)
  uint32_t target_count = 0;    // morph targets per vertex (every primitive of a mesh has the same number)
  std::vector<glm::uvec4> joints;   // [vertex * influence_sets + set]: indices into the skin's joints
  std::vector<glm::vec4> weights;   // [vertex * influence_sets + set]
  // [(vertex * target_count + target) * 3 + k]: the POSITION (k 0), NORMAL (1) and TANGENT (2) delta
  std::vector<glm::vec4> deltas;
  std::vector<uint8_t> flat_primitive;  // per primitive of the mesh: the file gave no normals (shaded flat)
};

// A punctual light (KHR_lights_punctual) as its file defines it, apart from the node that places
// it: Scene::update_world() turns it into the world-space Scene::punctual_lights entry.
struct LightSource {
  int node = -1;
  uint32_t type = RFPT_LIGHT_POINT;  // RFPT_LIGHT_*
  glm::vec3 intensity{0.0f};         // colour times intensity
  float range = 0.0f;                // 0: unlimited
  glm::vec2 cone{-1.0f, -1.0f};      // spot: cos(outer), cos(inner) cone angle
  std::string label;                 // "node 3 light 0 'sun'", for messages
  // The light placed by its node's world matrix; scene_scale (Scene::root_scale) scales point and
  // spot intensities by its square and ranges by it. Throws InputError ("SOURCE: LABEL: cause") for
  // a transform without a direction or a non-finite position.
  gpu::PunctualLight place(const glm::mat4& world, float scene_scale, const std::string& source) const;
};

struct Camera {
  std::string name;
  glm::vec3 position{0, 0, 1};
  glm::vec3 forward{0, 0, -1};
  glm::vec3 up{0, 1, 0};
  float yfov = 0.7853982f;  // radians
  // A thin lens (depth of field) where aperture_radius > 0: the aperture's radius and the
  // distance along forward to the plane in focus, world units. glTF cameras are pinholes; the
  // command line sets these.
  float aperture_radius = 0.0f;
  float focus_distance = 1.0f;
};

// An environment light: an equirectangular RGB image (see notes/environment-and-materials-design.md for the mapping).
struct Environment {
  bool present = false;
  uint32_t width = 0, height = 0;
  std::vector<float> rgb;         // width*height*3, linear radiance, top row first (+Y)
  glm::vec3 tint{1.0f};           // --env-strength (a constant environment's colour is its 1-texel image)
  float rotate_degrees = 0.0f;    // about +Y
  bool visible = true;            // camera rays that escape see it
  std::string source;             // file path, "constant R,G,B", or "default"
};

// Host-side geometry preparation for the BVH builder and acceleration-structure compaction
// (engine/scene/bvh_prep.h; defaults chosen by measurement, notes/measurements.md "Scene-complexity
// suite"). GpuScene applies them; the command-line tools take them from RFPT_BVH_PREP in the
// environment (apps/scene_options.h) through LoadOptions::bvh.
struct BvhPrepOptions {
  bool flatten = false;               // bake instances of small meshes into one world-space mesh (off: it lost on every suite scene)
  uint32_t flatten_max_triangles = 1u << 16;  // a mesh is baked if all its copies together have at most this many triangles (a mesh used once always is)
  bool flatten_one_geometry = false;  // measurement only: every baked triangle in one geometry with the first one's material (changes the image)
  bool split = false;                 // split long edges (off: it lost to Morton order alone on every suite scene)
  float split_edge_fraction = 0.02f;  // of the scene's bounding-box diagonal
  float split_max_growth = 3.0f;      // triangle budget: at most this times the input's triangles
  // Only edges whose bounding box is "fat" are split: 2 (|dx||dy| + |dy||dz| + |dz||dx|) / length^2
  // above this (0 for an axis-aligned edge, sin 2θ for one at θ to an axis in an axis plane, at most
  // 2): an axis-aligned sliver already has a tight box, so splitting it only deepens the tree.
  float split_min_box_ratio = 0.25f;
  // Spatial order of each primitive's triangles and of the TLAS instances: the median-partition
  // order that lavapipe's index-median builder turns into a good tree (2.1x PT rays/s on the
  // engine against Morton order, notes/measurements.md), else, with morton alone, a Morton curve.
  bool median = true;
  // The median cuts may also run along the 6 face and 4 body diagonals. Off: it takes the engine
  // joined into one single-material mesh from 0.67 to 0.78 Mrays/s of PT, is neutral on every
  // suite scene as its files have it, and makes the preparation 4-5x slower (interior 0.29 -> 1.15 s).
  bool diagonals = false;
  bool morton = false;
  // One BLAS per primitive of a multi-primitive mesh (lavapipe cuts a multi-geometry BLAS between
  // its geometries by count): 1.7x PT rays/s on the engine joined into one mesh of 34 primitives,
  // neutral on the file's own meshes (notes/measurements.md, "One BLAS per primitive").
  bool separate = true;
  bool compact = true;                // compact BLASes and the TLAS after building them
};

struct Scene {
  std::string source;  // file path or builtin:NAME, for messages
  std::vector<gpu::Vertex> vertices;
  std::vector<uint32_t> indices;
  std::vector<Mesh> meshes;
  std::vector<Instance> instances;
  std::vector<gpu::Material> materials;
  std::vector<Image> images;
  std::vector<TextureBinding> textures;
  std::vector<gpu::PunctualLight> punctual_lights;  // KHR_lights_punctual, world space
  Environment environment;
  Camera camera;
  bool camera_from_file = false;
  glm::vec3 bounds_min{1e30f}, bounds_max{-1e30f};
  std::vector<std::string> warnings;
  BvhPrepOptions bvh;

  // The hierarchy the loader placed everything by; empty for a scene built in memory, whose
  // instances, lights and camera are world-space as given.
  std::vector<Node> nodes;
  std::vector<uint32_t> roots;             // the chosen glTF scene's root nodes
  float root_scale = 1.0f;                 // LoadOptions::scale: the roots' parent transform is a uniform scale by it
  std::vector<LightSource> light_sources;  // where not empty, one per punctual_lights entry, in the same order
  int camera_node = -1;                    // the node of the chosen camera; -1: none (the camera frames the bounds)
  std::vector<Animation> animations;       // the file's, in its order (engine/scene/animation.h poses them)
  std::vector<Skin> skins;
  std::vector<Deformation> deformations;   // one per instance whose mesh a skin or morph targets move

  // Recomputes every reached node's world matrix from the node locals, then from them the
  // transforms of the instances that have a node, the punctual lights, the bounds (over all
  // instances) and the camera (from camera_node; framing the new bounds where a loaded file had
  // no camera). The loader ends with it, so a scene whose locals were changed and updated equals
  // one loaded from a file with those locals. Throws InputError, like the loader, for a transform
  // that leaves a camera or light without a direction or a position non-finite, and
  // std::logic_error for a hierarchy that is not a set of trees.
  void update_world();

  // The blended joint matrices of a skinned deformation (the skin's joints' world matrices times
  // their inverse bind matrices), as the device's deform pass reads them.
  std::vector<glm::mat4> joint_matrices(const Deformation& d) const;
  // The posed positions of a deformation's vertices, in the space its instance transform maps to
  // world (world space for a skinned one): the device computes the whole vertex; the host needs
  // positions for the bounds.
  std::vector<glm::vec3> deformed_positions(const Deformation& d) const;

  size_t triangle_count() const;
  // RFPT_FEATURE_* bits this scene needs in its shaders.
  uint32_t features() const;
};

// --env and its companions (notes/environment-and-materials-design.md).
struct EnvironmentOptions {
  std::string file;            // "" = none given (the default applies); "none" = no environment at all
  bool constant = false;       // --env-color
  glm::vec3 color{1.0f};
  float strength = 1.0f;
  float rotate_degrees = 0.0f;
  bool visible = true;
};

struct LoadOptions {
  std::string camera_name;  // "" = the first camera node
  float scale = 1.0f;       // uniform scale of the whole scene (camera position included): Scene::root_scale
  EnvironmentOptions environment;
  BvhPrepOptions bvh;       // the loaded scene's Scene::bvh
};

// Loads a .gltf/.glb path or builtin:NAME. Throws InputError naming the file and the cause.
Scene load_scene(const std::string& source, const LoadOptions& options = {});

// Loads a .gltf (JSON) or .glb (it starts with the magic "glTF") held in memory; `name` stands for
// the file in messages. Buffers and images must be embedded (data URIs or the GLB chunk): nothing is
// read from disk. Throws InputError like load_scene.
Scene load_scene_from_memory(const uint8_t* data, size_t size, const std::string& name, const LoadOptions& options = {});

// The names accepted after "builtin:".
std::vector<std::string> builtin_scene_names();

// A camera framing the scene bounds (used when the file has none, and by the viewer's F key).
Camera frame_bounds(const glm::vec3& lo, const glm::vec3& hi, float yfov);

}  // namespace rfpt
