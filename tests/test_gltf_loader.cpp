// glTF loader tests (CPU only): small files generated in code by gltf_test_writer.h, loaded with
// rfpt::load_scene, and every field the renderer relies on checked; plus the built-in scenes and
// bad inputs, each of which must be one InputError line naming the file and the cause.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "gltf_test_writer.h"
#include "scene/scene.h"
#include "test_support.h"
#include "util/errors.h"

using namespace rfpt;
using namespace rfpt::test;

namespace {

constexpr float kEps = 1e-5f;
// sin(45°) = cos(45°), the components of a 90° rotation quaternion, as JSON text.
const std::string kS45 = "0.70710678118654752";

#define EXPECT_VEC_NEAR(a, b, eps)                                                            \
  do {                                                                                        \
    glm::vec3 a_ = glm::vec3(a), b_ = glm::vec3(b);                                           \
    EXPECT_NEAR(a_.x, b_.x, eps) << #a " vs " #b;                                             \
    EXPECT_NEAR(a_.y, b_.y, eps) << #a " vs " #b;                                             \
    EXPECT_NEAR(a_.z, b_.z, eps) << #a " vs " #b;                                             \
  } while (0)

#define EXPECT_VEC4_NEAR(a, b, eps)                                                           \
  do {                                                                                        \
    glm::vec4 a_ = (a), b_ = (b);                                                             \
    for (int k_ = 0; k_ < 4; ++k_) EXPECT_NEAR(a_[k_], b_[k_], eps) << #a " vs " #b "[" << k_ << "]"; \
  } while (0)

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// Loads a file that must be rejected; checks the InputError is one line that starts with the path
// and contains every cause fragment. Returns the message.
std::string expect_input_error(const std::string& path, std::initializer_list<const char*> causes, const LoadOptions& o = {}) {
  try {
    load_scene(path, o);
  } catch (const InputError& e) {
    std::string m = e.what();
    EXPECT_EQ(m.rfind(path, 0), 0u) << "message does not start with the path: " << m;
    EXPECT_FALSE(contains(m, "\n")) << "message is not one line: " << m;
    EXPECT_GT(m.size(), path.size() + 6) << "message names no cause: " << m;
    for (const char* c : causes) EXPECT_TRUE(contains(m, c)) << "'" << c << "' missing from: " << m;
    return m;
  } catch (const std::exception& e) {
    ADD_FAILURE() << path << ": expected InputError, got another exception: " << e.what();
    return "";
  }
  ADD_FAILURE() << path << ": loaded without an error";
  return "";
}

// Object-space positions of a primitive's triangles.
using Tri = std::array<glm::vec3, 3>;
std::vector<Tri> triangles(const Scene& s, const Primitive& p) {
  std::vector<Tri> out;
  for (uint32_t i = 0; i + 2 < p.index_count; i += 3) {
    Tri t;
    for (int k = 0; k < 3; ++k) {
      uint32_t idx = s.indices[p.first_index + i + k];
      EXPECT_LT(idx, p.vertex_count);
      t[k] = glm::vec3(s.vertices[p.vertex_offset + idx].position_u);
    }
    out.push_back(t);
  }
  return out;
}
// Same triangle with the same winding (any starting vertex).
bool same_triangle(const Tri& a, const Tri& b) {
  for (int r = 0; r < 3; ++r) {
    bool eq = true;
    for (int k = 0; k < 3; ++k) eq = eq && glm::length(a[k] - b[(k + r) % 3]) < kEps;
    if (eq) return true;
  }
  return false;
}
void expect_triangles(const std::vector<Tri>& got, const std::vector<Tri>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < want.size(); ++i)
    EXPECT_TRUE(same_triangle(got[i], want[i])) << "triangle " << i << " differs (vertices or winding)";
}

const gpu::Vertex& vertex(const Scene& s, const Primitive& p, uint32_t i) { return s.vertices[p.vertex_offset + i]; }

// A unit right triangle in z = 0 with +z normals: the smallest valid mesh.
int unit_triangle_mesh(GltfWriter& w, const std::string& name = "tri", int material = -1) {
  int pos = w.vec3s({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
  int nrm = w.vec3s({{0, 0, 1}, {0, 0, 1}, {0, 0, 1}});
  return w.mesh(primitive({{"POSITION", pos}, {"NORMAL", nrm}}, -1, material), name);
}

std::vector<uint8_t> tiny_png() { return png_bytes(1, 1, 4, {128, 128, 255, 255}); }

// ---------------------------------------------------------------------------------------------
// Node hierarchy and instancing

TEST(GltfLoader, NodeTransformsComposeParentTimesChild) {
  GltfWriter w;
  int mesh = unit_triangle_mesh(w);
  // Parent: T(1,2,3) · R(90° about +z) · S(2); child: a matrix scaling x by 3 then moving by +x.
  w.node("{\"name\":\"parent\",\"translation\":[1,2,3],\"rotation\":[0,0," + kS45 + "," + kS45 +
         "],\"scale\":[2,2,2],\"children\":[1]}");
  w.node("{\"name\":\"child\",\"mesh\":" + std::to_string(mesh) + ",\"matrix\":[3,0,0,0, 0,1,0,0, 0,0,1,0, 1,0,0,1]}");
  w.node("{\"name\":\"second\",\"mesh\":" + std::to_string(mesh) + ",\"translation\":[10,0,0]}");
  w.root(0);
  w.root(2);
  std::string path = w.write_gltf("hierarchy");
  Scene s = load_scene(path);
  EXPECT_EQ(s.source, path);

  ASSERT_EQ(s.instances.size(), 2u);
  // world = parent · child: linear part R·S·diag(3,1,1), translation T + R·S·(1,0,0).
  const glm::mat4 want(glm::vec4(0, 6, 0, 0), glm::vec4(-2, 0, 0, 0), glm::vec4(0, 0, 2, 0), glm::vec4(1, 4, 3, 1));
  for (int c = 0; c < 4; ++c) EXPECT_VEC4_NEAR(s.instances[0].transform[c], want[c], 1e-5f);
  const glm::mat4 second = s.instances[1].transform;
  EXPECT_VEC4_NEAR(second[3], glm::vec4(10, 0, 0, 1), kEps);
  for (int c = 0; c < 3; ++c) EXPECT_VEC4_NEAR(second[c], glm::mat4(1.0f)[c], kEps);

  // The mesh is stored once, in object space, and instanced twice.
  ASSERT_EQ(s.meshes.size(), 1u);
  EXPECT_EQ(s.instances[0].mesh, 0u);
  EXPECT_EQ(s.instances[1].mesh, 0u);
  EXPECT_EQ(s.meshes[0].name, "tri");
  EXPECT_EQ(s.vertices.size(), 3u);
  EXPECT_EQ(s.triangle_count(), 2u);
  EXPECT_VEC_NEAR(s.vertices[1].position_u, glm::vec3(1, 0, 0), kEps);

  // World bounds over both instances: (0,0,0)→(1,4,3), (1,0,0)→(1,10,3), (0,1,0)→(-1,4,3);
  // the second instance spans (10..11, 0..1, 0).
  EXPECT_VEC_NEAR(s.bounds_min, glm::vec3(-1, 0, 0), 1e-5f);
  EXPECT_VEC_NEAR(s.bounds_max, glm::vec3(11, 10, 3), 1e-5f);
}

TEST(GltfLoader, ScenesWithoutSceneListUseAllRootNodes) {
  GltfWriter w;
  int mesh = unit_triangle_mesh(w);
  w.node("{\"children\":[1]}");
  w.node("{\"mesh\":" + std::to_string(mesh) + ",\"translation\":[0,0,-1]}");
  w.node("{\"mesh\":" + std::to_string(mesh) + ",\"translation\":[0,0,4]}");
  // no "scenes": nodes 0 and 2 are roots, node 1 is only reached through node 0
  Scene s = load_scene(w.write_gltf("no_scene_list"));
  ASSERT_EQ(s.instances.size(), 2u);
  EXPECT_NEAR(s.instances[0].transform[3].z, -1.0f, kEps);
  EXPECT_NEAR(s.instances[1].transform[3].z, 4.0f, kEps);
}

TEST(GltfLoader, SameSceneFromExternalBinDataUriAndGlb) {
  GltfWriter w;
  int pos = w.vec3s({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}});
  int uv = w.vec2s({{0, 1}, {1, 1}, {1, 0}, {0, 0}});
  int idx = w.indices({0, 1, 2, 0, 2, 3}, kUShort);
  int mesh = w.mesh(primitive({{"POSITION", pos}, {"TEXCOORD_0", uv}}, idx), "quad");
  w.root(w.node("{\"mesh\":" + std::to_string(mesh) + ",\"translation\":[0,0,-2]}"));
  std::vector<std::string> paths = {w.write_gltf("container_bin"), w.write_embedded("container_uri"), w.write_glb("container_glb")};
  LoadOptions unlit;  // no default environment, whose warning this test does not count
  unlit.environment.file = "none";
  Scene ref = load_scene(paths[0], unlit);
  ASSERT_EQ(ref.vertices.size(), 6u);  // no normals: flat, three vertices per triangle
  for (auto& path : paths) {
    SCOPED_TRACE(path);
    Scene s = load_scene(path, unlit);
    ASSERT_EQ(s.vertices.size(), ref.vertices.size());
    ASSERT_EQ(s.indices, ref.indices);
    for (size_t i = 0; i < s.vertices.size(); ++i) {
      EXPECT_VEC4_NEAR(s.vertices[i].position_u, ref.vertices[i].position_u, 0.0f);
      EXPECT_VEC4_NEAR(s.vertices[i].normal_v, ref.vertices[i].normal_v, 0.0f);
    }
    ASSERT_EQ(s.instances.size(), 1u);
    EXPECT_NEAR(s.instances[0].transform[3].z, -2.0f, kEps);
    EXPECT_TRUE(s.warnings.empty()) << s.warnings.front();
  }
}

// ---------------------------------------------------------------------------------------------
// Geometry

TEST(GltfLoader, IndexedUByteUShortUIntAndNonIndexed) {
  GltfWriter w;
  int pos = w.vec3s({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}});
  int nrm = w.vec3s({{0, 0, 1}, {0, 0, 1}, {0, 0, 1}, {0, 0, 1}});
  int i8 = w.indices({0, 1, 2, 0, 2, 3}, kUByte);
  int i16 = w.indices({1, 2, 3}, kUShort);
  int i32 = w.indices({3, 0, 1}, kUInt);
  int pos3 = w.vec3s({{0, 0, 1}, {2, 0, 1}, {0, 2, 1}});
  int nrm3 = w.vec3s({{0, 0, 1}, {0, 0, 1}, {0, 0, 1}});
  int mesh = w.mesh({primitive({{"POSITION", pos}, {"NORMAL", nrm}}, i8), primitive({{"POSITION", pos}, {"NORMAL", nrm}}, i16),
                     primitive({{"POSITION", pos}, {"NORMAL", nrm}}, i32), primitive({{"POSITION", pos3}, {"NORMAL", nrm3}})},
                    "indexed");
  w.root(w.node("{\"mesh\":" + std::to_string(mesh) + "}"));
  Scene s = load_scene(w.write_glb("indices"));

  ASSERT_EQ(s.meshes.size(), 1u);
  const auto& prims = s.meshes[0].primitives;
  ASSERT_EQ(prims.size(), 4u);
  const std::vector<std::vector<uint32_t>> want = {{0, 1, 2, 0, 2, 3}, {1, 2, 3}, {3, 0, 1}, {0, 1, 2}};
  const std::vector<uint32_t> want_vertices = {4, 4, 4, 3};
  uint32_t vertex_offset = 0, first_index = 0;
  for (size_t p = 0; p < prims.size(); ++p) {
    SCOPED_TRACE("primitive " + std::to_string(p));
    EXPECT_EQ(prims[p].index_count, want[p].size());
    EXPECT_EQ(prims[p].vertex_count, want_vertices[p]);
    EXPECT_EQ(prims[p].vertex_offset, vertex_offset);
    EXPECT_EQ(prims[p].first_index, first_index);
    std::vector<uint32_t> got(s.indices.begin() + prims[p].first_index, s.indices.begin() + prims[p].first_index + prims[p].index_count);
    EXPECT_EQ(got, want[p]);
    vertex_offset += prims[p].vertex_count;
    first_index += prims[p].index_count;
  }
  EXPECT_EQ(s.vertices.size(), 15u);
  EXPECT_EQ(s.indices.size(), 15u);
  EXPECT_EQ(s.triangle_count(), 5u);
  EXPECT_VEC_NEAR(vertex(s, prims[3], 1).position_u, glm::vec3(2, 0, 1), kEps);
  EXPECT_VEC_NEAR(vertex(s, prims[1], 3).position_u, glm::vec3(0, 1, 0), kEps);
}

// Sparse accessors (glTF 2.0, 3.6.2.4): the base data, or zeros where the accessor has no
// bufferView, with the listed elements replaced.
TEST(GltfLoader, SparseAccessorsReplaceTheirElements) {
  GltfWriter w;
  std::vector<glm::vec3> base = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  int base_view = w.view(base);
  std::vector<uint16_t> which = {1, 3};
  std::vector<glm::vec3> values = {{2, 0, 0}, {0, 3, 0}};
  int iv = w.view(which), vv = w.view(values);
  std::string sparse = R"(,"sparse":{"count":2,"indices":{"bufferView":)" + std::to_string(iv) +
                       R"(,"componentType":5123},"values":{"bufferView":)" + std::to_string(vv) + "}}";
  int pos = w.accessor(base_view, kFloat, 4, "VEC3", false, 0, R"(,"min":[0,0,0],"max":[2,3,0])" + sparse);
  // No bufferView: zeros, then the same two elements. Written by hand (accessor() always names one).
  w.accessors.push_back(R"({"componentType":5126,"count":4,"type":"VEC3","min":[0,0,0],"max":[2,3,0])" + sparse + "}");
  int pos_zero = int(w.accessors.size()) - 1;
  int idx = w.indices({0, 1, 2, 0, 2, 3});
  int nrm = w.vec3s({{0, 0, 1}, {0, 0, 1}, {0, 0, 1}, {0, 0, 1}});  // with normals the vertices stay as they are
  int mesh = w.mesh({primitive({{"POSITION", pos}, {"NORMAL", nrm}}, idx), primitive({{"POSITION", pos_zero}, {"NORMAL", nrm}}, idx)}, "sparse");
  w.root(w.node("{\"mesh\":" + std::to_string(mesh) + "}"));
  Scene s = load_scene(w.write_gltf("sparse"));
  ASSERT_EQ(s.meshes.size(), 1u);
  const auto& prims = s.meshes[0].primitives;
  ASSERT_EQ(prims.size(), 2u);
  const std::vector<glm::vec3> want[2] = {{{0, 0, 0}, {2, 0, 0}, {1, 1, 0}, {0, 3, 0}}, {{0, 0, 0}, {2, 0, 0}, {0, 0, 0}, {0, 3, 0}}};
  for (int p = 0; p < 2; ++p)
    for (uint32_t k = 0; k < 4; ++k) {
      SCOPED_TRACE("primitive " + std::to_string(p) + " vertex " + std::to_string(k));
      EXPECT_VEC_NEAR(vertex(s, prims[p], k).position_u, want[p][k], kEps);
    }
}

TEST(GltfLoader, TriangleStripAndFanAreTriangulated) {
  GltfWriter w;
  // Strip zig-zag, counter-clockwise seen from +z; no normals, so every triangle gets a flat one.
  int strip = w.vec3s({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0, 2, 0}});
  int fan = w.vec3s({{0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}, {-1, 1, 1}});
  int quad = w.vec3s({{0, 0, 2}, {1, 0, 2}, {1, 1, 2}, {0, 1, 2}});
  int strip_idx = w.indices({0, 1, 3, 2}, kUShort);  // indexed strip over a quad
  int mesh = w.mesh({primitive({{"POSITION", strip}}, -1, -1, kStrip), primitive({{"POSITION", fan}}, -1, -1, kFan),
                     primitive({{"POSITION", quad}}, strip_idx, -1, kStrip)},
                    "strips");
  w.root(w.node("{\"mesh\":" + std::to_string(mesh) + "}"));
  Scene s = load_scene(w.write_gltf("strip_fan"));

  const auto& prims = s.meshes.at(0).primitives;
  ASSERT_EQ(prims.size(), 3u);
  using V = glm::vec3;
  expect_triangles(triangles(s, prims[0]), {{V(0, 0, 0), V(1, 0, 0), V(0, 1, 0)},
                                            {V(0, 1, 0), V(1, 0, 0), V(1, 1, 0)},
                                            {V(0, 1, 0), V(1, 1, 0), V(0, 2, 0)}});
  expect_triangles(triangles(s, prims[1]), {{V(0, 0, 1), V(1, 0, 1), V(1, 1, 1)},
                                            {V(0, 0, 1), V(1, 1, 1), V(0, 1, 1)},
                                            {V(0, 0, 1), V(0, 1, 1), V(-1, 1, 1)}});
  expect_triangles(triangles(s, prims[2]), {{V(0, 0, 2), V(1, 0, 2), V(0, 1, 2)}, {V(0, 1, 2), V(1, 0, 2), V(1, 1, 2)}});
  // Consistent winding: every flat normal faces +z.
  for (auto& p : prims)
    for (uint32_t i = 0; i < p.vertex_count; ++i) EXPECT_VEC_NEAR(vertex(s, p, i).normal_v, V(0, 0, 1), kEps);
  EXPECT_EQ(s.triangle_count(), 8u);
}

TEST(GltfLoader, PointsAndLinesAreSkippedWithWarning) {
  GltfWriter w;
  int pos = w.vec3s({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
  int mesh = w.mesh({primitive({{"POSITION", pos}}, -1, -1, kPoints), primitive({{"POSITION", pos}}, -1, -1, kLines),
                     primitive({{"POSITION", pos}}, -1, -1, kTriangles)},
                    "mixed");
  w.root(w.node("{\"mesh\":" + std::to_string(mesh) + "}"));
  std::string path = w.write_gltf("points_lines");
  LoadOptions unlit;  // no default environment, whose warning this test does not count
  unlit.environment.file = "none";
  Scene s = load_scene(path, unlit);
  ASSERT_EQ(s.meshes.at(0).primitives.size(), 1u);
  EXPECT_EQ(s.triangle_count(), 1u);
  ASSERT_EQ(s.warnings.size(), 2u);
  EXPECT_EQ(s.warnings[0].rfind(path, 0), 0u) << s.warnings[0];
  EXPECT_TRUE(contains(s.warnings[0], "mesh 'mixed' primitive 0")) << s.warnings[0];
  EXPECT_TRUE(contains(s.warnings[0], "mode 0")) << s.warnings[0];
  EXPECT_TRUE(contains(s.warnings[1], "mesh 'mixed' primitive 1")) << s.warnings[1];
  EXPECT_TRUE(contains(s.warnings[1], "mode 1")) << s.warnings[1];
}

TEST(GltfLoader, FileNormalsAreUsedAndNormalised) {
  GltfWriter w;
  int pos = w.vec3s({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}});
  int nrm = w.vec3s({{0, 0, 2}, {0, 3, 0}, {-4, 0, 0}, {1, 1, 1}});
  int idx = w.indices({0, 1, 2, 0, 2, 3});
  w.root(w.node("{\"mesh\":" + std::to_string(w.mesh(primitive({{"POSITION", pos}, {"NORMAL", nrm}}, idx))) + "}"));
  Scene s = load_scene(w.write_gltf("normals"));
  const auto& p = s.meshes.at(0).primitives.at(0);
  EXPECT_EQ(p.vertex_count, 4u);  // shared vertices stay shared
  EXPECT_VEC_NEAR(vertex(s, p, 0).normal_v, glm::vec3(0, 0, 1), kEps);
  EXPECT_VEC_NEAR(vertex(s, p, 1).normal_v, glm::vec3(0, 1, 0), kEps);
  EXPECT_VEC_NEAR(vertex(s, p, 2).normal_v, glm::vec3(-1, 0, 0), kEps);
  EXPECT_VEC_NEAR(vertex(s, p, 3).normal_v, glm::normalize(glm::vec3(1, 1, 1)), kEps);
  EXPECT_EQ(s.meshes[0].name, "#0");  // unnamed mesh
}

TEST(GltfLoader, MissingNormalsGiveFlatNormals) {
  GltfWriter w;
  // Two triangles sharing vertex 0 but facing +z and +x: shared vertices must be split.
  int pos = w.vec3s({{0, 0, 0}, {2, 0, 0}, {0, 2, 0}, {0, 0, 2}});
  int uv = w.vec2s({{0.1f, 0.2f}, {0.3f, 0.4f}, {0.5f, 0.6f}, {0.7f, 0.8f}});
  int idx = w.indices({0, 1, 2, 0, 2, 3}, kUByte);
  w.root(w.node("{\"mesh\":" + std::to_string(w.mesh(primitive({{"POSITION", pos}, {"TEXCOORD_0", uv}}, idx))) + "}"));
  Scene s = load_scene(w.write_gltf("flat_normals"));
  const auto& p = s.meshes.at(0).primitives.at(0);
  ASSERT_EQ(p.vertex_count, 6u);
  ASSERT_EQ(p.index_count, 6u);
  for (uint32_t i = 0; i < 6; ++i) EXPECT_EQ(s.indices[p.first_index + i], i);
  const glm::vec3 want_pos[6] = {{0, 0, 0}, {2, 0, 0}, {0, 2, 0}, {0, 0, 0}, {0, 2, 0}, {0, 0, 2}};
  const glm::vec2 want_uv[6] = {{0.1f, 0.2f}, {0.3f, 0.4f}, {0.5f, 0.6f}, {0.1f, 0.2f}, {0.5f, 0.6f}, {0.7f, 0.8f}};
  for (uint32_t i = 0; i < 6; ++i) {
    SCOPED_TRACE("vertex " + std::to_string(i));
    const auto& v = vertex(s, p, i);
    EXPECT_VEC_NEAR(v.position_u, want_pos[i], kEps);
    EXPECT_NEAR(v.position_u.w, want_uv[i].x, kEps);
    EXPECT_NEAR(v.normal_v.w, want_uv[i].y, kEps);
    // normalize(cross(b - a, c - a)), counter-clockwise winding
    EXPECT_VEC_NEAR(v.normal_v, i < 3 ? glm::vec3(0, 0, 1) : glm::vec3(1, 0, 0), kEps);
  }
}

TEST(GltfLoader, TexcoordsFloatAndNormalizedUShort) {
  GltfWriter w;
  int pos = w.vec3s({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
  int nrm = w.vec3s({{0, 0, 1}, {0, 0, 1}, {0, 0, 1}});
  int uvf = w.vec2s({{0.25f, 0.75f}, {1.5f, -0.5f}, {0, 1}});
  std::vector<uint16_t> u16 = {0, 65535, 65535, 0, 16384, 49151};
  int uvs = w.accessor(w.view(u16), kUShort, 3, "VEC2", /*normalized=*/true);
  int mesh = w.mesh({primitive({{"POSITION", pos}, {"NORMAL", nrm}, {"TEXCOORD_0", uvf}}),
                     primitive({{"POSITION", pos}, {"NORMAL", nrm}, {"TEXCOORD_0", uvs}})});
  w.root(w.node("{\"mesh\":" + std::to_string(mesh) + "}"));
  Scene s = load_scene(w.write_embedded("texcoords"));
  const auto& prims = s.meshes.at(0).primitives;
  ASSERT_EQ(prims.size(), 2u);
  const glm::vec2 want_f[3] = {{0.25f, 0.75f}, {1.5f, -0.5f}, {0, 1}};
  const glm::vec2 want_s[3] = {{0, 1}, {1, 0}, {16384 / 65535.0f, 49151 / 65535.0f}};
  for (uint32_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(vertex(s, prims[0], i).position_u.w, want_f[i].x, kEps);
    EXPECT_NEAR(vertex(s, prims[0], i).normal_v.w, want_f[i].y, kEps);
    EXPECT_NEAR(vertex(s, prims[1], i).position_u.w, want_s[i].x, 1e-6f);
    EXPECT_NEAR(vertex(s, prims[1], i).normal_v.w, want_s[i].y, 1e-6f);
  }
}

// A material whose normal texture is a tiny embedded PNG (so tangents matter).
int normal_mapped_material(GltfWriter& w) {
  int img = w.image_data_uri(tiny_png());
  int tex = w.texture("{\"source\":" + std::to_string(img) + "}");
  return w.material("{\"normalTexture\":{\"index\":" + std::to_string(tex) + "}}");
}

TEST(GltfLoader, TangentsFromFileAreKept) {
  GltfWriter w;
  int mat = normal_mapped_material(w);
  int pos = w.vec3s({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
  int nrm = w.vec3s({{0, 0, 1}, {0, 0, 1}, {0, 0, 1}});
  int uv = w.vec2s({{0, 0}, {1, 0}, {0, 1}});
  int tan = w.vec4s({{0, 1, 0, -1}, {0, 1, 0, -1}, {0, 1, 0, -1}});
  int mesh = w.mesh({primitive({{"POSITION", pos}, {"NORMAL", nrm}, {"TEXCOORD_0", uv}, {"TANGENT", tan}}, -1, mat),
                     primitive({{"POSITION", pos}, {"NORMAL", nrm}, {"TEXCOORD_0", uv}})});  // no normal map: no tangents
  w.root(w.node("{\"mesh\":" + std::to_string(mesh) + "}"));
  Scene s = load_scene(w.write_gltf("tangents_file"));
  const auto& prims = s.meshes.at(0).primitives;
  ASSERT_EQ(prims.size(), 2u);
  for (uint32_t i = 0; i < 3; ++i) {
    EXPECT_VEC4_NEAR(vertex(s, prims[0], i).tangent, glm::vec4(0, 1, 0, -1), kEps);
    EXPECT_VEC4_NEAR(vertex(s, prims[1], i).tangent, glm::vec4(0), 0.0f);  // w = 0: nothing to derive
  }
}

TEST(GltfLoader, TangentsDerivedFromTexcoordsForNormalMaps) {
  // glTF: texcoord (0,0) is the image's top-left, normal-map +X is +u and +Y is "up" in the image
  // (towards smaller v), and bitangent = cross(normal, tangent.xyz) * tangent.w.
  GltfWriter w;
  int mat = normal_mapped_material(w);
  int pos = w.vec3s({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}});
  int nrm = w.vec3s({{0, 0, 1}, {0, 0, 1}, {0, 0, 1}, {0, 0, 1}});
  int idx = w.indices({0, 1, 2, 0, 2, 3}, kUShort);
  struct Case {
    const char* what;
    std::vector<glm::vec2> uv;
    glm::vec4 tangent;
  };
  const std::vector<Case> cases = {
      // texture shown upright: u to the right (+x), v down the image (-y) → tangent +x, w = +1
      {"upright", {{0, 1}, {1, 1}, {1, 0}, {0, 0}}, {1, 0, 0, 1}},
      // u along +y, v along +x → tangent +y; image up (-v) is -x = cross(+z, +y) → w = +1
      {"rotated", {{0, 0}, {0, 1}, {1, 1}, {1, 0}}, {0, 1, 0, 1}},
      // mirrored vertically (v along +y) → tangent +x, w = -1
      {"mirrored", {{0, 0}, {1, 0}, {1, 1}, {0, 1}}, {1, 0, 0, -1}},
      // u along -x, v along -y → tangent -x; image up is +y = -cross(+z, -x) → w = -1
      {"flipped_u", {{1, 1}, {0, 1}, {0, 0}, {1, 0}}, {-1, 0, 0, -1}},
  };
  std::vector<std::string> prims;
  for (auto& c : cases) prims.push_back(primitive({{"POSITION", pos}, {"NORMAL", nrm}, {"TEXCOORD_0", w.vec2s(c.uv)}}, idx, mat));
  // The same quad without normals: flat normals first, then tangents.
  prims.push_back(primitive({{"POSITION", pos}, {"TEXCOORD_0", w.vec2s(cases[0].uv)}}, idx, mat));
  w.root(w.node("{\"mesh\":" + std::to_string(w.mesh(prims)) + "}"));
  Scene s = load_scene(w.write_gltf("tangents_derived"));
  const auto& got = s.meshes.at(0).primitives;
  ASSERT_EQ(got.size(), cases.size() + 1);
  for (size_t c = 0; c <= cases.size(); ++c) {
    const Case& want = cases[c == cases.size() ? 0 : c];
    SCOPED_TRACE(c == cases.size() ? std::string("flat upright") : std::string(want.what));
    for (uint32_t i = 0; i < got[c].vertex_count; ++i) {
      const auto& v = vertex(s, got[c], i);
      EXPECT_NEAR(glm::length(glm::vec3(v.tangent)), 1.0f, 1e-5f);
      EXPECT_NEAR(glm::dot(glm::vec3(v.tangent), glm::vec3(v.normal_v)), 0.0f, 1e-5f);
      EXPECT_VEC4_NEAR(v.tangent, want.tangent, 1e-5f);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Materials and textures

TEST(GltfLoader, MaterialFactorsAndExtensions) {
  GltfWriter w;
  w.extensions_used = {"KHR_materials_emissive_strength", "KHR_materials_specular"};
  w.material(R"({"name":"full","pbrMetallicRoughness":{"baseColorFactor":[0.1,0.2,0.3,0.4],"metallicFactor":0.25,
    "roughnessFactor":0.75},"emissiveFactor":[0.5,0.25,1.0],"alphaMode":"MASK","alphaCutoff":0.3,"doubleSided":true,
    "extensions":{"KHR_materials_emissive_strength":{"emissiveStrength":4.0},
                  "KHR_materials_specular":{"specularFactor":0.3,"specularColorFactor":[0.9,0.8,0.7]}}})");
  w.material(R"({"name":"mask_default","alphaMode":"MASK"})");
  w.material(R"({"extensions":{"KHR_materials_specular":{"specularColorFactor":[0.5,0.6,0.7]}}})");
  w.material(R"({"extensions":{"KHR_materials_specular":{"specularFactor":0.2}},"emissiveFactor":[1,2,3]})");
  w.material(R"({"name":"blend","alphaMode":"BLEND"})");
  int pos = w.vec3s({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
  int mesh = w.mesh({primitive({{"POSITION", pos}}, -1, 0), primitive({{"POSITION", pos}})});  // second: no material
  w.root(w.node("{\"mesh\":" + std::to_string(mesh) + "}"));
  std::string path = w.write_gltf("materials");
  Scene s = load_scene(path);

  ASSERT_EQ(s.materials.size(), 6u);  // five from the file plus the default
  const gpu::Material& m = s.materials[0];
  EXPECT_VEC4_NEAR(m.base_color, glm::vec4(0.1f, 0.2f, 0.3f, 0.4f), kEps);
  EXPECT_NEAR(m.metallic, 0.25f, kEps);
  EXPECT_NEAR(m.roughness, 0.75f, kEps);
  EXPECT_VEC_NEAR(m.emission, glm::vec3(2.0f, 1.0f, 4.0f), kEps);  // emissiveFactor * emissiveStrength
  EXPECT_VEC4_NEAR(m.specular, glm::vec4(0.9f, 0.8f, 0.7f, 0.3f), kEps);
  EXPECT_EQ(m.alpha_mode, RFPT_ALPHA_MASK);
  EXPECT_NEAR(m.alpha_cutoff, 0.3f, kEps);
  EXPECT_EQ(m.double_sided, 1u);
  EXPECT_EQ(m.base_color_tex, RFPT_NO_TEXTURE);
  EXPECT_EQ(m.metallic_roughness_tex, RFPT_NO_TEXTURE);
  EXPECT_EQ(m.normal_tex, RFPT_NO_TEXTURE);
  EXPECT_EQ(m.emissive_tex, RFPT_NO_TEXTURE);

  const gpu::Material& d = s.materials[1];  // glTF defaults
  EXPECT_VEC4_NEAR(d.base_color, glm::vec4(1), kEps);
  EXPECT_NEAR(d.metallic, 1.0f, kEps);
  EXPECT_NEAR(d.roughness, 1.0f, kEps);
  EXPECT_VEC_NEAR(d.emission, glm::vec3(0), kEps);
  EXPECT_VEC4_NEAR(d.specular, glm::vec4(1), kEps);
  EXPECT_EQ(d.alpha_mode, RFPT_ALPHA_MASK);
  EXPECT_NEAR(d.alpha_cutoff, 0.5f, kEps);
  EXPECT_EQ(d.double_sided, 0u);
  EXPECT_NEAR(d.normal_scale, 1.0f, kEps);

  EXPECT_VEC4_NEAR(s.materials[2].specular, glm::vec4(0.5f, 0.6f, 0.7f, 1.0f), kEps);  // specularFactor defaults to 1
  EXPECT_VEC4_NEAR(s.materials[3].specular, glm::vec4(1.0f, 1.0f, 1.0f, 0.2f), kEps);  // specularColorFactor defaults to 1
  EXPECT_VEC_NEAR(s.materials[3].emission, glm::vec3(1, 2, 3), kEps);                  // no strength extension: x1
  EXPECT_EQ(s.materials[4].alpha_mode, RFPT_ALPHA_BLEND);  // stochastic opacity in the shaders
  for (auto& wmsg : s.warnings) EXPECT_FALSE(contains(wmsg, "BLEND")) << wmsg;

  const gpu::Material& def = s.materials[5];  // for primitives without a material
  EXPECT_VEC4_NEAR(def.base_color, glm::vec4(1), kEps);
  EXPECT_EQ(def.alpha_mode, RFPT_ALPHA_OPAQUE);
  const auto& prims = s.meshes.at(0).primitives;
  ASSERT_EQ(prims.size(), 2u);
  EXPECT_EQ(prims[0].material, 0u);
  EXPECT_EQ(prims[1].material, 5u);
}

TEST(GltfLoader, TexturesColourSpacesSamplersAndImages) {
  GltfWriter w;
  // image 0: an external 2x1 RGBA file; image 1: a 1x2 RGB data URI.
  int img0 = w.image_file("textures_external.png", png_bytes(2, 1, 4, {255, 0, 0, 255, 0, 255, 0, 128}));
  int img1 = w.image_data_uri(png_bytes(1, 2, 3, {10, 20, 30, 40, 50, 60}), "inline");
  w.sampler("{\"wrapS\":33071,\"wrapT\":10497}");  // clamp u, repeat v
  int t0 = w.texture("{\"source\":" + std::to_string(img0) + "}");
  int t1 = w.texture("{\"source\":" + std::to_string(img1) + ",\"sampler\":0}");
  int mat = w.material("{\"pbrMetallicRoughness\":{\"baseColorTexture\":{\"index\":" + std::to_string(t0) +
                       "},\"metallicRoughnessTexture\":{\"index\":" + std::to_string(t1) + "}},\"normalTexture\":{\"index\":" +
                       std::to_string(t1) + ",\"scale\":0.6},\"emissiveTexture\":{\"index\":" + std::to_string(t0) +
                       "},\"emissiveFactor\":[1,1,1]}");
  int pos = w.vec3s({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
  int uv = w.vec2s({{0, 0}, {1, 0}, {0, 1}});
  w.root(w.node("{\"mesh\":" + std::to_string(w.mesh(primitive({{"POSITION", pos}, {"TEXCOORD_0", uv}}, -1, mat))) + "}"));
  Scene s = load_scene(w.write_gltf("textures"));

  const gpu::Material& m = s.materials.at(0);
  EXPECT_NEAR(m.normal_scale, 0.6f, kEps);
  auto binding = [&](int slot) {
    EXPECT_GE(slot, 0);
    EXPECT_LT(slot, (int)s.textures.size());
    return slot >= 0 && slot < (int)s.textures.size() ? s.textures[slot] : TextureBinding{9999, false, false, false};
  };
  TextureBinding bc = binding(m.base_color_tex), mr = binding(m.metallic_roughness_tex), nm = binding(m.normal_tex),
                 em = binding(m.emissive_tex);
  EXPECT_EQ(bc.image, 0u);
  EXPECT_TRUE(bc.srgb);  // colour data
  EXPECT_TRUE(bc.repeat_u && bc.repeat_v);  // no sampler: repeat
  EXPECT_EQ(em.image, 0u);
  EXPECT_TRUE(em.srgb);
  EXPECT_EQ(mr.image, 1u);
  EXPECT_FALSE(mr.srgb);  // non-colour data
  EXPECT_FALSE(mr.repeat_u);
  EXPECT_TRUE(mr.repeat_v);
  EXPECT_EQ(nm.image, 1u);
  EXPECT_FALSE(nm.srgb);
  EXPECT_NE(m.base_color_tex, m.metallic_roughness_tex);  // one image, two colour spaces: two bindings

  ASSERT_EQ(s.images.size(), 2u);
  EXPECT_EQ(s.images[0].width, 2u);
  EXPECT_EQ(s.images[0].height, 1u);
  EXPECT_EQ(s.images[0].rgba8, (std::vector<uint8_t>{255, 0, 0, 255, 0, 255, 0, 128}));
  EXPECT_EQ(s.images[0].name, "textures_external.png");
  EXPECT_EQ(s.images[1].width, 1u);
  EXPECT_EQ(s.images[1].height, 2u);
  EXPECT_EQ(s.images[1].rgba8, (std::vector<uint8_t>{10, 20, 30, 255, 40, 50, 60, 255}));  // RGB gets opaque alpha
  EXPECT_EQ(s.images[1].name, "inline");
}

TEST(GltfLoader, ImageInGlbBufferView) {
  GltfWriter w;
  auto png = png_bytes(1, 1, 4, {1, 2, 3, 4});
  int bv = w.view(png);
  int img = w.image("{\"bufferView\":" + std::to_string(bv) + ",\"mimeType\":\"image/png\"}");
  int tex = w.texture("{\"source\":" + std::to_string(img) + "}");
  int mat = w.material("{\"pbrMetallicRoughness\":{\"baseColorTexture\":{\"index\":" + std::to_string(tex) + "}}}");
  int pos = w.vec3s({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
  w.root(w.node("{\"mesh\":" + std::to_string(w.mesh(primitive({{"POSITION", pos}}, -1, mat))) + "}"));
  Scene s = load_scene(w.write_glb("image_in_glb"));
  ASSERT_EQ(s.images.size(), 1u);
  EXPECT_EQ(s.images[0].rgba8, (std::vector<uint8_t>{1, 2, 3, 4}));
  EXPECT_EQ(s.textures.at(s.materials.at(0).base_color_tex).image, 0u);
}

// ---------------------------------------------------------------------------------------------
// Cameras and scale

// Two perspective cameras: cam_a under a moved and scaled parent, and cam_b on node "node_b".
GltfWriter camera_scene() {
  GltfWriter w;
  int mesh = unit_triangle_mesh(w);
  const std::string& s = kS45;
  w.camera(R"({"name":"cam_a","type":"perspective","perspective":{"yfov":0.5,"znear":0.1}})");
  w.camera(R"({"name":"cam_b","type":"perspective","perspective":{"yfov":0.9,"znear":0.1}})");
  w.node("{\"name\":\"rig\",\"translation\":[10,0,0],\"scale\":[2,2,2],\"children\":[1]}");
  w.node("{\"name\":\"node_a\",\"camera\":0,\"translation\":[1,2,3],\"rotation\":[0," + s + ",0," + s + "]}");  // 90° about +y
  w.node("{\"name\":\"node_b\",\"camera\":1,\"translation\":[0,0,5],\"rotation\":[" + s + ",0,0," + s + "]}");  // 90° about +x
  w.node("{\"mesh\":" + std::to_string(mesh) + ",\"translation\":[0,0,-3]}");
  w.root(3);
  w.root(0);
  w.root(2);
  return w;
}

TEST(GltfLoader, FirstCameraNode) {
  Scene s = load_scene(camera_scene().write_gltf("camera_first"));
  EXPECT_TRUE(s.camera_from_file);
  EXPECT_EQ(s.camera.name, "cam_a");
  EXPECT_VEC_NEAR(s.camera.position, glm::vec3(12, 4, 6), 1e-5f);  // (10,0,0) + 2·(1,2,3)
  EXPECT_VEC_NEAR(s.camera.forward, glm::vec3(-1, 0, 0), 1e-5f);  // -z after 90° about +y, unit length
  EXPECT_VEC_NEAR(s.camera.up, glm::vec3(0, 1, 0), 1e-5f);
  EXPECT_NEAR(s.camera.yfov, 0.5f, 1e-6f);
}

TEST(GltfLoader, CameraChosenByName) {
  GltfWriter w = camera_scene();
  std::string path = w.write_gltf("camera_named");
  for (const char* name : {"cam_b", "node_b"}) {  // camera name or node name
    SCOPED_TRACE(name);
    LoadOptions o;
    o.camera_name = name;
    Scene s = load_scene(path, o);
    EXPECT_TRUE(s.camera_from_file);
    EXPECT_EQ(s.camera.name, "cam_b");
    EXPECT_VEC_NEAR(s.camera.position, glm::vec3(0, 0, 5), 1e-5f);
    EXPECT_VEC_NEAR(s.camera.forward, glm::vec3(0, 1, 0), 1e-5f);  // -z after 90° about +x
    EXPECT_VEC_NEAR(s.camera.up, glm::vec3(0, 0, 1), 1e-5f);
    EXPECT_NEAR(s.camera.yfov, 0.9f, 1e-6f);
  }
  LoadOptions a;
  a.camera_name = "cam_a";
  EXPECT_EQ(load_scene(path, a).camera.name, "cam_a");
}

TEST(GltfLoader, UnknownCameraNameIsAnError) {
  LoadOptions o;
  o.camera_name = "no_such_camera";
  expect_input_error(camera_scene().write_gltf("camera_unknown"), {"camera", "no_such_camera"}, o);
}

TEST(GltfLoader, NoCameraGivesFramingCamera) {
  GltfWriter w;
  int pos = w.vec3s({{-1, -2, -3}, {3, 2, 1}, {0, 4, 0}});
  w.root(w.node("{\"mesh\":" + std::to_string(w.mesh(primitive({{"POSITION", pos}}))) + ",\"translation\":[5,0,0]}"));
  Scene s = load_scene(w.write_gltf("camera_none"));
  EXPECT_FALSE(s.camera_from_file);
  EXPECT_VEC_NEAR(s.bounds_min, glm::vec3(4, -2, -3), kEps);
  EXPECT_VEC_NEAR(s.bounds_max, glm::vec3(8, 4, 1), kEps);
  glm::vec3 center = 0.5f * (s.bounds_min + s.bounds_max);
  glm::vec3 to_center = center - s.camera.position;
  float dist = glm::length(to_center);
  ASSERT_GT(dist, 0.0f);
  EXPECT_NEAR(glm::length(s.camera.forward), 1.0f, 1e-5f);
  EXPECT_VEC_NEAR(to_center / dist, s.camera.forward, 1e-5f);  // looks at the bounds center
  EXPECT_NEAR(glm::dot(s.camera.up, s.camera.forward), 0.0f, 1e-5f);
  // Far enough back that the bounding sphere fits the vertical field of view.
  float radius = 0.5f * glm::length(s.bounds_max - s.bounds_min);
  EXPECT_GE(dist * std::sin(0.5f * s.camera.yfov), radius * 0.999f);
  Camera f = frame_bounds(s.bounds_min, s.bounds_max, s.camera.yfov);
  EXPECT_VEC_NEAR(f.position, s.camera.position, 1e-5f);
}

TEST(GltfLoader, ScaleOptionScalesInstancesAndCamera) {
  GltfWriter w = camera_scene();
  std::string path = w.write_glb("scaled");
  Scene one = load_scene(path);
  LoadOptions o;
  o.scale = 2.5f;
  Scene s = load_scene(path, o);
  ASSERT_EQ(s.instances.size(), one.instances.size());
  for (size_t i = 0; i < s.instances.size(); ++i)
    for (int c = 0; c < 4; ++c) {
      glm::vec4 want = one.instances[i].transform[c] * (c < 3 ? 2.5f : 1.0f);
      if (c == 3) want = glm::vec4(glm::vec3(one.instances[i].transform[3]) * 2.5f, 1.0f);
      EXPECT_VEC4_NEAR(s.instances[i].transform[c], want, 1e-5f);
    }
  EXPECT_VEC_NEAR(s.camera.position, glm::vec3(12, 4, 6) * 2.5f, 1e-4f);
  EXPECT_VEC_NEAR(s.camera.forward, one.camera.forward, 1e-5f);
  EXPECT_VEC_NEAR(s.camera.up, one.camera.up, 1e-5f);
  EXPECT_VEC_NEAR(s.bounds_min, one.bounds_min * 2.5f, 1e-5f);
  EXPECT_VEC_NEAR(s.bounds_max, one.bounds_max * 2.5f, 1e-5f);
  EXPECT_VEC4_NEAR(s.vertices[1].position_u, one.vertices[1].position_u, 0.0f);  // object space untouched
  o.scale = 0.0f;
  expect_input_error(path, {"scale"}, o);
  o.scale = -1.0f;
  expect_input_error(path, {"scale"}, o);
}

// ---------------------------------------------------------------------------------------------
// Built-in scenes

TEST(GltfLoader, BuiltinCornell) {
  Scene s = load_scene("builtin:cornell");
  EXPECT_EQ(s.source, "builtin:cornell");
  EXPECT_TRUE(s.camera_from_file);
  EXPECT_GT(s.triangle_count(), 10u);
  EXPECT_TRUE(s.warnings.empty()) << s.warnings.front();
  int emissive = 0;
  for (auto& m : s.materials)
    if (m.emission.x > 0.0f) {
      ++emissive;
      EXPECT_VEC_NEAR(m.emission, glm::vec3(18.387f, 13.9873f, 6.75357f), 1e-3f);
    }
  EXPECT_EQ(emissive, 1);
}

TEST(GltfLoader, BuiltinFurnace) {
  Scene s = load_scene("builtin:furnace");
  EXPECT_TRUE(s.camera_from_file);
  int grey = -1;
  for (size_t i = 0; i < s.materials.size(); ++i) {
    const auto& m = s.materials[i];
    if (std::fabs(m.base_color.x - 0.5f) < 1e-6f && std::fabs(m.base_color.y - 0.5f) < 1e-6f &&
        std::fabs(m.base_color.z - 0.5f) < 1e-6f && m.emission.x == 0.0f)
      grey = (int)i;
  }
  ASSERT_GE(grey, 0) << "no albedo-0.5 sphere material";
  bool used = false;  // by the sphere's primitives
  for (auto& inst : s.instances)
    for (auto& p : s.meshes[inst.mesh].primitives) used = used || p.material == (uint32_t)grey;
  EXPECT_TRUE(used);
  bool emitter = false;  // and the enclosure glows white
  for (auto& m : s.materials) emitter = emitter || (m.emission.x > 0.0f && m.emission.x == m.emission.y && m.emission.y == m.emission.z);
  EXPECT_TRUE(emitter);
  auto names = builtin_scene_names();
  EXPECT_NE(std::find(names.begin(), names.end(), "furnace"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "cornell"), names.end());
}

TEST(GltfLoader, UnknownBuiltinListsNames) {
  std::string m = expect_input_error("builtin:nope", {"builtin:nope", "cornell", "furnace"});
  EXPECT_EQ(m.rfind("builtin:nope", 0), 0u);
}

// ---------------------------------------------------------------------------------------------
// Bad inputs: each one InputError naming the file and the cause, never a crash.

// A valid one-triangle file to break in different ways.
GltfWriter valid_triangle(const std::string& mesh_name = "tri") {
  GltfWriter w;
  w.root(w.node("{\"mesh\":" + std::to_string(unit_triangle_mesh(w, mesh_name)) + "}"));
  return w;
}

TEST(GltfLoaderErrors, TruncatedGlb) {
  auto bytes = valid_triangle().glb_bytes();
  for (size_t keep : {bytes.size() - 8, bytes.size() / 2, size_t(30), size_t(10)}) {
    SCOPED_TRACE("kept " + std::to_string(keep) + " bytes");
    std::string path = output_path("truncated.glb");
    write_bytes(path, bytes.data(), keep);
    expect_input_error(path, {});
  }
}

TEST(GltfLoaderErrors, MalformedJson) {
  std::string path = output_path("malformed.gltf");
  write_text(path, "{\"asset\":{\"version\":\"2.0\"},\"nodes\":[{\"mesh\":0}");
  expect_input_error(path, {"parse error"});
  write_text(path, "");
  expect_input_error(path, {"empty"});
}

TEST(GltfLoaderErrors, IndexOutOfRange) {
  GltfWriter w;
  int pos = w.vec3s({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
  int idx = w.indices({0, 1, 7}, kUShort);
  w.root(w.node("{\"mesh\":" + std::to_string(w.mesh(primitive({{"POSITION", pos}}, idx), "bad_idx")) + "}"));
  expect_input_error(w.write_gltf("index_range"), {"bad_idx", "index 7 out of range"});
}

TEST(GltfLoaderErrors, SparseAccessorOutOfRange) {
  auto write = [](const std::string& name, uint16_t index, int count, int values_bytes) {
    GltfWriter w;
    int base = w.view(std::vector<glm::vec3>{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
    int iv = w.view(std::vector<uint16_t>{index, 0});
    std::vector<uint8_t> vals(size_t(values_bytes), 0);
    int vv = w.view(vals);
    int pos = w.accessor(base, kFloat, 3, "VEC3", false, 0,
                         R"(,"min":[0,0,0],"max":[1,1,0],"sparse":{"count":)" + std::to_string(count) + R"(,"indices":{"bufferView":)" +
                             std::to_string(iv) + R"(,"componentType":5123},"values":{"bufferView":)" + std::to_string(vv) + "}}");
    w.root(w.node("{\"mesh\":" + std::to_string(w.mesh(primitive({{"POSITION", pos}}), "bad_sparse")) + "}"));
    return w.write_gltf(name);
  };
  expect_input_error(write("sparse_index", 9, 1, 12), {"bad_sparse", "sparse index 9 out of range"});
  expect_input_error(write("sparse_count", 0, 4, 48), {"bad_sparse", "sparse count 4 is not in 1..3"});
  expect_input_error(write("sparse_values", 1, 2, 12), {"bad_sparse", "sparse values", "reads past the end"});
  // No bufferView and a huge count: refused before anything is allocated.
  GltfWriter w;
  w.accessors.push_back(R"({"componentType":5126,"count":4000000000,"type":"VEC3","min":[0,0,0],"max":[0,0,0]})");
  w.root(w.node("{\"mesh\":" + std::to_string(w.mesh(primitive({{"POSITION", 0}}), "huge")) + "}"));
  expect_input_error(w.write_gltf("sparse_huge"), {"huge", "exceed 1 GiB"});
}

TEST(GltfLoaderErrors, AccessorPastEndOfBufferView) {
  GltfWriter w;
  std::vector<glm::vec3> p = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  int pos = w.accessor(w.view(p), kFloat, 4, "VEC3");  // 4 elements in a 3-element view
  w.root(w.node("{\"mesh\":" + std::to_string(w.mesh(primitive({{"POSITION", pos}}))) + "}"));
  expect_input_error(w.write_gltf("accessor_past_view"), {"accessor", "past the end of bufferView"});
  GltfWriter o;
  int pos2 = o.accessor(o.view(p), kFloat, 3, "VEC3", false, 4);  // byteOffset pushes the last element out
  o.root(o.node("{\"mesh\":" + std::to_string(o.mesh(primitive({{"POSITION", pos2}}))) + "}"));
  expect_input_error(o.write_glb("accessor_offset_past_view"), {"accessor", "past the end of bufferView"});
}

TEST(GltfLoaderErrors, HugeAccessorCountOrOffsetDoesNotOverflow) {
  std::vector<glm::vec3> p = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  {  // 12 * 2^62 wraps to 0 in 64 bits
    GltfWriter w;
    int pos = w.accessor(w.view(p), kFloat, size_t(1) << 62, "VEC3");
    w.root(w.node("{\"mesh\":" + std::to_string(w.mesh(primitive({{"POSITION", pos}}))) + "}"));
    expect_input_error(w.write_gltf("huge_count"), {"accessor"});
  }
  {
    GltfWriter w;
    int pos = w.accessor(w.view(p), kFloat, 3, "VEC3", false, std::numeric_limits<size_t>::max() - 7);
    w.root(w.node("{\"mesh\":" + std::to_string(w.mesh(primitive({{"POSITION", pos}}))) + "}"));
    expect_input_error(w.write_gltf("huge_accessor_offset"), {"accessor"});
  }
  {
    GltfWriter w;
    int pos = w.accessor(w.view(p), kFloat, 3, "VEC3");
    w.buffer_views[0] = "{\"buffer\":0,\"byteOffset\":" + std::to_string(std::numeric_limits<size_t>::max() - 7) + ",\"byteLength\":36}";
    w.root(w.node("{\"mesh\":" + std::to_string(w.mesh(primitive({{"POSITION", pos}}))) + "}"));
    expect_input_error(w.write_gltf("huge_view_offset"), {"bufferView 0", "buffer 0"});
  }
}

TEST(GltfLoaderErrors, BufferViewPastEndOfBuffer) {
  GltfWriter w;
  int pos = w.vec3s({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
  w.buffer_views[0] = "{\"buffer\":0,\"byteOffset\":8,\"byteLength\":36}";  // the buffer has 36 bytes
  w.root(w.node("{\"mesh\":" + std::to_string(w.mesh(primitive({{"POSITION", pos}}))) + "}"));
  expect_input_error(w.write_gltf("view_past_buffer"), {"bufferView 0", "exceeds buffer 0"});
  expect_input_error(w.write_glb("view_past_buffer"), {"bufferView 0", "exceeds buffer 0"});
}

TEST(GltfLoaderErrors, MissingExternalBuffer) {
  std::string path = valid_triangle().write_gltf("missing_bin");
  std::filesystem::remove(output_path("missing_bin.bin"));
  expect_input_error(path, {"not found", "missing_bin.bin"});
}

TEST(GltfLoaderErrors, BufferSmallerThanDeclared) {
  GltfWriter w = valid_triangle();
  w.buffer_length = (long long)w.bin.size() + 64;
  expect_input_error(w.write_gltf("short_bin"), {});
  expect_input_error(w.write_glb("short_glb"), {});
}

TEST(GltfLoaderErrors, MissingTextureImage) {
  GltfWriter w;
  w.image("{\"uri\":\"no_such_image.png\"}");
  w.texture("{\"source\":0}");
  int mat = w.material("{\"pbrMetallicRoughness\":{\"baseColorTexture\":{\"index\":0}}}");
  int pos = w.vec3s({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
  w.root(w.node("{\"mesh\":" + std::to_string(w.mesh(primitive({{"POSITION", pos}}, -1, mat))) + "}"));
  std::filesystem::remove(output_path("no_such_image.png"));
  expect_input_error(w.write_gltf("missing_image"), {"image 0", "no_such_image.png", "could not be loaded"});
}

TEST(GltfLoaderErrors, CorruptTextureImage) {
  GltfWriter w;
  write_text(output_path("corrupt_image.png"), "this is not a PNG");
  w.image("{\"uri\":\"corrupt_image.png\"}");
  w.texture("{\"source\":0}");
  int mat = w.material("{\"emissiveTexture\":{\"index\":0}}");
  int pos = w.vec3s({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
  w.root(w.node("{\"mesh\":" + std::to_string(w.mesh(primitive({{"POSITION", pos}}, -1, mat))) + "}"));
  expect_input_error(w.write_gltf("corrupt_image"), {"image"});
}

TEST(GltfLoaderErrors, ImageBufferViewPastBuffer) {
  // tinygltf hands &buffer.data[byteOffset] to the image decoder without checking the view.
  for (const char* view : {"{\"buffer\":0,\"byteOffset\":1073741824,\"byteLength\":64}", "{\"buffer\":0,\"byteOffset\":0,\"byteLength\":4096}"}) {
    SCOPED_TRACE(view);
    GltfWriter w;
    int pos = w.vec3s({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
    w.buffer_views.push_back(view);
    w.image("{\"bufferView\":1,\"mimeType\":\"image/png\"}");
    w.texture("{\"source\":0}");
    int mat = w.material("{\"pbrMetallicRoughness\":{\"baseColorTexture\":{\"index\":0}}}");
    w.root(w.node("{\"mesh\":" + std::to_string(w.mesh(primitive({{"POSITION", pos}}, -1, mat))) + "}"));
    expect_input_error(w.write_glb("image_view_past_buffer"), {"image", "bufferView 1", "buffer 0"});
  }
}

TEST(GltfLoaderErrors, NaNPosition) {
  GltfWriter w;
  float nan = std::numeric_limits<float>::quiet_NaN();
  int pos = w.vec3s({{0, 0, 0}, {1, nan, 0}, {0, 1, 0}});
  w.root(w.node("{\"mesh\":" + std::to_string(w.mesh(primitive({{"POSITION", pos}}), "nan_mesh")) + "}"));
  expect_input_error(w.write_glb("nan_position"), {"nan_mesh", "NaN"});
}

TEST(GltfLoaderErrors, InfPosition) {
  GltfWriter w;
  float inf = std::numeric_limits<float>::infinity();
  int pos = w.vec3s({{0, 0, 0}, {1, 0, 0}, {0, 1, -inf}});
  w.root(w.node("{\"mesh\":" + std::to_string(w.mesh(primitive({{"POSITION", pos}}), "inf_mesh")) + "}"));
  expect_input_error(w.write_gltf("inf_position"), {"inf_mesh", "Inf"});
}

TEST(GltfLoaderErrors, NonFiniteWorldPosition) {
  GltfWriter w;
  int mesh = unit_triangle_mesh(w, "far_mesh");
  w.root(w.node("{\"mesh\":" + std::to_string(mesh) + ",\"scale\":[1e38,1e38,1e38],\"children\":[1]}"));
  w.node("{\"mesh\":" + std::to_string(mesh) + ",\"scale\":[1e38,1e38,1e38]}");
  expect_input_error(w.write_gltf("inf_world"), {"far_mesh", "non-finite"});
}

TEST(GltfLoaderErrors, ZeroTriangles) {
  GltfWriter w;
  int pos = w.vec3s({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
  int idx = w.indices({0, 1}, kUShort);
  w.root(w.node("{\"mesh\":" + std::to_string(w.mesh(primitive({{"POSITION", pos}}, idx))) + "}"));
  expect_input_error(w.write_gltf("zero_triangles"), {"no triangles"});
}

TEST(GltfLoaderErrors, OnlyNonTrianglePrimitives) {
  GltfWriter w;
  int pos = w.vec3s({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}});
  int mesh = w.mesh({primitive({{"POSITION", pos}}, -1, -1, kLines), primitive({{"POSITION", pos}}, -1, -1, kPoints)});
  w.root(w.node("{\"mesh\":" + std::to_string(mesh) + "}"));
  expect_input_error(w.write_glb("lines_only"), {"no triangles"});
}

TEST(GltfLoaderErrors, NoMeshesAtAll) {
  GltfWriter w;
  w.root(w.node("{\"name\":\"empty\"}"));
  expect_input_error(w.write_gltf("no_meshes"), {"no triangles"});
}

TEST(GltfLoaderErrors, NonexistentFile) {
  std::string path = output_path("does_not_exist.gltf");
  std::filesystem::remove(path);
  expect_input_error(path, {"cannot open"});
}

TEST(GltfLoaderErrors, NotAGltfExtension) {
  std::string path = output_path("scene.obj");
  write_text(path, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  expect_input_error(path, {"not a .gltf or .glb"});
  std::string glb = output_path("not_binary.glb");
  write_text(glb, valid_triangle().json("x.bin"));
  expect_input_error(glb, {"magic"});
}

TEST(GltfLoaderErrors, WrongPositionComponentType) {
  GltfWriter w;
  std::vector<uint16_t> p = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  int pos = w.accessor(w.view(p), kUShort, 3, "VEC3");
  w.root(w.node("{\"mesh\":" + std::to_string(w.mesh(primitive({{"POSITION", pos}}), "ushort_pos")) + "}"));
  expect_input_error(w.write_gltf("position_ushort"), {"ushort_pos", "POSITION", "must be float"});
  GltfWriter v;
  int pos2 = v.vec2s({{0, 0}, {1, 0}, {0, 1}});  // VEC2 positions
  v.root(v.node("{\"mesh\":" + std::to_string(v.mesh(primitive({{"POSITION", pos2}}))) + "}"));
  expect_input_error(v.write_gltf("position_vec2"), {"POSITION", "components"});
}

TEST(GltfLoaderErrors, UnnormalizedIntegerTexcoords) {
  GltfWriter w;
  int pos = w.vec3s({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
  std::vector<uint16_t> t = {0, 0, 1, 0, 0, 1};
  int uv = w.accessor(w.view(t), kUShort, 3, "VEC2");
  w.root(w.node("{\"mesh\":" + std::to_string(w.mesh(primitive({{"POSITION", pos}, {"TEXCOORD_0", uv}}))) + "}"));
  expect_input_error(w.write_gltf("texcoord_ushort"), {"TEXCOORD_0", "normalized"});
}

TEST(GltfLoaderErrors, AttributeCountMismatch) {
  GltfWriter w;
  int pos = w.vec3s({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
  int nrm = w.vec3s({{0, 0, 1}, {0, 0, 1}});
  w.root(w.node("{\"mesh\":" + std::to_string(w.mesh(primitive({{"POSITION", pos}, {"NORMAL", nrm}}))) + "}"));
  expect_input_error(w.write_gltf("normal_count"), {"NORMAL", "count"});
}

TEST(GltfLoaderErrors, MaterialIndexOutOfRange) {
  GltfWriter w;
  w.material("{}");
  int pos = w.vec3s({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
  w.root(w.node("{\"mesh\":" + std::to_string(w.mesh(primitive({{"POSITION", pos}}, -1, 5))) + "}"));
  expect_input_error(w.write_gltf("material_range"), {"material 5 out of range"});
}

TEST(GltfLoaderErrors, TextureIndexOutOfRange) {
  GltfWriter w;
  w.material("{\"pbrMetallicRoughness\":{\"baseColorTexture\":{\"index\":3}}}");
  int pos = w.vec3s({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
  w.root(w.node("{\"mesh\":" + std::to_string(w.mesh(primitive({{"POSITION", pos}}, -1, 0))) + "}"));
  expect_input_error(w.write_gltf("texture_range"), {"texture 3 out of range"});
  GltfWriter v;  // a texture whose image index is out of range
  v.texture("{\"source\":4}");
  v.material("{\"normalTexture\":{\"index\":0}}");
  int pos2 = v.vec3s({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
  v.root(v.node("{\"mesh\":" + std::to_string(v.mesh(primitive({{"POSITION", pos2}}, -1, 0))) + "}"));
  expect_input_error(v.write_gltf("texture_image_range"), {"texture 0"});
}

TEST(GltfLoaderErrors, NodeAndMeshIndicesOutOfRange) {
  GltfWriter w = valid_triangle();
  w.root(7);
  expect_input_error(w.write_gltf("node_range"), {"node 7"});
  GltfWriter v = valid_triangle();
  v.root(v.node("{\"mesh\":9}"));
  expect_input_error(v.write_gltf("mesh_range"), {"mesh 9"});
}

TEST(GltfLoaderErrors, NodeCycle) {
  GltfWriter w;
  int mesh = unit_triangle_mesh(w);
  w.root(w.node("{\"mesh\":" + std::to_string(mesh) + ",\"children\":[1]}"));
  w.node("{\"children\":[0]}");
  expect_input_error(w.write_gltf("node_cycle"), {"node hierarchy", "cycle"});
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// extensionsRequired: what rfpt does not implement is named, before any data it encodes is read

namespace {

// A Draco-compressed triangle as an exporter writes it: the POSITION accessor has no bufferView,
// the data lies in a bufferView the primitive's extension names.
GltfWriter draco_triangle() {
  GltfWriter w;
  std::vector<uint8_t> blob(64, 0xd7);
  int bv = w.view(blob);
  w.accessors.push_back("{\"componentType\":5126,\"count\":3,\"type\":\"VEC3\",\"min\":[0,0,0],\"max\":[1,1,0]}");
  w.meshes.push_back("{\"name\":\"draco_mesh\",\"primitives\":[{\"attributes\":{\"POSITION\":0},\"extensions\":"
                     "{\"KHR_draco_mesh_compression\":{\"bufferView\":" + std::to_string(bv) + ",\"attributes\":{\"POSITION\":0}}}}]}");
  w.root(w.node("{\"mesh\":0}"));
  w.extensions_used = {"KHR_draco_mesh_compression"};
  w.extensions_required = {"KHR_draco_mesh_compression"};
  return w;
}

}  // namespace

TEST(GltfLoaderErrors, UnimplementedRequiredExtensionIsNamed) {
  GltfWriter w = draco_triangle();
  for (const std::string& path : {w.write_gltf("draco"), w.write_embedded("draco_embedded"), w.write_glb("draco")}) {
    std::string m = expect_input_error(path, {"requires glTF extension KHR_draco_mesh_compression", "does not implement"});
    EXPECT_FALSE(contains(m, "bufferView")) << m;
  }
  // Named even when tinygltf cannot read the buffers at all (here: the .bin is missing).
  GltfWriter v = draco_triangle();
  std::string path = v.write_gltf("draco_no_bin");
  std::filesystem::remove(output_path("draco_no_bin.bin"));
  expect_input_error(path, {"KHR_draco_mesh_compression"});
}

TEST(GltfLoaderErrors, SeveralUnimplementedRequiredExtensionsAreAllNamed) {
  GltfWriter w = valid_triangle();
  w.extensions_used = {"EXT_meshopt_compression", "KHR_texture_transform", "KHR_draco_mesh_compression"};
  w.extensions_required = {"EXT_meshopt_compression", "KHR_texture_transform", "KHR_draco_mesh_compression", "EXT_meshopt_compression"};
  std::string m = expect_input_error(w.write_gltf("meshopt_draco"), {"extensions EXT_meshopt_compression, KHR_draco_mesh_compression,"});
  EXPECT_FALSE(contains(m, "KHR_texture_transform")) << m;
}

TEST(GltfLoaderErrors, MeshQuantizationIsNotImplemented) {
  // KHR_mesh_quantization allows integer POSITION and NORMAL, which the loader does not read.
  GltfWriter w = valid_triangle();
  w.extensions_used = w.extensions_required = {"KHR_mesh_quantization"};
  expect_input_error(w.write_glb("quantized"), {"KHR_mesh_quantization"});
}

TEST(GltfLoader, ImplementedRequiredExtensionsLoad) {
  GltfWriter w = valid_triangle();
  w.extensions_used = w.extensions_required = {"KHR_materials_emissive_strength", "KHR_materials_specular", "KHR_lights_punctual",
                                               "KHR_materials_transmission", "KHR_materials_ior", "KHR_materials_volume",
                                               "KHR_texture_transform"};
  Scene s = load_scene(w.write_gltf("required_implemented"));
  EXPECT_EQ(s.triangle_count(), 1u);
  // Only used (not required), an unimplemented extension is no error: the file has a fallback.
  GltfWriter v = valid_triangle();
  v.extensions_used = {"KHR_draco_mesh_compression"};
  EXPECT_EQ(load_scene(v.write_glb("draco_used_only")).triangle_count(), 1u);
}

// ---------------------------------------------------------------------------------------------
// load_scene_from_memory (the fuzz target's entry point)

TEST(GltfLoader, FromMemoryMatchesFromFile) {
  GltfWriter w;
  int mesh = unit_triangle_mesh(w, "mem_tri");
  w.material("{\"pbrMetallicRoughness\":{\"baseColorTexture\":{\"index\":0}}}");
  w.texture("{\"source\":0}");
  w.image_data_uri(tiny_png());
  w.meshes[mesh] = "{\"name\":\"mem_tri\",\"primitives\":[" + primitive({{"POSITION", 0}, {"NORMAL", 1}}, -1, 0) + "]}";
  w.root(w.node("{\"mesh\":0}"));
  std::string text = w.json("data:application/octet-stream;base64," + base64(w.bin));
  auto glb = w.glb_bytes();
  Scene a = load_scene(w.write_embedded("mem_embedded"));
  Scene b = load_scene_from_memory(reinterpret_cast<const uint8_t*>(text.data()), text.size(), "text");
  Scene c = load_scene_from_memory(glb.data(), glb.size(), "binary");
  for (const Scene* s : {&b, &c}) {
    ASSERT_EQ(s->vertices.size(), a.vertices.size());
    for (size_t i = 0; i < a.vertices.size(); ++i) EXPECT_VEC4_NEAR(s->vertices[i].position_u, a.vertices[i].position_u, 0.0f);
    EXPECT_EQ(s->indices, a.indices);
    ASSERT_EQ(s->images.size(), 1u);
    EXPECT_EQ(s->images[0].rgba8, a.images[0].rgba8);
  }
}

TEST(GltfLoaderErrors, FromMemoryReadsNoFiles) {
  GltfWriter w = valid_triangle();
  w.write_gltf("mem_external");  // the .bin exists next to the test output, but memory has no directory
  std::string text = w.json(output_path("mem_external.bin"));
  try {
    load_scene_from_memory(reinterpret_cast<const uint8_t*>(text.data()), text.size(), "memory.gltf");
    ADD_FAILURE() << "an external buffer was read from memory";
  } catch (const InputError& e) {
    std::string m = e.what();
    EXPECT_EQ(m.rfind("memory.gltf: ", 0), 0u) << m;
    EXPECT_TRUE(contains(m, "must embed")) << m;
    EXPECT_FALSE(contains(m, "\n")) << m;
  }
  EXPECT_THROW(load_scene_from_memory(nullptr, 0, "empty"), InputError);
}

// ---------------------------------------------------------------------------------------------
// Image headers are checked before decoding (found by reasoning about the fuzz target's slow inputs:
// a 19-byte PNM header declaring 9000x9000 made stb_image allocate and zero-fill 243 MB, which
// tinygltf and the loader copied twice more, and took 37 s under ASan)

namespace {

std::string image_scene(const std::vector<uint8_t>& image_bytes, const std::string& name) {
  GltfWriter w;
  w.material("{\"pbrMetallicRoughness\":{\"baseColorTexture\":{\"index\":0}}}");
  w.texture("{\"source\":0}");
  w.image("{\"uri\":\"data:image/png;base64," + base64(image_bytes) + "\"}");
  int pos = w.vec3s({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
  w.root(w.node("{\"mesh\":" + std::to_string(w.mesh(primitive({{"POSITION", pos}}, -1, 0))) + "}"));
  return w.write_embedded(name);
}

}  // namespace

TEST(GltfLoaderErrors, ImageThatIsNeitherPngNorJpeg) {
  const std::string pnm = "P6 9000 9000 255\n";
  expect_input_error(image_scene(std::vector<uint8_t>(pnm.begin(), pnm.end()), "image_pnm"), {"image 0", "neither PNG nor JPEG"});
  std::vector<uint8_t> bmp(58, 0);  // a 1x1 24-bit BMP
  const uint8_t head[] = {'B', 'M', 58, 0, 0, 0, 0, 0, 0, 0, 54, 0, 0, 0, 40, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 24, 0};
  std::copy(std::begin(head), std::end(head), bmp.begin());
  expect_input_error(image_scene(bmp, "image_bmp"), {"image 0", "neither PNG nor JPEG"});
}

TEST(GltfLoaderErrors, ImageHeaderBeyondTheSizeLimit) {
  auto set_be32 = [](std::vector<uint8_t>& b, size_t at, uint32_t v) {
    for (int k = 0; k < 4; ++k) b[at + k] = uint8_t(v >> (24 - 8 * k));
  };
  std::vector<uint8_t> wide = tiny_png();
  set_be32(wide, 16, 20000);  // IHDR width
  expect_input_error(image_scene(wide, "image_wide"), {"image 0", "20000x1", "beyond what rfpt loads"});
  std::vector<uint8_t> big = tiny_png();
  set_be32(big, 16, 10000);
  set_be32(big, 20, 10000);
  expect_input_error(image_scene(big, "image_big"), {"image 0", "10000x10000", "texels"});
  // The loader still reads a PNG within the limits.
  EXPECT_EQ(load_scene(image_scene(tiny_png(), "image_ok")).images.at(0).width, 1u);
}

// Found by reasoning about the fuzz target (a hang: libFuzzer timeout, 1.2 GB): nodes that list the
// same child twice, 24 deep, gave 2^24 instances of one mesh from a 2 KB file.
TEST(GltfLoaderErrors, SharedChildrenAreRejectedNotMultiplied) {
  GltfWriter w;
  int mesh = unit_triangle_mesh(w);
  const int depth = 24;
  for (int i = 0; i < depth; ++i) w.node("{\"children\":[" + std::to_string(i + 1) + "," + std::to_string(i + 1) + "]}");
  w.node("{\"mesh\":" + std::to_string(mesh) + "}");
  w.root(0);
  expect_input_error(w.write_gltf("shared_children"), {"node 24 is reached twice", "trees"});
  GltfWriter v;  // two parents
  int m2 = unit_triangle_mesh(v);
  v.root(v.node("{\"children\":[2]}"));
  v.root(v.node("{\"children\":[2]}"));
  v.node("{\"mesh\":" + std::to_string(m2) + "}");
  expect_input_error(v.write_glb("two_parents"), {"node 2 is reached twice"});
  GltfWriter r;  // a root listed twice in the scene
  int m3 = unit_triangle_mesh(r);
  r.root(r.node("{\"mesh\":" + std::to_string(m3) + "}"));
  r.root(0);
  expect_input_error(r.write_gltf("root_twice"), {"node 0 is reached twice"});
}

// A camera the renderer cannot use (it would render NaN or nothing) is an input error.
TEST(GltfLoaderErrors, DegenerateCamera) {
  for (const char* bad : {"\"yfov\":0", "\"yfov\":-0.5", "\"yfov\":3.5"}) {
    GltfWriter w = valid_triangle();
    w.camera(std::string("{\"name\":\"cam\",\"type\":\"perspective\",\"perspective\":{") + bad + ",\"znear\":0.1}}");
    w.root(w.node("{\"camera\":0,\"translation\":[0,0,3]}"));
    expect_input_error(w.write_gltf("camera_bad_fov"), {"camera 'cam'", "yfov"});
  }
  GltfWriter w = valid_triangle();  // a zero scale makes the view direction 0/0
  w.camera("{\"name\":\"flat\",\"type\":\"perspective\",\"perspective\":{\"yfov\":0.8,\"znear\":0.1}}");
  w.root(w.node("{\"camera\":0,\"scale\":[0,0,0]}"));
  expect_input_error(w.write_glb("camera_zero_scale"), {"camera 'flat'", "non-finite"});
}

// Found with a hand-written input to the fuzz target (ASan: stack-overflow in
// tinygltf::ParseJsonAsValue; the release rfpt segfaulted): 20000 nested arrays in "extras" (40 KB)
// recursed once per level. Such JSON is refused before parsing.
TEST(GltfLoaderErrors, DeeplyNestedJsonIsRefusedBeforeParsing) {
  const std::string deep = std::string(20000, '[') + std::string(20000, ']');
  GltfWriter w = valid_triangle();
  w.material("{\"extras\":" + deep + "}");
  expect_input_error(w.write_gltf("deep_extras"), {"JSON nested deeper than 128 levels"});
  expect_input_error(w.write_glb("deep_extras"), {"JSON nested deeper than 128 levels"});
  std::string text = w.json("data:application/octet-stream;base64," + base64(w.bin));
  EXPECT_THROW(load_scene_from_memory(reinterpret_cast<const uint8_t*>(text.data()), text.size(), "deep"), InputError);
  // Brackets inside strings do not count, and 100 levels of extras are fine.
  GltfWriter v = valid_triangle();
  v.material("{\"name\":\"" + std::string(300, '[') + "\",\"extras\":" + std::string(100, '[') + std::string(100, ']') + "}");
  EXPECT_EQ(load_scene(v.write_glb("nested_ok")).triangle_count(), 1u);
  EXPECT_EQ(load_scene(v.write_gltf("nested_ok")).triangle_count(), 1u);
}
