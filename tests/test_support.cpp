#include "test_support.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "io/image_io.h"
#include "io/metrics.h"

namespace rfpt::test {

void GpuTest::SetUp() {
  vk::ContextOptions o;
  o.validation = true;
  o.quiet = true;
  ctx_ = std::make_unique<vk::Context>(o);
}

void GpuTest::TearDown() {
  ASSERT_TRUE(ctx_);
  ctx_->wait_idle();
  EXPECT_EQ(ctx_->validation_message_count(), 0u) << "Vulkan validation reported messages (see stderr)";
  ctx_.reset();
}

std::shared_ptr<const GpuScene> upload(const vk::Context& ctx, const Scene& scene) { return std::make_shared<const GpuScene>(ctx, scene); }

FrameImage render_scene(const vk::Context& ctx, const std::string& source, const RenderSettings& settings, uint32_t spp,
                        const LoadOptions& options, RenderStats* stats) {
  Scene scene = load_scene(source, options);
  Renderer r(ctx, upload(ctx, scene), settings);
  for (uint32_t done = 0; done < spp;) {
    uint32_t n = std::min<uint32_t>(spp - done, 32);
    r.render(n);
    done += n;
  }
  if (stats) *stats = r.stats();
  return r.resolve();
}

void image_mean(const FrameImage& img, double* mean, double* standard_error) {
  double sum = 0.0, var = 0.0;
  size_t n = img.mean.size();
  for (size_t i = 0; i < n; ++i) {
    sum += img.mean[i];
    var += img.variance[i];
  }
  *mean = sum / n;
  *standard_error = std::sqrt(var) / n;
}

StoredReference load_stored_reference(const std::string& prefix) {
  RgbImage mean = read_exr(source_path(prefix + ".exr"));
  RgbImage var = read_exr(source_path(prefix + "_var.exr"));
  if (mean.width != var.width || mean.height != var.height) throw std::runtime_error(prefix + ": mean and variance sizes differ");
  return StoredReference{mean.width, mean.height, std::move(mean.rgb), std::move(var.rgb)};
}

RenderStats expect_rf_consistent(const vk::Context& ctx, const Scene& scene, const RenderSettings& rf_settings,
                                 const std::vector<float>& reference, const std::string& label, bool match_pt_at_256) {
  Renderer rf(ctx, upload(ctx, scene), rf_settings);
  RenderSettings p = rf_settings;
  p.method = Method::PathTracing;
  Renderer pt(ctx, upload(ctx, scene), p);
  double previous = 1e30;
  uint32_t done = 0;
  for (uint32_t spp : {4u, 16u, 64u, 256u}) {
    rf.render(spp - done);
    pt.render(spp - done);
    done = spp;
    FrameImage a = rf.resolve(), b = pt.resolve();
    double e_rf = compare_images(a.mean, reference).relmse, e_pt = compare_images(b.mean, reference).relmse;
    double mean_radius = 0;
    for (float r : a.rf_radius_px) mean_radius += r;
    mean_radius /= std::max<size_t>(a.rf_radius_px.size(), 1);
    std::printf("[ consistency ] %s %3u spp: relMSE rf %.5f pt %.5f, mean kernel radius %.2f px\n", label.c_str(), spp, e_rf, e_pt,
                mean_radius);
    EXPECT_LT(e_rf, previous) << label << " " << spp << " spp: the error must fall as spp grows";
    previous = e_rf;
    // "No worse than PT beyond noise": the relMSE of n values has a relative spread of about
    // sqrt(2 / n); allow 4 of those.
    if (spp == 256u && match_pt_at_256) EXPECT_LT(e_rf, e_pt * (1.0 + 4.0 * std::sqrt(2.0 / a.mean.size()))) << label;
  }
  return rf.stats();
}

std::string source_path(const std::string& relative) { return std::string(RFPT_SOURCE_DIR) + "/" + relative; }

std::string output_path(const std::string& name) {
  std::filesystem::create_directories(RFPT_TEST_OUTPUT_DIR);
  return std::string(RFPT_TEST_OUTPUT_DIR) + "/" + name;
}

gpu::Material lambertian_material(float albedo) {
  gpu::Material m{};
  m.base_color = glm::vec4(albedo, albedo, albedo, 1.0f);
  m.specular = glm::vec4(1.0f, 1.0f, 1.0f, 0.0f);  // specularFactor 0: pure Lambert
  m.roughness = 1.0f;
  m.normal_scale = 1.0f;
  m.alpha_cutoff = 0.5f;
  m.ior = 1.5f;
  m.base_color_tex = m.metallic_roughness_tex = m.normal_tex = m.emissive_tex = RFPT_NO_TEXTURE;
  m.specular_tex = m.specular_color_tex = m.transmission_tex = RFPT_NO_TEXTURE;
  return m;
}

}  // namespace rfpt::test
