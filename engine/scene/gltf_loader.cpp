// glTF 2.0 through tinygltf: accessors, meshes, the node hierarchy and the camera. Every accessor,
// buffer view and index is bounds-checked here before anything reaches the GPU; the first problem
// found is thrown as one InputError line. Materials and textures: gltf_materials.cpp; reading
// the file or buffer and the checks before tinygltf parses it: gltf_file.cpp.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>
#include <glm/gtc/type_ptr.hpp>

#include "scene/gltf_internal.h"
#include "scene/gltf_lights.h"
#include "util/errors.h"

namespace rfpt::gltf {

void Loader::fail(const std::string& what) const { throw InputError(source + ": " + what); }

namespace {

int component_size(int type) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
    case TINYGLTF_COMPONENT_TYPE_INT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
    default: return 0;
  }
}

float read_component(const uint8_t* p, int type, bool normalized) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_FLOAT: { float f; std::memcpy(&f, p, 4); return f; }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return normalized ? p[0] / 255.0f : p[0];
    case TINYGLTF_COMPONENT_TYPE_BYTE: { int8_t v; std::memcpy(&v, p, 1); return normalized ? std::max(v / 127.0f, -1.0f) : v; }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: { uint16_t v; std::memcpy(&v, p, 2); return normalized ? v / 65535.0f : v; }
    case TINYGLTF_COMPONENT_TYPE_SHORT: { int16_t v; std::memcpy(&v, p, 2); return normalized ? std::max(v / 32767.0f, -1.0f) : v; }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: { uint32_t v; std::memcpy(&v, p, 4); return float(v); }
    default: return 0.0f;
  }
}

void derive_tangents(std::vector<gpu::Vertex>& verts, const std::vector<uint32_t>& idx) {
  std::vector<glm::vec3> t(verts.size(), glm::vec3(0)), b(verts.size(), glm::vec3(0));
  for (size_t i = 0; i + 2 < idx.size(); i += 3) {
    const auto &v0 = verts[idx[i]], &v1 = verts[idx[i + 1]], &v2 = verts[idx[i + 2]];
    glm::vec3 e1 = glm::vec3(v1.position_u) - glm::vec3(v0.position_u);
    glm::vec3 e2 = glm::vec3(v2.position_u) - glm::vec3(v0.position_u);
    glm::vec2 d1(v1.position_u.w - v0.position_u.w, v1.normal_v.w - v0.normal_v.w);
    glm::vec2 d2(v2.position_u.w - v0.position_u.w, v2.normal_v.w - v0.normal_v.w);
    float det = d1.x * d2.y - d2.x * d1.y;
    if (std::fabs(det) < 1e-20f) continue;
    float r = 1.0f / det;
    glm::vec3 tt = (e1 * d2.y - e2 * d1.y) * r;
    glm::vec3 bb = (e2 * d1.x - e1 * d2.x) * r;
    for (int k = 0; k < 3; ++k) {
      t[idx[i + k]] += tt;
      b[idx[i + k]] += bb;
    }
  }
  for (size_t i = 0; i < verts.size(); ++i) {
    glm::vec3 nn(verts[i].normal_v);
    glm::vec3 tt = t[i] - nn * glm::dot(nn, t[i]);
    float len = glm::length(tt);
    if (!(len > 1e-20f)) continue;  // w stays 0: the shader builds an arbitrary frame
    tt /= len;
    // glTF texcoord v runs down the image while normal-map +Y points up it, so the bitangent
    // cross(n, t) * w must follow -dP/dv (b holds +dP/dv).
    float w = glm::dot(glm::cross(nn, tt), b[i]) > 0.0f ? -1.0f : 1.0f;
    verts[i].tangent = glm::vec4(tt, w);
  }
}

NodeTransform local_transform(const tinygltf::Node& n) {
  NodeTransform t;
  if (n.matrix.size() == 16) {
    t.has_matrix = true;
    for (int i = 0; i < 16; ++i) glm::value_ptr(t.matrix)[i] = (float)n.matrix[i];  // column-major, like glTF
    return t;
  }
  if (n.translation.size() == 3) t.translation = glm::vec3(n.translation[0], n.translation[1], n.translation[2]);
  if (n.rotation.size() == 4) t.rotation = glm::quat((float)n.rotation[3], (float)n.rotation[0], (float)n.rotation[1], (float)n.rotation[2]);
  if (n.scale.size() == 3) t.scale = glm::vec3(n.scale[0], n.scale[1], n.scale[2]);
  return t;
}

}  // namespace

// The bytes [offset, offset + bytes) of bufferView `index`, after checking that they lie inside it
// and that it lies inside its buffer.
static const uint8_t* bufferview_bytes(const Loader& L, int index, uint64_t offset, uint64_t bytes, const std::string& name) {
  const tinygltf::Model& model = L.model;
  if (index < 0 || index >= (int)model.bufferViews.size()) L.fail(name + " has no valid bufferView");
  const auto& bv = model.bufferViews[index];
  if (bv.buffer < 0 || bv.buffer >= (int)model.buffers.size()) L.fail(name + ": bufferView " + std::to_string(index) + " names a missing buffer");
  const auto& buf = model.buffers[bv.buffer];
  // Offsets and counts come from the file as 64-bit values: every check is written so it cannot wrap.
  if (bv.byteOffset > buf.data.size() || bv.byteLength > buf.data.size() - bv.byteOffset)
    L.fail("bufferView " + std::to_string(index) + " exceeds buffer " + std::to_string(bv.buffer) + " (byteOffset " +
           std::to_string(bv.byteOffset) + " + byteLength " + std::to_string(bv.byteLength) + " > " + std::to_string(buf.data.size()) + " bytes)");
  if (offset > bv.byteLength || bytes > bv.byteLength - offset) L.fail(name + " reads past the end of bufferView " + std::to_string(index));
  return buf.data.data() + bv.byteOffset + offset;
}

// Bytes of one accessor element, after checking that the whole accessor lies inside its buffer.
// An accessor without a bufferView is zeros (glTF 2.0, 3.6.2.3), and a sparse one the base data (or
// zeros) with its listed elements replaced (3.6.2.4); both are materialised in dense_accessors.
Loader::View Loader::view(int accessor_index, const std::string& what) const {
  if (accessor_index < 0 || accessor_index >= (int)model.accessors.size())
    fail(what + " accessor " + std::to_string(accessor_index) + " out of range");
  const auto& acc = model.accessors[accessor_index];
  std::string name = what + " accessor " + std::to_string(accessor_index);
  int comps = tinygltf::GetNumComponentsInType(acc.type);
  int csize = component_size(acc.componentType);
  if (comps <= 0 || csize <= 0) fail(name + " has an invalid type");
  size_t elem = size_t(comps) * csize;
  const bool dense = acc.bufferView >= 0 && !acc.sparse.isSparse;
  const uint8_t* base = nullptr;
  size_t stride = elem;
  if (acc.bufferView >= 0) {
    if (acc.bufferView >= (int)model.bufferViews.size()) fail(name + " has no valid bufferView");
    const auto& bv = model.bufferViews[acc.bufferView];
    stride = bv.byteStride ? bv.byteStride : elem;
    if (stride < elem) fail(name + ": byteStride smaller than the element");
    uint64_t span = acc.count > 0 ? (acc.count - 1 > (UINT64_MAX - elem) / stride ? UINT64_MAX : (acc.count - 1) * stride + elem) : 0;
    base = bufferview_bytes(*this, acc.bufferView, acc.byteOffset, span, name);
  }
  if (dense) return View{base, stride, acc.count, acc.componentType, comps, acc.normalized};

  if (auto it = dense_accessors.find(accessor_index); it != dense_accessors.end())
    return View{it->second.data(), elem, acc.count, acc.componentType, comps, acc.normalized};
  // A file can claim any count for an accessor that has no data of its own (a few bytes of JSON):
  // cap what all of them together may allocate.
  constexpr uint64_t kMaxDenseBytes = uint64_t(1) << 30;
  if (acc.count > (kMaxDenseBytes - dense_bytes) / elem)
    fail(name + ": " + std::to_string(acc.count) + " elements to materialise (sparse or without a bufferView) exceed 1 GiB with the others");
  dense_bytes += uint64_t(acc.count) * elem;
  std::vector<uint8_t> out(size_t(acc.count) * elem, 0);
  if (base)
    for (size_t i = 0; i < acc.count; ++i) std::memcpy(out.data() + i * elem, base + i * stride, elem);
  if (acc.sparse.isSparse) {
    const auto& sp = acc.sparse;
    std::string sname = name + " sparse";
    if (sp.count < 1 || size_t(sp.count) > acc.count)
      fail(sname + " count " + std::to_string(sp.count) + " is not in 1.." + std::to_string(acc.count));
    int isize = sp.indices.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE    ? 1
                : sp.indices.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT ? 2
                : sp.indices.componentType == TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT   ? 4
                                                                                      : 0;
    if (isize == 0) fail(sname + " indices must be unsigned byte, short or int");
    if (sp.indices.byteOffset < 0 || sp.values.byteOffset < 0) fail(sname + " has a negative byteOffset");
    const uint8_t* idx = bufferview_bytes(*this, sp.indices.bufferView, uint64_t(sp.indices.byteOffset), uint64_t(sp.count) * isize, sname + " indices");
    const uint8_t* val = bufferview_bytes(*this, sp.values.bufferView, uint64_t(sp.values.byteOffset), uint64_t(sp.count) * elem, sname + " values");
    for (int k = 0; k < sp.count; ++k) {
      uint32_t i = 0;
      std::memcpy(&i, idx + size_t(k) * isize, isize);  // little-endian, as glTF's buffers are
      if (i >= acc.count) fail(sname + " index " + std::to_string(i) + " out of range (" + std::to_string(acc.count) + " elements)");
      std::memcpy(out.data() + size_t(i) * elem, val + size_t(k) * elem, elem);
    }
  }
  const uint8_t* data = out.data();
  dense_accessors.emplace(accessor_index, std::move(out));
  return View{data, elem, acc.count, acc.componentType, comps, acc.normalized};
}

std::vector<glm::vec4> Loader::read_floats(int accessor, int want_components, const std::string& what, bool allow_normalized_ints) const {
  View v = view(accessor, what);
  if (v.components != want_components) fail(what + " accessor " + std::to_string(accessor) + " has " + std::to_string(v.components) + " components, expected " + std::to_string(want_components));
  if (v.component_type != TINYGLTF_COMPONENT_TYPE_FLOAT && !(allow_normalized_ints && v.normalized))
    fail(what + " accessor " + std::to_string(accessor) + " must be float" + (allow_normalized_ints ? " or normalized integers" : ""));
  std::vector<glm::vec4> out(v.count, glm::vec4(0.0f));
  int cs = component_size(v.component_type);
  for (size_t i = 0; i < v.count; ++i)
    for (int c = 0; c < v.components; ++c)
      out[i][c] = read_component(v.data + i * v.stride + c * cs, v.component_type, v.normalized);
  return out;
}

std::vector<uint32_t> Loader::read_indices(int accessor, const std::string& what) const {
  View v = view(accessor, what);
  if (v.components != 1) fail(what + " accessor must be SCALAR");
  std::vector<uint32_t> out(v.count);
  for (size_t i = 0; i < v.count; ++i) {
    const uint8_t* p = v.data + i * v.stride;
    switch (v.component_type) {
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: out[i] = p[0]; break;
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: { uint16_t x; std::memcpy(&x, p, 2); out[i] = x; break; }
      case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: { uint32_t x; std::memcpy(&x, p, 4); out[i] = x; break; }
      default: fail(what + " accessor must be unsigned byte, short or int");
    }
  }
  return out;
}

std::vector<glm::uvec4> Loader::read_joints(int accessor, const std::string& what) const {
  View v = view(accessor, what);
  if (v.components != 4) fail(what + " accessor " + std::to_string(accessor) + " must be VEC4");
  if (v.component_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && v.component_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT)
    fail(what + " accessor " + std::to_string(accessor) + " must be unsigned byte or unsigned short");
  std::vector<glm::uvec4> out(v.count);
  const int cs = component_size(v.component_type);
  for (size_t i = 0; i < v.count; ++i)
    for (int c = 0; c < 4; ++c) out[i][c] = uint32_t(read_component(v.data + i * v.stride + c * cs, v.component_type, false));
  return out;
}

std::vector<glm::mat4> Loader::read_matrices(int accessor, const std::string& what) const {
  View v = view(accessor, what);
  if (v.components != 16 || v.component_type != TINYGLTF_COMPONENT_TYPE_FLOAT)
    fail(what + " accessor " + std::to_string(accessor) + " must be a float MAT4");
  std::vector<glm::mat4> out(v.count);
  for (size_t i = 0; i < v.count; ++i) {
    float m[16];
    std::memcpy(m, v.data + i * v.stride, sizeof m);
    for (int k = 0; k < 16; ++k) {
      if (!std::isfinite(m[k])) fail(what + " matrix " + std::to_string(i) + " is not finite");
      out[i][k / 4][k % 4] = m[k];  // column-major, as glTF stores them
    }
  }
  return out;
}

void Loader::load_primitive(const tinygltf::Primitive& p, const std::string& mesh_name, size_t prim_index, Mesh& mesh,
                            std::vector<uint32_t>* source_vertices) {
  std::string what = "mesh '" + mesh_name + "' primitive " + std::to_string(prim_index);
  int mode = p.mode < 0 ? TINYGLTF_MODE_TRIANGLES : p.mode;
  if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP && mode != TINYGLTF_MODE_TRIANGLE_FAN) {
    scene.warnings.push_back(source + ": " + what + " has non-triangle mode " + std::to_string(mode) + "; skipped");
    return;
  }
  auto pos_it = p.attributes.find("POSITION");
  if (pos_it == p.attributes.end()) fail(what + " has no POSITION");
  std::vector<glm::vec4> pos = read_floats(pos_it->second, 3, what + " POSITION", false);
  for (auto& v : pos)
    if (!std::isfinite(v.x) || !std::isfinite(v.y) || !std::isfinite(v.z)) fail(what + " has a NaN or Inf POSITION");
  size_t n = pos.size();
  auto optional = [&](const char* attr, int comps, bool norm_ints) {
    auto it = p.attributes.find(attr);
    if (it == p.attributes.end()) return std::vector<glm::vec4>();
    auto v = read_floats(it->second, comps, what + " " + attr, norm_ints);
    if (v.size() != n) fail(what + " " + attr + " count differs from POSITION count");
    return v;
  };
  std::vector<glm::vec4> nrm = optional("NORMAL", 3, false);
  std::vector<glm::vec4> uv = optional("TEXCOORD_0", 2, true);
  std::vector<glm::vec4> tan = optional("TANGENT", 4, false);

  std::vector<uint32_t> idx;
  if (p.indices >= 0) {
    idx = read_indices(p.indices, what + " indices");
    for (uint32_t i : idx)
      if (i >= n) fail(what + " index " + std::to_string(i) + " out of range (" + std::to_string(n) + " vertices)");
  } else {
    idx.resize(n);
    for (size_t i = 0; i < n; ++i) idx[i] = (uint32_t)i;
  }
  std::vector<uint32_t> tri;
  if (mode == TINYGLTF_MODE_TRIANGLES) {
    tri.assign(idx.begin(), idx.begin() + (idx.size() / 3) * 3);
  } else {
    for (size_t i = 2; i < idx.size(); ++i) {
      if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
        if (i % 2 == 0) tri.insert(tri.end(), {idx[i - 2], idx[i - 1], idx[i]});
        else tri.insert(tri.end(), {idx[i - 1], idx[i - 2], idx[i]});
      } else {
        tri.insert(tri.end(), {idx[0], idx[i - 1], idx[i]});
      }
    }
  }
  if (tri.empty()) {
    scene.warnings.push_back(source + ": " + what + " has no triangles; skipped");
    return;
  }
  uint32_t material = p.material >= 0 ? (uint32_t)p.material : (uint32_t)scene.materials.size() - 1;
  if (p.material >= (int)model.materials.size()) fail(what + " material " + std::to_string(p.material) + " out of range");

  // Without normals glTF asks for flat normals: give every triangle its own three vertices.
  bool flat = nrm.empty();
  std::vector<gpu::Vertex> verts;
  std::vector<uint32_t> out_idx;
  auto make_vertex = [&](uint32_t i) {
    gpu::Vertex v{};
    v.position_u = glm::vec4(glm::vec3(pos[i]), uv.empty() ? 0.0f : uv[i].x);
    v.normal_v = glm::vec4(flat ? glm::vec3(0) : glm::vec3(nrm[i]), uv.empty() ? 0.0f : uv[i].y);
    v.tangent = tan.empty() ? glm::vec4(0) : tan[i];
    return v;
  };
  if (flat) {
    for (size_t t = 0; t < tri.size(); t += 3) {
      glm::vec3 a(pos[tri[t]]), b(pos[tri[t + 1]]), c(pos[tri[t + 2]]);
      glm::vec3 ng = glm::cross(b - a, c - a);
      float len = glm::length(ng);
      ng = len > 0.0f ? ng / len : glm::vec3(0, 0, 1);
      for (int k = 0; k < 3; ++k) {
        gpu::Vertex v = make_vertex(tri[t + k]);
        v.normal_v = glm::vec4(ng, v.normal_v.w);
        out_idx.push_back((uint32_t)verts.size());
        verts.push_back(v);
        if (source_vertices) source_vertices->push_back(tri[t + k]);
      }
    }
  } else {
    for (size_t i = 0; i < n; ++i) verts.push_back(make_vertex((uint32_t)i));
    if (source_vertices)
      for (size_t i = 0; i < n; ++i) source_vertices->push_back(uint32_t(i));
    out_idx = tri;
    for (auto& v : verts) {
      glm::vec3 nn(v.normal_v);
      float len = glm::length(nn);
      if (!std::isfinite(len) || len == 0.0f) nn = glm::vec3(0);  // the shader falls back to the geometric normal
      else nn /= len;
      v.normal_v = glm::vec4(nn, v.normal_v.w);
    }
  }
  // Tangents derived from texcoords where the file has none and a normal map needs them.
  const gpu::Material& mat = scene.materials[material];
  if (tan.empty() && mat.normal_tex != RFPT_NO_TEXTURE && !uv.empty()) derive_tangents(verts, out_idx);

  Primitive prim;
  prim.first_index = (uint32_t)scene.indices.size();
  prim.index_count = (uint32_t)out_idx.size();
  prim.vertex_offset = (uint32_t)scene.vertices.size();
  prim.vertex_count = (uint32_t)verts.size();
  prim.material = material;
  scene.indices.insert(scene.indices.end(), out_idx.begin(), out_idx.end());
  scene.vertices.insert(scene.vertices.end(), verts.begin(), verts.end());
  mesh.primitives.push_back(prim);
}

uint32_t Loader::load_mesh(int index) {
  auto it = mesh_map.find(index);
  if (it != mesh_map.end()) return it->second;
  const auto& m = model.meshes[index];
  Mesh mesh;
  mesh.name = m.name.empty() ? "#" + std::to_string(index) : m.name;
  for (size_t i = 0; i < m.primitives.size(); ++i) load_primitive(m.primitives[i], mesh.name, i, mesh);
  uint32_t id = (uint32_t)scene.meshes.size();
  scene.meshes.push_back(std::move(mesh));
  mesh_map[index] = id;
  return id;
}

void Loader::visit(int node_index, int parent, const glm::mat4& parent_world, int depth) {
  if (node_index < 0 || node_index >= (int)model.nodes.size()) fail("node " + std::to_string(node_index) + " out of range");
  if (depth > 256) fail("node hierarchy deeper than 256 levels (a cycle?)");
  if (reached.size() != model.nodes.size()) reached.assign(model.nodes.size(), false);
  if (reached[node_index])
    fail("node " + std::to_string(node_index) + " is reached twice: the node hierarchy must be a set of trees (a cycle, or a node with two parents)");
  reached[node_index] = true;
  const auto& n = model.nodes[node_index];
  Node& node = scene.nodes[node_index];
  node.parent = parent;
  if (parent >= 0) scene.nodes[parent].children.push_back((uint32_t)node_index);
  // The world matrix as Scene::update_world() computes it, for the hooks and the checks here.
  glm::mat4 world = parent_world * node.local.to_matrix();
  for (const NodeHook& hook : node_hooks) hook(node_index, n, world);
  if (n.mesh >= 0) {
    if (n.mesh >= (int)model.meshes.size()) fail("node " + std::to_string(node_index) + " mesh " + std::to_string(n.mesh) + " out of range");
    Instance inst;
    inst.mesh = deforms(n) ? load_deforming_mesh(node_index, uint32_t(scene.instances.size())) : load_mesh(n.mesh);
    inst.transform = world;
    inst.node = node_index;
    node.mesh = (int)inst.mesh;
    if (!scene.meshes[inst.mesh].primitives.empty()) scene.instances.push_back(inst);
    else if (!scene.deformations.empty() && scene.deformations.back().instance == scene.instances.size()) scene.deformations.pop_back();
  }
  if (n.camera >= 0 && n.camera < (int)model.cameras.size()) {
    node.camera = n.camera;
    const auto& cam = model.cameras[n.camera];
    bool wanted = options.camera_name.empty() ? !camera_found : (cam.name == options.camera_name || n.name == options.camera_name);
    if (wanted && cam.type == "perspective") {
      scene.camera.name = cam.name.empty() ? n.name : cam.name;
      scene.camera.position = glm::vec3(world[3]);
      scene.camera.forward = glm::normalize(-glm::vec3(world[2]));
      scene.camera.up = glm::normalize(glm::vec3(world[1]));
      scene.camera.yfov = (float)cam.perspective.yfov;
      const Camera& c = scene.camera;
      if (!(c.yfov > 0.0f && c.yfov < 3.14159f) || !std::isfinite(glm::dot(c.position + c.forward + c.up, glm::vec3(1.0f))))
        fail("camera " + (c.name.empty() ? "" : "'" + c.name + "' ") + "(node " + std::to_string(node_index) + ") has a yfov outside (0, pi) or a degenerate or non-finite transform");
      camera_found = true;
      scene.camera_node = node_index;
    }
  }
  for (int c : n.children) visit(c, node_index, world, depth + 1);
}

void Loader::run() {
  image_used.assign(model.images.size(), false);
  load_materials();
  node_hooks.push_back([this](int index, const tinygltf::Node& n, const glm::mat4& world) {
    load_node_light(model, n, index, world, source, options.scale, scene);  // KHR_lights_punctual (gltf_lights.cpp)
  });
  // Every node at its file index; the visit below links those the chosen scene reaches.
  scene.nodes.resize(model.nodes.size());
  for (size_t i = 0; i < model.nodes.size(); ++i) {
    scene.nodes[i].name = model.nodes[i].name;
    scene.nodes[i].local = local_transform(model.nodes[i]);
    scene.nodes[i].rest = scene.nodes[i].local;
  }
  load_skins();
  load_animations();
  std::vector<int> roots;
  int scene_index = model.defaultScene >= 0 ? model.defaultScene : 0;
  if (scene_index < (int)model.scenes.size()) {
    roots = model.scenes[scene_index].nodes;
  } else {
    std::vector<bool> is_child(model.nodes.size(), false);
    for (auto& n : model.nodes)
      for (int c : n.children)
        if (c >= 0 && c < (int)is_child.size()) is_child[c] = true;
    for (size_t i = 0; i < model.nodes.size(); ++i)
      if (!is_child[i]) roots.push_back((int)i);
  }
  scene.root_scale = options.scale;
  glm::mat4 root = glm::scale(glm::mat4(1.0f), glm::vec3(options.scale));
  for (int r : roots) {
    visit(r, -1, root, 0);
    scene.roots.push_back((uint32_t)r);
  }
  if (!options.camera_name.empty() && !camera_found) fail("no perspective camera named '" + options.camera_name + "'");
  if (scene.instances.empty()) fail("the scene has no triangles");

  // World matrices, instances, lights, bounds and camera, from the node locals as any later
  // update computes them.
  scene.camera_from_file = camera_found;
  scene.update_world();

  load_images();
}

}  // namespace rfpt::gltf
