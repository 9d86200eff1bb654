// The a-trous baseline (--method atrous): it must leave a flat, noise-free image exactly as it is,
// stay validation-clean, and actually denoise a path-traced Cornell box without moving its mean.
#include <gtest/gtest.h>

#include <cstring>

#include "io/image_io.h"
#include "io/metrics.h"
#include "methods/method.h"
#include "test_support.h"

namespace rfpt::test {
namespace {

class Atrous : public GpuTest {};

TEST_F(Atrous, PreservesAFlatNoiseFreeImageExactly) {
  const uint32_t W = 40, H = 24;
  const size_t n = size_t(W) * H;
  // The method's filter alone, over trace outputs written by hand.
  const VkBufferUsageFlags sb = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT;
  TraceOutputs trace;
  trace.flags = RFPT_FLAG_SPLIT_ACCUM;
  trace.accum = vk::Buffer(ctx(), n * sizeof(gpu::AccumPixel), sb, true);
  trace.direct_accum = vk::Buffer(ctx(), n * sizeof(gpu::AccumPixel), sb, true);
  trace.aux = vk::Buffer(ctx(), n * sizeof(gpu::AuxPixel), sb, true);
  vk::Buffer temporal_constants(ctx(), sizeof(gpu::TemporalConstants), sb, true);
  const glm::vec3 value(0.7f, 0.3f, 0.11f), direct_value(0.2f, 0.1f, 0.05f), albedo(0.6f, 0.5f, 0.4f);
  const float frames = 16.0f;
  auto* a = static_cast<gpu::AccumPixel*>(trace.accum.mapped());
  auto* d = static_cast<gpu::AccumPixel*>(trace.direct_accum.mapped());
  auto* x = static_cast<gpu::AuxPixel*>(trace.aux.mapped());
  for (size_t i = 0; i < n; ++i) {
    a[i] = {glm::vec4(value * frames, frames), glm::vec4(0), glm::vec4(value * value * frames, 0)};
    d[i] = {glm::vec4(direct_value * frames, frames), glm::vec4(0), glm::vec4(direct_value * direct_value * frames, 0)};
    x[i] = {glm::vec4(albedo * frames, frames), glm::vec4(0, 0, frames, frames), glm::vec4(0, 0, 0, 3.0f * frames)};
  }
  RenderSettings s;
  s.method = Method::Atrous;
  s.width = W;
  s.height = H;
  std::unique_ptr<RenderMethod> method = method_info(s).create(MethodSetup{ctx(), s, trace, temporal_constants});
  RenderStats stats;
  method->run_image_filter(W, H, uint32_t(frames), stats);
  ASSERT_NE(method->display_image(), nullptr);
  std::vector<glm::vec4> o(n);
  vk::download_buffer(ctx(), *method->display_image(), o.data(), n * sizeof(glm::vec4));
  for (size_t i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) ASSERT_NEAR(o[i][c], value[c], 1e-6f * value[c]) << "pixel " << i << " channel " << c;
}

TEST_F(Atrous, DenoisesCornellWithoutMovingItsMean) {
  RgbImage ref = read_exr(source_path("tests/reference/cornell_64.exr"));
  RenderSettings s;
  s.width = s.height = 64;
  s.seed = 12;
  FrameImage pt = render_scene(ctx(), "builtin:cornell", s, 8);
  s.method = Method::Atrous;
  FrameImage at = render_scene(ctx(), "builtin:cornell", s, 8);
  double e_pt = compare_images(pt.mean, ref.rgb).relmse, e_at = compare_images(at.mean, ref.rgb).relmse;
  double m_pt = 0, m_at = 0;
  for (size_t i = 0; i < pt.mean.size(); ++i) {
    m_pt += pt.mean[i];
    m_at += at.mean[i];
  }
  std::printf("[ atrous ] 8 spp relMSE pt %.4f atrous %.4f; mean pt %.5f atrous %.5f\n", e_pt, e_at, m_pt / pt.mean.size(),
              m_at / at.mean.size());
  EXPECT_LT(e_at, 0.5 * e_pt);
  EXPECT_NEAR(m_at / m_pt, 1.0, 0.03);
}

// At 1 spp no pixel has a variance of its own; the spatial estimate (7x7 moments, as SVGF does
// while the history is short) must still let the filter work: less error than the path-traced
// image it filters, at 1 and at 2 spp, and the mean kept.
TEST_F(Atrous, FiltersFromTheFirstFrame) {
  RgbImage ref = read_exr(source_path("tests/reference/cornell_64.exr"));
  for (uint32_t spp : {1u, 2u}) {
    RenderSettings s;
    s.width = s.height = 64;
    s.seed = 5;
    FrameImage pt = render_scene(ctx(), "builtin:cornell", s, spp);
    s.method = Method::Atrous;
    FrameImage at = render_scene(ctx(), "builtin:cornell", s, spp);
    double e_pt = compare_images(pt.mean, ref.rgb).relmse, e_at = compare_images(at.mean, ref.rgb).relmse;
    double m_pt = 0, m_at = 0;
    for (size_t i = 0; i < pt.mean.size(); ++i) {
      m_pt += pt.mean[i];
      m_at += at.mean[i];
    }
    std::printf("[ atrous ] %u spp relMSE pt %.4f atrous %.4f; mean pt %.5f atrous %.5f\n", spp, e_pt, e_at, m_pt / pt.mean.size(),
                m_at / at.mean.size());
    EXPECT_LT(e_at, 0.5 * e_pt) << spp << " spp";
    EXPECT_NEAR(m_at / m_pt, 1.0, 0.05) << spp << " spp";
  }
}

}  // namespace
}  // namespace rfpt::test
