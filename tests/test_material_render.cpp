// Texture transforms and alpha in the shaders, rendered on the device: KHR_texture_transform must
// move the texels where the extension says (pixels compared with the texel pattern predicted on
// the CPU), and alphaMode BLEND must let 1 - alpha of the light through, for camera and shadow
// rays alike, with decisions independent across pixels.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "gltf_test_writer.h"
#include "test_support.h"

namespace rfpt::test {
namespace {

std::string vec_json(glm::vec3 v) { return json_floats({v.x, v.y, v.z}); }


// Black and without a specular lobe: the surface returns nothing, only emits or blocks.
const char* kBlack = R"("pbrMetallicRoughness":{"baseColorFactor":[0,0,0,1],"metallicFactor":0},
    "extensions":{"KHR_materials_specular":{"specularFactor":0}})";

// ---------------------------------------------------------------------------------------------
// KHR_texture_transform

constexpr int kTexels = 4;
uint8_t texel_value(int i, int j, int c) { return uint8_t(c == 0 ? 30 + 70 * i : c == 1 ? 30 + 70 * j : 200 - 40 * ((i + j) % 4)); }
float srgb_to_linear(uint8_t v) {
  double x = v / 255.0;
  return float(x <= 0.04045 ? x / 12.92 : std::pow((x + 0.055) / 1.055, 2.4));
}

struct UvTransform {
  glm::vec2 offset{0.0f}, scale{1.0f};
  float rotation = 0.0f;
  // uv' = T * R * S * uv with the rotation as in the loader (see gltf_materials.cpp).
  glm::vec2 apply(glm::vec2 uv, float sign = 1.0f) const {
    float c = std::cos(rotation), s = sign * std::sin(rotation);
    glm::vec2 p = uv * scale;
    return glm::vec2(c * p.x + s * p.y, -s * p.x + c * p.y) + offset;
  }
};

// An emissive quad filling a square view exactly, its emissiveTexture (4x4 texels, NEAREST,
// REPEAT) under `t`: pixel (x, y) sees uv = ((x, y) + jitter) / size.
std::string texture_transform_scene(const std::string& name, const UvTransform* t) {
  GltfWriter w;
  std::vector<uint8_t> px;
  for (int j = 0; j < kTexels; ++j)
    for (int i = 0; i < kTexels; ++i)
      for (int c = 0; c < 3; ++c) px.push_back(texel_value(i, j, c));
  int img = w.image_data_uri(png_bytes(kTexels, kTexels, 3, px));
  int smp = w.sampler(R"({"magFilter":9728,"minFilter":9728,"wrapS":10497,"wrapT":10497})");
  int tex = w.texture("{\"source\":" + std::to_string(img) + ",\"sampler\":" + std::to_string(smp) + "}");
  std::string ext;
  if (t) {
    char buf[256];
    std::snprintf(buf, sizeof buf, R"(,"extensions":{"KHR_texture_transform":{"offset":[%.9g,%.9g],"rotation":%.9g,"scale":[%.9g,%.9g]}})",
                  t->offset.x, t->offset.y, t->rotation, t->scale.x, t->scale.y);
    ext = buf;
    w.extensions_used = {"KHR_texture_transform"};
  }
  int mat = w.material(std::string("{") + kBlack + ",\"emissiveFactor\":[1,1,1],\"emissiveTexture\":{\"index\":" + std::to_string(tex) + ext + "}}");
  add_node(w, quad_mesh(w, {0, 0, 0}, {1, 0, 0}, {0, 1, 0}, mat));
  const float d = 3.0f;  // tan(yfov / 2) * d = 1: the quad's edges are the image's
  w.camera("{\"type\":\"perspective\",\"perspective\":{\"yfov\":" + std::to_string(2.0 * std::atan(1.0 / d)) + ",\"znear\":0.01}}");
  w.root(w.node("{\"camera\":0,\"translation\":[0,0," + std::to_string(d) + "]}"));
  return w.write_embedded(name);
}

// The texel a uv falls in (REPEAT), or -1 when the pixel's footprint straddles texels.
int texel_of_pixel(const UvTransform& t, int x, int y, int size, float sign) {
  int found = -1;
  for (float jx : {0.02f, 0.98f})
    for (float jy : {0.02f, 0.98f}) {
      glm::vec2 uv = t.apply(glm::vec2((x + jx) / size, (y + jy) / size), sign);
      int i = ((int)std::floor(uv.x * kTexels) % kTexels + kTexels) % kTexels;
      int j = ((int)std::floor(uv.y * kTexels) % kTexels + kTexels) % kTexels;
      int k = j * kTexels + i;
      if (found >= 0 && found != k) return -1;
      found = k;
    }
  return found;
}

class TextureTransformRender : public GpuTest {};

// Pixels whose whole footprint lies in one texel must show exactly that texel's (linear) value.
void check_pattern(const FrameImage& img, const UvTransform& t, const char* label) {
  int size = (int)img.width, checked = 0, wrong = 0, mirrored_differs = 0;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      int k = texel_of_pixel(t, x, y, size, 1.0f);
      if (k < 0) continue;
      ++checked;
      const float* p = &img.mean[(size_t(y) * size + x) * 3];
      bool ok = true;
      for (int c = 0; c < 3; ++c) ok = ok && std::fabs(p[c] - srgb_to_linear(texel_value(k % kTexels, k / kTexels, c))) < 3e-3f;
      if (!ok && ++wrong <= 5)
        ADD_FAILURE() << label << ": pixel (" << x << ", " << y << ") = (" << p[0] << ", " << p[1] << ", " << p[2] << "), expected texel ("
                      << k % kTexels << ", " << k / kTexels << ")";
      int m = texel_of_pixel(t, x, y, size, -1.0f);  // the other rotation sign
      mirrored_differs += m != k;
    }
  std::printf("[ texture transform ] %s: %d of %d pixels inside one texel, %d wrong, %d would differ with the opposite rotation\n", label,
              checked, size * size, wrong, mirrored_differs);
  EXPECT_GT(checked, size * size / 3) << "too few pixels tested";
  EXPECT_EQ(wrong, 0);
  if (t.rotation != 0.0f) EXPECT_GT(mirrored_differs, checked / 4) << "the test cannot tell the rotation's sign";
}

TEST_F(TextureTransformRender, TexelsLandWhereTheTransformSays) {
  RenderSettings s;
  s.width = s.height = 32;
  UvTransform identity;
  check_pattern(render_scene(ctx(), texture_transform_scene("tt_identity", nullptr), s, 4), identity, "identity");
  UvTransform t;
  t.offset = {0.15f, -0.2f};
  t.rotation = 0.4f;
  t.scale = {1.7f, 1.3f};
  check_pattern(render_scene(ctx(), texture_transform_scene("tt_transformed", &t), s, 4), t, "offset+rotation+scale");
}

// ---------------------------------------------------------------------------------------------
// alphaMode BLEND

const char* kBlendAlpha = "0.3";

int blend_material(GltfWriter& w) {
  return w.material(std::string(R"({"alphaMode":"BLEND","pbrMetallicRoughness":{"baseColorFactor":[0,0,0,)") + kBlendAlpha +
                                   R"(],"metallicFactor":0},"extensions":{"KHR_materials_specular":{"specularFactor":0}}})");
}

// A BLEND quad (alpha 0.3) filling the view in front of an emitter of radiance 1.
std::string blend_coverage_scene() {
  GltfWriter w;
  int blend = blend_material(w);
  int light = w.material(std::string("{") + kBlack + ",\"emissiveFactor\":[1,1,1]}");
  add_node(w, quad_mesh(w, {0, 0, 0}, {1.5f, 0, 0}, {0, 1.5f, 0}, blend));
  add_node(w, quad_mesh(w, {0, 0, -1}, {3, 0, 0}, {0, 3, 0}, light));
  w.camera(R"({"type":"perspective","perspective":{"yfov":0.5,"znear":0.01}})");
  w.root(w.node("{\"camera\":0,\"translation\":[0,0,3]}"));
  return w.write_embedded("blend_coverage");
}

class AlphaBlendRender : public GpuTest {};

// Mean of the red channel over the pixels and its standard error. These scenes are grey, so the
// three channels are one sample each: image_mean's error, which takes them as three, would be
// sqrt(3) too small.
void red_mean(const FrameImage& img, double* mean, double* se) {
  double sum = 0.0, var = 0.0;
  size_t n = img.mean.size() / 3;
  for (size_t i = 0; i < n; ++i) {
    sum += img.mean[i * 3];
    var += img.variance[i * 3];
  }
  *mean = sum / n;
  *se = std::sqrt(var) / n;
}

TEST_F(AlphaBlendRender, TransmitsOneMinusAlpha) {
  std::string path = blend_coverage_scene();
  RenderSettings s;
  s.width = s.height = 16;
  s.sampler = Sampler::Independent;
  double mean, se;
  red_mean(render_scene(ctx(), path, s, 64), &mean, &se);
  std::printf("[ alpha blend ] transmitted %.4f +- %.4f (expected 0.7)\n", mean, se);
  EXPECT_GT(se, 0.0);
  EXPECT_NEAR(mean, 0.7, 4.0 * se + 1e-4);

  // One sample per pixel: every pixel is 0 or 1, and the fraction of 1s is 0.7 only if the
  // decisions are independent across pixels (a decision shared by the frame gives 0 or 1).
  s.width = s.height = 32;
  FrameImage one = render_scene(ctx(), path, s, 1);
  double lit = 0;
  for (size_t i = 0; i < one.mean.size(); ++i) {
    EXPECT_TRUE(one.mean[i] < 1e-4f || std::fabs(one.mean[i] - 1.0f) < 1e-4f) << "value " << one.mean[i];
    lit += one.mean[i] > 0.5f;
  }
  double frac = lit / one.mean.size();
  double sd = std::sqrt(0.21 / (one.mean.size() / 3.0));  // pixels, not channels, are the trials
  std::printf("[ alpha blend ] one frame: %.3f of the pixels see the light (sd %.3f)\n", frac, sd);
  EXPECT_NEAR(frac, 0.7, 5.0 * sd);
}

// A floor lit from above through a BLEND sheet (alpha 0.3), seen by a camera below the sheet:
// every light path crosses the sheet once, so the floor gets 0.7 of the light it gets without.
std::string blend_shadow_scene(bool with_sheet) {
  GltfWriter w;
  int floor = w.material(R"({"pbrMetallicRoughness":{"baseColorFactor":[0.8,0.8,0.8,1],"metallicFactor":0},
      "extensions":{"KHR_materials_specular":{"specularFactor":0}}})");
  int light = w.material(std::string("{") + kBlack + ",\"emissiveFactor\":[5,5,5]}");
  int blend = blend_material(w);
  add_node(w, quad_mesh(w, {0, 0, 0}, {0, 0, 5}, {5, 0, 0}, floor));    // faces +y
  add_node(w, quad_mesh(w, {0, 2, 0}, {0.5f, 0, 0}, {0, 0, 0.5f}, light));  // faces -y
  if (with_sheet) add_node(w, quad_mesh(w, {0, 1, 0}, {5, 0, 0}, {0, 0, 5}, blend));
  w.camera(R"({"type":"perspective","perspective":{"yfov":0.6,"znear":0.01}})");
  w.root(w.node("{\"camera\":0,\"translation\":[0,0.5,0],\"rotation\":[-0.70710678,0,0,0.70710678]}"));  // looking down
  return w.write_embedded(with_sheet ? "blend_shadow_sheet" : "blend_shadow_open");
}

TEST_F(AlphaBlendRender, ShadowRaysSeeTheSameOpacity) {
  RenderSettings s;
  s.width = s.height = 16;
  s.sampler = Sampler::Independent;
  double open, open_se, sheet, sheet_se;
  red_mean(render_scene(ctx(), blend_shadow_scene(false), s, 32), &open, &open_se);
  red_mean(render_scene(ctx(), blend_shadow_scene(true), s, 32), &sheet, &sheet_se);
  ASSERT_GT(open, 0.0);
  double ratio = sheet / open;
  double se = ratio * std::sqrt(std::pow(open_se / open, 2) + std::pow(sheet_se / sheet, 2));
  std::printf("[ alpha blend ] floor under the sheet / open floor = %.4f +- %.4f (expected 0.7)\n", ratio, se);
  EXPECT_NEAR(ratio, 0.7, 4.0 * se + 1e-4);
}


// ---------------------------------------------------------------------------------------------
// KHR_materials_specular textures

// A grey dielectric quad under a big emitter behind the camera. `textured`: specularFactor 1 and
// specularColorFactor 1 times a 1x1 texture (RGB sRGB (188, 150, 220), A 128); otherwise the
// factors are the texture's values themselves; `plain`: no KHR_materials_specular at all.
std::string specular_scene(const std::string& name, bool textured, bool plain) {
  GltfWriter w;
  std::string spec;
  if (textured) {
    int img = w.image_data_uri(png_bytes(1, 1, 4, {188, 150, 220, 128}));
    w.texture("{\"source\":" + std::to_string(img) + "}");
    spec = R"("KHR_materials_specular":{"specularTexture":{"index":0},"specularColorTexture":{"index":0}})";
  } else if (!plain) {
    spec = "\"KHR_materials_specular\":{\"specularFactor\":" + std::to_string(128.0 / 255.0) + ",\"specularColorFactor\":" +
           vec_json({srgb_to_linear(188), srgb_to_linear(150), srgb_to_linear(220)}) + "}";
  }
  int mat = w.material(R"({"pbrMetallicRoughness":{"baseColorFactor":[0.3,0.3,0.3,1],"metallicFactor":0,"roughnessFactor":0.4},
      "extensions":{)" + spec + "}}");
  int light = w.material(std::string("{") + kBlack + ",\"emissiveFactor\":[1,1,1]}");
  add_node(w, quad_mesh(w, {0, 0, 0}, {1.5f, 0, 0}, {0, 1.5f, 0}, mat));
  add_node(w, quad_mesh(w, {0, 0, 4}, {0, 3, 0}, {3, 0, 0}, light));  // faces -z, behind the camera
  w.camera(R"({"type":"perspective","perspective":{"yfov":0.5,"znear":0.01}})");
  w.root(w.node("{\"camera\":0,\"translation\":[0,0,3]}"));
  return w.write_embedded(name);
}

class SpecularTextureRender : public GpuTest {};

TEST_F(SpecularTextureRender, TexturesActLikeTheFactorsTheyHold) {
  RenderSettings s;
  s.width = s.height = 16;
  FrameImage factors = render_scene(ctx(), specular_scene("spec_factors", false, false), s, 8);
  FrameImage textured = render_scene(ctx(), specular_scene("spec_textured", true, false), s, 8);
  FrameImage plain = render_scene(ctx(), specular_scene("spec_plain", false, true), s, 8);
  double sum_f[3] = {0, 0, 0}, sum_t[3] = {0, 0, 0}, sum_p[3] = {0, 0, 0};
  for (size_t i = 0; i < factors.mean.size(); ++i) {
    sum_f[i % 3] += factors.mean[i];
    sum_t[i % 3] += textured.mean[i];
    sum_p[i % 3] += plain.mean[i];
  }
  for (int c = 0; c < 3; ++c) {
    std::printf("[ specular textures ] channel %d: factors %.5f, textures %.5f, without the extension %.5f\n", c, sum_f[c], sum_t[c], sum_p[c]);
    EXPECT_NEAR(sum_t[c], sum_f[c], 2e-3 * sum_f[c]) << "channel " << c;  // the same random numbers: nearly the same image
  }
  // ...and the extension visibly changes the image, so the comparison means something.
  EXPECT_GT(std::fabs(sum_p[0] - sum_f[0]) + std::fabs(sum_p[1] - sum_f[1]), 0.05 * (sum_p[0] + sum_p[1]));
}

}  // namespace
}  // namespace rfpt::test
