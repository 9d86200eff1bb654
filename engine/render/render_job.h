#pragma once
// A render job and the session that renders jobs: what `rfpt render`, the benchmarks and the tests
// render through, so that none of them repeats the planning (tiles, host memory), the time budget
// or the assembly of the image, and so that a process rendering frame after frame builds the
// scene's acceleration structures once.
//
//   RenderSession session(ctx, load_scene("builtin:cornell"));
//   RenderJob job;
//   job.settings.width = job.settings.height = 256;
//   job.budget.spp = 16;
//   JobResult a = session.render(job);  // builds the GpuScene
//   job.camera = some_other_camera;
//   JobResult b = session.render(job);  // renders from the same GpuScene
#include <cstdint>
#include <memory>
#include <optional>
#include <set>
#include <string>

#include "render/renderer.h"
#include "render/shutter.h"
#include "render/tiled_render.h"
#include "scene/scene.h"

namespace rfpt {

// The image layers a job can return beside the mean, each an EXR layer of its name (aov_name()):
// the first-hit layers of every method, and radiance filtering's kernel outputs. Enumerated in
// the order the EXR holds them.
enum class Aov { Variance, Count, Albedo, Normal, Depth, RfRadius, RfGathered, RfVariance };
const char* aov_name(Aov aov);  // variance, count, albedo, normal, depth, radius, gathered, rfvariance
bool parse_aov(const std::string& name, Aov* aov);
std::string aov_names();  // "variance, count, ..., rfvariance", for messages
bool aov_needs_rf(Aov aov);

struct RenderJob {
  // settings.width x height is the whole frame; the tile fields (image_width, tile_x, ...) are the
  // tiler's own and stay 0.
  RenderSettings settings;
  std::optional<Camera> camera;  // none: the scene's
  // The window of the frame to render; unset: all of it. Its pixels are those of the whole
  // frame's render, bit for bit: it renders with the method's apron, as a tile does.
  ImageRegion region;
  FrameBudget budget;
  // Forced tiles of this inner size (both 0: tiles only where the image would not fit the device).
  uint32_t tile_width = 0, tile_height = 0;
  std::set<Aov> aovs;
  // rf: keeps the kernel-radius layers though no AOV asks for them (the stats file reports the
  // radii's mean and maximum).
  bool keep_rf_layers = false;
  // Host bytes per pixel that the caller's outputs take beside the image (a PNG's 8-bit RGB: 3):
  // counted when the job is checked against the host's memory.
  uint32_t output_bytes_per_pixel = 0;
  // Motion blur (render/shutter.h): with a shutter, frame i is traced with the session's scene
  // posed by `animations` at shutter_time(*shutter, i, settings.seed), from `camera` where set,
  // else from the posed scene's camera with the lens below, so an animated camera blurs too.
  // Without one nothing is posed: the session's scene renders as it is.
  std::optional<ShutterInterval> shutter;
  AnimationSelection animations;
  float aperture_radius = 0.0f, focus_distance = 1.0f;  // the posed camera's thin lens (0: a pinhole)
};

struct SessionOptions {
  std::string scene_name;       // how messages and the stats file name the scene (its path, builtin:NAME)
  HostMemoryLimit host_memory;  // a cap below what the system reports, if the caller has one
};

// A job checked and planned: its tiles and the host memory it needs, which fitted.
struct JobPlan {
  RenderJob job;
  TilePlan tiles;
  ImageLayers layers;       // what the host image keeps
  uint64_t host_bytes = 0;  // what was checked against the host's memory
};

struct JobResult {
  // The region's pixels (the frame's, without one): the mean and the layers the job asked for;
  // others may be present (an untiled render returns every layer) or empty.
  FrameImage image;
  RenderStats stats;  // frames: the image's spp; rays, dropped samples and GPU times include the aprons
  TilePlan tiles;
  vk::TraceBackend backend = vk::TraceBackend::Query;  // the one that traced: Query or Pipeline
  // The render's wall time: the Renderer's construction (and the GpuScene's, in a session's first
  // job), the frames, and the image's readback.
  double wall_seconds = 0.0;
};

// Holds the loaded scene and, once the first job (or gpu_scene()) builds it, the scene on the
// device, which every later job and Renderer of the session shares: the acceleration structures
// are built once per session, not once per job.
class RenderSession {
 public:
  RenderSession(const vk::Context& ctx, std::shared_ptr<const Scene> scene, SessionOptions options = {});
  RenderSession(const vk::Context& ctx, Scene scene, SessionOptions options = {});

  // Checks the job and plans it: its tiles, and the host memory it needs against what this
  // process may use. Throws InputError with a one-line reason; builds nothing.
  JobPlan plan(const RenderJob& job) const;
  JobResult render(const JobPlan& plan, const ProgressFn& progress = {});
  JobResult render(const RenderJob& job, const ProgressFn& progress = {});

  // A Renderer over the session's GpuScene, for callers that drive the frames themselves
  // (benchmarks). The first one builds the GpuScene, its trace pipeline compiling meanwhile.
  std::unique_ptr<Renderer> make_renderer(const RenderSettings& settings, const BenchHooks& hooks = {});
  const std::shared_ptr<const GpuScene>& gpu_scene();  // builds it if no job has yet
  bool has_gpu_scene() const { return gpu_scene_ != nullptr; }

  const vk::Context& context() const { return ctx_; }
  const Scene& scene() const { return *scene_; }
  const SessionOptions& options() const { return options_; }

 private:
  const vk::Context& ctx_;
  std::shared_ptr<const Scene> scene_;
  SessionOptions options_;
  // Built by the first Renderer, so that its trace pipeline compiles meanwhile (make_renderer()).
  // It stays as the session's scene is.
  std::shared_ptr<const GpuScene> gpu_scene_;
  // Motion-blurred jobs pose a copy of the scene frame by frame and update a GpuScene of their
  // own (built by the first such job), so that gpu_scene_ never moves under a still job.
  std::unique_ptr<Scene> posed_;
  std::shared_ptr<GpuScene> moving_gpu_;
  double posed_time_ = 0.0;
  bool posed_valid_ = false;
  void pose_at(const RenderJob& job, uint32_t frame, Renderer& r);
};

}  // namespace rfpt
