#pragma once
// Drives the passes frame by frame: progressive accumulation, counters, GPU timings, readback.
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "passes/atrous_pass.h"
#include "passes/filter_pass.h"
#include "passes/path_trace_pass.h"
#include "passes/reproject_pass.h"
#include "scene/gpu_scene.h"
#include "vk/timer.h"

namespace rfpt {

enum class Method { PathTracing, RadianceFiltering, Atrous };
// Sobol: the pixel jitter and the primary hit's light sample are Owen-scrambled Sobol points, so
// the per-pixel noise falls faster than 1/N. Independent: i.i.d. samples, for statistical tests
// whose per-pixel variance estimates assume them.
enum class Sampler { Sobol, Independent };

// Radiance filtering settings; defaults chosen by measurement (see README).
struct RfSettings {
  float threshold = 0.005f;          // relative standard error wanted of the accumulated pixel
  float max_window = 8.0f;           // kernel window half-size cap, pixels
  uint32_t mode = RFPT_RF_MODE_COPY; // or RFPT_RF_MODE_MIS
  float roughness_threshold = 0.1f;  // smoother non-Lambertian surfaces pass through unfiltered
  float alpha = 2.0f / 3.0f;         // SPPM shrink exponent of the radius bound
  uint32_t max_taps = 49;            // tap budget per pixel and frame, 1..RFPT_RF_MAX_TAPS: the nearest whole rings of pixels
  bool surface_tests = true;         // plane-distance and normal tests against thin-wall leaks
  bool bias_test = true;             // shrink kernels whose filtered mean drifts from the pixel's own
  // --rf-direct: also filter the direct light of the primary hit's NEE (with its MIS partner, the
  // emission its BSDF sample finds). Copy mode only. Off by default: see README, "--rf-direct".
  bool filter_direct = false;
};

// Reuse across camera motion (rfpt view): instead of restarting, set_camera() keeps each pixel's
// accumulated estimate where reprojection by its primary hit finds the same surface in the previous
// frame (a bounded history), and radiance filtering also gathers the radiance samples of the last
// frames, found by their world positions. A camera that never moves renders exactly as without it.
struct TemporalSettings {
  bool enabled = false;       // off: every camera change restarts accumulation
  uint32_t record_frames = 1; // rf: frames of gather records the filter reads, this one included (1..RFPT_TEMPORAL_MAX_RECORDS); 1 by measurement (notes/temporal)
  float record_decay = 0.5f;  // rf: weight of a history record per frame of its age
  uint32_t max_history = 8;   // frames a reprojected accumulation may count (an exponential average beyond); 8 by measurement (notes/temporal)
  uint32_t record_r2 = 2;     // rf: a history frame's taps are the pixels within this squared distance (<= 16) of the point's pixel there
};

struct RenderSettings {
  Method method = Method::PathTracing;
  TemporalSettings temporal;
  RfSettings rf;
  AtrousSettings atrous;
  uint32_t width = 512, height = 512;  // what one Renderer renders: the image, or one tile of it
  // A tile of a larger image (engine/render/tiled_render.h): the whole image's size (0: the image is
  // width x height) and the tile's origin in it. Pixels draw their samples and camera rays from their
  // global coordinate, so a tile renders exactly the pixels an untiled render would.
  uint32_t image_width = 0, image_height = 0;
  uint32_t tile_x = 0, tile_y = 0;
  uint32_t seed = 0;
  uint32_t max_depth = 64;     // a guard only: Russian roulette ends paths long before
  uint32_t rr_start_depth = 3;
  Sampler sampler = Sampler::Sobol;
  // How the trace pass traces: Auto = ray queries where the device has them, else a ray-tracing
  // pipeline. Either gives the same image (tests/test_backends.cpp).
  vk::TraceBackend backend = vk::TraceBackend::Auto;
};

// Hooks of benchmarks and tests into the Renderer, apart from what a user renders with.
struct BenchHooks {
  uint32_t debug_flags = 0;                 // RFPT_FLAG_* (tests: RFPT_FLAG_INJECT_NAN)
  const char* trace_shader = "path_trace";  // or a shader with its bindings (bench_bare_rays)
  // The trace shader's RFPT_FEATURE_* specialisation: 0 = what the scene uses (the default);
  // benchmarks set RFPT_FEATURES_ALL to measure what specialisation saves.
  uint32_t shader_features = 0;
};

struct RenderStats {
  uint32_t frames = 0;
  uint64_t dropped_samples = 0;
  uint64_t rays = 0;
  std::map<std::string, double> gpu_ms;  // per pass, summed over frames
};

// The accumulated image: per-pixel mean and variance of that mean (both RGB), and sample counts.
struct FrameImage {
  uint32_t width = 0, height = 0;
  std::vector<float> mean;      // w*h*3
  std::vector<float> variance;  // w*h*3, variance of the mean
  std::vector<float> count;     // w*h valid samples
  std::vector<float> albedo;    // w*h*3 mean first-hit base colour (0 on background)
  std::vector<float> normal;    // w*h*3 mean first-hit shading normal, world space, in [-1, 1]
  std::vector<float> depth;     // w*h mean camera distance of the first hit (0 on background)
  // Radiance filtering debug outputs of the last frame (empty for path tracing), w*h each.
  std::vector<float> rf_radius_px, rf_gathered, rf_variance;
};

// The radiance filter's taps are the pixels within a squared distance r2 of the pixel (whole
// rings, up to RFPT_GATHER_APRON): how many that is, and the largest r2 a tap budget affords.
uint32_t tap_count_within(uint32_t r2);
uint32_t tap_radius2_for_budget(uint32_t max_taps);

// Every per-pixel buffer is bound whole, so an image must fit the device's descriptor limits: one
// storage buffer may span maxStorageBufferRange bytes (128 MiB on lavapipe: 2.8 Mpixels of 48-byte
// accumulation texels), one texel buffer maxTexelBufferElements texels. Empty if these settings
// fit, else the one-line reason (which buffer, the limit); the Renderer throws it as an InputError
// before allocating anything.
std::string image_size_error(const vk::Context& ctx, const RenderSettings& settings);
// Shrinks settings.width and height, keeping their ratio, until image_size_error() is empty;
// true if it had to.
bool fit_image_to_device(const vk::Context& ctx, RenderSettings& settings);

// The camera of a width x height image; untiled (tile origin 0, image size = width x height).
gpu::FrameConstants make_frame_constants(const Camera& cam, uint32_t width, uint32_t height);

class Renderer {
 public:
  // Renders `scene`, which the caller builds and may share between Renderers (the viewer keeps it
  // across method and size changes). `pipeline`: the trace pipeline, if the caller had it compiled
  // already (make_renderer() compiles it while the GpuScene builds); else the Renderer makes it.
  Renderer(const vk::Context& ctx, std::shared_ptr<const GpuScene> scene, const RenderSettings& settings, const BenchHooks& hooks = {},
           std::optional<TracePipeline> pipeline = std::nullopt);
  ~Renderer();
  // Restarts accumulation, or, with settings.temporal.enabled and an image to reuse, keeps the
  // reprojected history (the next render() reprojects it; see TemporalSettings).
  void set_camera(const Camera& cam);
  void reset();
  // Renders another tile of the same image from now on (origin x, y, size w x h, which must not
  // exceed the width and height the Renderer was built for): one Renderer serves every tile of a
  // tiled render. Restarts accumulation and stats.
  void set_tile(uint32_t x, uint32_t y, uint32_t w, uint32_t h);
  void render(uint32_t frames);
  // A benchmark's view: re-runs the last frame (one first if none) `reps` times, each in its own
  // submit, and returns every pass's GPU milliseconds per run. The image restarts afterwards.
  std::map<std::string, std::vector<double>> time_passes(uint32_t reps);
  // Image filters (a-trous) run on the accumulation when asked, not per frame: resolve() runs
  // them first; the viewer calls run_image_filter() for each displayed frame.
  void run_image_filter();
  FrameImage resolve();
  const RenderStats& stats() const { return stats_; }
  const RenderSettings& settings() const { return settings_; }
  vk::TraceBackend backend() const { return backend_; }  // the one in use: Query or Pipeline
  // True once the camera moved since the last reset with temporal reuse on: the image holds
  // reprojected history, and rf reads the record ring.
  bool temporal_active() const { return temporal_active_; }
  uint32_t frames_since_move() const { return frames_since_move_; }
  const GpuScene& gpu_scene() const { return *scene_; }
  const std::shared_ptr<const GpuScene>& shared_gpu_scene() const { return scene_; }
  uint32_t trace_features() const;  // the trace shader's RFPT_FEATURE_* specialisation
  const Camera& camera() const { return camera_; }
  // Device buffers for passes that read the accumulation (display, image filters).
  const vk::Buffer& accum_buffer() const { return accum_targets_.accum; }   // gpu::AccumPixel per pixel
  const vk::Buffer& aux_buffer() const { return accum_targets_.aux; }       // gpu::AuxPixel per pixel
  const vk::Buffer& rf_aov_buffer() const { return rf_targets_.aov; }    // gpu::FilterAov per pixel (1 element for PT)
  const vk::Buffer& atrous_output_buffer() const { return atrous_targets_.output; }  // vec4 per pixel: the filtered image (1 element otherwise)

 private:
  gpu::FrameConstants frame_constants() const;
  gpu::FilterConstants filter_constants(const gpu::FrameConstants& fc) const;
  void record_frame(VkCommandBuffer cmd, const gpu::FrameConstants& fc, const gpu::FilterConstants& pc, bool reproject);
  void render_batch(uint32_t frames);
  void write_temporal_constants();
  void record_history_copy(VkCommandBuffer cmd);

  const vk::Context& ctx_;
  RenderSettings settings_;
  vk::TraceBackend backend_;
  uint32_t capacity_width_, capacity_height_;  // what the per-pixel buffers were allocated for
  Camera camera_;
  BenchHooks hooks_;
  std::shared_ptr<const GpuScene> scene_;
  // Every method's per-frame targets (each made by its pass; 1-element buffers for methods not in use).
  AccumTargets accum_targets_;
  RfTargets rf_targets_;
  AtrousTargets atrous_targets_;
  TemporalTargets temporal_targets_;
  std::unique_ptr<PathTracePass> path_trace_;
  std::unique_ptr<FilterPass> filter_;
  std::unique_ptr<AtrousPass> atrous_;
  std::unique_ptr<ReprojectPass> reproject_;
  uint32_t ring_slots_ = 0;  // record_frames - 1 for rf with temporal reuse, else 0
  struct RingSlot {
    bool valid = false;
    uint32_t frame = 0;  // stats_.frames when it was traced
    Camera camera;
  };
  std::vector<RingSlot> ring_;
  bool temporal_active_ = false, pending_move_ = false;
  Camera previous_camera_;  // the camera of the last rendered frame, which the history buffers will hold
  uint32_t frames_since_move_ = 0;
  vk::GpuTimer timer_;
  vk::CommandBuffer cmd_;
  RenderStats stats_;
  bool needs_clear_ = true;
  uint32_t filtered_frames_ = ~0u;  // frames the image filter's output reflects
  uint64_t scene_version_ = 0;      // the GpuScene::version() the image was rendered at
};

// Builds the GpuScene of `scene` and a Renderer over it, the trace pipeline compiling on a second
// thread meanwhile (on lavapipe both are CPU work of ~0.1-0.3 s each; a 2-core machine runs them
// side by side).
std::unique_ptr<Renderer> make_renderer(const vk::Context& ctx, const Scene& scene, const RenderSettings& settings, const BenchHooks& hooks = {});

}  // namespace rfpt
