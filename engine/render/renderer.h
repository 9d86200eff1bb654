#pragma once
// Drives a frame: the trace pass, reprojection under temporal reuse, then the active method's
// passes (engine/methods/), with progressive accumulation, counters, GPU timings and readback.
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "methods/method.h"
#include "passes/path_trace_pass.h"
#include "passes/reproject_pass.h"
#include "passes/trace_outputs.h"
#include "camera/camera_model.h"
#include "render/frame_image.h"
#include "render/render_settings.h"
#include "scene/gpu_scene.h"
#include "vk/timer.h"

namespace rfpt {

// Hooks of benchmarks and tests into the Renderer, apart from what a user renders with.
struct BenchHooks {
  uint32_t debug_flags = 0;                 // RFPT_FLAG_* (tests: RFPT_FLAG_INJECT_NAN)
  const char* trace_shader = "path_trace";  // or a shader with its bindings (bench_bare_rays)
  // The trace shader's RFPT_FEATURE_* specialisation: 0 = what the scene uses (the default);
  // benchmarks set RFPT_FEATURES_ALL to measure what specialisation saves.
  uint32_t shader_features = 0;
};

// Every per-pixel buffer is bound whole, so an image must fit the device's descriptor limits: one
// storage buffer may span maxStorageBufferRange bytes (128 MiB on lavapipe: 2.8 Mpixels of 48-byte
// accumulation texels), one texel buffer maxTexelBufferElements texels. Empty if these settings
// fit, else the one-line reason (which buffer, the limit); the Renderer throws it as an InputError
// before allocating anything.
std::string image_size_error(const vk::Context& ctx, const RenderSettings& settings);
// Shrinks settings.width and height, keeping their ratio, until image_size_error() is empty;
// true if it had to.
bool fit_image_to_device(const vk::Context& ctx, RenderSettings& settings);

// Every device buffer a Renderer of these settings allocates (the trace outputs, then the
// method's own), in the order image_size_error() checks them.
std::vector<BufferNeed> device_buffers(const RenderSettings& settings);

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
  // Motion blur: the GpuScene (GpuScene::update) and `cam` now show another instant of the same
  // exposure, so the next render() adds its frames to the image instead of restarting it, as
  // render() otherwise does after an update() and set_camera() after a move. Each radiance sample
  // keeps the instant it was traced at; methods gather them as they do any other frame's. The
  // caller poses before every frame (render(1)): a batch is traced at one instant. Throws
  // std::logic_error under temporal reuse, whose reprojection assumes a still scene between moves.
  void continue_exposure(const Camera& cam);
  void reset();
  // Renders another tile of the same image from now on (origin x, y, size w x h, which must not
  // exceed the width and height the Renderer was built for): one Renderer serves every tile of a
  // tiled render. Restarts accumulation and stats.
  void set_tile(uint32_t x, uint32_t y, uint32_t w, uint32_t h);
  void render(uint32_t frames);
  // A benchmark's view: re-runs the last frame (one first if none) `reps` times, each in its own
  // submit, and returns every pass's GPU milliseconds per run. The image restarts afterwards.
  std::map<std::string, std::vector<double>> time_passes(uint32_t reps);
  // A method's image filter runs on the accumulation when asked, not per frame: resolve() runs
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
  const vk::Buffer& accum_buffer() const { return trace_.accum; }  // gpu::AccumPixel per pixel
  const vk::Buffer& aux_buffer() const { return trace_.aux; }      // gpu::AuxPixel per pixel
  // What the method shows instead of the accumulation (vec4 per pixel, an image filter's output),
  // and its gpu::FilterAov per pixel; null where it has none.
  const vk::Buffer* method_image_buffer() const { return method_->display_image(); }
  const vk::Buffer* method_aov_buffer() const { return method_->display_aov(); }
  const MethodInfo& method() const { return method_info_; }

 private:
  uint32_t image_width() const { return settings_.image_width ? settings_.image_width : settings_.width; }
  uint32_t image_height() const { return settings_.image_height ? settings_.image_height : settings_.height; }
  gpu::FrameConstants frame_constants() const;
  void record_frame(VkCommandBuffer cmd, const gpu::FrameConstants& fc, uint32_t frames_since_move, bool reproject);
  void render_batch(uint32_t frames);
  void write_temporal_constants();
  void write_camera_parameters();

  const vk::Context& ctx_;
  RenderSettings settings_;
  const MethodInfo& method_info_;
  vk::TraceBackend backend_;
  uint32_t capacity_width_, capacity_height_;  // what the per-pixel buffers were allocated for
  Camera camera_;
  BenchHooks hooks_;
  std::shared_ptr<const GpuScene> scene_;
  uint32_t trace_flags_;  // RFPT_FLAG_* of the method and temporal reuse
  TraceOutputs trace_;
  TemporalTargets temporal_targets_;
  vk::Buffer camera_buffer_;  // gpu::CameraParameters, host-visible: the camera_ of the batch being rendered
  std::unique_ptr<PathTracePass> path_trace_;
  std::unique_ptr<ReprojectPass> reproject_;
  std::unique_ptr<RenderMethod> method_;
  bool temporal_active_ = false, pending_move_ = false;
  Camera previous_camera_;  // the camera of the last rendered frame, which the history buffers will hold
  uint32_t frames_since_move_ = 0;
  vk::GpuTimer timer_;
  vk::CommandBuffer cmd_;
  RenderStats stats_;
  bool needs_clear_ = true;
  uint64_t scene_version_ = 0;      // the GpuScene::version() the image was rendered at (or continued to)
};

// Builds the GpuScene of `scene` and a Renderer over it, the trace pipeline compiling on a second
// thread meanwhile (on lavapipe both are CPU work of ~0.1-0.3 s each; a 2-core machine runs them
// side by side).
std::unique_ptr<Renderer> make_renderer(const vk::Context& ctx, const Scene& scene, const RenderSettings& settings, const BenchHooks& hooks = {});

}  // namespace rfpt
