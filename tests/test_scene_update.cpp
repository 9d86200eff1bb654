// A scene that moves: the loader keeps the node hierarchy (Scene::nodes), Scene::update_world()
// recomputes everything placed by it from the node locals, and GpuScene::update() brings the device
// up to date without rebuilding a BLAS. A node moved that way must give exactly what loading a file
// in which that node was moved gives: the same world-space scene, bit for bit, and the same
// fixed-seed image.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>

#include <glm/gtc/matrix_transform.hpp>

#include "gltf_test_writer.h"
#include "render/renderer.h"
#include "scene/bvh_prep.h"
#include "scene/gpu_scene.h"
#include "test_support.h"
#include "vk/accel.h"

namespace rfpt::test {
namespace {

// The room's nodes, at these indices in its file.
enum RoomNode { kFloor, kWall, kGroup, kPanel, kLamp, kBulb, kCam, kMatrixPanel, kOutside, kRoomNodes };
const char* const kNodeNames[kRoomNodes] = {"floor", "wall", "group", "panel", "lamp", "bulb", "cam", "matrix_panel", "outside"};

NodeTransform trs(glm::vec3 t, glm::quat r = glm::quat(1.0f, 0.0f, 0.0f, 0.0f), glm::vec3 s = glm::vec3(1.0f)) {
  NodeTransform n;
  n.translation = t;
  n.rotation = r;
  n.scale = s;
  return n;
}
glm::quat about_y(float radians) { return glm::quat(std::cos(0.5f * radians), 0.0f, std::sin(0.5f * radians), 0.0f); }
glm::quat about_x(float radians) { return glm::quat(std::cos(0.5f * radians), std::sin(0.5f * radians), 0.0f, 0.0f); }

// The locals of the nodes that move; the rest of the room is fixed.
struct RoomPose {
  NodeTransform group = trs({0.5f, 0.6f, -1.0f});
  NodeTransform panel = trs({0.0f, 0.1f, 0.0f}, about_y(0.3f), {1.0f, 1.5f, 1.0f});
  NodeTransform lamp = trs({0.0f, 1.9f, -1.0f});
  NodeTransform bulb = trs({0.8f, 1.5f, 0.0f});
  NodeTransform cam = trs({0.0f, 1.0f, 3.5f}, about_x(-0.1f));
  NodeTransform& of(RoomNode n) {
    switch (n) {
      case kGroup: return group;
      case kPanel: return panel;
      case kLamp: return lamp;
      case kBulb: return bulb;
      default: return cam;
    }
  }
};

// The pose with one node moved (a translation and, where it turns, a rotation).
RoomPose moved(RoomNode n) {
  RoomPose p;
  switch (n) {
    case kGroup: p.group = trs({-0.6f, 0.4f, -0.5f}); break;
    case kPanel: p.panel = trs({-0.25f, 0.2f, 0.25f}, about_y(-0.5f), {1.0f, 1.5f, 1.0f}); break;
    case kLamp: p.lamp = trs({0.5f, 1.8f, -0.5f}); break;
    case kBulb: p.bulb = trs({-0.7f, 1.2f, 0.5f}); break;
    default: p.cam = trs({0.5f, 1.2f, 3.0f}, about_y(0.15f)); break;
  }
  return p;
}

// JSON floats are written with 9 significant digits, which read back as the same floats.
std::string trs_json(const NodeTransform& t) {
  return "\"translation\":" + json_floats({t.translation.x, t.translation.y, t.translation.z}) + ",\"rotation\":" +
         json_floats({t.rotation.x, t.rotation.y, t.rotation.z, t.rotation.w}) + ",\"scale\":" + json_floats({t.scale.x, t.scale.y, t.scale.z});
}

const float kPanelMatrix[16] = {0, 0, -1, 0, 0, 1, 0, 0, 1, 0, 0, 0, -1.5f, 0.5f, -1.2f, 1};  // column-major: a turn about Y, then a move

// A floor, a back wall, a red panel under a parent node, the same panel placed by a matrix, an
// emissive quad facing down, a point light and a camera; one more node that the scene does not
// reach. Returns the .gltf path.
std::string write_room(const RoomPose& p, const std::string& name) {
  GltfWriter w;
  w.material("{\"pbrMetallicRoughness\":{\"baseColorFactor\":[0.8,0.8,0.8,1],\"metallicFactor\":0}}");
  w.material("{\"pbrMetallicRoughness\":{\"baseColorFactor\":[0.8,0.2,0.1,1],\"metallicFactor\":0}}");
  w.material("{\"emissiveFactor\":[1,1,1],\"pbrMetallicRoughness\":{\"baseColorFactor\":[0,0,0,1],\"metallicFactor\":0}}");
  int floor = quad_mesh(w, {0, 0, 0}, {2, 0, 0}, {0, 0, -2}, 0);
  int wall = quad_mesh(w, {0, 1, -2}, {2, 0, 0}, {0, 1, 0}, 0);
  int panel = quad_mesh(w, {0, 0, 0}, {0.3f, 0, 0}, {0, 0.3f, 0}, 1);
  int lamp = quad_mesh(w, {0, 0, 0}, {0.4f, 0, 0}, {0, 0, 0.4f}, 2);
  auto mesh = [](int m) { return "\"mesh\":" + std::to_string(m); };
  w.node("{\"name\":\"floor\"," + mesh(floor) + "}");
  w.node("{\"name\":\"wall\"," + mesh(wall) + "}");
  w.node("{\"name\":\"group\"," + trs_json(p.group) + ",\"children\":[" + std::to_string(kPanel) + "]}");
  w.node("{\"name\":\"panel\"," + mesh(panel) + "," + trs_json(p.panel) + "}");
  w.node("{\"name\":\"lamp\"," + mesh(lamp) + "," + trs_json(p.lamp) + "}");
  w.node("{\"name\":\"bulb\"," + trs_json(p.bulb) + ",\"extensions\":{\"KHR_lights_punctual\":{\"light\":0}}}");
  w.node("{\"name\":\"cam\",\"camera\":0," + trs_json(p.cam) + "}");
  std::ostringstream matrix;
  matrix.precision(9);
  for (int i = 0; i < 16; ++i) matrix << (i ? "," : "[") << kPanelMatrix[i];
  w.node("{\"name\":\"matrix_panel\"," + mesh(panel) + ",\"matrix\":" + matrix.str() + "]}");
  w.node("{\"name\":\"outside\"," + mesh(floor) + ",\"translation\":[0,5,0]}");
  w.cameras.push_back("{\"type\":\"perspective\",\"perspective\":{\"yfov\":0.9,\"znear\":0.01}}");
  w.lights.push_back("{\"type\":\"point\",\"color\":[1,0.9,0.8],\"intensity\":4}");
  w.extensions_used = {"KHR_lights_punctual"};
  for (int r : {kFloor, kWall, kGroup, kLamp, kBulb, kCam, kMatrixPanel}) w.root(r);
  return w.write_gltf(name);
}

bool same_bits(const void* a, const void* b, size_t bytes) { return std::memcmp(a, b, bytes) == 0; }
template <class T>
bool same_bits(const T& a, const T& b) {
  return same_bits(&a, &b, sizeof(T));
}

// Where two loaded-or-updated scenes differ in what the hierarchy places, in words ("" if nowhere).
std::string placed_difference(const Scene& a, const Scene& b) {
  if (a.instances.size() != b.instances.size()) return "instance count";
  for (size_t i = 0; i < a.instances.size(); ++i)
    if (a.instances[i].mesh != b.instances[i].mesh || a.instances[i].node != b.instances[i].node ||
        !same_bits(a.instances[i].transform, b.instances[i].transform))
      return "instance " + std::to_string(i);
  if (a.punctual_lights.size() != b.punctual_lights.size()) return "light count";
  for (size_t i = 0; i < a.punctual_lights.size(); ++i)
    if (!same_bits(a.punctual_lights[i], b.punctual_lights[i])) return "punctual light " + std::to_string(i);
  if (!same_bits(a.camera.position, b.camera.position) || !same_bits(a.camera.forward, b.camera.forward) ||
      !same_bits(a.camera.up, b.camera.up) || a.camera.yfov != b.camera.yfov)
    return "camera";
  if (!same_bits(a.bounds_min, b.bounds_min) || !same_bits(a.bounds_max, b.bounds_max)) return "bounds";
  for (size_t i = 0; i < std::min(a.nodes.size(), b.nodes.size()); ++i)
    if (!same_bits(a.nodes[i].world, b.nodes[i].world)) return std::string("world matrix of ") + kNodeNames[i];
  return "";
}

// Values (of every layer) whose bits differ between two images.
size_t differing_values(const FrameImage& a, const FrameImage& b) {
  size_t n = 0;
  const std::vector<float>* la[] = {&a.mean, &a.variance, &a.count, &a.albedo, &a.normal, &a.depth};
  const std::vector<float>* lb[] = {&b.mean, &b.variance, &b.count, &b.albedo, &b.normal, &b.depth};
  for (int k = 0; k < 6; ++k) {
    if (la[k]->size() != lb[k]->size()) return ~size_t(0);
    for (size_t i = 0; i < la[k]->size(); ++i) n += !same_bits(&(*la[k])[i], &(*lb[k])[i], sizeof(float));
  }
  return n;
}

constexpr uint32_t kFrames = 3;

RenderSettings small_settings() {
  RenderSettings s;
  s.width = 32;
  s.height = 24;
  s.seed = 7;
  return s;
}

FrameImage render(const vk::Context& ctx, const std::shared_ptr<const GpuScene>& gpu) {
  Renderer r(ctx, gpu, small_settings());
  r.render(kFrames);
  return r.resolve();
}

Scene load_room(const RoomPose& pose, const std::string& name, const BvhPrepOptions& bvh = {}) {
  LoadOptions o;
  o.bvh = bvh;
  return load_scene(write_room(pose, name), o);
}

// ---- the hierarchy on the CPU -------------------------------------------------------------------

TEST(SceneHierarchy, KeepsTheFilesNodesParentsAndLocals) {
  RoomPose pose;
  Scene s = load_room(pose, "room_hierarchy");
  ASSERT_EQ(s.nodes.size(), size_t(kRoomNodes));
  for (int i = 0; i < kRoomNodes; ++i) EXPECT_EQ(s.nodes[i].name, kNodeNames[i]);
  EXPECT_EQ(s.roots, (std::vector<uint32_t>{kFloor, kWall, kGroup, kLamp, kBulb, kCam, kMatrixPanel}));
  EXPECT_EQ(s.root_scale, 1.0f);
  EXPECT_EQ(s.nodes[kPanel].parent, int(kGroup));
  EXPECT_EQ(s.nodes[kGroup].children, std::vector<uint32_t>{kPanel});
  EXPECT_EQ(s.nodes[kGroup].parent, -1);
  // TRS stays TRS, bit for bit, and a matrix stays a matrix.
  const NodeTransform& panel = s.nodes[kPanel].local;
  EXPECT_FALSE(panel.has_matrix);
  EXPECT_TRUE(same_bits(panel.translation, pose.panel.translation));
  EXPECT_TRUE(same_bits(panel.rotation, pose.panel.rotation));
  EXPECT_TRUE(same_bits(panel.scale, pose.panel.scale));
  const NodeTransform& plain = s.nodes[kFloor].local;  // no T, R or S in the file: the identity parts
  EXPECT_FALSE(plain.has_matrix);
  EXPECT_TRUE(same_bits(plain.translation, glm::vec3(0.0f)));
  EXPECT_TRUE(same_bits(plain.rotation, glm::quat(1.0f, 0.0f, 0.0f, 0.0f)));
  EXPECT_TRUE(same_bits(plain.scale, glm::vec3(1.0f)));
  const NodeTransform& matrix = s.nodes[kMatrixPanel].local;
  EXPECT_TRUE(matrix.has_matrix);
  EXPECT_TRUE(same_bits(&matrix.matrix, kPanelMatrix, sizeof kPanelMatrix));
  // What each node carries, and which node each placed thing came from.
  EXPECT_EQ(s.nodes[kPanel].mesh, s.nodes[kMatrixPanel].mesh);
  EXPECT_GE(s.nodes[kPanel].mesh, 0);
  EXPECT_EQ(s.nodes[kGroup].mesh, -1);
  EXPECT_EQ(s.nodes[kCam].camera, 0);
  EXPECT_EQ(s.camera_node, int(kCam));
  EXPECT_TRUE(s.camera_from_file);
  ASSERT_EQ(s.light_sources.size(), 1u);
  EXPECT_EQ(s.light_sources[0].node, int(kBulb));
  EXPECT_EQ(s.nodes[kBulb].light, 0);
  EXPECT_EQ(s.light_sources[0].type, RFPT_LIGHT_POINT);
  ASSERT_EQ(s.instances.size(), 5u);
  const int instance_nodes[] = {kFloor, kWall, kPanel, kLamp, kMatrixPanel};  // depth first from the roots
  for (size_t i = 0; i < 5; ++i) EXPECT_EQ(s.instances[i].node, instance_nodes[i]) << i;
  // The node the scene does not reach is kept at its index, with nothing attached.
  EXPECT_EQ(s.nodes[kOutside].parent, -1);
  EXPECT_EQ(s.nodes[kOutside].mesh, -1);
  // World matrices: the parent's times the local, and everything placed follows them.
  glm::mat4 panel_world = s.nodes[kGroup].local.to_matrix() * s.nodes[kPanel].local.to_matrix();
  EXPECT_TRUE(same_bits(s.nodes[kPanel].world, panel_world));
  EXPECT_TRUE(same_bits(s.instances[2].transform, panel_world));
  EXPECT_TRUE(same_bits(glm::vec3(s.punctual_lights[0].position_range), pose.bulb.translation));
  EXPECT_TRUE(same_bits(s.camera.position, pose.cam.translation));
}

TEST(SceneHierarchy, UpdatingTheLoadedLocalsChangesNothing) {
  Scene loaded = load_room(RoomPose{}, "room_unchanged");
  Scene updated = loaded;
  updated.update_world();
  EXPECT_EQ(placed_difference(updated, loaded), "");
  // The camera-less case frames the bounds, as the loader does.
  Scene framed = loaded;
  framed.camera_node = -1;
  framed.camera = Camera{};
  framed.update_world();
  Camera want = frame_bounds(loaded.bounds_min, loaded.bounds_max, 0.7853982f);
  EXPECT_TRUE(same_bits(framed.camera.position, want.position));
}

TEST(SceneHierarchy, UpdatingMovedLocalsMatchesLoadingTheMovedFile) {
  for (RoomNode n : {kPanel, kGroup, kBulb, kLamp, kCam}) {
    Scene scene = load_room(RoomPose{}, "room_cpu_base");
    Scene fresh = load_room(moved(n), std::string("room_cpu_") + kNodeNames[n]);
    ASSERT_NE(placed_difference(scene, fresh), "") << kNodeNames[n] << ": the move should change the scene";
    scene.nodes[n].local = moved(n).of(n);
    scene.update_world();
    EXPECT_EQ(placed_difference(scene, fresh), "") << "moved " << kNodeNames[n];
  }
}

TEST(SceneHierarchy, LoadScaleIsTheRootsParentTransform) {
  Scene one = load_room(RoomPose{}, "room_scale_1");
  LoadOptions o;
  o.scale = 2.0f;
  Scene two = load_scene(write_room(RoomPose{}, "room_scale_2"), o);
  EXPECT_EQ(two.root_scale, 2.0f);
  for (int i = 0; i < kRoomNodes; ++i) EXPECT_TRUE(same_bits(two.nodes[i].local.to_matrix(), one.nodes[i].local.to_matrix())) << kNodeNames[i];
  ASSERT_EQ(two.instances.size(), one.instances.size());
  for (size_t i = 0; i < one.instances.size(); ++i) {
    glm::mat4 want = glm::scale(glm::mat4(1.0f), glm::vec3(2.0f)) * one.instances[i].transform;
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) EXPECT_NEAR(two.instances[i].transform[c][r], want[c][r], 1e-6f);
  }
  // A point light keeps its irradiance at twice the distance with four times the intensity.
  EXPECT_FLOAT_EQ(two.punctual_lights[0].intensity.x, 4.0f * one.punctual_lights[0].intensity.x);
  // Updating after a change of the root scale is loading with it.
  one.root_scale = 2.0f;
  one.update_world();
  EXPECT_EQ(placed_difference(one, two), "");
}

// A scene built in memory, without nodes: update_world() keeps its world-space instances, lights
// and camera and only recomputes the bounds.
Scene triangles_in_memory() {
  Scene s;
  s.source = "test:memory";
  for (glm::vec3 p : {glm::vec3(-1, 0, -1), glm::vec3(1, 0, -1), glm::vec3(0, 0, 1), glm::vec3(-1, 0, 0), glm::vec3(0, 1, 0), glm::vec3(0, 0, 0)}) {
    gpu::Vertex v{};
    v.position_u = glm::vec4(p, 0.0f);
    v.normal_v = glm::vec4(0, 1, 0, 0);
    s.vertices.push_back(v);
  }
  s.indices = {0, 2, 1, 0, 1, 2};
  s.materials.push_back(lambertian_material(0.7f));
  gpu::Material light = lambertian_material(0.0f);
  light.emission = glm::vec4(3.0f, 3.0f, 3.0f, 0.0f);
  s.materials.push_back(light);
  Mesh floor{"floor", {}}, lamp{"lamp", {}};
  floor.primitives.push_back(Primitive{0, 3, 0, 3, 0});
  lamp.primitives.push_back(Primitive{3, 3, 3, 3, 1});
  s.meshes = {floor, lamp};
  s.instances.push_back(Instance{0, glm::scale(glm::mat4(1.0f), glm::vec3(3.0f))});
  s.instances.push_back(Instance{1, glm::translate(glm::mat4(1.0f), glm::vec3(0.0f, 2.0f, 0.0f))});
  s.instances.push_back(Instance{0, glm::translate(glm::mat4(1.0f), glm::vec3(0.5f, 0.2f, 0.0f))});
  s.camera.position = glm::vec3(0, 1.5f, 4);
  s.camera.forward = glm::normalize(glm::vec3(0, -0.3f, -1));
  s.update_world();  // the bounds
  return s;
}

TEST(SceneHierarchy, ASceneWithoutNodesKeepsItsWorldSpaceInstances) {
  Scene s = triangles_in_memory();
  Scene before = s;
  s.instances[2].transform = glm::translate(glm::mat4(1.0f), glm::vec3(0.0f, 5.0f, 0.0f));
  s.update_world();
  EXPECT_TRUE(same_bits(s.instances[0].transform, before.instances[0].transform));
  EXPECT_TRUE(same_bits(s.instances[2].transform, glm::translate(glm::mat4(1.0f), glm::vec3(0.0f, 5.0f, 0.0f))));
  EXPECT_TRUE(same_bits(s.camera.position, before.camera.position));
  EXPECT_FLOAT_EQ(s.bounds_max.y, 5.0f);
  EXPECT_FLOAT_EQ(before.bounds_max.y, 3.0f);
}

// GpuScene::update orders the TLAS instances for the new transforms as a fresh preparation does.
TEST(SceneHierarchy, PlacedInstancesMatchAFreshPreparation) {
  Scene scene = load_room(RoomPose{}, "room_plan_base");
  SceneGeometry base = prepare_geometry(scene, scene.bvh);
  scene.nodes[kGroup].local = moved(kGroup).of(kGroup);
  scene.update_world();
  SceneGeometry fresh = prepare_geometry(scene, scene.bvh);
  ASSERT_NE(base.instance_source, fresh.instance_source) << "the move should change the instances' spatial order";
  std::vector<uint32_t> source;
  std::vector<Instance> placed = place_instances(base.plan, scene, &source);
  EXPECT_EQ(source, fresh.instance_source);
  ASSERT_EQ(placed.size(), fresh.instances.size());
  for (size_t i = 0; i < placed.size(); ++i) {
    EXPECT_EQ(placed[i].mesh, fresh.instances[i].mesh) << i;
    EXPECT_TRUE(same_bits(placed[i].transform, fresh.instances[i].transform)) << i;
  }
}

// ---- on the device ------------------------------------------------------------------------------

class SceneUpdate : public GpuTest, public ::testing::WithParamInterface<RoomNode> {};

TEST_P(SceneUpdate, MovedNodeRendersLikeLoadingTheMovedFile) {
  const RoomNode n = GetParam();
  Scene scene = load_room(RoomPose{}, "room_base");
  Scene fresh = load_room(moved(n), std::string("room_moved_") + kNodeNames[n]);
  auto gpu = std::make_shared<GpuScene>(ctx(), scene);
  Renderer r(ctx(), gpu, small_settings());
  r.render(kFrames);
  FrameImage before = r.resolve();

  const VkAccelerationStructureKHR tlas = gpu->tlas();
  const VkBuffer buffers[] = {gpu->addresses().get(), gpu->light_info().get(), gpu->punctual_lights().get(), gpu->env_texels().get()};
  const uint64_t blas_builds = vk::AccelerationStructure::blas_builds_so_far(), builds = vk::AccelerationStructure::builds_so_far();
  const uint64_t rebuilds = vk::AccelerationStructure::tlas_rebuilds_so_far();
  scene.nodes[n].local = moved(n).of(n);
  scene.update_world();
  gpu->update(scene);
  EXPECT_EQ(vk::AccelerationStructure::blas_builds_so_far(), blas_builds) << "a rigid motion rebuilt a BLAS";
  EXPECT_EQ(vk::AccelerationStructure::tlas_rebuilds_so_far(), rebuilds + 1);
  EXPECT_EQ(vk::AccelerationStructure::builds_so_far(), builds + 1);
  EXPECT_EQ(gpu->tlas(), tlas);
  const VkBuffer after[] = {gpu->addresses().get(), gpu->light_info().get(), gpu->punctual_lights().get(), gpu->env_texels().get()};
  for (int i = 0; i < 4; ++i) EXPECT_EQ(after[i], buffers[i]) << i;
  EXPECT_EQ(gpu->version(), 1u);

  // The Renderer sees the new version and restarts; the camera it renders from is its own.
  if (n == kCam) r.set_camera(gpu->camera());
  r.render(kFrames);
  EXPECT_EQ(r.stats().frames, kFrames) << "the Renderer did not restart its accumulation";
  FrameImage updated = r.resolve();

  auto fresh_gpu = upload(ctx(), fresh);
  EXPECT_TRUE(same_bits(gpu->camera().position, fresh_gpu->camera().position) && same_bits(gpu->camera().forward, fresh_gpu->camera().forward));
  EXPECT_EQ(gpu->emitter_count(), fresh_gpu->emitter_count());
  EXPECT_EQ(gpu->emitted_power(), fresh_gpu->emitted_power());
  FrameImage loaded = render(ctx(), fresh_gpu);
  EXPECT_GT(differing_values(before, loaded), 0u) << "moving " << kNodeNames[n] << " should change the image";
  EXPECT_EQ(differing_values(updated, loaded), 0u) << "moved " << kNodeNames[n] << " by update";
}

INSTANTIATE_TEST_SUITE_P(Nodes, SceneUpdate, ::testing::Values(kPanel, kGroup, kBulb, kLamp, kCam),
                         [](const auto& info) { return std::string(kNodeNames[info.param]); });

class SceneUpdateDevice : public GpuTest {};

TEST_F(SceneUpdateDevice, RebuildsNoBlas) {
  Scene scene = load_room(RoomPose{}, "room_blas");
  const uint64_t before_upload = vk::AccelerationStructure::blas_builds_so_far();
  auto gpu = std::make_shared<GpuScene>(ctx(), scene);
  const uint64_t uploaded = vk::AccelerationStructure::blas_builds_so_far();
  ASSERT_EQ(uploaded - before_upload, gpu->build_stats().blas_count);
  ASSERT_GT(gpu->build_stats().blas_count, 0u);
  const uint64_t rebuilds = vk::AccelerationStructure::tlas_rebuilds_so_far();
  for (int step = 1; step <= 3; ++step) {
    scene.nodes[kGroup].local.translation.x -= 0.25f;
    scene.nodes[kLamp].local.translation.z += 0.1f;
    scene.update_world();
    gpu->update(scene);
  }
  EXPECT_EQ(vk::AccelerationStructure::blas_builds_so_far(), uploaded);
  EXPECT_EQ(vk::AccelerationStructure::tlas_rebuilds_so_far(), rebuilds + 3);
  EXPECT_EQ(gpu->version(), 3u);
}

// The flatten lever bakes instances into world space: moving one is refused, naming it, and
// leaves the GpuScene as it was; what flattening did not bake (a light) still moves.
TEST_F(SceneUpdateDevice, FlattenedInstanceThatMovesIsRefused) {
  BvhPrepOptions flat;
  flat.flatten = true;
  Scene scene = load_room(RoomPose{}, "room_flat_base", flat);
  auto gpu = std::make_shared<GpuScene>(ctx(), scene);
  ASSERT_GT(gpu->build_stats().prep.instances_flattened, 0u);
  const NodeTransform rest = scene.nodes[kPanel].local;
  scene.nodes[kPanel].local = moved(kPanel).of(kPanel);
  scene.update_world();
  try {
    gpu->update(scene);
    ADD_FAILURE() << "a baked instance moved without an error";
  } catch (const std::logic_error& e) {
    std::string m = e.what();
    EXPECT_NE(m.find("node 'panel'"), std::string::npos) << m;
    EXPECT_NE(m.find("flatten"), std::string::npos) << m;
  }
  EXPECT_EQ(gpu->version(), 0u);

  scene.nodes[kPanel].local = rest;
  scene.nodes[kBulb].local = moved(kBulb).of(kBulb);
  scene.update_world();
  gpu->update(scene);
  EXPECT_EQ(gpu->version(), 1u);
  FrameImage updated = render(ctx(), gpu);
  FrameImage loaded = render(ctx(), upload(ctx(), load_room(moved(kBulb), "room_flat_bulb", flat)));
  EXPECT_EQ(differing_values(updated, loaded), 0u);
}

TEST_F(SceneUpdateDevice, AnotherSceneIsRefused) {
  Scene scene = load_room(RoomPose{}, "room_refuse");
  auto gpu = std::make_shared<GpuScene>(ctx(), scene);
  Scene other = load_scene("builtin:cornell");
  EXPECT_THROW(gpu->update(other), std::logic_error);
  Scene fewer = scene;
  fewer.instances.pop_back();
  EXPECT_THROW(gpu->update(fewer), std::logic_error);
  Scene dark = scene;
  dark.punctual_lights.clear();
  dark.light_sources.clear();
  EXPECT_THROW(gpu->update(dark), std::logic_error);
  EXPECT_EQ(gpu->version(), 0u);
}

// A scene built in memory moves by its instances' transforms alone.
TEST_F(SceneUpdateDevice, SceneWithoutNodesMovesByItsInstances) {
  Scene scene = triangles_in_memory();
  auto gpu = std::make_shared<GpuScene>(ctx(), scene);
  FrameImage before = render(ctx(), gpu);
  scene.instances[1].transform = glm::translate(glm::mat4(1.0f), glm::vec3(0.8f, 1.5f, 0.3f));  // the lamp
  scene.instances[2].transform = glm::translate(glm::mat4(1.0f), glm::vec3(-0.6f, 0.4f, 0.5f));
  scene.update_world();
  gpu->update(scene);
  FrameImage updated = render(ctx(), gpu);
  FrameImage loaded = render(ctx(), upload(ctx(), scene));
  EXPECT_GT(differing_values(before, loaded), 0u);
  EXPECT_EQ(differing_values(updated, loaded), 0u);
}

}  // namespace
}  // namespace rfpt::test
