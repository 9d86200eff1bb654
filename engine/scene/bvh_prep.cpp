#include "scene/bvh_prep.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <numeric>
#include <sstream>
#include <unordered_map>

#include "util/errors.h"

namespace rfpt {

SceneGeometry scene_geometry(const Scene& scene) {
  SceneGeometry g{scene.vertices, scene.indices, scene.meshes, scene.instances, {}, {}};
  for (uint32_t i = 0; i < scene.instances.size(); ++i) g.instance_source.push_back(i);
  return g;
}

static size_t count_triangles(const SceneGeometry& g) {
  size_t n = 0;
  for (const Instance& inst : g.instances)
    for (const Primitive& p : g.meshes[inst.mesh].primitives) n += p.index_count / 3;
  return n;
}

// ---- one BLAS per primitive ----------------------------------------------------------------------

// Gives every primitive of a mesh with several its own mesh, and every instance of such a mesh one
// instance per primitive (the same transform, in primitive order, so the emitter table's order is
// kept). Lavapipe builds a BLAS from its geometries' triangles concatenated and cut at the index
// median, so the top of a multi-geometry BLAS splits between geometries wherever the count falls,
// not in space; as separate BLASes the TLAS separates them.
// Not applied where it would take the TLAS past kMaxSeparatedInstances instances (a mesh of many
// primitives instanced many times), which a device's maxInstanceCount may not hold.
static constexpr size_t kMaxSeparatedInstances = size_t(1) << 20;
static void separate_primitives(SceneGeometry& g, size_t* separated) {
  size_t after = 0;
  for (const Instance& inst : g.instances) after += std::max<size_t>(1, g.meshes[inst.mesh].primitives.size());
  if (after > std::max(kMaxSeparatedInstances, g.instances.size())) return;
  std::vector<std::vector<uint32_t>> mesh_of(g.meshes.size());  // original mesh -> its new meshes
  std::vector<Mesh> meshes;
  for (size_t m = 0; m < g.meshes.size(); ++m) {
    const Mesh& mesh = g.meshes[m];
    if (mesh.primitives.size() < 2) {
      mesh_of[m].push_back(uint32_t(meshes.size()));
      meshes.push_back(mesh);
      continue;
    }
    for (size_t k = 0; k < mesh.primitives.size(); ++k) {
      mesh_of[m].push_back(uint32_t(meshes.size()));
      meshes.push_back(Mesh{mesh.name + "#" + std::to_string(k), {mesh.primitives[k]}});
    }
    *separated += 1;
  }
  std::vector<Instance> instances;
  std::vector<uint32_t> source;
  for (size_t i = 0; i < g.instances.size(); ++i)
    for (uint32_t nm : mesh_of[g.instances[i].mesh]) {
      instances.push_back(Instance{nm, g.instances[i].transform});
      source.push_back(g.instance_source[i]);
    }
  g.meshes.swap(meshes);
  g.instances.swap(instances);
  g.instance_source.swap(source);
}

// ---- flattening ---------------------------------------------------------------------------------

// Bakes the instances of meshes whose copies together have at most o.flatten_max_triangles
// triangles (or that are used once) into one world-space mesh with one primitive per material.
// The shader's hit reconstruction is reproduced exactly: positions by the transform, normals by its
// inverse transpose, tangents by its linear part; a mirroring transform flips the winding (and the
// bitangent sign) so the front face and the tangent frame stay where they were.
static SceneGeometry flatten(const SceneGeometry& in, const BvhPrepOptions& o, size_t* flattened) {
  std::vector<size_t> copies(in.meshes.size(), 0), tris(in.meshes.size(), 0);
  for (const Instance& inst : in.instances) copies[inst.mesh]++;
  for (size_t m = 0; m < in.meshes.size(); ++m)
    for (const Primitive& p : in.meshes[m].primitives) tris[m] += p.index_count / 3;
  auto baked = [&](uint32_t mesh) { return copies[mesh] == 1 || copies[mesh] * tris[mesh] <= o.flatten_max_triangles; };
  size_t n_baked = 0;
  for (const Instance& inst : in.instances) n_baked += baked(inst.mesh) ? 1 : 0;
  *flattened = 0;
  if (n_baked < 2) return in;  // nothing to merge

  SceneGeometry out;
  out.plan = in.plan;
  // Meshes kept as instances are copied as they are (their vertex/index ranges re-based).
  std::vector<int> kept_index(in.meshes.size(), -1);
  for (const Instance& inst : in.instances) {
    if (baked(inst.mesh) || kept_index[inst.mesh] >= 0) continue;
    kept_index[inst.mesh] = (int)out.meshes.size();
    Mesh m = in.meshes[inst.mesh];
    for (Primitive& p : m.primitives) {
      uint32_t vo = (uint32_t)out.vertices.size(), fi = (uint32_t)out.indices.size();
      out.vertices.insert(out.vertices.end(), in.vertices.begin() + p.vertex_offset, in.vertices.begin() + p.vertex_offset + p.vertex_count);
      out.indices.insert(out.indices.end(), in.indices.begin() + p.first_index, in.indices.begin() + p.first_index + p.index_count);
      p.vertex_offset = vo;
      p.first_index = fi;
    }
    out.meshes.push_back(std::move(m));
  }
  // Baked primitives, grouped by material in first-seen order.
  std::map<uint32_t, size_t> group_of;
  std::vector<uint32_t> group_material;
  std::vector<std::vector<gpu::Vertex>> gv;
  std::vector<std::vector<uint32_t>> gi;
  for (size_t ii = 0; ii < in.instances.size(); ++ii) {
    const Instance& inst = in.instances[ii];
    if (!baked(inst.mesh)) {
      out.instances.push_back({(uint32_t)kept_index[inst.mesh], inst.transform});
      out.instance_source.push_back(in.instance_source[ii]);
      continue;
    }
    ++*flattened;
    out.plan.baked.push_back(in.instance_source[ii]);
    out.plan.baked_transforms.push_back(inst.transform);
    glm::mat3 lin(inst.transform);
    glm::mat3 nrm = glm::transpose(glm::inverse(lin));
    bool mirror = glm::determinant(lin) < 0.0f;
    for (const Primitive& p : in.meshes[inst.mesh].primitives) {
      uint32_t group_key = o.flatten_one_geometry ? 0u : p.material;
      auto it = group_of.find(group_key);
      if (it == group_of.end()) {
        it = group_of.emplace(group_key, gv.size()).first;
        group_material.push_back(p.material);
        gv.emplace_back();
        gi.emplace_back();
      }
      auto& V = gv[it->second];
      auto& I = gi[it->second];
      uint32_t base = (uint32_t)V.size();
      for (uint32_t k = 0; k < p.vertex_count; ++k) {
        gpu::Vertex v = in.vertices[p.vertex_offset + k];
        glm::vec3 pw = glm::vec3(inst.transform * glm::vec4(glm::vec3(v.position_u), 1.0f));
        glm::vec3 nw = nrm * glm::vec3(v.normal_v);
        glm::vec3 tw = lin * glm::vec3(v.tangent);
        v.position_u = glm::vec4(pw, v.position_u.w);
        v.normal_v = glm::vec4(nw, v.normal_v.w);
        v.tangent = glm::vec4(tw, mirror ? -v.tangent.w : v.tangent.w);
        V.push_back(v);
      }
      for (uint32_t k = 0; k < p.index_count; k += 3) {
        uint32_t a = in.indices[p.first_index + k], b = in.indices[p.first_index + k + 1], c = in.indices[p.first_index + k + 2];
        if (mirror) std::swap(b, c);
        I.push_back(base + a);
        I.push_back(base + b);
        I.push_back(base + c);
      }
    }
  }
  Mesh merged;
  merged.name = "flattened";
  for (size_t g = 0; g < gv.size(); ++g) {
    Primitive p;
    p.vertex_offset = (uint32_t)out.vertices.size();
    p.first_index = (uint32_t)out.indices.size();
    p.vertex_count = (uint32_t)gv[g].size();
    p.index_count = (uint32_t)gi[g].size();
    p.material = group_material[g];
    out.vertices.insert(out.vertices.end(), gv[g].begin(), gv[g].end());
    out.indices.insert(out.indices.end(), gi[g].begin(), gi[g].end());
    merged.primitives.push_back(p);
  }
  out.instances.push_back({(uint32_t)out.meshes.size(), glm::mat4(1.0f)});
  out.instance_source.push_back(kBakedInstance);
  out.meshes.push_back(std::move(merged));
  return out;
}

// ---- splitting ----------------------------------------------------------------------------------

static gpu::Vertex midpoint(const gpu::Vertex& a, const gpu::Vertex& b) {
  // a + b is commutative in floating point, so both triangles of an edge (and a seam between two
  // primitives with equal vertices) get bit-identical midpoints.
  gpu::Vertex m;
  m.position_u = 0.5f * (a.position_u + b.position_u);
  m.normal_v = 0.5f * (a.normal_v + b.normal_v);  // unnormalised: the shader interpolates raw normals
  m.tangent = glm::vec4(0.5f * (glm::vec3(a.tangent) + glm::vec3(b.tangent)), a.tangent.w);
  if (a.tangent.w != b.tangent.w) m.tangent.w = std::min(a.tangent.w, b.tangent.w);  // mixed handedness: keep one consistently
  return m;
}

// Largest stretch of the instance transforms that use each mesh: an object-space edge of length l
// is at most l * stretch long in the world.
static std::vector<float> mesh_stretch(const SceneGeometry& g) {
  std::vector<float> s(g.meshes.size(), 0.0f);
  for (const Instance& inst : g.instances) {
    glm::mat3 m(inst.transform);
    float k = std::max({glm::length(m[0]), glm::length(m[1]), glm::length(m[2])});
    s[inst.mesh] = std::max(s[inst.mesh], k);
  }
  return s;
}

struct EdgeKey {
  uint64_t v;
  bool operator==(const EdgeKey& o) const { return v == o.v; }
};
struct EdgeHash {
  size_t operator()(const EdgeKey& k) const { return std::hash<uint64_t>()(k.v * 0x9E3779B97F4A7C15ull); }
};
static EdgeKey edge_key(uint32_t a, uint32_t b) { return {a < b ? (uint64_t(a) << 32 | b) : (uint64_t(b) << 32 | a)}; }

struct SplitPrim {
  std::vector<gpu::Vertex> V;
  std::vector<uint32_t> I;
  float limit2 = 0.0f;  // squared object-space edge limit
  bool done = false;
};

// Applies one round's chosen midpoints to a primitive: a triangle with k split edges becomes k + 1
// triangles (the 1-2, 1-3 and 1-4 patterns).
static void apply_splits(SplitPrim& sp, const std::unordered_map<EdgeKey, uint32_t, EdgeHash>& mid) {
  const std::vector<gpu::Vertex>& V = sp.V;
  std::vector<uint32_t>& I = sp.I;
  std::vector<uint32_t> out;
  out.reserve(I.size() + 6 * mid.size());
  for (size_t t = 0; t < I.size(); t += 3) {
    uint32_t v[3] = {I[t], I[t + 1], I[t + 2]};
    int m[3];
    int k = 0;
    for (int e = 0; e < 3; ++e) {
      auto it = mid.find(edge_key(v[e], v[(e + 1) % 3]));
      m[e] = it == mid.end() ? -1 : (int)it->second;
      k += m[e] >= 0;
    }
    auto emit = [&](uint32_t x, uint32_t y, uint32_t z) { out.push_back(x); out.push_back(y); out.push_back(z); };
    if (k == 0) {
      emit(v[0], v[1], v[2]);
    } else if (k == 3) {
      emit(v[0], m[0], m[2]);
      emit(m[0], v[1], m[1]);
      emit(m[2], m[1], v[2]);
      emit(m[0], m[1], m[2]);
    } else if (k == 1) {
      int e = m[0] >= 0 ? 0 : m[1] >= 0 ? 1 : 2;  // edge v[e] -> v[e+1] split
      uint32_t a = v[e], b = v[(e + 1) % 3], c = v[(e + 2) % 3], x = (uint32_t)m[e];
      emit(a, x, c);
      emit(x, b, c);
    } else {
      int e = m[0] < 0 ? 0 : m[1] < 0 ? 1 : 2;  // the edge v[e] -> v[e+1] is the one not split
      uint32_t a = v[e], b = v[(e + 1) % 3], c = v[(e + 2) % 3];
      uint32_t mb = (uint32_t)m[(e + 1) % 3], mc = (uint32_t)m[(e + 2) % 3];  // on b-c and on c-a
      emit(mc, mb, c);
      // The quad a, b, mb, mc: cut along its shorter diagonal.
      auto d2 = [&](uint32_t p, uint32_t q) {
        glm::vec3 d = glm::vec3(V[p].position_u) - glm::vec3(V[q].position_u);
        return glm::dot(d, d);
      };
      if (d2(a, mb) <= d2(b, mc)) {
        emit(a, b, mb);
        emit(a, mb, mc);
      } else {
        emit(a, b, mc);
        emit(b, mb, mc);
      }
    }
  }
  I.swap(out);
}

// Rounds of splitting, over all primitives together: every edge longer than its primitive's
// limit is a candidate; candidates are taken longest first (relative to the limit) while the
// budget of new triangles lasts; a split edge adds one triangle per adjacent triangle.
static void split(SceneGeometry& g, float limit_world, float min_box_ratio, size_t budget, BvhPrepStats* st) {
  std::vector<float> stretch = mesh_stretch(g);
  std::vector<SplitPrim> prims;
  for (size_t mi = 0; mi < g.meshes.size(); ++mi)
    for (const Primitive& p : g.meshes[mi].primitives) {
      SplitPrim sp;
      sp.V.assign(g.vertices.begin() + p.vertex_offset, g.vertices.begin() + p.vertex_offset + p.vertex_count);
      sp.I.assign(g.indices.begin() + p.first_index, g.indices.begin() + p.first_index + p.index_count);
      float limit = stretch[mi] > 0.0f ? limit_world / stretch[mi] : 0.0f;
      sp.limit2 = limit * limit;
      sp.done = !(limit > 0.0f);
      prims.push_back(std::move(sp));
    }
  struct Candidate {
    float ratio;  // squared length / squared limit
    uint32_t prim, uses;
    EdgeKey key;
  };
  for (int round = 0; round < 32 && budget > 0; ++round) {
    std::vector<Candidate> cand;
    for (uint32_t pi = 0; pi < prims.size(); ++pi) {
      SplitPrim& sp = prims[pi];
      if (sp.done) continue;
      std::unordered_map<EdgeKey, uint32_t, EdgeHash> uses;
      std::vector<std::pair<float, EdgeKey>> long_edges;
      for (size_t t = 0; t < sp.I.size(); t += 3)
        for (int e = 0; e < 3; ++e) {
          uint32_t a = sp.I[t + e], b = sp.I[t + (e + 1) % 3];
          glm::vec3 d = glm::vec3(sp.V[a].position_u) - glm::vec3(sp.V[b].position_u);
          float l2 = glm::dot(d, d);
          if (!(l2 > sp.limit2) || !std::isfinite(l2)) continue;
          glm::vec3 ad = glm::abs(d);
          if (min_box_ratio > 0.0f && 2.0f * (ad.x * ad.y + ad.y * ad.z + ad.z * ad.x) <= min_box_ratio * l2) continue;
          auto [it, fresh] = uses.emplace(edge_key(a, b), 0u);
          if (fresh) long_edges.push_back({l2 / sp.limit2, it->first});
          it->second++;
        }
      if (long_edges.empty()) sp.done = true;
      for (auto& [r, key] : long_edges) cand.push_back({r, pi, uses[key], key});
    }
    if (cand.empty()) break;
    std::sort(cand.begin(), cand.end(), [](const Candidate& x, const Candidate& y) {
      if (x.ratio != y.ratio) return x.ratio > y.ratio;
      if (x.prim != y.prim) return x.prim < y.prim;
      return x.key.v < y.key.v;
    });
    std::vector<std::unordered_map<EdgeKey, uint32_t, EdgeHash>> mid(prims.size());
    for (const Candidate& c : cand) {
      if (c.uses > budget) {
        st->split_budget_hit = true;
        budget = 0;
        break;
      }
      budget -= c.uses;
      SplitPrim& sp = prims[c.prim];
      uint32_t a = uint32_t(c.key.v >> 32), b = uint32_t(c.key.v & 0xffffffffu);
      mid[c.prim].emplace(c.key, (uint32_t)sp.V.size());
      sp.V.push_back(midpoint(sp.V[a], sp.V[b]));
      ++st->edges_split;
    }
    for (size_t pi = 0; pi < prims.size(); ++pi)
      if (!mid[pi].empty()) apply_splits(prims[pi], mid[pi]);
  }
  SceneGeometry out;
  out.instances = g.instances;
  out.instance_source = g.instance_source;
  out.plan = std::move(g.plan);
  size_t k = 0;
  for (size_t mi = 0; mi < g.meshes.size(); ++mi) {
    Mesh m = g.meshes[mi];
    for (Primitive& p : m.primitives) {
      SplitPrim& sp = prims[k++];
      p.vertex_offset = (uint32_t)out.vertices.size();
      p.first_index = (uint32_t)out.indices.size();
      p.vertex_count = (uint32_t)sp.V.size();
      p.index_count = (uint32_t)sp.I.size();
      out.vertices.insert(out.vertices.end(), sp.V.begin(), sp.V.end());
      out.indices.insert(out.indices.end(), sp.I.begin(), sp.I.end());
    }
    out.meshes.push_back(std::move(m));
  }
  g = std::move(out);
}

// ---- Morton order -------------------------------------------------------------------------------

static uint32_t spread10(uint32_t x) {
  x &= 0x3ff;
  x = (x | (x << 16)) & 0x30000ff;
  x = (x | (x << 8)) & 0x300f00f;
  x = (x | (x << 4)) & 0x30c30c3;
  x = (x | (x << 2)) & 0x9249249;
  return x;
}

// The order of points along a Morton curve over their bounding box (10 bits per axis; ties keep
// the input order). Non-finite points count as the origin.
static std::vector<uint32_t> morton_permutation(std::vector<glm::vec3> c) {
  glm::vec3 lo(1e30f), hi(-1e30f);
  for (glm::vec3& x : c) {
    if (!std::isfinite(x.x + x.y + x.z)) x = glm::vec3(0.0f);
    lo = glm::min(lo, x);
    hi = glm::max(hi, x);
  }
  glm::vec3 ext = glm::max(hi - lo, glm::vec3(1e-30f));
  std::vector<std::pair<uint32_t, uint32_t>> key(c.size());
  for (size_t i = 0; i < c.size(); ++i) {
    glm::vec3 q = glm::clamp((c[i] - lo) / ext * 1023.0f, glm::vec3(0.0f), glm::vec3(1023.0f));
    key[i] = {spread10(uint32_t(q.x)) | spread10(uint32_t(q.y)) << 1 | spread10(uint32_t(q.z)) << 2, (uint32_t)i};
  }
  std::sort(key.begin(), key.end());  // (key, index) pairs: equal keys stay in input order
  std::vector<uint32_t> order(c.size());
  for (size_t i = 0; i < c.size(); ++i) order[i] = key[i].second;
  return order;
}

// ---- Median-partition order ---------------------------------------------------------------------
//
// Lavapipe (Mesa 25.0) builds its BVH on the CPU from the primitives in input order: each node's
// range [first, last] is cut at (first + last) / 2, with no sorting and no SAH, so the input order
// is the tree (notes/measurements.md, "lavapipe's builder"). This order makes those cuts a good
// top-down tree: it partitions each range at exactly that index, the smaller centroids along the
// axis whose split has the lowest surface-area cost on the left, and recurses. On other drivers,
// which build their own trees, it is as good an order as any spatial one.

static float half_area(glm::vec3 lo, glm::vec3 hi) {
  glm::vec3 e = glm::max(hi - lo, glm::vec3(0.0f));
  return e.x * e.y + e.y * e.z + e.z * e.x;
}

struct Boxes {
  std::vector<glm::vec3> centre, lo, hi;
};

// The directions a range may be cut along: the axes, then (with the `diagonals` lever) the six
// face and four body diagonals. A balanced cut along a diagonal separates a part that runs at 45
// degrees to the axes (CAD models are full of them) where no axis does: on the engine joined into
// one mesh the surface-area cost of the tree falls by 8 % (notes/measurements.md).
static const glm::vec3 kCutDirections[13] = {{1, 0, 0}, {0, 1, 0},  {0, 0, 1},  {1, 1, 0},  {1, -1, 0}, {1, 0, 1},  {1, 0, -1},
                                             {0, 1, 1}, {0, 1, -1}, {1, 1, 1},  {1, 1, -1}, {1, -1, 1}, {-1, 1, 1}};

static void median_partition(std::vector<uint32_t>& idx, const Boxes& b, int directions, size_t first, size_t last) {
  // Each primitive's centre projected on every direction, once.
  std::vector<float> key(b.centre.size() * size_t(directions));
  for (size_t i = 0; i < b.centre.size(); ++i)
    for (int d = 0; d < directions; ++d) key[i * directions + d] = glm::dot(b.centre[i], kCutDirections[d]);
  // An explicit stack: a sorted input would recurse log2(n) deep only, but stay safe on any n.
  std::vector<std::pair<size_t, size_t>> todo{{first, last}};
  while (!todo.empty()) {
    auto [f, l] = todo.back();
    todo.pop_back();
    if (f >= l) continue;
    size_t split = (f + l) / 2;
    auto by_direction = [&](int d) {
      std::nth_element(idx.begin() + f, idx.begin() + split + 1, idx.begin() + l + 1,
                       [&](uint32_t x, uint32_t y) { return key[size_t(x) * directions + d] < key[size_t(y) * directions + d]; });
    };
    int best_dir = 0;
    float best = 3e38f;
    for (int d = 0; d < directions; ++d) {
      by_direction(d);
      glm::vec3 l0(3e38f), l1(-3e38f), r0(3e38f), r1(-3e38f);
      for (size_t i = f; i <= split; ++i) { l0 = glm::min(l0, b.lo[idx[i]]); l1 = glm::max(l1, b.hi[idx[i]]); }
      for (size_t i = split + 1; i <= l; ++i) { r0 = glm::min(r0, b.lo[idx[i]]); r1 = glm::max(r1, b.hi[idx[i]]); }
      float cost = half_area(l0, l1) * float(split - f + 1) + half_area(r0, r1) * float(l - split);
      if (cost < best) {
        best = cost;
        best_dir = d;
      }
    }
    if (best_dir != directions - 1) by_direction(best_dir);
    todo.push_back({f, split});
    todo.push_back({split + 1, l});
  }
}

// Non-finite points count as the origin (a NaN vertex must not break the partition's ordering).
static std::vector<uint32_t> median_permutation(Boxes b, int directions) {
  for (size_t i = 0; i < b.centre.size(); ++i)
    if (!std::isfinite(b.centre[i].x + b.centre[i].y + b.centre[i].z + b.lo[i].x + b.lo[i].y + b.lo[i].z + b.hi[i].x + b.hi[i].y + b.hi[i].z))
      b.centre[i] = b.lo[i] = b.hi[i] = glm::vec3(0.0f);
  std::vector<uint32_t> idx(b.centre.size());
  for (size_t i = 0; i < idx.size(); ++i) idx[i] = uint32_t(i);
  if (!idx.empty()) median_partition(idx, b, directions, 0, idx.size() - 1);
  return idx;
}

static std::vector<uint32_t> spatial_permutation(Boxes b, bool median, int directions) {
  return median ? median_permutation(std::move(b), directions) : morton_permutation(std::move(b.centre));
}

// Emissive primitives (as build_emitter_table counts them) keep their triangle order and emissive
// instances their relative order: the emitter table, whose order decides which triangle a light
// sample picks, then stays the same, so fixed-seed images (the golden tests) do not change.
static bool emissive(const Scene& scene, const Primitive& p) {
  const gpu::Material& m = scene.materials[p.material];
  return 0.2126f * m.emission.x + 0.7152f * m.emission.y + 0.0722f * m.emission.z > 0.0f;
}

static void order_triangles(const Scene& scene, SceneGeometry& g, bool median, int directions) {
  for (const Mesh& m : g.meshes)
    for (const Primitive& p : m.primitives) {
      uint32_t n = p.index_count / 3;
      if (n < 2 || emissive(scene, p)) continue;
      uint32_t* I = g.indices.data() + p.first_index;
      const gpu::Vertex* V = g.vertices.data() + p.vertex_offset;
      Boxes b{std::vector<glm::vec3>(n), std::vector<glm::vec3>(n), std::vector<glm::vec3>(n)};
      for (uint32_t t = 0; t < n; ++t) {
        glm::vec3 v0(V[I[3 * t]].position_u), v1(V[I[3 * t + 1]].position_u), v2(V[I[3 * t + 2]].position_u);
        b.centre[t] = (v0 + v1 + v2) / 3.0f;
        b.lo[t] = glm::min(v0, glm::min(v1, v2));
        b.hi[t] = glm::max(v0, glm::max(v1, v2));
      }
      std::vector<uint32_t> order = spatial_permutation(std::move(b), median, directions);
      std::vector<uint32_t> sorted(3 * size_t(n));
      for (uint32_t t = 0; t < n; ++t)
        for (int k = 0; k < 3; ++k) sorted[3 * t + k] = I[3 * order[t] + k];
      std::copy(sorted.begin(), sorted.end(), I);
    }
}

// What ordering the TLAS instances needs of the prepared meshes: their object-space boxes and
// which of them emit.
static void plan_instances(const Scene& scene, SceneGeometry& g, const BvhPrepOptions& o) {
  InstancePlan& plan = g.plan;
  plan.instances = g.instances;
  plan.source = g.instance_source;
  plan.ordered = o.median || o.morton;
  plan.median = o.median;
  plan.directions = o.diagonals ? 13 : 3;
  plan.mesh_emissive.assign(g.meshes.size(), 0);
  plan.mesh_lo.assign(g.meshes.size(), glm::vec3(1e30f));
  plan.mesh_hi.assign(g.meshes.size(), glm::vec3(-1e30f));
  if (!plan.ordered) return;
  for (size_t m = 0; m < g.meshes.size(); ++m)
    for (const Primitive& p : g.meshes[m].primitives) {
      plan.mesh_emissive[m] = plan.mesh_emissive[m] || emissive(scene, p);
      for (uint32_t k = 0; k < p.vertex_count; ++k) {
        glm::vec3 x(g.vertices[p.vertex_offset + k].position_u);
        plan.mesh_lo[m] = glm::min(plan.mesh_lo[m], x);
        plan.mesh_hi[m] = glm::max(plan.mesh_hi[m], x);
      }
    }
}

// TLAS instances in the order of their world-space boxes (the TLAS builder sees them in this
// order; the geometry and emitter tables follow the instance order, so they stay consistent).
std::vector<Instance> place_instances(const InstancePlan& plan, const Scene& scene, std::vector<uint32_t>* source_out) {
  const size_t n = plan.instances.size();
  std::vector<Instance> placed = plan.instances;
  for (size_t i = 0; i < n; ++i)
    if (plan.source[i] != kBakedInstance) placed[i].transform = scene.instances.at(plan.source[i]).transform;
  std::vector<uint32_t> order(n);
  for (size_t i = 0; i < n; ++i) order[i] = uint32_t(i);
  if (plan.ordered && n >= 3) {
    Boxes boxes{std::vector<glm::vec3>(n), std::vector<glm::vec3>(n), std::vector<glm::vec3>(n)};
    for (size_t i = 0; i < n; ++i) {
      const Instance& inst = placed[i];
      glm::vec3 a = plan.mesh_lo[inst.mesh], b = plan.mesh_hi[inst.mesh];
      glm::vec3 c = a.x <= b.x ? glm::vec3(inst.transform * glm::vec4(0.5f * (a + b), 1.0f)) : glm::vec3(inst.transform[3]);
      boxes.centre[i] = boxes.lo[i] = boxes.hi[i] = c;
      if (a.x <= b.x)
        for (int k = 0; k < 8; ++k) {
          glm::vec3 w(inst.transform * glm::vec4((k & 1) ? b.x : a.x, (k & 2) ? b.y : a.y, (k & 4) ? b.z : a.z, 1.0f));
          boxes.lo[i] = glm::min(boxes.lo[i], w);
          boxes.hi[i] = glm::max(boxes.hi[i], w);
        }
    }
    order = spatial_permutation(std::move(boxes), plan.median, plan.directions);
    // The slots the sort gave to emissive instances take them in their original order.
    std::vector<uint32_t> lit_in_order;
    for (uint32_t i = 0; i < n; ++i)
      if (plan.mesh_emissive[placed[i].mesh]) lit_in_order.push_back(i);
    size_t next = 0;
    for (uint32_t& i : order)
      if (plan.mesh_emissive[placed[i].mesh]) i = lit_in_order[next++];
  }
  std::vector<Instance> sorted;
  sorted.reserve(n);
  if (source_out) source_out->clear();
  for (uint32_t i : order) {
    sorted.push_back(placed[i]);
    if (source_out) source_out->push_back(plan.source[i]);
  }
  return sorted;
}

SceneGeometry prepare_geometry(const Scene& scene, const BvhPrepOptions& o, BvhPrepStats* stats) {
  auto t0 = std::chrono::steady_clock::now();
  BvhPrepStats st;
  SceneGeometry g = scene_geometry(scene);
  st.triangles_in = count_triangles(g);
  st.instances_in = g.instances.size();
  if (o.flatten) g = flatten(g, o, &st.instances_flattened);
  if (o.split && o.split_edge_fraction > 0.0f) {
    float diag = glm::length(scene.bounds_max - scene.bounds_min);
    size_t unique = 0;
    for (const Mesh& m : g.meshes)
      for (const Primitive& p : m.primitives) unique += p.index_count / 3;
    size_t budget = size_t(std::max(0.0f, o.split_max_growth - 1.0f) * double(unique));
    if (std::isfinite(diag) && diag > 0.0f) split(g, o.split_edge_fraction * diag, o.split_min_box_ratio, budget, &st);
  }
  if (o.separate) separate_primitives(g, &st.meshes_separated);
  if (o.median || o.morton) order_triangles(scene, g, o.median, o.diagonals ? 13 : 3);
  plan_instances(scene, g, o);
  g.instances = place_instances(g.plan, scene, &g.instance_source);
  st.triangles_out = count_triangles(g);
  st.instances_out = g.instances.size();
  st.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (stats) *stats = st;
  return g;
}

std::string describe(const BvhPrepOptions& o) {
  std::ostringstream s;
  s << (o.flatten ? "flatten" : "noflatten") << "," << (o.split ? "split" : "nosplit") << "," << (o.median ? "median" : "nomedian") << ","
    << (o.diagonals ? "diagonals" : "nodiagonals") << "," << (o.morton ? "morton" : "nomorton") << "," << (o.separate ? "separate" : "noseparate") << ","
    << (o.compact ? "compact" : "nocompact");
  return s.str();
}

BvhPrepOptions parse_bvh_prep(const std::string& text) {
  BvhPrepOptions o;
  if (text == "on" || text.empty()) return o;
  if (text == "off") {
    o.flatten = o.split = o.median = o.diagonals = o.morton = o.separate = o.compact = false;
    return o;
  }
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    bool on = true;
    std::string name = item;
    if (name.rfind("no", 0) == 0) {
      on = false;
      name = name.substr(2);
    }
    if (name == "flatten") o.flatten = on;
    else if (name == "split") o.split = on;
    else if (name == "median") o.median = on;
    else if (name == "diagonals") o.diagonals = on;
    else if (name == "morton") o.morton = on;
    else if (name == "separate") o.separate = on;
    else if (name == "compact") o.compact = on;
    else throw InputError("RFPT_BVH_PREP: unknown lever '" + item + "' (flatten, split, median, diagonals, morton, separate, compact, each optionally with a 'no' prefix; or on / off)");
  }
  return o;
}

}  // namespace rfpt
