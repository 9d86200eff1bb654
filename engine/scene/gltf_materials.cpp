// glTF materials, textures and images: the metallic-roughness core, KHR_materials_emissive_strength,
// _specular (factors and textures), _transmission, _ior and _volume, and KHR_texture_transform on
// every texture slot. Every factor is checked (finite, within the range its specification gives);
// the first bad one is one InputError line naming the file, the material and the value.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

#include "scene/gltf_internal.h"

namespace rfpt::gltf {

namespace {

// A texture reference, from a core textureInfo or from an extension's JSON object.
struct TextureRef {
  int index = -1;
  int texcoord = 0;
  const tinygltf::Value* transform = nullptr;  // the KHR_texture_transform object, if any
};

const tinygltf::Value* member(const tinygltf::Value& v, const char* key) {
  if (!v.IsObject() || !v.Has(key)) return nullptr;
  return &v.Get(key);
}

const tinygltf::Value* transform_of(const tinygltf::ExtensionMap& ext) {
  auto it = ext.find("KHR_texture_transform");
  return it == ext.end() ? nullptr : &it->second;
}

// Reads one material (or one of its extensions) and fails with "material N 'name': ...".
struct MaterialReader {
  Loader& loader;
  std::string what;  // "material 3 'glass'"

  [[noreturn]] void fail(const std::string& msg) const { loader.fail(what + ": " + msg); }

  static std::string num(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    return buf;
  }

  // A factor that must lie in [lo, hi]. Exporters' rounding (1.0000001) is clamped, not refused.
  float check(const char* name, double v, double lo, double hi) const {
    if (!std::isfinite(v)) fail(std::string(name) + " is not a finite number");
    const double slack = 1e-5;
    if (v < lo - slack || v > hi + slack)
      fail(std::string(name) + " " + num(v) + " is outside [" + num(lo) + ", " + (std::isinf(hi) ? std::string("inf") : num(hi)) + "]");
    return (float)std::min(std::max(v, lo), hi);
  }

  // An extension's number: absent -> def; present -> a finite number in [lo, hi].
  float number(const tinygltf::Value& ext, const char* ext_name, const char* key, float def, double lo, double hi) const {
    const tinygltf::Value* v = member(ext, key);
    if (!v) return def;
    std::string name = std::string(ext_name) + " " + key;
    if (!v->IsNumber()) fail(name + " must be a number");
    return check(name.c_str(), v->GetNumberAsDouble(), lo, hi);
  }

  glm::vec3 color(const tinygltf::Value& ext, const char* ext_name, const char* key, glm::vec3 def, double lo, double hi) const {
    const tinygltf::Value* v = member(ext, key);
    if (!v) return def;
    std::string name = std::string(ext_name) + " " + key;
    if (!v->IsArray() || v->ArrayLen() != 3) fail(name + " must be 3 numbers");
    glm::vec3 c;
    for (int k = 0; k < 3; ++k) {
      if (!v->Get(k).IsNumber()) fail(name + " must be 3 numbers");
      c[k] = check(name.c_str(), v->Get(k).GetNumberAsDouble(), lo, hi);
    }
    return c;
  }

  // An extension's textureInfo object: {"index": i, "texCoord": t, "extensions": {...}}.
  TextureRef texture(const tinygltf::Value& ext, const char* ext_name, const char* key) const {
    TextureRef r;
    const tinygltf::Value* v = member(ext, key);
    if (!v) return r;
    std::string name = std::string(ext_name) + " " + key;
    const tinygltf::Value* index = member(*v, "index");
    if (!index || !index->IsInt() || index->GetNumberAsInt() < 0) fail(name + " needs a non-negative integer index");
    r.index = index->GetNumberAsInt();
    if (const tinygltf::Value* tc = member(*v, "texCoord")) {
      if (!tc->IsInt() || tc->GetNumberAsInt() < 0) fail(name + " texCoord must be a non-negative integer");
      r.texcoord = tc->GetNumberAsInt();
    }
    if (const tinygltf::Value* e = member(*v, "extensions")) r.transform = member(*e, "KHR_texture_transform");
    return r;
  }
};

// KHR_texture_transform as two rows of uv' = T * R * S * (u, v, 1). The rotation is the one
// implementations (Babylon.js, Blender, the glTF Sample Viewer) and the extension's own JSON
// example agree on: u' = cos r * u + sin r * v, v' = -sin r * u + cos r * v before the offset,
// counter-clockwise in glTF's v-down UV space. The GLSL listing of the extension text has the
// opposite sign, a known error (KhronosGroup/glTF issue #1563).
void apply_transform(const MaterialReader& r, const std::string& slot, const tinygltf::Value& t, TextureBinding& b, int& texcoord) {
  std::string name = slot + " KHR_texture_transform";
  if (!t.IsObject()) r.fail(name + " must be an object");
  auto pair = [&](const char* key, glm::vec2 def) {
    const tinygltf::Value* v = member(t, key);
    if (!v) return def;
    if (!v->IsArray() || v->ArrayLen() != 2 || !v->Get(0).IsNumber() || !v->Get(1).IsNumber()) r.fail(name + " " + key + " must be 2 numbers");
    glm::vec2 out((float)v->Get(0).GetNumberAsDouble(), (float)v->Get(1).GetNumberAsDouble());
    if (!std::isfinite(out.x) || !std::isfinite(out.y)) r.fail(name + " " + key + " is not finite");
    return out;
  };
  glm::vec2 offset = pair("offset", glm::vec2(0.0f));
  glm::vec2 scale = pair("scale", glm::vec2(1.0f));
  float rotation = r.number(t, name.c_str(), "rotation", 0.0f, -std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity());
  if (const tinygltf::Value* tc = member(t, "texCoord")) {
    if (!tc->IsInt() || tc->GetNumberAsInt() < 0) r.fail(name + " texCoord must be a non-negative integer");
    texcoord = tc->GetNumberAsInt();  // overrides the textureInfo's
  }
  float c = std::cos(rotation), s = std::sin(rotation);
  b.row0 = glm::vec3(c * scale.x, s * scale.y, offset.x);
  b.row1 = glm::vec3(-s * scale.x, c * scale.y, offset.y);
}

// The TextureBinding slot for a reference (RFPT_NO_TEXTURE without one). Slots are shared by
// references that agree on image, colour space, sampler and transform.
int texture(Loader& L, const MaterialReader& r, const TextureRef& ref, bool srgb, const std::string& slot) {
  if (ref.index < 0) return RFPT_NO_TEXTURE;
  const auto& model = L.model;
  std::string what = r.what + " " + slot;
  if (ref.index >= (int)model.textures.size()) L.fail(what + " texture " + std::to_string(ref.index) + " out of range");
  const auto& tex = model.textures[ref.index];
  // glTF lets a texture omit its source when an extension supplies one (KHR_texture_basisu,
  // EXT_texture_webp); without a source rfpt can read, the slot reads as untextured.
  if (tex.source < 0) {
    L.warn(what + " texture " + std::to_string(ref.index) + " has no image source rfpt can read; the slot is untextured");
    return RFPT_NO_TEXTURE;
  }
  if (tex.source >= (int)model.images.size()) L.fail(what + " texture " + std::to_string(ref.index) + " has no valid image");
  const auto& img = model.images[tex.source];
  if (img.width <= 0 || img.height <= 0 || img.image.empty())
    L.fail("image " + std::to_string(tex.source) + (img.uri.empty() ? "" : " ('" + img.uri + "')") + " could not be loaded");
  TextureBinding b;
  b.image = (uint32_t)tex.source;
  b.srgb = srgb;
  if (tex.sampler >= 0 && tex.sampler < (int)model.samplers.size()) {
    b.repeat_u = model.samplers[tex.sampler].wrapS != TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE;
    b.repeat_v = model.samplers[tex.sampler].wrapT != TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE;
    b.nearest = model.samplers[tex.sampler].magFilter == TINYGLTF_TEXTURE_FILTER_NEAREST;
  }
  int texcoord = ref.texcoord;
  if (ref.transform) apply_transform(r, slot, *ref.transform, b, texcoord);
  if (texcoord != 0) L.warn(what + " uses TEXCOORD_" + std::to_string(texcoord) + "; only TEXCOORD_0 is supported, using it");
  L.image_used[tex.source] = true;
  for (size_t i = 0; i < L.scene.textures.size(); ++i)
    if (L.scene.textures[i] == b) return (int)i;
  L.scene.textures.push_back(b);
  return (int)L.scene.textures.size() - 1;
}

TextureRef ref_of(const tinygltf::TextureInfo& t) { return {t.index, t.texCoord, transform_of(t.extensions)}; }
TextureRef ref_of(const tinygltf::NormalTextureInfo& t) { return {t.index, t.texCoord, transform_of(t.extensions)}; }

const tinygltf::Value* extension(const tinygltf::Material& m, const char* name) {
  auto it = m.extensions.find(name);
  if (it == m.extensions.end()) return nullptr;
  return &it->second;
}

constexpr double kInf = std::numeric_limits<double>::infinity();

gpu::Material default_material() {
  gpu::Material d{};
  d.base_color = glm::vec4(1.0f);
  d.specular = glm::vec4(1.0f);
  d.metallic = 1.0f;
  d.roughness = 1.0f;
  d.normal_scale = 1.0f;
  d.alpha_cutoff = 0.5f;
  d.ior = 1.5f;
  d.attenuation = glm::vec4(1.0f, 1.0f, 1.0f, 0.0f);  // KHR_materials_volume defaults: white, no distance
  d.base_color_tex = d.metallic_roughness_tex = d.normal_tex = d.emissive_tex = RFPT_NO_TEXTURE;
  d.specular_tex = d.specular_color_tex = d.transmission_tex = RFPT_NO_TEXTURE;
  return d;
}

gpu::Material read_material(Loader& L, const tinygltf::Material& m, const std::string& what) {
  MaterialReader r{L, what};
  gpu::Material g = default_material();
  const auto& pbr = m.pbrMetallicRoughness;
  if (pbr.baseColorFactor.size() != 4) r.fail("baseColorFactor must be 4 numbers");
  for (int k = 0; k < 4; ++k) g.base_color[k] = r.check("baseColorFactor", pbr.baseColorFactor[k], 0.0, 1.0);
  g.metallic = r.check("metallicFactor", pbr.metallicFactor, 0.0, 1.0);
  g.roughness = r.check("roughnessFactor", pbr.roughnessFactor, 0.0, 1.0);
  // emissiveFactor is [0, 1] in the specification; larger values are accepted (older exporters
  // wrote HDR emission there before KHR_materials_emissive_strength existed).
  if (m.emissiveFactor.size() != 3) r.fail("emissiveFactor must be 3 numbers");
  glm::vec3 emissive;
  for (int k = 0; k < 3; ++k) emissive[k] = r.check("emissiveFactor", m.emissiveFactor[k], 0.0, kInf);
  float strength = 1.0f;
  if (const tinygltf::Value* es = extension(m, "KHR_materials_emissive_strength"))
    strength = r.number(*es, "KHR_materials_emissive_strength", "emissiveStrength", 1.0f, 0.0, kInf);
  g.emission = glm::vec4(emissive * strength, 0.0f);
  if (!std::isfinite(g.emission.x + g.emission.y + g.emission.z)) r.fail("emissiveFactor * emissiveStrength overflows");
  g.normal_scale = r.check("normalTexture scale", m.normalTexture.scale, -kInf, kInf);
  g.alpha_cutoff = r.check("alphaCutoff", m.alphaCutoff, 0.0, kInf);
  if (m.alphaMode == "MASK") g.alpha_mode = RFPT_ALPHA_MASK;
  else if (m.alphaMode == "BLEND") g.alpha_mode = RFPT_ALPHA_BLEND;
  else if (m.alphaMode == "OPAQUE" || m.alphaMode.empty()) g.alpha_mode = RFPT_ALPHA_OPAQUE;
  else r.fail("alphaMode '" + m.alphaMode + "' is not OPAQUE, MASK or BLEND");
  g.double_sided = m.doubleSided ? 1u : 0u;
  g.base_color_tex = texture(L, r, ref_of(pbr.baseColorTexture), true, "baseColorTexture");
  g.metallic_roughness_tex = texture(L, r, ref_of(pbr.metallicRoughnessTexture), false, "metallicRoughnessTexture");
  g.normal_tex = texture(L, r, ref_of(m.normalTexture), false, "normalTexture");
  g.emissive_tex = texture(L, r, ref_of(m.emissiveTexture), true, "emissiveTexture");

  if (const tinygltf::Value* sp = extension(m, "KHR_materials_specular")) {
    const char* e = "KHR_materials_specular";
    g.specular.w = r.number(*sp, e, "specularFactor", 1.0f, 0.0, 1.0);
    glm::vec3 c = r.color(*sp, e, "specularColorFactor", glm::vec3(1.0f), 0.0, kInf);
    g.specular = glm::vec4(c, g.specular.w);
    g.specular_tex = texture(L, r, r.texture(*sp, e, "specularTexture"), false, "specularTexture");                  // A channel
    g.specular_color_tex = texture(L, r, r.texture(*sp, e, "specularColorTexture"), true, "specularColorTexture");   // RGB
  }
  if (const tinygltf::Value* tr = extension(m, "KHR_materials_transmission")) {
    const char* e = "KHR_materials_transmission";
    g.transmission = r.number(*tr, e, "transmissionFactor", 0.0f, 0.0, 1.0);
    g.transmission_tex = texture(L, r, r.texture(*tr, e, "transmissionTexture"), false, "transmissionTexture");  // R channel
  }
  if (const tinygltf::Value* io = extension(m, "KHR_materials_ior")) {
    // ior >= 1, or exactly 0: the specular-glossiness compatibility mode, an infinite IOR whose
    // Fresnel term is 1 everywhere; stored as 0 (((0 - 1) / (0 + 1))^2 = 1 gives F0 = 1 as is).
    g.ior = r.number(*io, "KHR_materials_ior", "ior", 1.5f, 0.0, kInf);
    if (g.ior != 0.0f && g.ior < 1.0f) r.fail("KHR_materials_ior ior " + MaterialReader::num(g.ior) + " must be >= 1 or 0");
  }
  if (const tinygltf::Value* vo = extension(m, "KHR_materials_volume")) {
    const char* e = "KHR_materials_volume";
    g.thickness = r.number(*vo, e, "thicknessFactor", 0.0f, 0.0, kInf);
    // thicknessTexture is not read: a path tracer measures the thickness on the geometry.
    glm::vec3 color = r.color(*vo, e, "attenuationColor", glm::vec3(1.0f), 0.0, 1.0);
    float distance = 0.0f;  // 0: none (the default, an infinite distance)
    if (member(*vo, "attenuationDistance")) {
      distance = r.number(*vo, e, "attenuationDistance", 0.0f, 0.0, kInf);
      if (!(distance > 0.0f)) r.fail("KHR_materials_volume attenuationDistance must be > 0");
    }
    g.attenuation = glm::vec4(color, distance);
  }
  return g;
}

}  // namespace

void Loader::load_materials() {
  for (size_t i = 0; i < model.materials.size(); ++i) {
    const auto& m = model.materials[i];
    std::string what = "material " + std::to_string(i) + (m.name.empty() ? "" : " '" + m.name + "'");
    scene.materials.push_back(read_material(*this, m, what));
  }
  // Default material for primitives without one: white Lambert-plus-GGX, roughness 1 (glTF default).
  scene.materials.push_back(default_material());
}

void Loader::load_images() {
  scene.images.resize(model.images.size());
  for (size_t i = 0; i < model.images.size(); ++i) {
    if (!image_used[i]) continue;
    const auto& img = model.images[i];
    Image out;
    out.width = img.width;
    out.height = img.height;
    out.name = img.uri.empty() ? img.name : img.uri;
    size_t texels = size_t(img.width) * img.height;
    int comps = img.component;
    int bytes = img.bits == 16 ? 2 : 1;
    if (comps < 1 || comps > 4 || img.image.size() < texels * comps * bytes) fail("image " + std::to_string(i) + " has an unexpected pixel layout");
    out.rgba8.resize(texels * 4);
    for (size_t t = 0; t < texels; ++t) {
      uint8_t c[4] = {0, 0, 0, 255};
      for (int k = 0; k < comps; ++k) c[k] = bytes == 2 ? img.image[(t * comps + k) * 2 + 1] : img.image[t * comps + k];
      if (comps == 1) c[1] = c[2] = c[0];
      if (comps == 2) { c[3] = c[1]; c[1] = c[2] = c[0]; }
      std::memcpy(&out.rgba8[t * 4], c, 4);
    }
    scene.images[i] = std::move(out);
  }
}

}  // namespace rfpt::gltf
