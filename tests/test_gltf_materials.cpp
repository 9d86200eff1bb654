// glTF material extensions on the loader side (CPU only): KHR_materials_transmission, _ior,
// _volume, _specular textures and KHR_texture_transform on every slot, their defaults, and bad
// values, each of which must be one InputError line naming the file, the material and the value.
#include <gtest/gtest.h>

#include <cmath>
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

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// One unit triangle with texcoords using material 0, plus a 1x1 image and texture 0 over it.
GltfWriter material_scene(const std::string& material_json, int extra_textures = 0) {
  GltfWriter w;
  int img = w.image_data_uri(png_bytes(1, 1, 4, {200, 100, 50, 128}));
  for (int i = 0; i <= extra_textures; ++i) w.texture("{\"source\":" + std::to_string(img) + "}");
  w.material(material_json);
  int pos = w.vec3s({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
  int uv = w.vec2s({{0, 0}, {1, 0}, {0, 1}});
  w.root(w.node("{\"mesh\":" + std::to_string(w.mesh(primitive({{"POSITION", pos}, {"TEXCOORD_0", uv}}, -1, 0))) + "}"));
  return w;
}

std::string expect_error(const std::string& path, std::initializer_list<const char*> causes) {
  try {
    load_scene(path);
  } catch (const InputError& e) {
    std::string m = e.what();
    EXPECT_EQ(m.rfind(path, 0), 0u) << "message does not start with the path: " << m;
    EXPECT_FALSE(contains(m, "\n")) << "message is not one line: " << m;
    for (const char* c : causes) EXPECT_TRUE(contains(m, c)) << "'" << c << "' missing from: " << m;
    return m;
  }
  ADD_FAILURE() << path << ": loaded without an error";
  return "";
}

const TextureBinding& binding(const Scene& s, int slot) {
  static TextureBinding none{};
  EXPECT_GE(slot, 0);
  EXPECT_LT(slot, (int)s.textures.size());
  return slot >= 0 && slot < (int)s.textures.size() ? s.textures[slot] : none;
}

TEST(GltfMaterials, TransmissionIorVolumeAndSpecularTextures) {
  GltfWriter w = material_scene(R"({"name":"glass","extensions":{
      "KHR_materials_transmission":{"transmissionFactor":0.6,"transmissionTexture":{"index":0}},
      "KHR_materials_ior":{"ior":1.33},
      "KHR_materials_volume":{"thicknessFactor":0.2,"attenuationColor":[0.5,0.6,0.7],"attenuationDistance":2.5},
      "KHR_materials_specular":{"specularFactor":0.4,"specularTexture":{"index":0},
                                "specularColorFactor":[0.9,0.8,2.0],"specularColorTexture":{"index":0}}}})");
  w.extensions_used = {"KHR_materials_transmission", "KHR_materials_ior", "KHR_materials_volume", "KHR_materials_specular"};
  std::string path = w.write_gltf("mat_ext");
  Scene s = load_scene(path);
  const gpu::Material& m = s.materials.at(0);
  EXPECT_NEAR(m.transmission, 0.6f, kEps);
  EXPECT_NEAR(m.ior, 1.33f, kEps);
  EXPECT_NEAR(m.thickness, 0.2f, kEps);
  EXPECT_NEAR(m.attenuation.x, 0.5f, kEps);
  EXPECT_NEAR(m.attenuation.y, 0.6f, kEps);
  EXPECT_NEAR(m.attenuation.z, 0.7f, kEps);
  EXPECT_NEAR(m.attenuation.w, 2.5f, kEps);
  EXPECT_NEAR(m.specular.w, 0.4f, kEps);
  EXPECT_NEAR(m.specular.z, 2.0f, kEps);  // specularColorFactor may exceed 1
  // Colour spaces: transmission (R) and specular (A) are linear data, specularColor is sRGB.
  EXPECT_FALSE(binding(s, m.transmission_tex).srgb);
  EXPECT_FALSE(binding(s, m.specular_tex).srgb);
  EXPECT_TRUE(binding(s, m.specular_color_tex).srgb);
  EXPECT_EQ(m.transmission_tex, m.specular_tex);  // same texture, same colour space, no transform: one slot
  EXPECT_NE(m.specular_tex, m.specular_color_tex);
  for (auto& msg : s.warnings) EXPECT_FALSE(contains(msg, "ignored")) << msg;
  uint32_t f = s.features();
  EXPECT_TRUE(f & RFPT_FEATURE_TRANSMISSION);
  EXPECT_TRUE(f & RFPT_FEATURE_VOLUME);
  EXPECT_TRUE(f & RFPT_FEATURE_SPECULAR_TEXTURES);
  EXPECT_FALSE(f & RFPT_FEATURE_TEXTURE_TRANSFORM);
  EXPECT_FALSE(f & RFPT_FEATURE_ALPHA);
}

TEST(GltfMaterials, ExtensionDefaults) {
  GltfWriter w = material_scene(R"({"extensions":{"KHR_materials_transmission":{},"KHR_materials_ior":{},
      "KHR_materials_volume":{},"KHR_materials_specular":{}}})");
  w.material(R"({"extensions":{"KHR_materials_ior":{"ior":0},"KHR_materials_volume":{"thicknessFactor":1}}})");
  w.material("{}");
  Scene s = load_scene(w.write_gltf("mat_defaults"));
  ASSERT_EQ(s.materials.size(), 4u);
  for (size_t i : {0u, 2u, 3u}) {  // empty extension objects, no extensions, the default material
    const gpu::Material& m = s.materials[i];
    SCOPED_TRACE("material " + std::to_string(i));
    EXPECT_EQ(m.transmission, 0.0f);
    EXPECT_EQ(m.transmission_tex, RFPT_NO_TEXTURE);
    EXPECT_NEAR(m.ior, 1.5f, kEps);
    EXPECT_EQ(m.thickness, 0.0f);  // thin-walled
    EXPECT_EQ(m.attenuation, glm::vec4(1, 1, 1, 0));  // white, no attenuation distance
    EXPECT_EQ(m.specular, glm::vec4(1.0f));
    EXPECT_EQ(m.specular_tex, RFPT_NO_TEXTURE);
    EXPECT_EQ(m.specular_color_tex, RFPT_NO_TEXTURE);
  }
  // ior 0 is the specification's specular-glossiness mode (an infinite IOR), kept as 0.
  EXPECT_EQ(s.materials[1].ior, 0.0f);
  EXPECT_EQ(s.materials[1].thickness, 1.0f);
  EXPECT_EQ(s.materials[1].attenuation.w, 0.0f);  // a volume without attenuationDistance does not absorb
  EXPECT_EQ(s.features() & (RFPT_FEATURE_TRANSMISSION | RFPT_FEATURE_VOLUME | RFPT_FEATURE_SPECULAR_TEXTURES), 0u);
}

TEST(GltfMaterials, ExporterRoundingIsClampedNotRefused) {
  GltfWriter w = material_scene(R"({"pbrMetallicRoughness":{"baseColorFactor":[1.0000001,1,1,1],"roughnessFactor":-0.0000001},
      "extensions":{"KHR_materials_transmission":{"transmissionFactor":1.000001}}})");
  Scene s = load_scene(w.write_gltf("mat_rounding"));
  EXPECT_EQ(s.materials.at(0).base_color.x, 1.0f);
  EXPECT_EQ(s.materials.at(0).roughness, 0.0f);
  EXPECT_EQ(s.materials.at(0).transmission, 1.0f);
}

TEST(GltfMaterials, BadValuesAreOneLineErrors) {
  struct Case {
    const char* name;
    std::string json;
    std::vector<const char*> causes;
  };
  const std::string t = R"({"name":"bad","extensions":{)";
  std::vector<Case> cases = {
      {"transmission_high", t + R"("KHR_materials_transmission":{"transmissionFactor":1.5}}})", {"transmissionFactor", "1.5", "[0, 1]"}},
      {"transmission_neg", t + R"("KHR_materials_transmission":{"transmissionFactor":-0.1}}})", {"transmissionFactor", "-0.1"}},
      {"transmission_text", t + R"("KHR_materials_transmission":{"transmissionFactor":"x"}}})", {"transmissionFactor", "number"}},
      {"transmission_tex", t + R"("KHR_materials_transmission":{"transmissionTexture":{"index":-2}}}})", {"transmissionTexture", "index"}},
      {"transmission_tex_range", t + R"("KHR_materials_transmission":{"transmissionTexture":{"index":7}}}})", {"transmissionTexture", "texture 7 out of range"}},
      {"ior_low", t + R"("KHR_materials_ior":{"ior":0.5}}})", {"ior", "0.5", ">= 1 or 0"}},
      {"ior_neg", t + R"("KHR_materials_ior":{"ior":-1}}})", {"ior", "-1"}},
      {"thickness_neg", t + R"("KHR_materials_volume":{"thicknessFactor":-1}}})", {"thicknessFactor", "-1"}},
      {"distance_zero", t + R"("KHR_materials_volume":{"attenuationDistance":0}}})", {"attenuationDistance", "> 0"}},
      {"distance_neg", t + R"("KHR_materials_volume":{"attenuationDistance":-2}}})", {"attenuationDistance"}},
      {"atten_color_high", t + R"("KHR_materials_volume":{"attenuationColor":[2,0,0]}}})", {"attenuationColor", "2"}},
      {"atten_color_short", t + R"("KHR_materials_volume":{"attenuationColor":[1,1]}}})", {"attenuationColor", "3 numbers"}},
      {"specular_high", t + R"("KHR_materials_specular":{"specularFactor":2}}})", {"specularFactor", "2"}},
      {"specular_color_neg", t + R"("KHR_materials_specular":{"specularColorFactor":[-1,0,0]}}})", {"specularColorFactor", "-1"}},
      {"specular_tex", t + R"("KHR_materials_specular":{"specularColorTexture":{"index":"a"}}}})", {"specularColorTexture", "index"}},
      {"strength_neg", t + R"("KHR_materials_emissive_strength":{"emissiveStrength":-1}}})", {"emissiveStrength", "-1"}},
      {"transform_scale", R"({"name":"bad","emissiveTexture":{"index":0,"extensions":{"KHR_texture_transform":{"scale":[1]}}}})",
       {"emissiveTexture", "KHR_texture_transform", "scale", "2 numbers"}},
      {"transform_rotation", R"({"name":"bad","normalTexture":{"index":0,"extensions":{"KHR_texture_transform":{"rotation":"r"}}}})",
       {"normalTexture", "rotation", "number"}},
      {"transform_texcoord", R"({"name":"bad","pbrMetallicRoughness":{"baseColorTexture":{"index":0,"extensions":{"KHR_texture_transform":{"texCoord":-1}}}}})",
       {"baseColorTexture", "texCoord"}},
      {"base_color_high", R"({"name":"bad","pbrMetallicRoughness":{"baseColorFactor":[2,0,0,1]}})", {"baseColorFactor", "2", "[0, 1]"}},
      {"metallic_high", R"({"name":"bad","pbrMetallicRoughness":{"metallicFactor":1.5}})", {"metallicFactor", "1.5"}},
      {"roughness_neg", R"({"name":"bad","pbrMetallicRoughness":{"roughnessFactor":-0.5}})", {"roughnessFactor", "-0.5"}},
      {"emissive_neg", R"({"name":"bad","emissiveFactor":[0,-1,0]})", {"emissiveFactor", "-1"}},
      {"alpha_mode", R"({"name":"bad","alphaMode":"SOMETIMES"})", {"alphaMode", "SOMETIMES"}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    std::string path = material_scene(c.json).write_gltf(std::string("mat_bad_") + c.name);
    std::string m = expect_error(path, {"material 0 'bad'"});
    for (const char* cause : c.causes) EXPECT_TRUE(contains(m, cause)) << "'" << cause << "' missing from: " << m;
  }
}

// KHR_texture_transform with offset (0.25, -0.5), rotation 0.3 and scale (2, 3): rows of T * R * S.
const std::string kTransform = R"({"offset":[0.25,-0.5],"rotation":0.3,"scale":[2,3]})";

void expect_transform(const TextureBinding& b, float offset_u, float offset_v, float rotation, float su, float sv) {
  float c = std::cos(rotation), s = std::sin(rotation);
  EXPECT_NEAR(b.row0.x, c * su, kEps);
  EXPECT_NEAR(b.row0.y, s * sv, kEps);
  EXPECT_NEAR(b.row0.z, offset_u, kEps);
  EXPECT_NEAR(b.row1.x, -s * su, kEps);
  EXPECT_NEAR(b.row1.y, c * sv, kEps);
  EXPECT_NEAR(b.row1.z, offset_v, kEps);
}

TEST(GltfMaterials, TextureTransformOnEverySlot) {
  auto tt = [](const char* extra = "") { return std::string(R"("extensions":{"KHR_texture_transform":)") + kTransform + "}" + extra; };
  std::string ext_tex = "{\"index\":0," + tt() + "}";
  GltfWriter w = material_scene(
      "{\"pbrMetallicRoughness\":{\"baseColorTexture\":{\"index\":0," + tt() + "},\"metallicRoughnessTexture\":{\"index\":0," + tt() +
      "}},\"normalTexture\":{\"index\":0," + tt() + "},\"emissiveTexture\":{\"index\":0," + tt() + "},\"emissiveFactor\":[1,1,1]," +
      "\"extensions\":{\"KHR_materials_specular\":{\"specularTexture\":" + ext_tex + ",\"specularColorTexture\":" + ext_tex +
      "},\"KHR_materials_transmission\":{\"transmissionTexture\":" + ext_tex + "}}}");
  // A second material: the same texture with no transform, and with another one.
  w.material(R"({"pbrMetallicRoughness":{"baseColorTexture":{"index":0}},
      "emissiveTexture":{"index":0,"extensions":{"KHR_texture_transform":{"offset":[0.5,0]}}},"emissiveFactor":[1,1,1]})");
  w.extensions_used = {"KHR_texture_transform", "KHR_materials_specular", "KHR_materials_transmission"};
  Scene s = load_scene(w.write_gltf("mat_transform"));
  const gpu::Material& m = s.materials.at(0);
  for (int slot : {m.base_color_tex, m.metallic_roughness_tex, m.normal_tex, m.emissive_tex, m.specular_tex, m.specular_color_tex,
                   m.transmission_tex}) {
    SCOPED_TRACE("slot " + std::to_string(slot));
    const TextureBinding& b = binding(s, slot);
    EXPECT_TRUE(b.has_transform());
    expect_transform(b, 0.25f, -0.5f, 0.3f, 2.0f, 3.0f);
  }
  // The transform is part of the binding: sRGB baseColor and emissive with the same transform
  // share one slot, linear data another; the untransformed baseColor and the offset emissive of
  // material 1 each get their own.
  EXPECT_EQ(m.base_color_tex, m.emissive_tex);
  EXPECT_EQ(m.base_color_tex, m.specular_color_tex);
  EXPECT_EQ(m.metallic_roughness_tex, m.normal_tex);
  EXPECT_NE(m.base_color_tex, m.metallic_roughness_tex);
  const gpu::Material& m1 = s.materials.at(1);
  EXPECT_NE(m1.base_color_tex, m.base_color_tex);
  EXPECT_FALSE(binding(s, m1.base_color_tex).has_transform());
  EXPECT_NE(m1.emissive_tex, m1.base_color_tex);
  expect_transform(binding(s, m1.emissive_tex), 0.5f, 0.0f, 0.0f, 1.0f, 1.0f);
  EXPECT_EQ(s.textures.size(), 4u);
  EXPECT_TRUE(s.features() & RFPT_FEATURE_TEXTURE_TRANSFORM);
}

TEST(GltfMaterials, TextureTransformTexCoordOverrideWarns) {
  // texCoord 1 in the transform overrides the textureInfo's 0; only TEXCOORD_0 exists here.
  GltfWriter w = material_scene(R"({"emissiveFactor":[1,1,1],"emissiveTexture":{"index":0,"texCoord":0,
      "extensions":{"KHR_texture_transform":{"texCoord":1}}}})");
  std::string path = w.write_gltf("mat_transform_texcoord");
  Scene s = load_scene(path);
  bool warned = false;
  for (auto& msg : s.warnings) warned = warned || (contains(msg, "TEXCOORD_1") && contains(msg, "emissiveTexture") && msg.rfind(path, 0) == 0);
  EXPECT_TRUE(warned);
  EXPECT_FALSE(binding(s, s.materials.at(0).emissive_tex).has_transform());  // texCoord alone moves nothing
}

TEST(GltfMaterials, TextureWithoutSourceIsUntexturedWithAWarning) {
  // glTF allows a texture without "source" (an extension such as KHR_texture_basisu supplies it).
  GltfWriter w = material_scene(R"({"pbrMetallicRoughness":{"baseColorTexture":{"index":1}}})");
  w.texture("{}");
  std::string path = w.write_gltf("mat_texture_no_source");
  Scene s = load_scene(path);
  EXPECT_EQ(s.materials.at(0).base_color_tex, RFPT_NO_TEXTURE);
  bool warned = false;
  for (auto& msg : s.warnings) warned = warned || (contains(msg, "texture 1 has no image source") && msg.rfind(path, 0) == 0);
  EXPECT_TRUE(warned);
}

TEST(GltfMaterials, BlendAndMaskNeedTheAlphaFeature) {
  GltfWriter w = material_scene(R"({"alphaMode":"BLEND","pbrMetallicRoughness":{"baseColorFactor":[1,1,1,0.3]}})");
  Scene s = load_scene(w.write_gltf("mat_blend"));
  EXPECT_EQ(s.materials.at(0).alpha_mode, RFPT_ALPHA_BLEND);
  EXPECT_NEAR(s.materials.at(0).base_color.w, 0.3f, kEps);
  EXPECT_TRUE(s.features() & RFPT_FEATURE_ALPHA);
  Scene o = load_scene(material_scene("{}").write_gltf("mat_opaque"));
  EXPECT_FALSE(o.features() & RFPT_FEATURE_ALPHA);
}

}  // namespace
