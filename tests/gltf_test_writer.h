#pragma once
// Builds small glTF 2.0 files in code for the loader tests: one binary buffer plus JSON arrays of
// objects given as text, written as .gltf + external .bin, as .gltf with a base64 data-URI buffer,
// or as .glb. JSON fragments are taken verbatim so tests can also write deliberately broken files.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <initializer_list>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <glm/glm.hpp>
#include <stb_image_write.h>  // implementation lives in the engine library (engine/io/image_io.cpp)

#include "test_support.h"

namespace rfpt::test {

// glTF component types.
constexpr int kByte = 5120, kUByte = 5121, kShort = 5122, kUShort = 5123, kUInt = 5125, kFloat = 5126;
// glTF primitive modes.
constexpr int kPoints = 0, kLines = 1, kTriangles = 4, kStrip = 5, kFan = 6;

inline std::string base64(const uint8_t* data, size_t n) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < n; i += 3) {
    uint32_t v = uint32_t(data[i]) << 16;
    if (i + 1 < n) v |= uint32_t(data[i + 1]) << 8;
    if (i + 2 < n) v |= data[i + 2];
    out += t[(v >> 18) & 63];
    out += t[(v >> 12) & 63];
    out += i + 1 < n ? t[(v >> 6) & 63] : '=';
    out += i + 2 < n ? t[v & 63] : '=';
  }
  return out;
}
inline std::string base64(const std::vector<uint8_t>& v) { return base64(v.data(), v.size()); }

inline void write_bytes(const std::string& path, const void* data, size_t n) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(static_cast<const char*>(data), (std::streamsize)n);
  if (!f) throw std::runtime_error("cannot write " + path);
}
inline void write_text(const std::string& path, const std::string& s) { write_bytes(path, s.data(), s.size()); }

// A PNG of w*h pixels with comp channels (8 bit), encoded in memory.
inline std::vector<uint8_t> png_bytes(int w, int h, int comp, const std::vector<uint8_t>& pixels) {
  if (pixels.size() != size_t(w) * h * comp) throw std::runtime_error("png_bytes: pixel count mismatch");
  std::vector<uint8_t> out;
  stbi_write_png_to_func(
      [](void* ctx, void* data, int size) {
        auto* o = static_cast<std::vector<uint8_t>*>(ctx);
        o->insert(o->end(), static_cast<uint8_t*>(data), static_cast<uint8_t*>(data) + size);
      },
      &out, w, h, comp, pixels.data(), w * comp);
  if (out.empty()) throw std::runtime_error("png_bytes: encoding failed");
  return out;
}

inline std::string json_floats(std::initializer_list<float> v) {
  std::ostringstream s;
  s.precision(9);
  s << "[";
  bool first = true;
  for (float f : v) {
    s << (first ? "" : ",") << f;
    first = false;
  }
  s << "]";
  return s.str();
}

// JSON of one primitive: attributes as (name, accessor) pairs; -1 leaves indices/material/mode out.
inline std::string primitive(std::initializer_list<std::pair<const char*, int>> attributes, int indices = -1,
                             int material = -1, int mode = -1) {
  std::string s = "{\"attributes\":{";
  bool first = true;
  for (auto& a : attributes) {
    s += (first ? "\"" : ",\"") + std::string(a.first) + "\":" + std::to_string(a.second);
    first = false;
  }
  s += "}";
  if (indices >= 0) s += ",\"indices\":" + std::to_string(indices);
  if (material >= 0) s += ",\"material\":" + std::to_string(material);
  if (mode >= 0) s += ",\"mode\":" + std::to_string(mode);
  return s + "}";
}

class GltfWriter {
 public:
  std::vector<uint8_t> bin;  // buffer 0
  std::vector<std::string> buffer_views, accessors, meshes, nodes, materials, textures, images, samplers, cameras;
  std::vector<std::string> animations, skins;
  std::vector<std::string> lights;  // KHR_lights_punctual's lights (list the extension in extensions_used)
  std::vector<int> scene_nodes;  // roots of scene 0; empty = no "scenes" array at all
  std::vector<std::string> extensions_used;
  std::vector<std::string> extensions_required;
  std::string buffer_extra;      // extra JSON members of buffer 0, written verbatim
  long long buffer_length = -1;  // byteLength written for buffer 0; -1 = the real size

  // A bufferView over bytes appended to the buffer (4-byte aligned); returns its index.
  int view(const void* data, size_t bytes, size_t stride = 0) {
    while (bin.size() % 4) bin.push_back(0);
    size_t offset = bin.size();
    bin.insert(bin.end(), static_cast<const uint8_t*>(data), static_cast<const uint8_t*>(data) + bytes);
    std::string s = "{\"buffer\":0,\"byteOffset\":" + std::to_string(offset) + ",\"byteLength\":" + std::to_string(bytes);
    if (stride) s += ",\"byteStride\":" + std::to_string(stride);
    return add(buffer_views, s + "}");
  }
  template <class T>
  int view(const std::vector<T>& v, size_t stride = 0) {
    return view(v.data(), v.size() * sizeof(T), stride);
  }

  int accessor(int buffer_view, int component_type, size_t count, const std::string& type, bool normalized = false,
               size_t byte_offset = 0, const std::string& extra = "") {
    std::string s = "{\"bufferView\":" + std::to_string(buffer_view) + ",\"componentType\":" + std::to_string(component_type) +
                    ",\"count\":" + std::to_string(count) + ",\"type\":\"" + type + "\"";
    if (normalized) s += ",\"normalized\":true";
    if (byte_offset) s += ",\"byteOffset\":" + std::to_string(byte_offset);
    return add(accessors, s + extra + "}");
  }

  // Float accessors over fresh bufferViews. vec3s also writes min/max as the spec requires for POSITION.
  int vec3s(const std::vector<glm::vec3>& v) {
    glm::vec3 lo(1e30f), hi(-1e30f);
    for (auto& p : v) lo = glm::min(lo, p), hi = glm::max(hi, p);
    std::string mm = v.empty() ? "" : ",\"min\":" + json_floats({lo.x, lo.y, lo.z}) + ",\"max\":" + json_floats({hi.x, hi.y, hi.z});
    if (!std::isfinite(lo.x + lo.y + lo.z + hi.x + hi.y + hi.z)) mm = "";
    return accessor(view(v), kFloat, v.size(), "VEC3", false, 0, mm);
  }
  int vec2s(const std::vector<glm::vec2>& v) { return accessor(view(v), kFloat, v.size(), "VEC2"); }
  int vec4s(const std::vector<glm::vec4>& v) { return accessor(view(v), kFloat, v.size(), "VEC4"); }
  // Index accessor in the given component type (kUByte, kUShort or kUInt).
  int indices(const std::vector<uint32_t>& idx, int component_type = kUInt) {
    std::vector<uint8_t> bytes;
    for (uint32_t i : idx) {
      if (component_type == kUByte) bytes.push_back(uint8_t(i));
      else if (component_type == kUShort) { uint16_t x = uint16_t(i); append(bytes, &x, 2); }
      else append(bytes, &i, 4);
    }
    return accessor(view(bytes), component_type, idx.size(), "SCALAR");
  }

  int mesh(const std::vector<std::string>& primitives, const std::string& name = "") {
    std::string s = "{";
    if (!name.empty()) s += "\"name\":\"" + name + "\",";
    s += "\"primitives\":[";
    for (size_t i = 0; i < primitives.size(); ++i) s += (i ? "," : "") + primitives[i];
    return add(meshes, s + "]}");
  }
  int mesh(const std::string& primitive_json, const std::string& name = "") { return mesh(std::vector<std::string>{primitive_json}, name); }
  int node(const std::string& json) { return add(nodes, json); }
  int material(const std::string& json) { return add(materials, json); }
  int texture(const std::string& json) { return add(textures, json); }
  int sampler(const std::string& json) { return add(samplers, json); }
  int camera(const std::string& json) { return add(cameras, json); }
  int image(const std::string& json) { return add(images, json); }
  // An image stored as a file next to the glTF (written now, under output_path) or as a data URI.
  int image_file(const std::string& file_name, const std::vector<uint8_t>& png) {
    write_bytes(output_path(file_name), png.data(), png.size());
    return image("{\"uri\":\"" + file_name + "\"}");
  }
  int image_data_uri(const std::vector<uint8_t>& png, const std::string& name = "") {
    return image("{" + (name.empty() ? std::string() : "\"name\":\"" + name + "\",") + "\"uri\":\"data:image/png;base64," +
                 base64(png) + "\"}");
  }
  void root(int node_index) { scene_nodes.push_back(node_index); }

  // The glTF JSON. buffer_uri: "" leaves the uri out (GLB), anything else is written as given.
  std::string json(const std::string& buffer_uri) const {
    std::string s = "{\"asset\":{\"version\":\"2.0\",\"generator\":\"rfpt tests\"}";
    if (!extensions_used.empty()) s += ",\"extensionsUsed\":" + string_array(extensions_used);
    if (!extensions_required.empty()) s += ",\"extensionsRequired\":" + string_array(extensions_required);
    if (!scene_nodes.empty()) {
      s += ",\"scene\":0,\"scenes\":[{\"nodes\":[";
      for (size_t i = 0; i < scene_nodes.size(); ++i) s += (i ? "," : "") + std::to_string(scene_nodes[i]);
      s += "]}]";
    }
    s += member("nodes", nodes) + member("meshes", meshes) + member("accessors", accessors) +
         member("bufferViews", buffer_views) + member("materials", materials) + member("textures", textures) +
         member("images", images) + member("samplers", samplers) + member("cameras", cameras) +
         member("animations", animations) + member("skins", skins);
    if (!lights.empty()) s += ",\"extensions\":{\"KHR_lights_punctual\":{" + member("lights", lights).substr(1) + "}}";
    size_t length = buffer_length >= 0 ? size_t(buffer_length) : bin.size();
    if (!bin.empty() || buffer_length >= 0) {
      s += ",\"buffers\":[{\"byteLength\":" + std::to_string(length);
      if (!buffer_uri.empty()) s += ",\"uri\":\"" + buffer_uri + "\"";
      s += buffer_extra + "}]";
    }
    return s + "}";
  }

  // NAME.gltf with its buffer in NAME.bin, both under output_path; returns the .gltf path.
  std::string write_gltf(const std::string& name) const {
    write_bytes(output_path(name + ".bin"), bin.data(), bin.size());
    std::string path = output_path(name + ".gltf");
    write_text(path, json(name + ".bin"));
    return path;
  }
  // NAME.gltf with the buffer inline as a base64 data URI.
  std::string write_embedded(const std::string& name) const {
    std::string path = output_path(name + ".gltf");
    write_text(path, json("data:application/octet-stream;base64," + base64(bin)));
    return path;
  }
  std::vector<uint8_t> glb_bytes() const {
    std::string j = json("");
    while (j.size() % 4) j += ' ';
    std::vector<uint8_t> b = bin;
    while (b.size() % 4) b.push_back(0);
    std::vector<uint8_t> out;
    uint32_t total = uint32_t(12 + 8 + j.size() + (b.empty() ? 0 : 8 + b.size()));
    append_u32(out, 0x46546C67u);  // "glTF"
    append_u32(out, 2);
    append_u32(out, total);
    append_u32(out, uint32_t(j.size()));
    append_u32(out, 0x4E4F534Au);  // "JSON"
    append(out, j.data(), j.size());
    if (!b.empty()) {
      append_u32(out, uint32_t(b.size()));
      append_u32(out, 0x004E4942u);  // "BIN\0"
      append(out, b.data(), b.size());
    }
    return out;
  }
  std::string write_glb(const std::string& name) const {
    std::string path = output_path(name + ".glb");
    auto bytes = glb_bytes();
    write_bytes(path, bytes.data(), bytes.size());
    return path;
  }

 private:
  static int add(std::vector<std::string>& list, const std::string& json) {
    list.push_back(json);
    return int(list.size()) - 1;
  }
  static void append(std::vector<uint8_t>& out, const void* data, size_t n) {
    out.insert(out.end(), static_cast<const uint8_t*>(data), static_cast<const uint8_t*>(data) + n);
  }
  static void append_u32(std::vector<uint8_t>& out, uint32_t v) {
    uint8_t b[4] = {uint8_t(v), uint8_t(v >> 8), uint8_t(v >> 16), uint8_t(v >> 24)};
    append(out, b, 4);
  }
  static std::string member(const char* name, const std::vector<std::string>& list) {
    if (list.empty()) return "";
    std::string s = ",\"" + std::string(name) + "\":[";
    for (size_t i = 0; i < list.size(); ++i) s += (i ? "," : "") + list[i];
    return s + "]";
  }
  static std::string string_array(const std::vector<std::string>& v) {
    std::string s = "[";
    for (size_t i = 0; i < v.size(); ++i) s += (i ? ",\"" : "\"") + v[i] + "\"";
    return s + "]";
  }
};

// A quad c +- a +- b facing cross(a, b), uv (0,0) at c - a + b and (1,1) at c + a - b (v runs
// along -b, as glTF's v runs down the image).
inline int quad_mesh(GltfWriter& w, glm::vec3 c, glm::vec3 a, glm::vec3 b, int material) {
  glm::vec3 n = glm::normalize(glm::cross(a, b));
  int pos = w.vec3s({c - a - b, c + a - b, c + a + b, c - a + b});
  int nrm = w.vec3s({n, n, n, n});
  int uv = w.vec2s({{0, 1}, {1, 1}, {1, 0}, {0, 0}});
  int idx = w.indices({0, 1, 2, 0, 2, 3});
  return w.mesh(primitive({{"POSITION", pos}, {"NORMAL", nrm}, {"TEXCOORD_0", uv}}, idx, material));
}
inline void add_node(GltfWriter& w, int mesh) { w.root(w.node("{\"mesh\":" + std::to_string(mesh) + "}")); }

}  // namespace rfpt::test
