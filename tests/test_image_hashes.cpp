// Fixed-seed images pinned by hash: every method (pt, rf copy and mis, with and without
// --rf-direct, atrous), both sampler kinds, a moving camera with temporal reuse and both trace
// backends render exactly the bits they rendered when the hashes were recorded. A refactor that
// changes no image keeps these green; a change that moves any pixel's mean or variance by one ulp
// turns them red, with the new hash printed (`rfpt_tests --gtest_filter='*ImageHashes*'` prints
// every hash; paste them in only for an intended change of the image).
//
// llvmpipe compiles shaders for the host CPU's vector width, so the bits are those of one device:
// the table holds the hashes of the device it was recorded on; another device fails with the
// hashes it rendered, to be pinned in a table of its own.
#include <gtest/gtest.h>

#include <cstring>
#include <map>

#include "render/renderer.h"
#include "test_support.h"

namespace rfpt::test {
namespace {

uint64_t fnv1a(uint64_t h, const void* data, size_t bytes) {
  const uint8_t* p = static_cast<const uint8_t*>(data);
  for (size_t i = 0; i < bytes; ++i) h = (h ^ p[i]) * 0x100000001b3ull;
  return h;
}

uint64_t image_hash(const FrameImage& img) {
  uint64_t h = 0xcbf29ce484222325ull;
  for (const std::vector<float>* layer : {&img.mean, &img.variance, &img.count, &img.albedo, &img.normal, &img.depth, &img.rf_radius_px,
                                          &img.rf_gathered, &img.rf_variance})
    h = fnv1a(h, layer->data(), layer->size() * sizeof(float));
  return h;
}

struct Case {
  const char* name;
  const char* scene;
  const char* method;  // pt, rf, rf-mis, rf-direct, atrous
  bool independent = false;
  bool temporal = false;       // rf/pt with temporal reuse: 3 frames, a camera move, 3 more
  bool pipeline = false;       // the ray-tracing-pipeline backend
  uint32_t frames = 5;         // still: frames rendered; temporal: before the move, and after it
};

const Case kCases[] = {
    {"cornell_pt", "assets/cornell.gltf", "pt"},
    {"cornell_rf", "assets/cornell.gltf", "rf"},
    {"cornell_rf_mis", "assets/cornell.gltf", "rf-mis"},
    {"cornell_rf_direct", "assets/cornell.gltf", "rf-direct"},
    {"cornell_atrous", "assets/cornell.gltf", "atrous"},
    {"cornell_pt_independent", "assets/cornell.gltf", "pt", true},
    {"checker_rf", "assets/checker.gltf", "rf"},
    {"glass_rf", "assets/glass.gltf", "rf"},
    {"env_sun_rf_direct", "assets/env_sun.gltf", "rf-direct"},
    {"spot_light_atrous", "assets/spot_light.gltf", "atrous"},
    {"tex_transform_pt", "assets/tex_transform.gltf", "pt"},
    {"cornell_rf_temporal", "assets/cornell.gltf", "rf", false, true},
    {"cornell_atrous_temporal", "assets/cornell.gltf", "atrous", false, true},
    {"cornell_pt_pipeline", "assets/cornell.gltf", "pt", false, false, true},
    {"cornell_rf_pipeline", "assets/cornell.gltf", "rf", false, false, true},
    // Past 16 frames the filter's moments are the pixel's own and its bias test runs.
    {"cornell_rf_20spp", "assets/cornell.gltf", "rf", false, false, false, 20},
    {"cornell_rf_mis_20spp", "assets/cornell.gltf", "rf-mis", false, false, false, 20},
    {"cornell_rf_direct_temporal_20", "assets/cornell.gltf", "rf-direct", false, true, false, 10},
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }

// Recorded with llvmpipe (LLVM 15.0.6, 256 bits), Mesa 25.0.7, on 2026-12-22; the 20-frame cases
// after the structural refactor, whose renders were checked equal to the code before it through
// `rfpt render` and `rfpt view --record`, bit for bit.
const char* kRecordedDevice = "llvmpipe (LLVM 15.0.6, 256 bits)";
const std::map<std::string, uint64_t> kRecorded = {
    {"cornell_pt", 0x320a17109a8261f1ull},
    {"cornell_rf", 0x12fc393088614d25ull},
    {"cornell_rf_mis", 0xc2311b89307947dfull},
    {"cornell_rf_direct", 0x59a31b937f7cc37bull},
    {"cornell_atrous", 0xfaa85184cca296c1ull},
    {"cornell_pt_independent", 0x9d87afa84fbd5cfeull},
    {"checker_rf", 0x568c072c8741ebe9ull},
    {"glass_rf", 0x07c113050e353b26ull},
    {"env_sun_rf_direct", 0x06c34c569c8fbc73ull},
    {"spot_light_atrous", 0x2fbf142f60c34299ull},
    {"tex_transform_pt", 0x870066e03cd33cd2ull},
    {"cornell_rf_temporal", 0x34139ffb5987d3a0ull},
    {"cornell_atrous_temporal", 0x97af1cb13ca2d2d5ull},
    {"cornell_pt_pipeline", 0x320a17109a8261f1ull},
    {"cornell_rf_pipeline", 0x12fc393088614d25ull},
    {"cornell_rf_20spp", 0x6c403fa3597c2880ull},
    {"cornell_rf_mis_20spp", 0xf2283447ccbeb009ull},
    {"cornell_rf_direct_temporal_20", 0xed54d5587ebae0e5ull},
};

RenderSettings settings_for(const Case& c) {
  RenderSettings s;
  s.width = 40;
  s.height = 32;
  s.seed = 7;
  std::string m = c.method;
  s.method = m == "pt" ? Method::PathTracing : m == "atrous" ? Method::Atrous : Method::RadianceFiltering;
  if (m == "rf-mis") s.rf.mode = RFPT_RF_MODE_MIS;
  if (m == "rf-direct") s.rf.filter_direct = true;
  if (c.independent) s.sampler = Sampler::Independent;
  if (c.temporal) {
    s.temporal.enabled = true;
    s.temporal.record_frames = 3;
  }
  if (c.pipeline) s.backend = vk::TraceBackend::Pipeline;
  return s;
}

class ImageHashes : public GpuTest, public ::testing::WithParamInterface<Case> {};

TEST_P(ImageHashes, FixedSeedRenderKeepsItsBits) {
  const Case& c = GetParam();
  RenderSettings s = settings_for(c);
  Scene scene = load_scene(source_path(c.scene));
  Renderer r(ctx(), upload(ctx(), scene), s);
  if (c.temporal) {
    r.render(c.frames == 5 ? 3 : c.frames);
    Camera moved = scene.camera;
    moved.position += glm::vec3(0.03f, 0.01f, 0.0f);
    moved.forward = glm::normalize(moved.forward + glm::vec3(0.02f, 0.0f, 0.0f));
    r.set_camera(moved);
    r.render(c.frames == 5 ? 3 : c.frames);
  } else {
    r.render(c.frames);
  }
  uint64_t h = image_hash(r.resolve());
  std::printf("[ image hash ] on %s:     {\"%s\", 0x%016llxull},\n", ctx().device_name().c_str(), c.name, (unsigned long long)h);
  ASSERT_EQ(ctx().device_name(), kRecordedDevice) << "no hashes recorded for this device; the line above is its hash of " << c.name;
  auto it = kRecorded.find(c.name);
  ASSERT_NE(it, kRecorded.end()) << c.name << ": no recorded hash";
  EXPECT_EQ(it->second, h) << c.name << ": the image changed (new hash 0x" << std::hex << h << ")";
}

INSTANTIATE_TEST_SUITE_P(Methods, ImageHashes, ::testing::ValuesIn(kCases), [](const auto& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace rfpt::test
