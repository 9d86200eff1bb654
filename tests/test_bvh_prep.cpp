// Geometry prepared for the BVH (engine/scene/bvh_prep.h): flattening, long-edge
// splitting, Morton order and AS compaction must leave the surface, its shading and its emitters
// unchanged. CPU tests check the geometry exactly; the GPU test renders a scene the levers really
// change (long thin emissive, textured and alpha-masked triangles, a mirrored instance) with all
// levers on and all off and compares the images by z-scores from their measured standard errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <map>
#include <set>

#include "gltf_test_writer.h"
#include "scene/bvh_prep.h"
#include "scene/gpu_scene.h"
#include "test_support.h"
#include "util/errors.h"

namespace rfpt::test {
namespace {

// A room of long thin triangles: a fan-triangulated floor and back wall (slivers from one
// corner), a one-sided emissive light made of 12 slivers, and a checker-textured, alpha-masked
// (MASK, half the texels cut away) sliver plate instanced twice, once mirrored.
std::string write_sliver_scene() {
  GltfWriter w;
  auto fan_quad = [&](glm::vec3 c, glm::vec3 u, glm::vec3 v, int n, std::vector<glm::vec3>& P, std::vector<glm::vec3>& N,
                      std::vector<glm::vec2>& T, std::vector<uint32_t>& I) {
    // Vertices along the far edges, fanned from corner c - u - v: long thin triangles.
    glm::vec3 nrm = glm::normalize(glm::cross(u, v));
    uint32_t base = (uint32_t)P.size();
    P.push_back(c - u - v);
    T.push_back({0, 1});
    for (int i = 0; i <= n; ++i) {  // along +v at +u, then along +u at +v
      float s = -1.0f + 2.0f * i / n;
      P.push_back(c + u + s * v);
      T.push_back({1, (1 - s) / 2});
    }
    for (int i = n - 1; i >= 0; --i) {
      float s = -1.0f + 2.0f * i / n;
      P.push_back(c + s * u + v);
      T.push_back({(s + 1) / 2, 0});
    }
    for (size_t k = base; k < P.size(); ++k) N.push_back(nrm);
    uint32_t m = (uint32_t)(P.size() - base);
    for (uint32_t k = 1; k + 1 < m; ++k) {
      I.push_back(base);
      I.push_back(base + k);
      I.push_back(base + k + 1);
    }
  };
  auto mesh = [&](glm::vec3 c, glm::vec3 u, glm::vec3 v, int n, int material) {
    std::vector<glm::vec3> P, N;
    std::vector<glm::vec2> T;
    std::vector<uint32_t> I;
    fan_quad(c, u, v, n, P, N, T, I);
    int pos = w.vec3s(P), nrm = w.vec3s(N), uv = w.vec2s(T), idx = w.indices(I);
    return w.mesh(primitive({{"POSITION", pos}, {"NORMAL", nrm}, {"TEXCOORD_0", uv}}, idx, material));
  };
  const std::string lambert = "\"metallicFactor\":0,\"roughnessFactor\":1},\"extensions\":{\"KHR_materials_specular\":{\"specularFactor\":0}}";
  int white = w.material("{\"pbrMetallicRoughness\":{\"baseColorFactor\":[0.8,0.8,0.8,1]," + lambert + "}");
  int light = w.material(
      "{\"pbrMetallicRoughness\":{\"baseColorFactor\":[0,0,0,1],\"metallicFactor\":0},\"emissiveFactor\":[1,0.9,0.8],"
      "\"extensions\":{\"KHR_materials_specular\":{\"specularFactor\":0},\"KHR_materials_emissive_strength\":{\"emissiveStrength\":12}}}");
  // 8x8 checker: colour squares and alpha holes.
  std::vector<uint8_t> px(8 * 8 * 4);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) {
      uint8_t* p = &px[(y * 8 + x) * 4];
      bool a = (x + y) % 2 == 0;
      p[0] = a ? 220 : 40, p[1] = a ? 60 : 200, p[2] = 60, p[3] = (x / 2 + y / 2) % 2 == 0 ? 255 : 0;
    }
  int sampler = w.sampler("{\"magFilter\":9728,\"minFilter\":9728}");
  int image = w.image_data_uri(png_bytes(8, 8, 4, px));
  int tex = w.texture("{\"sampler\":" + std::to_string(sampler) + ",\"source\":" + std::to_string(image) + "}");
  int masked = w.material("{\"pbrMetallicRoughness\":{\"baseColorFactor\":[1,1,1,1],\"baseColorTexture\":{\"index\":" + std::to_string(tex) +
                          "}," + lambert + ",\"alphaMode\":\"MASK\",\"alphaCutoff\":0.5,\"doubleSided\":true}");
  w.extensions_used = {"KHR_materials_specular", "KHR_materials_emissive_strength"};
  int floor = mesh({0, 0, 0}, {1.5f, 0, 0}, {0, 0, -1.5f}, 9, white);
  int wall = mesh({0, 1.2f, -1.5f}, {1.5f, 0, 0}, {0, 1.2f, 0}, 9, white);
  int lamp = mesh({0, 2.3f, 0}, {0.4f, 0, 0}, {0, 0, 0.4f}, 6, light);  // cross(u, v) = -Y: faces down
  int plate = mesh({0, 0, 0}, {0.45f, 0, 0}, {0, 0.7f, 0}, 7, masked);
  int root = w.node("{\"children\":[1,2,3,4,5,6]}");
  (void)root;
  w.node("{\"mesh\":" + std::to_string(floor) + "}");
  w.node("{\"mesh\":" + std::to_string(wall) + "}");
  w.node("{\"mesh\":" + std::to_string(lamp) + "}");
  w.node("{\"mesh\":" + std::to_string(plate) + ",\"translation\":[-0.55,0.75,-0.3],\"rotation\":[0,0.2588190,0,0.9659258]}");
  w.node("{\"mesh\":" + std::to_string(plate) + ",\"translation\":[0.55,0.75,0.1],\"scale\":[-1,1,1]}");  // mirrored
  w.camera("{\"type\":\"perspective\",\"perspective\":{\"yfov\":0.9,\"znear\":0.01}}");
  w.node("{\"camera\":0,\"translation\":[0,1.1,3.2]}");
  w.root(0);
  // One file per test: ctest runs the tests in parallel processes, and two writing one file race
  // (a reader saw an empty .bin).
  return w.write_gltf(std::string("bvh_prep_slivers_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
}

BvhPrepOptions all_off() { return parse_bvh_prep("off"); }
// Every lever on, whatever the defaults, and every long edge split (no box-ratio filter): the
// largest change of the geometry.
BvhPrepOptions all_on() {
  BvhPrepOptions o = parse_bvh_prep("on");
  o.flatten = o.split = o.median = o.diagonals = o.separate = o.compact = true;
  o.split_min_box_ratio = 0.0f;
  return o;
}

double triangle_area(const SceneGeometry& g, const Primitive& p, uint32_t t, const glm::mat4& m) {
  glm::vec3 v[3];
  for (int k = 0; k < 3; ++k)
    v[k] = glm::vec3(m * glm::vec4(glm::vec3(g.vertices[p.vertex_offset + g.indices[p.first_index + 3 * t + k]].position_u), 1.0f));
  return 0.5 * glm::length(glm::cross(glm::dvec3(v[1] - v[0]), glm::dvec3(v[2] - v[0])));
}

// World-space area per material, and signed (winding) normal sum per material: what the surface is.
std::map<uint32_t, glm::dvec4> surface_by_material(const SceneGeometry& g) {
  std::map<uint32_t, glm::dvec4> out;
  for (const Instance& inst : g.instances) {
    float det = glm::determinant(glm::mat3(inst.transform));
    for (const Primitive& p : g.meshes[inst.mesh].primitives)
      for (uint32_t t = 0; t < p.index_count / 3; ++t) {
        glm::vec3 v[3];
        for (int k = 0; k < 3; ++k)
          v[k] = glm::vec3(inst.transform *
                           glm::vec4(glm::vec3(g.vertices[p.vertex_offset + g.indices[p.first_index + 3 * t + k]].position_u), 1.0f));
        glm::dvec3 c = glm::cross(glm::dvec3(v[1] - v[0]), glm::dvec3(v[2] - v[0])) * (det < 0 ? -0.5 : 0.5);
        out[p.material] += glm::dvec4(c, glm::length(c));
      }
  }
  return out;
}

TEST(BvhPrep, LeversKeepSurfaceAreaAndOrientationPerMaterial) {
  Scene scene = load_scene(write_sliver_scene());
  BvhPrepStats st;
  SceneGeometry off = prepare_geometry(scene, all_off());
  SceneGeometry on = prepare_geometry(scene, all_on(), &st);
  EXPECT_GT(st.triangles_out, 2 * st.triangles_in) << "the levers must change this scene's geometry";
  EXPECT_GT(st.edges_split, 0u);
  EXPECT_EQ(st.instances_flattened, scene.instances.size());
  // Flattened into one mesh, then one instance per material's primitive (separate).
  EXPECT_EQ(on.instances.size(), on.meshes.size());
  EXPECT_GT(on.instances.size(), 1u);
  for (const Mesh& m : on.meshes) EXPECT_EQ(m.primitives.size(), 1u);
  auto a = surface_by_material(off), b = surface_by_material(on);
  ASSERT_EQ(a.size(), b.size());
  for (auto& [m, s] : a) {
    for (int k = 0; k < 4; ++k) EXPECT_NEAR(b[m][k], s[k], 1e-5 * s.w + 1e-9) << "material " << m << " component " << k;
  }
}

TEST(BvhPrep, SplitEdgesAreShortSharedAndInterpolated) {
  Scene scene = load_scene(write_sliver_scene());
  BvhPrepOptions o = all_off();
  o.flatten = true;
  SceneGeometry flat = prepare_geometry(scene, o);
  o.split = true;
  o.split_max_growth = 1000.0f;  // no budget limit: every edge must end short
  o.split_min_box_ratio = 0.0f;
  SceneGeometry g = prepare_geometry(scene, o);
  float limit = o.split_edge_fraction * glm::length(scene.bounds_max - scene.bounds_min);
  ASSERT_EQ(g.meshes.size(), 1u);
  for (size_t pi = 0; pi < g.meshes[0].primitives.size(); ++pi) {
    const Primitive& p = g.meshes[0].primitives[pi];
    const Primitive& q = flat.meshes[0].primitives[pi];
    std::map<std::pair<uint32_t, uint32_t>, int> edges;
    for (uint32_t t = 0; t < p.index_count / 3; ++t)
      for (int e = 0; e < 3; ++e) {
        uint32_t a = g.indices[p.first_index + 3 * t + e], b = g.indices[p.first_index + 3 * t + (e + 1) % 3];
        float len = glm::length(glm::vec3(g.vertices[p.vertex_offset + a].position_u) - glm::vec3(g.vertices[p.vertex_offset + b].position_u));
        EXPECT_LE(len, limit * 1.0001f);
        edges[{std::min(a, b), std::max(a, b)}]++;
      }
    // Inner edges stay shared by two triangles (no T-junctions): the number of boundary edges,
    // used once, grows only by the splits of the original boundary.
    size_t boundary = 0;
    for (auto& [e, n] : edges) boundary += n == 1;
    std::map<std::pair<uint32_t, uint32_t>, int> edges0;
    for (uint32_t t = 0; t < q.index_count / 3; ++t)
      for (int e = 0; e < 3; ++e) {
        uint32_t a = flat.indices[q.first_index + 3 * t + e], b = flat.indices[q.first_index + 3 * t + (e + 1) % 3];
        edges0[{std::min(a, b), std::max(a, b)}]++;
      }
    double boundary_length = 0;
    for (auto& [e, n] : edges0)
      if (n == 1)
        boundary_length += glm::length(glm::vec3(flat.vertices[q.vertex_offset + e.first].position_u) -
                                       glm::vec3(flat.vertices[q.vertex_offset + e.second].position_u));
    double boundary_length_after = 0;
    for (auto& [e, n] : edges)
      if (n == 1)
        boundary_length_after += glm::length(glm::vec3(g.vertices[p.vertex_offset + e.first].position_u) -
                                             glm::vec3(g.vertices[p.vertex_offset + e.second].position_u));
    EXPECT_NEAR(boundary_length_after, boundary_length, 1e-4 * boundary_length) << "a T-junction adds boundary edges";
    for (auto& [e, n] : edges) EXPECT_LE(n, 2);
    EXPECT_GT(boundary, 0u);
    // Every vertex lies on the input surface with the input's interpolated attributes: find it on
    // an input triangle by barycentrics and compare uv and (unnormalised) normal.
    for (uint32_t k = 0; k < p.vertex_count; ++k) {
      const gpu::Vertex& v = g.vertices[p.vertex_offset + k];
      glm::vec3 x(v.position_u);
      // A vertex on a seam lies on several input triangles (floor and wall share a material,
      // hence a primitive): it must match the attributes of one of them.
      bool found = false, matched = false;
      for (uint32_t t = 0; t < q.index_count / 3 && !matched; ++t) {
        const gpu::Vertex* w[3];
        for (int j = 0; j < 3; ++j) w[j] = &flat.vertices[q.vertex_offset + flat.indices[q.first_index + 3 * t + j]];
        glm::dvec3 a(w[0]->position_u), b(w[1]->position_u), c(w[2]->position_u);
        glm::dvec3 n = glm::cross(b - a, c - a);
        double nn = glm::dot(n, n);
        if (nn <= 0) continue;
        glm::dvec3 d = glm::dvec3(x) - a;
        if (std::fabs(glm::dot(d, n)) > 1e-5 * std::sqrt(nn)) continue;
        double l1 = glm::dot(glm::cross(d, c - a), n) / nn, l2 = glm::dot(glm::cross(b - a, d), n) / nn, l0 = 1 - l1 - l2;
        if (l0 < -1e-5 || l1 < -1e-5 || l2 < -1e-5) continue;
        found = true;
        glm::dvec2 uv = l0 * glm::dvec2(w[0]->position_u.w, w[0]->normal_v.w) + l1 * glm::dvec2(w[1]->position_u.w, w[1]->normal_v.w) +
                        l2 * glm::dvec2(w[2]->position_u.w, w[2]->normal_v.w);
        glm::dvec3 nrm = l0 * glm::dvec3(w[0]->normal_v) + l1 * glm::dvec3(w[1]->normal_v) + l2 * glm::dvec3(w[2]->normal_v);
        matched = std::fabs(v.position_u.w - uv.x) < 1e-4 && std::fabs(v.normal_v.w - uv.y) < 1e-4 &&
                  glm::length(glm::dvec3(v.normal_v) - nrm) < 1e-4;
      }
      EXPECT_TRUE(matched) << "vertex " << k << " of primitive " << pi << ": attributes are not the input's interpolated ones";
      EXPECT_TRUE(found) << "vertex " << k << " of primitive " << pi << " is off the input surface";
    }
  }
}

TEST(BvhPrep, SplitLeavesAxisAlignedEdgesAlone) {
  Scene scene = load_scene(write_sliver_scene());
  BvhPrepOptions o = all_off();
  o.split = true;
  o.split_max_growth = 1000.0f;
  BvhPrepStats st;
  SceneGeometry g = prepare_geometry(scene, o, &st);
  EXPECT_GT(st.edges_split, 0u);
  float limit = o.split_edge_fraction * glm::length(scene.bounds_max - scene.bounds_min);
  size_t long_left = 0;
  for (const Mesh& m : g.meshes)
    for (const Primitive& p : m.primitives)
      for (uint32_t i = 0; i < p.index_count; ++i) {
        uint32_t a = g.indices[p.first_index + i], b = g.indices[p.first_index + (i % 3 == 2 ? i - 2 : i + 1)];
        glm::vec3 d = glm::abs(glm::vec3(g.vertices[p.vertex_offset + a].position_u) - glm::vec3(g.vertices[p.vertex_offset + b].position_u));
        float l2 = glm::dot(d, d);
        if (l2 <= limit * limit * 1.0001f) continue;
        ++long_left;  // the instances' object space is unscaled, so the world limit applies
        EXPECT_LE(2.0f * (d.x * d.y + d.y * d.z + d.z * d.x), o.split_min_box_ratio * l2 * 1.0001f);
      }
  EXPECT_GT(long_left, 0u) << "the scene has long axis-aligned edges, which stay";
}

TEST(BvhPrep, SplitRespectsTheBudget) {
  Scene scene = load_scene(write_sliver_scene());
  BvhPrepOptions o = all_off();
  o.split = true;
  o.split_max_growth = 1.5f;
  o.split_min_box_ratio = 0.0f;
  BvhPrepStats st;
  prepare_geometry(scene, o, &st);
  EXPECT_TRUE(st.split_budget_hit);
  EXPECT_LE(double(st.triangles_out), 1.5 * st.triangles_in + 1);
  EXPECT_GT(st.triangles_out, st.triangles_in);
}

// Both spatial orders (the median partition, the default, and the Morton curve) only permute
// each primitive's triangles.
TEST(BvhPrep, SpatialOrdersPermuteTrianglesWithinPrimitives) {
  Scene scene = load_scene(write_sliver_scene());
  for (bool median : {true, false}) {
    BvhPrepOptions o = all_off();
    o.median = median;
    o.morton = !median;
    SceneGeometry a = scene_geometry(scene), b = prepare_geometry(scene, o);
    ASSERT_EQ(a.indices.size(), b.indices.size());
    for (const Mesh& m : a.meshes)
      for (const Primitive& p : m.primitives) {
        std::multiset<std::tuple<uint32_t, uint32_t, uint32_t>> x, y;
        for (uint32_t i = p.first_index; i < p.first_index + p.index_count; i += 3) {
          x.insert({a.indices[i], a.indices[i + 1], a.indices[i + 2]});
          y.insert({b.indices[i], b.indices[i + 1], b.indices[i + 2]});
        }
        EXPECT_EQ(x, y) << (median ? "median" : "morton");
      }
  }
}

// The median-partition order makes lavapipe's cuts of each index range at (first + last) / 2
// spatial splits: for a grid of triangles shuffled at random, the two halves of every such cut
// (down to 8 triangles) are separated along some axis by their centroids, as a top-down
// object-median tree's children are.
TEST(BvhPrep, MedianOrderMakesEveryIndexMedianCutASpatialSplit) {
  const int n = 24;  // n x n quads -> 2 n^2 triangles
  std::vector<glm::vec3> pos;
  std::vector<uint32_t> idx;
  for (int y = 0; y <= n; ++y)
    for (int x = 0; x <= n; ++x) pos.push_back(glm::vec3(float(x), 0.0f, float(y)));
  std::vector<std::array<uint32_t, 3>> tris;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      uint32_t a = y * (n + 1) + x, b = a + 1, c = a + (n + 1), d = c + 1;
      tris.push_back({a, c, b});
      tris.push_back({b, c, d});
    }
  std::mt19937 rng(7);
  std::shuffle(tris.begin(), tris.end(), rng);
  GltfWriter w;
  for (auto& t : tris) idx.insert(idx.end(), t.begin(), t.end());
  add_node(w, w.mesh(primitive({{"POSITION", w.vec3s(pos)}}, w.indices(idx), -1)));
  Scene scene = load_scene(w.write_gltf("bvh_prep_grid"));
  // With the diagonals lever a cut may run along a face or body diagonal: check those directions too.
  const std::vector<glm::vec3> directions = {{1, 0, 0}, {0, 1, 0},  {0, 0, 1},  {1, 1, 0},  {1, -1, 0}, {1, 0, 1},  {1, 0, -1},
                                             {0, 1, 1}, {0, 1, -1}, {1, 1, 1},  {1, 1, -1}, {1, -1, 1}, {-1, 1, 1}};
  for (bool diagonals : {false, true}) {
    SCOPED_TRACE(diagonals ? "diagonals" : "axes");
    BvhPrepOptions o = all_off();
    o.median = true;
    o.diagonals = diagonals;
    SceneGeometry g = prepare_geometry(scene, o);
    const Primitive& p = g.meshes.at(0).primitives.at(0);
    auto centroid = [&](size_t t) {
      glm::vec3 c(0.0f);
      for (int k = 0; k < 3; ++k) c += glm::vec3(g.vertices[p.vertex_offset + g.indices[p.first_index + 3 * t + k]].position_u);
      return c / 3.0f;
    };
    std::vector<std::pair<size_t, size_t>> todo{{0, p.index_count / 3 - 1}};
    int cuts = 0;
    while (!todo.empty()) {
      auto [f, l] = todo.back();
      todo.pop_back();
      if (l - f + 1 < 8) continue;
      size_t split = (f + l) / 2;
      bool separated = false;
      for (size_t d = 0; d < (diagonals ? directions.size() : 3) && !separated; ++d) {
        float left_max = -1e30f, right_min = 1e30f;
        for (size_t t = f; t <= split; ++t) left_max = std::max(left_max, glm::dot(centroid(t), directions[d]));
        for (size_t t = split + 1; t <= l; ++t) right_min = std::min(right_min, glm::dot(centroid(t), directions[d]));
        separated = left_max <= right_min;
      }
      EXPECT_TRUE(separated) << "range [" << f << ", " << l << "] cut at " << split;
      ++cuts;
      todo.push_back({f, split});
      todo.push_back({split + 1, l});
    }
    EXPECT_GT(cuts, 100);
  }
}

// One BLAS per primitive: flattening bakes the sliver scene into one mesh with a primitive per
// material; `separate` then gives each its own mesh and instance, keeping every triangle.
TEST(BvhPrep, SeparateGivesEveryPrimitiveItsOwnMesh) {
  Scene scene = load_scene(write_sliver_scene());
  BvhPrepOptions o = all_off();
  o.flatten = true;
  SceneGeometry flat = prepare_geometry(scene, o);
  size_t primitives = 0;
  for (const Instance& inst : flat.instances) primitives += flat.meshes[inst.mesh].primitives.size();
  ASSERT_GT(primitives, flat.instances.size()) << "the flattened scene should hold a multi-primitive mesh";
  o.separate = true;
  BvhPrepStats st;
  SceneGeometry sep = prepare_geometry(scene, o, &st);
  EXPECT_EQ(sep.instances.size(), primitives);
  EXPECT_GE(st.meshes_separated, 1u);
  for (const Mesh& m : sep.meshes) EXPECT_EQ(m.primitives.size(), 1u);
  EXPECT_EQ(st.triangles_out, st.triangles_in);
  EmitterTable a = build_emitter_table(scene, flat), b = build_emitter_table(scene, sep);
  ASSERT_EQ(a.triangles.size(), b.triangles.size());
  EXPECT_NEAR(a.total_power, b.total_power, 1e-6 * a.total_power);
}

TEST(BvhPrep, EmitterPowerUnchanged) {
  Scene scene = load_scene(write_sliver_scene());
  EmitterTable off = build_emitter_table(scene, prepare_geometry(scene, all_off()));
  EmitterTable on = build_emitter_table(scene, prepare_geometry(scene, all_on()));
  EXPECT_GT(on.triangles.size(), off.triangles.size());
  EXPECT_NEAR(on.total_power, off.total_power, 1e-5 * off.total_power);
}

TEST(BvhPrep, ParsesLeverLists) {
  BvhPrepOptions d;  // the defaults: median-partition order and compaction on, Morton, splitting and flattening off
  EXPECT_TRUE(d.median && !d.morton && d.compact && !d.split && !d.flatten);
  BvhPrepOptions o = parse_bvh_prep("flatten,split,nocompact");
  EXPECT_TRUE(o.flatten && o.median && o.split && !o.compact);
  o = parse_bvh_prep("nomedian,morton");
  EXPECT_TRUE(!o.median && o.morton);
  o = parse_bvh_prep("off");
  EXPECT_FALSE(o.flatten || o.median || o.morton || o.split || o.compact);
  EXPECT_THROW(parse_bvh_prep("nosuchlever"), InputError);
}

class BvhPrepRender : public GpuTest {};

// Levers on vs off render the same image: independent renders (different seeds, i.i.d. samples),
// per-pixel z-scores from both images' standard errors must look like unit-variance noise and
// the image means agree within 4 standard errors.
TEST_F(BvhPrepRender, LeversOnMatchLeversOff) {
  std::string file = write_sliver_scene();
  RenderSettings s;
  s.sampler = Sampler::Independent;
  s.width = s.height = 64;
  FrameImage img[2];
  AccelBuildStats build[2];
  for (int k = 0; k < 2; ++k) {
    Scene scene = load_scene(file);
    scene.bvh = k == 0 ? all_off() : all_on();
    s.seed = 101 + 7 * k;
    Renderer r(ctx(), upload(ctx(), scene), s);
    for (int f = 0; f < 512; f += 32) r.render(32);
    EXPECT_EQ(r.stats().dropped_samples, 0u);
    img[k] = r.resolve();
    build[k] = r.gpu_scene().build_stats();
  }
  EXPECT_GT(build[1].triangles, 2 * build[0].triangles);
  EXPECT_EQ(build[1].instances, 3u);  // flattened, then one per material (white, light, checker plate)
  EXPECT_LE(build[1].blas_compacted_bytes, build[1].blas_bytes);
  double z2 = 0, sum_a = 0, sum_b = 0, var = 0;
  size_t n = 0, outliers = 0;
  for (size_t i = 0; i < img[0].mean.size(); ++i) {
    double v = img[0].variance[i] + img[1].variance[i];
    sum_a += img[0].mean[i];
    sum_b += img[1].mean[i];
    var += v;
    if (v <= 0) {
      EXPECT_NEAR(img[0].mean[i], img[1].mean[i], 1e-4 * std::max(1.0f, img[0].mean[i])) << "noise-free value " << i;
      continue;
    }
    double z = (img[1].mean[i] - img[0].mean[i]) / std::sqrt(v);
    z2 += z * z;
    outliers += std::fabs(z) > 5.0;
    ++n;
  }
  double total = double(img[0].mean.size());
  double se = std::sqrt(var) / total, mz2 = z2 / n;
  std::printf("[ bvh prep ] levers off %.6f, on %.6f (se %.2g, %.2f sigma); mean z^2 %.3f over %zu values, %zu beyond 5 sigma; %zu -> %zu triangles\n",
              sum_a / total, sum_b / total, se, (sum_b - sum_a) / total / se, mz2, n, outliers, build[0].triangles, build[1].triangles);
  EXPECT_GT(n, img[0].mean.size() / 2);
  EXPECT_LT(std::fabs(sum_b - sum_a) / total, 4.0 * se);
  EXPECT_NEAR(mz2, 1.0, 0.15);
  EXPECT_LT(double(outliers), 1e-3 * n + 2.0);
}


// RFPT_GEOMETRY_FLAT_NORMALS: set where every vertex normal is its triangle's face normal (either
// side: the shader turns normals to the face's side), and only there; the material index beside it
// is kept.
TEST(SceneTables, FlatNormalBitMarksFlatPrimitivesOnly) {
  GltfWriter w;
  int mat = w.material("{\"pbrMetallicRoughness\":{\"baseColorFactor\":[0.5,0.5,0.5,1]}}");
  glm::vec3 c(0.0f), a(1.0f, 0.0f, 0.0f), b(0.0f, 0.0f, -1.0f);
  std::vector<glm::vec3> pos = {c - a - b, c + a - b, c + a + b, c - a + b};
  int idx = w.indices({0, 1, 2, 0, 2, 3});
  auto with_normals = [&](std::vector<glm::vec3> n) {
    return w.mesh(primitive({{"POSITION", w.vec3s(pos)}, {"NORMAL", w.vec3s(n)}}, idx, mat));
  };
  glm::vec3 up(0.0f, 1.0f, 0.0f), tilted = glm::normalize(glm::vec3(0.01f, 1.0f, 0.0f));
  add_node(w, quad_mesh(w, c, a, b, mat));                               // 0: the face normal
  add_node(w, with_normals({-up, -up, -up, -up}));                       // 1: the face normal's opposite
  add_node(w, with_normals({up, up, tilted, up}));                       // 2: one vertex tilted by 0.01
  add_node(w, w.mesh(primitive({{"POSITION", w.vec3s(pos)}}, idx, mat)));  // 3: no normals (the loader's flat ones)
  add_node(w, with_normals({up, up, -up, up}));                          // 4: one vertex flipped
  Scene scene = load_scene(w.write_gltf("scene_tables_flat_normals"));
  EmitterTable t = build_emitter_table(scene);
  ASSERT_EQ(t.geometries.size(), 5u);
  const bool expected[5] = {true, true, false, true, false};
  for (size_t i = 0; i < 5; ++i) {
    EXPECT_EQ((t.geometries[i].material & RFPT_GEOMETRY_FLAT_NORMALS) != 0u, expected[i]) << "geometry " << i;
    EXPECT_EQ(t.geometries[i].material & RFPT_GEOMETRY_MATERIAL_MASK, scene.meshes[scene.instances[i].mesh].primitives[0].material);
  }
}

}  // namespace
}  // namespace rfpt::test
