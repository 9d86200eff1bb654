// The render-job library (engine/render/render_job.h), called directly: a job renders what a
// Renderer renders, bit for bit; a session builds its acceleration structures once for all its
// jobs; a job's camera, time budget, tiles and region behave as `rfpt render`'s options do; a bad
// job is refused with one line before anything is built; and the output writers write what the
// job returned.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <tuple>

#include <glm/gtc/matrix_transform.hpp>

#include "io/image_io.h"
#include "render/job_output.h"
#include "render/render_job.h"
#include "test_support.h"
#include "vk/accel.h"

namespace rfpt::test {
namespace {

class RenderJobTest : public GpuTest {
 protected:
  Scene cornell() { return load_scene(source_path("assets/cornell.gltf")); }
};

RenderJob small_job(Method method, uint32_t spp) {
  RenderJob job;
  job.settings.width = 40;
  job.settings.height = 32;
  job.settings.seed = 7;
  job.settings.method = method;
  job.settings.atrous.iterations = 2;  // an apron of 8 px instead of 64, for these small images
  job.budget.spp = spp;
  return job;
}

// Every AOV the method has.
std::set<Aov> every_aov(Method m) {
  std::set<Aov> s = {Aov::Variance, Aov::Count, Aov::Albedo, Aov::Normal, Aov::Depth};
  if (m == Method::RadianceFiltering) s.insert({Aov::RfRadius, Aov::RfGathered, Aov::RfVariance});
  return s;
}

struct Layer {
  const char* name;
  std::vector<float> FrameImage::*values;
  int channels;
};
const Layer kLayers[] = {{"mean", &FrameImage::mean, 3},         {"variance", &FrameImage::variance, 3},
                         {"count", &FrameImage::count, 1},       {"albedo", &FrameImage::albedo, 3},
                         {"normal", &FrameImage::normal, 3},     {"depth", &FrameImage::depth, 1},
                         {"rf radius", &FrameImage::rf_radius_px, 1}, {"rf gathered", &FrameImage::rf_gathered, 1},
                         {"rf variance", &FrameImage::rf_variance, 1}};

// Every layer of `part` against the window at x0, y0 of `whole`, bit for bit (a layer may be
// empty in both: the method has none).
void expect_window(const FrameImage& whole, const FrameImage& part, uint32_t x0, uint32_t y0, const std::string& label) {
  ASSERT_LE(x0 + part.width, whole.width) << label;
  ASSERT_LE(y0 + part.height, whole.height) << label;
  for (const Layer& l : kLayers) {
    const std::vector<float>& a = whole.*l.values;
    const std::vector<float>& b = part.*l.values;
    if (a.empty() && b.empty()) continue;
    ASSERT_EQ(a.size(), size_t(whole.width) * whole.height * l.channels) << label << ": " << l.name << " of the whole image";
    ASSERT_EQ(b.size(), size_t(part.width) * part.height * l.channels) << label << ": " << l.name << " of the window";
    size_t differing = 0;
    for (uint32_t y = 0; y < part.height; ++y)
      for (uint32_t x = 0; x < part.width; ++x)
        for (int c = 0; c < l.channels; ++c) {
          float u = a[(size_t(y + y0) * whole.width + x + x0) * l.channels + c], v = b[(size_t(y) * part.width + x) * l.channels + c];
          if (std::memcmp(&u, &v, sizeof u) != 0) ++differing;
        }
    EXPECT_EQ(differing, 0u) << label << ": " << l.name << ": " << differing << " values differ";
  }
}

void expect_same(const FrameImage& a, const FrameImage& b, const std::string& label) {
  ASSERT_EQ(a.width, b.width) << label;
  ASSERT_EQ(a.height, b.height) << label;
  expect_window(a, b, 0, 0, label);
}

bool same_mean(const FrameImage& a, const FrameImage& b) {
  return a.mean.size() == b.mean.size() && std::memcmp(a.mean.data(), b.mean.data(), a.mean.size() * sizeof(float)) == 0;
}

TEST_F(RenderJobTest, RendersTheRenderersImage) {
  for (Method m : {Method::PathTracing, Method::RadianceFiltering, Method::Atrous}) {
    Scene scene = cornell();
    RenderJob job = small_job(m, 5);
    Renderer r(ctx(), upload(ctx(), scene), job.settings);
    r.render(5);
    FrameImage direct = r.resolve();
    RenderSession session(ctx(), std::move(scene));
    JobResult res = session.render(job);
    EXPECT_FALSE(res.tiles.tiled());
    EXPECT_EQ(res.stats.frames, 5u);
    EXPECT_EQ(res.stats.dropped_samples, 0u);
    EXPECT_GT(res.stats.rays, 0u);
    EXPECT_EQ(res.backend, vk::TraceBackend::Query);
    EXPECT_GT(res.wall_seconds, 0.0);
    expect_same(direct, res.image, std::string("method ") + std::to_string(int(m)));
  }
}

TEST_F(RenderJobTest, SessionBuildsItsAccelerationStructuresOnce) {
  RenderSession session(ctx(), cornell());
  EXPECT_FALSE(session.has_gpu_scene());
  RenderJob a = small_job(Method::PathTracing, 2);
  RenderJob b = small_job(Method::RadianceFiltering, 3);
  b.settings.seed = 11;
  b.settings.width = 24;
  const uint64_t before = vk::AccelerationStructure::builds_so_far();
  JobResult ra = session.render(a);
  const uint64_t after_first = vk::AccelerationStructure::builds_so_far();
  EXPECT_GT(after_first, before) << "the first job builds the scene's acceleration structures";
  EXPECT_TRUE(session.has_gpu_scene());
  const GpuScene* first = session.gpu_scene().get();
  JobResult rb = session.render(b);
  std::unique_ptr<Renderer> r = session.make_renderer(a.settings);
  EXPECT_EQ(vk::AccelerationStructure::builds_so_far(), after_first) << "later jobs and Renderers rebuilt them";
  EXPECT_EQ(session.gpu_scene().get(), first);
  EXPECT_EQ(&r->gpu_scene(), first);
  // Shared, the GpuScene gives each job what a session of its own would.
  RenderSession fresh(ctx(), cornell());
  expect_same(fresh.render(b).image, rb.image, "second job");
  expect_same(fresh.render(a).image, ra.image, "first job");
}

// A session hands a job of the same settings the last job's Renderer, restarted: every job must
// still render what a fresh session renders for it alone, whatever came before.
TEST_F(RenderJobTest, JobsAfterJobsRenderAFreshSessionsImage) {
  for (Method m : {Method::PathTracing, Method::RadianceFiltering, Method::Atrous}) {
    const std::string label = std::string("method ") + std::to_string(int(m));
    Scene scene = cornell();
    Camera other = scene.camera;
    other.position += glm::vec3(0.3f, -0.2f, 0.1f);
    RenderSession session(ctx(), std::move(scene));
    RenderJob a = small_job(m, 3), b = a, window = a;
    b.camera = other;
    window.region = ImageRegion{5, 4, 20, 16};
    const JobResult ra = session.render(a), rb = session.render(b), ra2 = session.render(a), rw = session.render(window);
    const JobResult rb2 = session.render(b);
    EXPECT_FALSE(same_mean(ra.image, rb.image)) << label << ": the camera did not move";
    for (const auto& [job, result, what] : {std::tuple<const RenderJob&, const JobResult&, const char*>{a, ra2, "the first job again"},
                                            {b, rb2, "another camera after a window"}, {window, rw, "a window"}}) {
      RenderSession fresh(ctx(), cornell());
      JobResult want = fresh.render(job);
      EXPECT_EQ(result.stats.frames, want.stats.frames) << label << ": " << what;
      expect_same(want.image, result.image, label + ": " + what);
    }
  }
}

// move_scene() moves the session's scene for later jobs through GpuScene::update(): no BLAS is
// built again, and a job renders what a session of the moved scene renders.
TEST_F(RenderJobTest, MovedSceneRendersWhatASessionOfTheMovedSceneRenders) {
  auto move = [](Scene& s) {
    ASSERT_FALSE(s.instances.empty());
    const int node = s.instances[0].node;
    if (node >= 0 && !s.nodes[node].local.has_matrix) {
      s.nodes[node].local.translation += glm::vec3(0.15f, 0.1f, -0.05f);
    } else {
      for (Node& n : s.nodes) n.local = n.rest;  // nodes stay as loaded; the instance moves itself
      s.instances[0].transform = glm::translate(glm::mat4(1.0f), glm::vec3(0.15f, 0.1f, -0.05f)) * s.instances[0].transform;
    }
    s.update_world();
  };
  RenderSession session(ctx(), cornell());
  const RenderJob job = small_job(Method::RadianceFiltering, 3);
  const JobResult before = session.render(job);
  const GpuScene* gpu = session.gpu_scene().get();
  const uint64_t blas = vk::AccelerationStructure::blas_builds_so_far();
  session.move_scene(move);
  const JobResult after = session.render(job);
  EXPECT_EQ(vk::AccelerationStructure::blas_builds_so_far(), blas) << "moving the scene rebuilt a BLAS";
  EXPECT_EQ(session.gpu_scene().get(), gpu) << "moving the scene built a new GpuScene";
  EXPECT_GE(gpu->version(), 1u);
  Scene moved = cornell();
  move(moved);
  RenderSession fresh(ctx(), std::move(moved));
  const JobResult want = fresh.render(job);
  EXPECT_FALSE(same_mean(before.image, want.image)) << "the move did not change the image";
  expect_same(want.image, after.image, "moved by move_scene()");
}

TEST_F(RenderJobTest, CameraOverrideIsTheSceneWithThatCamera) {
  Scene scene = cornell();
  Camera moved = scene.camera;
  moved.position += glm::vec3(0.3f, 0.1f, -0.2f);
  moved.forward = glm::normalize(moved.forward + glm::vec3(0.1f, 0.0f, 0.0f));
  moved.yfov *= 0.8f;
  Scene with_camera = scene;
  with_camera.camera = moved;
  for (Method m : {Method::RadianceFiltering, Method::Atrous}) {
    RenderJob job = small_job(m, 3);
    RenderSession session(ctx(), scene);
    FrameImage home = session.render(job).image;
    job.camera = moved;
    FrameImage overridden = session.render(job).image;
    EXPECT_FALSE(same_mean(home, overridden)) << "the camera override changed nothing";
    RenderJob plain = small_job(m, 3);
    expect_same(RenderSession(ctx(), with_camera).render(plain).image, overridden, "camera override");
    // Tiles take the camera too.
    job.tile_width = 16;
    job.tile_height = 12;
    job.aovs = every_aov(m);
    JobResult tiled = session.render(job);
    EXPECT_TRUE(tiled.tiles.tiled());
    expect_same(overridden, tiled.image, "camera override, tiled");
  }
}

TEST_F(RenderJobTest, TimeBudgetGivesOneSppEverywhere) {
  RenderSession session(ctx(), cornell());
  for (uint32_t tile : {0u, 16u}) {
    RenderJob job = small_job(Method::PathTracing, 1);
    job.budget.seconds = 0.3;
    job.tile_width = job.tile_height = tile;
    job.aovs = {Aov::Count};
    double last_fraction = 0.0;
    JobResult res = session.render(job, [&](double f, uint32_t) { last_fraction = f; });
    EXPECT_EQ(res.tiles.tiled(), tile != 0);
    ASSERT_GE(res.stats.frames, 1u);
    EXPECT_GE(res.wall_seconds, 0.3);
    EXPECT_GT(last_fraction, 0.0) << "no progress reported";
    const std::vector<float>& count = res.image.count;
    ASSERT_EQ(count.size(), size_t(40 * 32));
    EXPECT_EQ(std::count(count.begin(), count.end(), float(res.stats.frames)), std::ptrdiff_t(count.size()))
        << "pixels of another spp than " << res.stats.frames << " (tile " << tile << ")";
  }
}

TEST_F(RenderJobTest, TiledEqualsUntiled) {
  RenderSession session(ctx(), cornell());
  for (Method m : {Method::PathTracing, Method::RadianceFiltering, Method::Atrous}) {
    RenderJob job = small_job(m, 5);
    job.aovs = every_aov(m);
    JobResult whole = session.render(job);
    job.tile_width = 16;
    job.tile_height = 12;
    JobResult tiled = session.render(job);
    EXPECT_EQ(tiled.tiles.tiles.size(), 9u);
    EXPECT_EQ(tiled.stats.frames, 5u);
    expect_same(whole.image, tiled.image, std::string("tiled, method ") + std::to_string(int(m)));
  }
}

TEST_F(RenderJobTest, RenderTiledRendersFromASharedGpuScene) {
  Scene scene = cornell();
  RenderSettings s = small_job(Method::RadianceFiltering, 3).settings;
  FrameBudget budget;
  budget.spp = 3;
  TilePlan plan = plan_tiles(ctx(), s, 16, 16, budget.spp);
  ASSERT_TRUE(plan.tiled());
  FrameImage own = render_tiled(ctx(), scene, s, plan, budget, ImageLayers{});
  std::shared_ptr<const GpuScene> shared = upload(ctx(), scene);
  const uint64_t builds = vk::AccelerationStructure::builds_so_far();
  FrameImage a = render_tiled(ctx(), shared, s, plan, budget, ImageLayers{});
  FrameImage b = render_tiled(ctx(), shared, s, plan_tiles(ctx(), s), budget, ImageLayers{});
  EXPECT_EQ(vk::AccelerationStructure::builds_so_far(), builds);
  expect_same(own, a, "shared GpuScene, tiled");
  expect_same(own, b, "shared GpuScene, untiled");
}

// A region's pixels are the whole frame's: its tiles' aprons reach beyond the window, within the
// frame, for the neighbours rf and a-trous read.
TEST_F(RenderJobTest, RegionIsTheWindowOfTheWholeImage) {
  RenderSession session(ctx(), cornell());
  for (Method m : {Method::PathTracing, Method::RadianceFiltering, Method::Atrous}) {
    RenderJob job = small_job(m, 5);
    job.aovs = every_aov(m);
    FrameImage whole = session.render(job).image;
    struct Window {
      ImageRegion region;
      uint32_t tile;
    };
    for (const Window& w : {Window{{7, 5, 20, 17}, 0}, Window{{28, 20, 12, 12}, 0}, Window{{3, 9, 30, 20}, 8}, Window{{0, 0, 40, 32}, 0}}) {
      RenderJob r = job;
      r.region = w.region;
      r.tile_width = r.tile_height = w.tile;
      JobResult res = session.render(r);
      ASSERT_EQ(res.image.width, w.region.width);
      ASSERT_EQ(res.image.height, w.region.height);
      EXPECT_EQ(res.stats.frames, 5u);
      std::ostringstream label;
      label << "method " << int(m) << ", region " << w.region.x << "," << w.region.y << "," << w.region.width << "," << w.region.height
            << ", tiles " << w.tile;
      expect_window(whole, res.image, w.region.x, w.region.y, label.str());
    }
  }
}

TEST_F(RenderJobTest, BadJobsThrowOneLineAndBuildNothing) {
  struct Case {
    const char* name;
    void (*edit)(RenderJob&);
    const char* mentions;
  };
  const Case cases[] = {
      {"zero width", [](RenderJob& j) { j.settings.width = 0; }, "image size"},
      {"too tall", [](RenderJob& j) { j.settings.height = 20000; }, "16384"},
      {"tile fields set", [](RenderJob& j) { j.settings.tile_x = 4; }, "tile"},
      {"tile of no height", [](RenderJob& j) { j.tile_width = 8; }, "tiles"},
      {"zero spp", [](RenderJob& j) { j.budget.spp = 0; }, "spp"},
      {"negative seconds", [](RenderJob& j) { j.budget.seconds = -1.0; }, "seconds"},
      {"nan seconds", [](RenderJob& j) { j.budget.seconds = std::numeric_limits<double>::quiet_NaN(); }, "seconds"},
      {"rf AOV without rf", [](RenderJob& j) { j.aovs = {Aov::RfRadius}; }, "radius"},
      {"region outside", [](RenderJob& j) { j.region = {30, 0, 11, 4}; }, "region 30,0,11,4"},
      {"region of no height", [](RenderJob& j) { j.region = {0, 0, 4, 0}; }, "region"},
      {"region of no size", [](RenderJob& j) { j.region = {5, 5, 0, 0}; }, "region"},
      {"tile past the device",
       [](RenderJob& j) {
         j.settings.width = j.settings.height = 16384;
         j.settings.method = Method::RadianceFiltering;
         j.tile_width = j.tile_height = 16384;
       },
       "maxStorageBufferRange"},
  };
  RenderSession session(ctx(), cornell());
  for (const Case& c : cases) {
    RenderJob job = small_job(Method::PathTracing, 2);
    c.edit(job);
    try {
      session.render(job);
      ADD_FAILURE() << c.name << ": accepted";
    } catch (const InputError& e) {
      std::string what = e.what();
      EXPECT_FALSE(what.empty()) << c.name;
      EXPECT_EQ(what.find('\n'), std::string::npos) << c.name << ": more than one line: " << what;
      EXPECT_NE(what.find(c.mentions), std::string::npos) << c.name << ": " << what;
    }
  }
  EXPECT_FALSE(session.has_gpu_scene()) << "a refused job built the scene";

  // The host memory cap of the session's options, named in the refusal.
  SessionOptions capped;
  capped.host_memory.bytes = 1 << 20;
  capped.host_memory.name = "the test's cap";
  RenderSession small(ctx(), cornell(), capped);
  RenderJob big = small_job(Method::PathTracing, 1);
  big.settings.width = big.settings.height = 1024;
  try {
    small.plan(big);
    ADD_FAILURE() << "a 1024x1024 image fitted 1 MiB";
  } catch (const InputError& e) {
    std::string what = e.what();
    EXPECT_NE(what.find("--size 1024x1024"), std::string::npos) << what;
    EXPECT_NE(what.find("the test's cap"), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  }
  EXPECT_NO_THROW(small.plan(small_job(Method::PathTracing, 1)));  // 40x32 fits
}

std::string read_text(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

TEST_F(RenderJobTest, OutputsWriteWhatTheJobReturned) {
  const std::string dir = output_path("render_job_outputs");
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  SessionOptions o;
  o.scene_name = "cornell \"quoted\"";
  RenderSession session(ctx(), cornell(), o);
  RenderJob job = small_job(Method::RadianceFiltering, 2);
  job.tile_width = 20;  // tiled: the image holds only the layers asked for
  job.tile_height = 16;
  job.aovs = {Aov::Count, Aov::RfRadius};
  JobResult res = session.render(job);
  ASSERT_TRUE(res.tiles.tiled());
  EXPECT_TRUE(res.image.variance.empty());

  ImageFiles files;
  files.exr = dir + "/out.exr";
  files.png = dir + "/out.png";
  files.aovs = job.aovs;
  write_image_files(res.image, files);
  RgbImage mean = read_exr(files.exr);
  ASSERT_EQ(mean.width, 40);
  EXPECT_TRUE(mean.rgb == res.image.mean);
  int w = 0, h = 0;
  EXPECT_TRUE(read_exr_channel(files.exr, "count.Y", &w, &h) == res.image.count);
  EXPECT_TRUE(read_exr_channel(files.exr, "radius.Y", &w, &h) == res.image.rf_radius_px);
  EXPECT_EQ(read_text(files.png).substr(1, 3), "PNG");
  files.aovs.insert(Aov::Variance);  // not kept by this job
  EXPECT_THROW(write_image_files(res.image, files), std::invalid_argument);

  std::string js = stats_json(session, job, res);
  for (const char* s : {"\"scene\": \"cornell \\\"quoted\\\"\",\n", "\"method\": \"rf\",\n", "\"width\": 40,\n  \"height\": 32,\n",
                        "\"spp\": 2,\n", "\"tiles\": 4,\n", "\"tile\": [20, 16],\n", "\"tile_apron\": 4,\n", "\"rf_kernel_radius_px_max\": "})
    EXPECT_NE(js.find(s), std::string::npos) << s << " missing in\n" << js;
  EXPECT_EQ(js.find("\"region\""), std::string::npos) << js;
  write_stats_json(dir + "/stats.json", session, job, res);
  EXPECT_EQ(read_text(dir + "/stats.json"), js);
}

}  // namespace
}  // namespace rfpt::test
