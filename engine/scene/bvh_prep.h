#pragma once
// Geometry prepared for the BVH builder, host-side, before GpuScene builds BLASes, so
// the emitter table and the primitive IDs the shaders see are those of the prepared geometry:
//  - flattening: instances of small meshes are baked into world space and merged, one primitive
//    per material, into one mesh (one BLAS) instead of one TLAS instance each;
//  - splitting: every edge longer than a fraction of the scene diagonal whose bounding box is not
//    thin (split_min_box_ratio) is split at its midpoint (the same decision and the same midpoint
//    vertex for both triangles of an edge, so no T-junctions), every attribute interpolated
//    linearly as the shader interpolates it, in rounds over all primitives, the longest edges
//    (relative to their limit) first while the triangle budget lasts;
//  - separation: every primitive of a multi-primitive mesh its own mesh (BLAS), each instance of
//    such a mesh one instance per primitive;
//  - spatial order of each primitive's triangles and of the TLAS instances (by their world-space
//    boxes): the median-partition order (`median`, the default), which makes lavapipe's builder,
//    a cut of each node's index range in half, a top-down SAH-chosen object-median tree; or a
//    Morton curve of the centroids (`nomedian,morton`). Emissive primitives and the relative
//    order of emissive instances are left alone, so the emitter table, hence the light sample a
//    given random number picks, is unchanged (fixed-seed images stay bit-identical).
// None of these changes the surface or its shading; ray-query primitive indices and the alpha
// hash of BLEND materials change, which moves the noise, not the image (BvhPrepRender test).
// Compaction of the acceleration structures is applied by GpuScene (a device-side copy).
// Defaults, chosen by measurement on the scene-complexity suite (notes/measurements.md): the
// median-partition order, one BLAS per primitive of a multi-primitive mesh (separate) and
// compaction on; Morton order, splitting and flattening off.
#include <cstdint>
#include <string>
#include <vector>

#include "scene/scene.h"

namespace rfpt {

// InstancePlan::source of the instances of the flattened mesh, which stand for no one Scene instance.
constexpr uint32_t kBakedInstance = 0xffffffffu;

// How prepare_geometry made and ordered the TLAS instances, kept without the vertices so that
// GpuScene::update can place them for new transforms exactly as a fresh preparation would.
struct InstancePlan {
  std::vector<Instance> instances;  // the prepared instances before the spatial order
  std::vector<uint32_t> source;     // per entry: the Scene::instances entry it stands for, or kBakedInstance
  std::vector<uint32_t> baked;      // the Scene::instances the flatten lever baked into world space
  std::vector<glm::mat4> baked_transforms;  // ... and the transforms they were baked with
  std::vector<glm::vec3> mesh_lo, mesh_hi;  // object-space bounds of each prepared mesh (lo.x > hi.x: no vertices)
  std::vector<uint8_t> mesh_emissive;       // a prepared mesh has an emissive primitive: its instances keep their relative order
  bool ordered = false;                     // median or morton
  bool median = true;
  int directions = 3;
};

struct SceneGeometry {
  std::vector<gpu::Vertex> vertices;
  std::vector<uint32_t> indices;
  std::vector<Mesh> meshes;
  std::vector<Instance> instances;
  std::vector<uint32_t> instance_source;  // per instance: as InstancePlan::source
  InstancePlan plan;                      // filled by prepare_geometry
};

struct BvhPrepStats {
  size_t triangles_in = 0, triangles_out = 0;
  size_t instances_in = 0, instances_out = 0;
  size_t instances_flattened = 0;
  size_t edges_split = 0;
  size_t meshes_separated = 0;  // multi-primitive meshes given one BLAS per primitive
  bool split_budget_hit = false;
  double ms = 0.0;  // host time of the whole preparation
};

SceneGeometry scene_geometry(const Scene& scene);

// Applies the levers of `o` (scene.h's BvhPrepOptions) to a copy of the scene's geometry.
SceneGeometry prepare_geometry(const Scene& scene, const BvhPrepOptions& o, BvhPrepStats* stats = nullptr);

// The TLAS instances of a preparation for the current transforms of scene's instances (the plan's
// baked ones stay as baked), in the order prepare_geometry gives them for those transforms;
// *source receives each one's InstancePlan::source. prepare_geometry ends with it.
std::vector<Instance> place_instances(const InstancePlan& plan, const Scene& scene, std::vector<uint32_t>* source);

// "noflatten,nosplit,median,nomorton,compact" style list of the levers, for logs.
std::string describe(const BvhPrepOptions& o);
// Parses RFPT_BVH_PREP-style text: "off", "on", or a comma list of lever names, each optionally
// prefixed with "no" (e.g. "nosplit,nocompact"), starting from the defaults. Throws InputError.
BvhPrepOptions parse_bvh_prep(const std::string& text);

}  // namespace rfpt
