// Tiled rendering (engine/render/tiled_render.h): an image rendered in tiles, each with an apron of
// the method's dependency radius, must equal the untiled render of the same settings wherever both
// can be rendered. Pixels draw their samples and camera rays from their global coordinate and
// every neighbour a pixel reads lies within its tile's apron, so the expectation is bit-exact, on
// every layer. An apron one pixel short must show the seams (the test can fail), and the planner
// must cover every image up to 16384^2 with tiles the device can bind.
#include <gtest/gtest.h>

#include <cstring>
#include <set>

#include "render/tiled_render.h"
#include "scene/scene.h"
#include "test_support.h"

namespace rfpt::test {
namespace {

class TiledRender : public GpuTest {};

struct Diff {
  size_t differing = 0, total = 0;
  double max_abs = 0.0;
};
Diff diff(const std::vector<float>& a, const std::vector<float>& b) {
  Diff d;
  d.total = a.size();
  if (a.size() != b.size()) {
    d.differing = std::max(a.size(), b.size());
    return d;
  }
  for (size_t i = 0; i < a.size(); ++i)
    if (std::memcmp(&a[i], &b[i], sizeof(float)) != 0) {
      ++d.differing;
      d.max_abs = std::max(d.max_abs, double(std::fabs(a[i] - b[i])));
    }
  return d;
}

// Every layer of two images, bit for bit; returns how many values of the mean differ.
size_t expect_same_image(const FrameImage& a, const FrameImage& b, const std::string& label, bool expect_equal = true) {
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  struct Layer {
    const char* name;
    const std::vector<float>& x;
    const std::vector<float>& y;
  };
  Layer layers[] = {{"mean", a.mean, b.mean},         {"variance", a.variance, b.variance},  {"count", a.count, b.count},
                    {"albedo", a.albedo, b.albedo},   {"normal", a.normal, b.normal},        {"depth", a.depth, b.depth},
                    {"rf radius", a.rf_radius_px, b.rf_radius_px}, {"rf gathered", a.rf_gathered, b.rf_gathered},
                    {"rf variance", a.rf_variance, b.rf_variance}};
  size_t mean_differing = 0;
  for (const Layer& l : layers) {
    Diff d = diff(l.x, l.y);
    if (std::string(l.name) == "mean") mean_differing = d.differing;
    if (expect_equal)
      EXPECT_EQ(d.differing, 0u) << label << ": " << l.name << ": " << d.differing << " of " << d.total << " values differ (max |diff| "
                                 << d.max_abs << ")";
  }
  return mean_differing;
}

FrameImage untiled(const vk::Context& ctx, const Scene& scene, const RenderSettings& s, uint32_t spp) {
  TilePlan plan = plan_tiles(ctx, s);
  EXPECT_FALSE(plan.tiled());
  FrameBudget b;
  b.spp = spp;
  return render_tiled(ctx, scene, s, plan, b, ImageLayers{});
}

FrameImage tiled(const vk::Context& ctx, const Scene& scene, const RenderSettings& s, uint32_t spp, const TilePlan& plan) {
  EXPECT_TRUE(plan.tiled());
  FrameBudget b;
  b.spp = spp;
  RenderStats st;
  FrameImage img = render_tiled(ctx, scene, s, plan, b, ImageLayers{}, &st);
  EXPECT_EQ(st.frames, spp);
  EXPECT_EQ(st.dropped_samples, 0u);
  return img;
}

struct Case {
  const char* label;
  Method method;
  uint32_t width, height, tile_w, tile_h, spp;
  uint32_t atrous_iterations;
  uint32_t expected_apron;  // for this spp
  bool filter_direct = false;  // rf: --rf-direct (its direct kernel has the same reach)
};

// Sizes that the tiles do not divide; a-trous' default apron (64 px) needs a larger image for some
// tile's rendered region to stop short of the image on both sides.
const Case kCases[] = {
    {"pt", Method::PathTracing, 96, 80, 40, 32, 4, 5, 0},
    {"rf 4 spp (pooled moments)", Method::RadianceFiltering, 96, 80, 32, 40, 4, 5, 4},
    {"rf 17 spp (bias test)", Method::RadianceFiltering, 72, 60, 28, 24, 17, 5, 4},
    {"rf --rf-direct 17 spp", Method::RadianceFiltering, 72, 60, 28, 24, 17, 5, 4, true},
    {"atrous 2 spp (spatial variance), 2 iterations", Method::Atrous, 96, 80, 32, 40, 2, 2, 8},
    {"atrous 5 spp, 2 iterations", Method::Atrous, 96, 80, 40, 32, 5, 2, 6},
    {"atrous 2 spp, 5 iterations", Method::Atrous, 200, 150, 64, 48, 2, 5, 64},
};

RenderSettings settings_of(const Case& c) {
  RenderSettings s;
  s.method = c.method;
  s.width = c.width;
  s.height = c.height;
  s.seed = 3;
  s.atrous.iterations = c.atrous_iterations;
  s.rf.filter_direct = c.filter_direct;
  return s;
}

TEST_F(TiledRender, EqualsTheUntiledRenderBitForBit) {
  Scene scene = load_scene("builtin:cornell");
  for (const Case& c : kCases) {
    RenderSettings s = settings_of(c);
    TilePlan plan = plan_tiles(ctx(), s, c.tile_w, c.tile_h, c.spp);
    EXPECT_EQ(plan.apron, c.expected_apron) << c.label;
    // Some tile must render less than the whole image, or the comparison proves nothing.
    bool partial = false;
    for (const Tile& t : plan.tiles) partial = partial || (t.rw < c.width && t.rh < c.height && t.rx > 0 && t.ry > 0);
    EXPECT_TRUE(partial) << c.label << ": every tile renders the whole image";
    FrameImage a = untiled(ctx(), scene, s, c.spp);
    FrameImage b = tiled(ctx(), scene, s, c.spp, plan);
    expect_same_image(a, b, c.label);
  }
}

// The apron is the exact dependency radius: one pixel less and tiles see different neighbours.
TEST_F(TiledRender, AnApronOnePixelShortShowsSeams) {
  Scene scene = load_scene("builtin:cornell");
  for (const Case& c : kCases) {
    // The 5-iteration a-trous case would take a larger image for its 63 px to show.
    if (c.method == Method::PathTracing || c.width > 100) continue;
    RenderSettings s = settings_of(c);
    TilePlan plan = plan_tiles_with_apron(ctx(), s, c.tile_w, c.tile_h, c.expected_apron - 1);
    FrameImage a = untiled(ctx(), scene, s, c.spp);
    FrameImage b = tiled(ctx(), scene, s, c.spp, plan);
    size_t differing = expect_same_image(a, b, c.label, false);
    EXPECT_GT(differing, 0u) << c.label << ": an apron of " << c.expected_apron - 1 << " px gave the untiled image";
  }
}

TEST_F(TiledRender, DependencyRadiusFollowsTheSettings) {
  RenderSettings s;
  EXPECT_EQ(dependency_radius(s), 0u);
  s.method = Method::RadianceFiltering;
  EXPECT_EQ(dependency_radius(s), uint32_t(RFPT_GATHER_APRON));  // 49 taps: the disk of radius 4
  s.rf.max_taps = 21;                                               // r^2 <= 5: reach 2
  EXPECT_EQ(dependency_radius(s), 2u);
  s.rf.max_taps = 1;  // only the pixel's own sample; the moments' 3x3 pooling still reads 1 px
  EXPECT_EQ(dependency_radius(s), 1u);
  s.rf.max_taps = 49;
  s.rf.max_window = 3;
  EXPECT_EQ(dependency_radius(s), 3u);
  s = RenderSettings{};
  s.method = Method::Atrous;
  // Colour reach of the last iteration: 2 (1 + 2 + 4 + 8 + 16) plus the 3 of the spatial variance,
  // less 1: the variance is read only 1 px away by the colour of the next iteration, and the last
  // iteration's variance is never read.
  EXPECT_EQ(dependency_radius(s), 64u);
  s.atrous.iterations = 1;
  EXPECT_EQ(dependency_radius(s), 4u);  // max(2 + 0, 1 + 3): the prefiltered sigma reads the 7x7 variance 1 px away
  s.atrous.iterations = 2;
  EXPECT_EQ(dependency_radius(s), 8u);
  // From 4 frames on PREPARE's variance is the pixel's own: 2 less.
  EXPECT_EQ(dependency_radius(s, 3), 8u);
  EXPECT_EQ(dependency_radius(s, 4), 6u);
  s.atrous.iterations = 5;
  EXPECT_EQ(dependency_radius(s, 64), 62u);
}

// Plans (nothing rendered): every tile's rendered region fits one Renderer on this device, the
// inner regions partition the image, and each rendered region is its inner one grown by the apron
// and cut at the image's border.
TEST_F(TiledRender, PlansCoverLargeImagesWithTilesTheDeviceCanBind) {
  const uint32_t sizes[][2] = {{3840, 2160}, {8192, 8192}, {16384, 16384}, {16384, 1}, {1, 16384}, {4097, 3001}};
  for (Method m : {Method::PathTracing, Method::RadianceFiltering, Method::Atrous})
    for (auto& wh : sizes) {
      RenderSettings s;
      s.method = m;
      s.width = wh[0];
      s.height = wh[1];
      std::string label = std::to_string(wh[0]) + "x" + std::to_string(wh[1]) + " method " + std::to_string(int(m));
      TilePlan plan = plan_tiles(ctx(), s);
      EXPECT_EQ(plan.apron, dependency_radius(s));
      RenderSettings cap = s;
      cap.width = plan.capacity_width();
      cap.height = plan.capacity_height();
      EXPECT_EQ(image_size_error(ctx(), cap), "") << label;
      // The inner regions partition the image: a grid of tile_width x tile_height cells (the last
      // column and row cut by the image), each once.
      uint64_t area = 0;
      std::set<std::pair<uint32_t, uint32_t>> cells;
      for (const Tile& t : plan.tiles) {
        EXPECT_EQ(t.x % plan.tile_width, 0u) << label;
        EXPECT_EQ(t.y % plan.tile_height, 0u) << label;
        EXPECT_EQ(t.w, std::min(plan.tile_width, s.width - t.x)) << label;
        EXPECT_EQ(t.h, std::min(plan.tile_height, s.height - t.y)) << label;
        EXPECT_TRUE(cells.insert({t.x, t.y}).second) << label;
        area += uint64_t(t.w) * t.h;
        ASSERT_LE(t.x + t.w, s.width) << label;
        ASSERT_LE(t.y + t.h, s.height) << label;
        EXPECT_EQ(t.rx, t.x > plan.apron ? t.x - plan.apron : 0u) << label;
        EXPECT_EQ(t.ry, t.y > plan.apron ? t.y - plan.apron : 0u) << label;
        EXPECT_EQ(t.rx + t.rw, std::min(s.width, t.x + t.w + plan.apron)) << label;
        EXPECT_EQ(t.ry + t.rh, std::min(s.height, t.y + t.h + plan.apron)) << label;
      }
      EXPECT_EQ(area, uint64_t(s.width) * s.height) << label << ": not covered exactly once";
      // 3840x2160 needs at most 4 tiles for any method on a 128 MiB device.
      if (wh[0] == 3840 && image_size_error(ctx(), s) != "") EXPECT_LE(plan.tiles.size(), 4u) << label;
    }
  // What fits stays one untiled render: today's image.
  RenderSettings small;
  small.method = Method::RadianceFiltering;
  small.width = small.height = 512;
  EXPECT_FALSE(plan_tiles(ctx(), small).tiled());
  // A forced tile that cannot be bound is refused with the reason.
  RenderSettings huge;
  huge.width = huge.height = 16384;
  try {
    plan_tiles(ctx(), huge, 16384, 16384);
    ADD_FAILURE() << "a 16384^2 tile was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("maxStorageBufferRange"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("--tile 16384x16384"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rfpt::test
