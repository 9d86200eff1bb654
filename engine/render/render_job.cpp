#include "render/render_job.h"

#include <chrono>
#include <cmath>

namespace rfpt {

namespace {

struct AovEntry {
  Aov aov;
  const char* name;
};
const AovEntry kAovs[] = {{Aov::Variance, "variance"},   {Aov::Count, "count"},       {Aov::Albedo, "albedo"},
                          {Aov::Normal, "normal"},       {Aov::Depth, "depth"},       {Aov::RfRadius, "radius"},
                          {Aov::RfGathered, "gathered"}, {Aov::RfVariance, "rfvariance"}};

std::string size_text(uint32_t w, uint32_t h) { return std::to_string(w) + "x" + std::to_string(h); }

}  // namespace

const char* aov_name(Aov aov) {
  for (const AovEntry& e : kAovs)
    if (e.aov == aov) return e.name;
  return "?";
}

bool parse_aov(const std::string& name, Aov* aov) {
  for (const AovEntry& e : kAovs)
    if (name == e.name) {
      *aov = e.aov;
      return true;
    }
  return false;
}

std::string aov_names() {
  std::string s;
  for (const AovEntry& e : kAovs) s += std::string(s.empty() ? "" : ", ") + e.name;
  return s;
}

bool aov_needs_rf(Aov aov) { return aov == Aov::RfRadius || aov == Aov::RfGathered || aov == Aov::RfVariance; }

RenderSession::RenderSession(const vk::Context& ctx, std::shared_ptr<const Scene> scene, SessionOptions options)
    : ctx_(ctx), scene_(std::move(scene)), options_(std::move(options)) {
  if (!scene_) throw std::invalid_argument("RenderSession needs a scene");
}

RenderSession::RenderSession(const vk::Context& ctx, Scene scene, SessionOptions options)
    : RenderSession(ctx, std::make_shared<const Scene>(std::move(scene)), std::move(options)) {}

std::unique_ptr<Renderer> RenderSession::make_renderer(const RenderSettings& settings, const BenchHooks& hooks) {
  if (gpu_scene_) return std::make_unique<Renderer>(ctx_, gpu_scene_, settings, hooks);
  std::unique_ptr<Renderer> r = rfpt::make_renderer(ctx_, *scene_, settings, hooks);
  gpu_scene_ = r->shared_gpu_scene();
  return r;
}

const std::shared_ptr<const GpuScene>& RenderSession::gpu_scene() {
  if (!gpu_scene_) gpu_scene_ = std::make_shared<const GpuScene>(ctx_, *scene_);
  return gpu_scene_;
}

JobPlan RenderSession::plan(const RenderJob& job) const {
  const RenderSettings& s = job.settings;
  if (s.width < 1 || s.height < 1 || s.width > 16384 || s.height > 16384)
    throw InputError("image size " + size_text(s.width, s.height) + ": width and height must be in [1, 16384]");
  if (s.image_width || s.image_height || s.tile_x || s.tile_y)
    throw InputError("a job's settings name the whole frame: their tile fields (image size, tile origin) are the tiler's and must be 0");
  if (!std::isfinite(job.budget.seconds) || job.budget.seconds < 0.0)
    throw InputError("a job's time budget must be a finite number of seconds >= 0 (0: a fixed spp)");
  if (job.budget.seconds == 0.0 && (job.budget.spp < 1 || job.budget.spp > (1u << 24)))
    throw InputError("a job's spp must be in [1, " + std::to_string(1u << 24) + "], got " + std::to_string(job.budget.spp));
  if (job.shutter) {
    const ShutterInterval& sh = *job.shutter;
    if (!std::isfinite(sh.open) || !std::isfinite(sh.close) || sh.close < sh.open)
      throw InputError("a shutter must be OPEN,CLOSE with finite OPEN <= CLOSE (animation seconds)");
    if (s.temporal.enabled) throw InputError("motion blur (a shutter) and temporal reuse exclude each other: reprojection assumes a still scene");
    if (!(job.aperture_radius >= 0.0f) || (job.aperture_radius > 0.0f && !(job.focus_distance > 0.0f)))
      throw InputError("a shutter's lens needs an aperture radius >= 0 and a positive focus distance");
  }
  if ((job.tile_width == 0) != (job.tile_height == 0))
    throw InputError("a job's forced tiles need a width and a height, got " + size_text(job.tile_width, job.tile_height));
  const bool rf = s.method == Method::RadianceFiltering;
  for (Aov a : job.aovs)
    if (aov_needs_rf(a) && !rf) throw InputError(std::string("the AOV ") + aov_name(a) + " needs the rf method");
  const ImageRegion& r = job.region;
  const std::string what = !r.unset() ? "--region " + std::to_string(r.x) + "," + std::to_string(r.y) + "," + std::to_string(r.width) + "," +
                                            std::to_string(r.height)
                                      : "--size " + size_text(s.width, s.height);

  JobPlan p;
  p.job = job;
  p.tiles = plan_tiles(ctx_, s, job.tile_width, job.tile_height, job.budget.seconds > 0.0 ? 0 : job.budget.spp, r);
  ImageLayers& l = p.layers;
  l.variance = job.aovs.count(Aov::Variance) > 0;
  l.count = job.aovs.count(Aov::Count) > 0;
  l.albedo = job.aovs.count(Aov::Albedo) > 0;
  l.normal = job.aovs.count(Aov::Normal) > 0;
  l.depth = job.aovs.count(Aov::Depth) > 0;
  l.rf = job.keep_rf_layers || job.aovs.count(Aov::RfRadius) || job.aovs.count(Aov::RfGathered) || job.aovs.count(Aov::RfVariance);

  // The image lives on the host: only the layers asked for (an 8192^2 image of every layer takes
  // 3.8 GB, of the mean alone 0.8 GB), refused up front if it would not fit.
  const TilePlan& t = p.tiles;
  const uint64_t pixels = uint64_t(t.region_width) * t.region_height;
  uint64_t bytes = t.tiled() ? host_image_bytes(t.region_width, t.region_height, l, rf)
                             : pixels * (14 + 3) * sizeof(float) + pixels * 64;  // resolve(): every layer, and the readback
  bytes += pixels * job.output_bytes_per_pixel;
  // The Renderer's per-pixel buffers: host memory too on a CPU device (lavapipe).
  if (ctx_.properties().deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU) bytes += device_bytes_per_pixel(s) * t.capacity_width() * t.capacity_height();
  if (std::string e = host_memory_error(bytes, what, options_.host_memory); !e.empty()) throw InputError(e);
  p.host_bytes = bytes;
  return p;
}

void RenderSession::pose_at(const RenderJob& job, uint32_t frame, Renderer& r) {
  const double t = shutter_time(*job.shutter, frame, job.settings.seed);
  // A TLAS rebuild per frame is what motion blur costs; frames at the instant already posed (a
  // shutter of zero length) and a scene without animations skip it.
  if (!posed_valid_ || (t != posed_time_ && !posed_->animations.empty())) {
    apply_animations(*posed_, job.animations, t);
    moving_gpu_->update(*posed_);
    posed_time_ = t;
    posed_valid_ = true;
  }
  Camera cam = job.camera.value_or(posed_->camera);
  if (!job.camera) {
    cam.aperture_radius = job.aperture_radius;
    cam.focus_distance = job.focus_distance;
  }
  r.continue_exposure(cam);
}

JobResult RenderSession::render(const JobPlan& plan, const ProgressFn& progress) {
  const RenderJob& job = plan.job;
  JobResult res;
  res.tiles = plan.tiles;
  res.backend = vk::resolve_backend(ctx_, job.settings.backend);
  auto t0 = std::chrono::steady_clock::now();
  FrameHook before_frame;
  if (job.shutter) {
    if (!moving_gpu_) {
      posed_ = std::make_unique<Scene>(*scene_);
      moving_gpu_ = std::make_shared<GpuScene>(ctx_, *posed_);
    }
    posed_valid_ = false;  // this job may play other animations
    before_frame = [&](Renderer& r, uint32_t frame) { pose_at(job, frame, r); };
  }
  RendererFactory make = [&](const RenderSettings& s) {
    std::unique_ptr<Renderer> r = job.shutter ? std::make_unique<Renderer>(ctx_, moving_gpu_, s) : make_renderer(s);
    if (job.camera) r->set_camera(*job.camera);
    return r;
  };
  res.image = render_tiled(make, job.settings, plan.tiles, job.budget, plan.layers, &res.stats, progress, before_frame);
  res.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

JobResult RenderSession::render(const RenderJob& job, const ProgressFn& progress) { return render(plan(job), progress); }

}  // namespace rfpt
