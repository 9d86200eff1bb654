#pragma once
// Shared test utilities: a validated Vulkan context per test (any validation message fails the
// test), paths, and small statistics.
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "render/renderer.h"
#include "scene/scene.h"
#include "vk/context.h"

namespace rfpt::test {

// Test fixture for GPU tests: validation layers always on; TearDown fails on any message.
class GpuTest : public ::testing::Test {
 protected:
  void SetUp() override;
  void TearDown() override;
  vk::Context& ctx() { return *ctx_; }
  std::unique_ptr<vk::Context> ctx_;
};

// The scene on the device, for a Renderer.
std::shared_ptr<const GpuScene> upload(const vk::Context& ctx, const Scene& scene);

// Loads and renders `spp` frames; the image is resolved on return.
FrameImage render_scene(const vk::Context& ctx, const std::string& source, const RenderSettings& settings, uint32_t spp,
                        const LoadOptions& options = {}, RenderStats* stats = nullptr);

// Mean of the three channels over all pixels, and its standard error from the per-pixel variances.
void image_mean(const FrameImage& img, double* mean, double* standard_error);

std::string source_path(const std::string& relative);  // inside the repository

// A Lambertian material of grey albedo (specularFactor 0), no textures: for scenes built in memory.
gpu::Material lambertian_material(float albedo);

// Radiance filtering's consistency: RF (settings as given) and PT (the same settings, method PT)
// render the scene side by side to 4, 16, 64 and 256 spp; against `reference` (RGB) RF's relMSE
// must fall at every step and at 256 spp be no worse than PT's beyond the spread of a relMSE
// estimate (unless !match_pt_at_256: then only the falling error is asserted, and both errors are
// printed). Returns RF's renderer statistics.
RenderStats expect_rf_consistent(const vk::Context& ctx, const Scene& scene, const RenderSettings& rf_settings,
                                 const std::vector<float>& reference, const std::string& label, bool match_pt_at_256 = true);

// A stored reference image (tests/reference/PREFIX.exr) and the variance of its mean per value
// (PREFIX_var.exr), as tools/mitsuba_reference.py writes them.
struct StoredReference {
  int width = 0, height = 0;
  std::vector<float> mean, variance;  // RGB
};
StoredReference load_stored_reference(const std::string& prefix);
std::string output_path(const std::string& name);       // build/test_output/NAME

}  // namespace rfpt::test
