// Image sizes against the device's descriptor limits: every per-pixel buffer is bound whole, so one
// Renderer whose buffers would pass maxStorageBufferRange (or a texel buffer's
// maxTexelBufferElements) must refuse with its reason before anything is allocated, and the
// viewer's fitting must land on the largest size of the same shape that fits. (`rfpt render` splits
// such an image into tiles that each fit: tests/test_tiled_render.cpp; a --tile that does not fit
// is refused with this reason: tests/test_render_cli.cpp.) 16384^2 pixels of 48-byte accumulation texels pass
// any device's limit (a uint32), so these hold on every device.
#include <gtest/gtest.h>

#include "scene/scene.h"
#include "test_support.h"

namespace rfpt::test {
namespace {

class ImageLimits : public GpuTest {};

RenderSettings huge(Method method) {
  RenderSettings s;
  s.method = method;
  s.width = s.height = 16384;
  return s;
}

TEST_F(ImageLimits, TooLargeAnImageIsRefusedWithItsReason) {
  for (Method m : {Method::PathTracing, Method::RadianceFiltering, Method::Atrous}) {
    std::string e = image_size_error(ctx(), huge(m));
    EXPECT_NE(e.find("--size 16384x16384"), std::string::npos) << e;
    EXPECT_NE(e.find("maxStorageBufferRange"), std::string::npos) << e;
    EXPECT_THROW(Renderer(ctx(), upload(ctx(), load_scene("builtin:cornell")), huge(m)), InputError);
  }
  RenderSettings small;
  small.method = Method::RadianceFiltering;
  small.width = small.height = 64;
  EXPECT_EQ(image_size_error(ctx(), small), "");
}

TEST_F(ImageLimits, FittingKeepsTheShapeAndStopsAtTheLimit) {
  RenderSettings s = huge(Method::RadianceFiltering);
  s.height = 8192;
  ASSERT_TRUE(fit_image_to_device(ctx(), s));
  EXPECT_EQ(image_size_error(ctx(), s), "");
  EXPECT_NEAR(double(s.width) / s.height, 2.0, 0.01);
  // One step (5 %) larger would not fit.
  RenderSettings larger = s;
  larger.width = uint32_t(s.width / 0.95) + 1;
  larger.height = uint32_t(s.height / 0.95) + 1;
  EXPECT_NE(image_size_error(ctx(), larger), "");
  RenderSettings small;
  small.width = 100;
  small.height = 50;
  EXPECT_FALSE(fit_image_to_device(ctx(), small));
  EXPECT_EQ(small.width, 100u);
  EXPECT_EQ(small.height, 50u);
}

}  // namespace
}  // namespace rfpt::test
