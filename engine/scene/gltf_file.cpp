// Reading a glTF file or buffer: the checks that must come before tinygltf parses it (JSON depth,
// image formats and sizes, image bufferViews), tinygltf itself, extensionsRequired, and the entry
// points load_scene and load_scene_from_memory. What is parsed becomes a Scene in gltf_loader.cpp.
#include <stb_image.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>

#include "scene/builtin_assets.h"
#include "scene/environment.h"
#include "scene/gltf_extensions.h"
#include "scene/gltf_internal.h"
#include "util/errors.h"

namespace rfpt {

namespace {

// glTF 2.0 images are PNG or JPEG; stb_image would also decode BMP, TGA, PSD, GIF, HDR, PIC and
// PNM, whose headers can claim any size with no pixel data behind it. Sizes are checked from the
// header before anything is decoded: at most kMaxImageSide (Vulkan's usual maxImageDimension2D) on
// a side and kMaxImageTexels in all, so a small file cannot make the loader allocate gigabytes.
constexpr int kMaxImageSide = 16384;
constexpr long long kMaxImageTexels = 1ll << 26;  // 8192 x 8192: 256 MB as RGBA8
std::string image_format_error(const unsigned char* bytes, int size) {
  static const unsigned char png[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  bool is_png = size >= 8 && std::memcmp(bytes, png, 8) == 0;
  bool is_jpeg = size >= 3 && bytes[0] == 0xff && bytes[1] == 0xd8 && bytes[2] == 0xff;
  if (!is_png && !is_jpeg) return "is neither PNG nor JPEG (the image formats of glTF 2.0)";
  int w = 0, h = 0, comp = 0;
  if (!stbi_info_from_memory(bytes, size, &w, &h, &comp)) return std::string("has a broken ") + (is_png ? "PNG" : "JPEG") + " header";
  if (w <= 0 || h <= 0 || w > kMaxImageSide || h > kMaxImageSide || (long long)w * h > kMaxImageTexels)
    return "is " + std::to_string(w) + "x" + std::to_string(h) + ", beyond what rfpt loads (" + std::to_string(kMaxImageSide) +
           " on a side, " + std::to_string(kMaxImageTexels) + " texels)";
  return "";
}

// tinygltf's image loader, called with the model being parsed as user data: tinygltf hands an
// image's bufferView to the decoder as &buffer.data[byteOffset] and byteLength without checking
// either against the buffer, so check them here first (buffers and bufferViews are parsed by then).
bool load_image_checked(tinygltf::Image* image, const int index, std::string* err, std::string* warn, int req_width,
                        int req_height, const unsigned char* bytes, int size, void* user_data) {
  if (image->bufferView >= 0) {
    const auto& model = *static_cast<const tinygltf::Model*>(user_data);
    std::string bad;
    if (size_t(image->bufferView) >= model.bufferViews.size()) {
      bad = "bufferView " + std::to_string(image->bufferView) + " out of range";
    } else {
      const auto& bv = model.bufferViews[image->bufferView];
      size_t have = bv.buffer >= 0 && size_t(bv.buffer) < model.buffers.size() ? model.buffers[bv.buffer].data.size() : 0;
      if (bv.byteOffset > have || bv.byteLength > have - bv.byteOffset || bv.byteLength > size_t(INT32_MAX))
        bad = "bufferView " + std::to_string(image->bufferView) + " exceeds buffer " + std::to_string(bv.buffer) + " (byteOffset " +
              std::to_string(bv.byteOffset) + " + byteLength " + std::to_string(bv.byteLength) + " > " + std::to_string(have) + " bytes)";
    }
    if (!bad.empty()) {
      if (err) *err += "image " + std::to_string(index) + " " + bad + "\n";
      return false;
    }
  }
  if (std::string bad = image_format_error(bytes, size); !bad.empty()) {
    if (err) *err += "image " + std::to_string(index) + (image->uri.rfind("data:", 0) == 0 || image->uri.empty() ? "" : " ('" + image->uri + "')") + " " + bad + "\n";
    return false;
  }
  return tinygltf::LoadImageData(image, index, err, warn, req_width, req_height, bytes, size, nullptr);
}

bool ends_with(const std::string& s, const std::string& suf) {
  return s.size() >= suf.size() && std::equal(suf.rbegin(), suf.rend(), s.rbegin(), [](char a, char b) { return std::tolower(a) == std::tolower(b); });
}

std::string first_line(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
  for (auto& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  return s;
}

// tinygltf turns "extras" and "extensions" into tinygltf::Value by recursion, one stack frame per
// nesting level: 20000 nested arrays (40 KB) overflow the stack (ASan; the release build
// segfaults). glTF itself nests a few levels, so the JSON is scanned first and refused beyond
// kMaxJsonDepth.
constexpr int kMaxJsonDepth = 128;
std::string json_nesting_error(const char* text, size_t n) {
  int depth = 0;
  bool in_string = false;
  for (size_t i = 0; i < n; ++i) {
    char c = text[i];
    if (in_string) {
      if (c == '\\') ++i;
      else if (c == '"') in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxJsonDepth) return "JSON nested deeper than " + std::to_string(kMaxJsonDepth) + " levels";
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return "";
}
// The JSON chunk of a GLB (header: magic, version, length; chunk: length, "JSON", data), clipped
// to the bytes present; a malformed header is left to tinygltf.
std::pair<const char*, size_t> glb_json_chunk(const uint8_t* data, size_t size) {
  if (size < 20) return {nullptr, 0};
  uint32_t len;
  std::memcpy(&len, data + 12, 4);
  return {reinterpret_cast<const char*>(data + 20), std::min<size_t>(len, size - 20)};
}

// What tinygltf parsed, checked and turned into a Scene. extensionsRequired is read before the
// buffers, so an unimplemented one is reported even when tinygltf failed on the data it encodes.
Scene build_scene(const tinygltf::Model& model, bool ok, const std::string& err, const std::string& warn, const std::string& source,
                  const LoadOptions& options) {
  auto missing = unimplemented_gltf_extensions(model.extensionsRequired);
  if (!missing.empty()) {
    std::string list;
    for (auto& e : missing) list += (list.empty() ? "" : ", ") + e;
    throw InputError(source + ": requires glTF extension" + (missing.size() > 1 ? "s " : " ") + first_line(list) +
                     ", which rfpt does not implement");
  }
  // tinygltf requires a skin's inverseBindMatrices, which glTF makes optional (identity matrices,
  // 3.7.3.1): its complaint about a missing one is no error.
  std::string errors;
  {
    std::stringstream lines(err);
    std::string line;
    while (std::getline(lines, line))
      if (!line.empty() && line != "'inverseBindMatrices' property is missing in Skin.") errors += line + "\n";
  }
  if (!ok || !errors.empty()) throw InputError(source + ": " + first_line(errors.empty() ? "tinygltf could not parse the file" : errors));
  gltf::Loader loader(model, source, options);
  loader.scene.source = source;
  loader.scene.bvh = options.bvh;
  if (!warn.empty()) loader.scene.warnings.push_back(source + ": " + first_line(warn));
  loader.run();
  apply_environment(loader.scene, options.environment);
  return std::move(loader.scene);
}


// A scene held in memory has no directory: every external URI is refused (nothing is read from disk).
// "Exists" is true so that tinygltf goes on to no_read, whose message says why.
bool no_file_exists(const std::string&, void*) { return true; }
std::string no_expand(const std::string& path, void*) { return path; }
bool no_read(std::vector<unsigned char>*, std::string* err, const std::string& path, void*) {
  if (err) *err += "external file '" + path + "' cannot be read: a scene loaded from memory must embed its buffers and images\n";
  return false;
}
bool no_write(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
  if (err) *err += "no file can be written\n";
  return false;
}

}  // namespace

Camera frame_bounds(const glm::vec3& lo, const glm::vec3& hi, float yfov) {
  Camera c;
  glm::vec3 center = 0.5f * (lo + hi);
  float radius = std::max(0.5f * glm::length(hi - lo), 1e-6f);
  float dist = radius / std::sin(0.5f * yfov);
  c.name = "framing";
  c.yfov = yfov;
  c.forward = glm::vec3(0, 0, -1);
  c.up = glm::vec3(0, 1, 0);
  c.position = center - c.forward * dist;
  return c;
}

std::vector<std::string> builtin_scene_names() {
  std::vector<std::string> names;
  for (size_t i = 0; i < kBuiltinAssetCount; ++i) names.push_back(kBuiltinAssets[i].name);
  return names;
}

Scene load_scene(const std::string& source, const LoadOptions& options) {
  if (!(options.scale > 0.0f) || !std::isfinite(options.scale)) throw InputError(source + ": scene scale must be a positive finite number");
  tinygltf::TinyGLTF gltf;
  tinygltf::Model model;
  gltf.SetImageLoader(load_image_checked, &model);
  std::string err, warn;
  bool ok = false;
  if (source.rfind("builtin:", 0) == 0) {
    std::string name = source.substr(8);
    const BuiltinAsset* asset = nullptr;
    for (size_t i = 0; i < kBuiltinAssetCount; ++i)
      if (name == kBuiltinAssets[i].name) asset = &kBuiltinAssets[i];
    if (!asset) {
      std::string list;
      for (auto& n : builtin_scene_names()) list += (list.empty() ? "" : ", ") + n;
      throw InputError(source + ": no such built-in scene (have: " + list + ")");
    }
    ok = gltf.LoadASCIIFromString(&model, &err, &warn, asset->gltf, (unsigned)std::strlen(asset->gltf), "");
  } else {
    std::ifstream probe(source, std::ios::binary);
    if (!probe) throw InputError(source + ": cannot open file");
    char magic[4] = {0, 0, 0, 0};
    probe.read(magic, 4);
    bool glb = std::memcmp(magic, "glTF", 4) == 0;
    if (!glb && !ends_with(source, ".gltf") && !ends_with(source, ".glb"))
      throw InputError(source + ": not a .gltf or .glb file");
    if (ends_with(source, ".glb") && !glb) throw InputError(source + ": not a binary glTF (bad magic)");
    {
      // Only the JSON (a GLB's first chunk) is read for the nesting check; tinygltf reads the file itself.
      std::ifstream f(source, std::ios::binary);
      std::vector<char> head(20, 0);
      size_t json_size = SIZE_MAX, offset = 0;
      if (glb) {  // the JSON chunk's length, clipped below to what the file holds
        uint32_t len = 0;
        if (f.read(head.data(), 20).gcount() == 20) std::memcpy(&len, head.data() + 12, 4);
        json_size = len;
        offset = 20;
      }
      std::vector<char> text;
      f.clear();
      f.seekg(std::streamoff(offset));
      for (char buf[65536]; json_size > text.size() && f.read(buf, sizeof buf).gcount() > 0;)
        text.insert(text.end(), buf, buf + std::min<size_t>(size_t(f.gcount()), json_size - text.size()));
      if (std::string bad = json_nesting_error(text.data(), text.size()); !bad.empty()) throw InputError(source + ": " + bad);
    }
    ok = glb ? gltf.LoadBinaryFromFile(&model, &err, &warn, source) : gltf.LoadASCIIFromFile(&model, &err, &warn, source);
  }
  return build_scene(model, ok, err, warn, source, options);
}

Scene load_scene_from_memory(const uint8_t* data, size_t size, const std::string& name, const LoadOptions& options) {
  if (!(options.scale > 0.0f) || !std::isfinite(options.scale)) throw InputError(name + ": scene scale must be a positive finite number");
  if (size > size_t(UINT32_MAX)) throw InputError(name + ": larger than 4 GiB");
  if (size == 0 || data == nullptr) throw InputError(name + ": empty");
  tinygltf::TinyGLTF gltf;
  tinygltf::Model model;
  gltf.SetImageLoader(load_image_checked, &model);
  gltf.SetFsCallbacks(tinygltf::FsCallbacks{no_file_exists, no_expand, no_read, no_write, nullptr});
  std::string err, warn;
  bool glb = size >= 4 && std::memcmp(data, "glTF", 4) == 0;
  auto json = glb ? glb_json_chunk(data, size) : std::make_pair(reinterpret_cast<const char*>(data), size);
  if (std::string bad = json_nesting_error(json.first, json.second); !bad.empty()) throw InputError(name + ": " + bad);
  bool ok = glb ? gltf.LoadBinaryFromMemory(&model, &err, &warn, data, (unsigned)size, "")
                : gltf.LoadASCIIFromString(&model, &err, &warn, reinterpret_cast<const char*>(data), (unsigned)size, "");
  return build_scene(model, ok, err, warn, name, options);
}


}  // namespace rfpt
