#include "render/renderer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <future>
#include <stdexcept>

#include "camera/camera_model.h"

namespace rfpt {

std::vector<BufferNeed> device_buffers(const RenderSettings& s) {
  std::vector<BufferNeed> needs;
  const MethodInfo& m = method_info(s);
  TraceOutputs::declare(s.width, s.height, m.trace_flags(s) | (s.temporal.enabled ? RFPT_FLAG_TEMPORAL_AUX : 0u), &needs);
  m.buffers(s, s.width, s.height, &needs);
  return needs;
}

std::string image_size_error(const vk::Context& ctx, const RenderSettings& s) {
  const VkPhysicalDeviceLimits& lim = ctx.properties().limits;
  VkDeviceSize pixels = VkDeviceSize(s.width) * s.height;
  for (const BufferNeed& n : device_buffers(s)) {
    VkDeviceSize bytes = n.count * n.bytes_each;
    if (n.limit == BufferNeed::Unchecked) continue;
    bool texels = n.limit == BufferNeed::Texels;
    bool fits = texels ? bytes / 16 <= lim.maxTexelBufferElements : bytes <= lim.maxStorageBufferRange;
    if (fits) continue;
    char msg[512];
    if (texels)
      std::snprintf(msg, sizeof msg, "--size %ux%u is too large for %s: its %s would take %llu texels, more than one texel buffer may hold (maxTexelBufferElements %u)",
                    s.width, s.height, ctx.device_name().c_str(), n.what, (unsigned long long)(bytes / 16), lim.maxTexelBufferElements);
    else
      std::snprintf(msg, sizeof msg, "--size %ux%u is too large for %s: its %s would take %llu MiB, more than one storage buffer may span (maxStorageBufferRange %u MiB), so at most %llu pixels",
                    s.width, s.height, ctx.device_name().c_str(), n.what, (unsigned long long)(bytes >> 20), lim.maxStorageBufferRange >> 20,
                    (unsigned long long)(lim.maxStorageBufferRange / n.bytes_each * pixels / n.count));
    return msg;
  }
  return {};
}

bool fit_image_to_device(const vk::Context& ctx, RenderSettings& s) {
  const uint32_t w = s.width, h = s.height;
  for (double scale = 0.95; !image_size_error(ctx, s).empty() && (s.width > 1 || s.height > 1); scale *= 0.95) {
    s.width = std::max(1u, uint32_t(w * scale));
    s.height = std::max(1u, uint32_t(h * scale));
  }
  return s.width != w || s.height != h;
}

Renderer::Renderer(const vk::Context& ctx, std::shared_ptr<const GpuScene> scene, const RenderSettings& settings, const BenchHooks& hooks,
                   std::optional<TracePipeline> pipeline)
    : ctx_(ctx), settings_(settings), method_info_(method_info(settings)), backend_(vk::resolve_backend(ctx, settings.backend)),
      capacity_width_(settings.width), capacity_height_(settings.height), camera_(scene->camera()), hooks_(hooks), scene_(std::move(scene)),
      timer_(ctx) {
  if (std::string e = image_size_error(ctx, settings); !e.empty()) throw InputError(e);
  if (std::string e = method_info_.check(settings); !e.empty()) throw InputError(e);
  const TemporalSettings& ts = settings.temporal;
  if (ts.enabled && (ts.record_frames < 1 || ts.record_frames > RFPT_TEMPORAL_MAX_RECORDS || ts.max_history < 1 || ts.record_r2 > 16 ||
                     !(ts.record_decay >= 0.0f && ts.record_decay <= 1.0f)))
    throw InputError("temporal settings out of range: record frames 1.." + std::to_string(RFPT_TEMPORAL_MAX_RECORDS) +
                     ", history >= 1, record taps r2 <= 16, decay in [0, 1]");
  const uint32_t iw = image_width(), ih = image_height();
  if (iw > 65535 || ih > 65535 || settings.tile_x + settings.width > iw || settings.tile_y + settings.height > ih)
    throw InputError("tile " + std::to_string(settings.width) + "x" + std::to_string(settings.height) + " at " + std::to_string(settings.tile_x) +
                     "," + std::to_string(settings.tile_y) + " does not lie within the " + std::to_string(iw) + "x" + std::to_string(ih) + " image");
  // The pipeline is specialised for the scene's features; one compiled for a guess of them (from
  // the Scene, before the GpuScene dropped the emissive or punctual bit of lights of zero power)
  // is made again.
  const uint32_t features = hooks.shader_features ? hooks.shader_features : scene_->features();
  const uint32_t textures = (uint32_t)scene_->texture_descriptors().size();
  TracePipeline trace = pipeline && pipeline->features == features && pipeline->texture_count == textures && pipeline->backend == backend_
                            ? std::move(*pipeline)
                            : TracePipeline::make(ctx, hooks.trace_shader, textures, features, backend_);
  trace_flags_ = method_info_.trace_flags(settings) | (ts.enabled ? RFPT_FLAG_TEMPORAL_AUX : 0u);
  trace_ = TraceOutputs::make(ctx, settings.width, settings.height, trace_flags_);
  temporal_targets_ = TemporalTargets::make(ctx, VkDeviceSize(settings.width) * settings.height, ts.enabled, trace_flags_);
  camera_buffer_ = vk::Buffer(ctx, sizeof(gpu::CameraParameters), VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT, true);
  path_trace_ = std::make_unique<PathTracePass>(ctx, *scene_, trace_, camera_buffer_, std::move(trace));
  if (ts.enabled) reproject_ = std::make_unique<ReprojectPass>(ctx, trace_, temporal_targets_);
  method_ = method_info_.create(MethodSetup{ctx, settings, trace_, temporal_targets_.constants});
  cmd_ = vk::CommandBuffer(ctx);
}

Renderer::~Renderer() { vkDeviceWaitIdle(ctx_.device()); }

uint32_t Renderer::trace_features() const { return path_trace_->features(); }

void Renderer::set_camera(const Camera& cam) {
  bool untiled = image_width() == settings_.width && image_height() == settings_.height;
  if (settings_.temporal.enabled && untiled && stats_.frames > 0 && !needs_clear_) {
    if (!pending_move_) previous_camera_ = camera_;  // several moves between frames: the history is still the last frame's
    camera_ = cam;
    pending_move_ = true;
    temporal_active_ = true;
    frames_since_move_ = 0;
    return;
  }
  camera_ = cam;
  reset();
}

void Renderer::continue_exposure(const Camera& cam) {
  if (settings_.temporal.enabled) throw std::logic_error("Renderer::continue_exposure: motion blur and temporal reuse exclude each other");
  camera_ = cam;
  scene_version_ = scene_->version();
}

void Renderer::set_tile(uint32_t x, uint32_t y, uint32_t w, uint32_t h) {
  const uint32_t iw = image_width(), ih = image_height();
  if (w == 0 || h == 0 || w > capacity_width_ || h > capacity_height_ || x + w > iw || y + h > ih)
    throw std::logic_error("Renderer::set_tile: the tile does not fit the renderer or the image");
  settings_.image_width = iw;
  settings_.image_height = ih;
  settings_.tile_x = x;
  settings_.tile_y = y;
  settings_.width = w;
  settings_.height = h;
  reset();
}

void Renderer::reset() {
  needs_clear_ = true;
  temporal_active_ = pending_move_ = false;
  frames_since_move_ = 0;
  method_->reset();
  stats_ = RenderStats{};
}

gpu::FrameConstants Renderer::frame_constants() const {
  // The camera (write_camera_parameters) spans the whole image; the dispatch covers this tile.
  gpu::FrameConstants fc{};
  fc.image_width = image_width();
  fc.image_height = image_height();
  fc.width = settings_.width;
  fc.height = settings_.height;
  fc.tile_origin = settings_.tile_x | (settings_.tile_y << 16);
  fc.seed = settings_.seed;
  fc.emitter_count = scene_->emitter_count();
  fc.max_depth = settings_.max_depth;
  fc.rr_start_depth = settings_.rr_start_depth;
  fc.flags = hooks_.debug_flags | trace_flags_ | (settings_.sampler == Sampler::Independent ? RFPT_FLAG_INDEPENDENT_SAMPLES : 0u);
  fc.rf_roughness_threshold = settings_.rf.roughness_threshold;
  fc.frame_index = stats_.frames;
  return fc;
}

void Renderer::record_frame(VkCommandBuffer cmd, const gpu::FrameConstants& fc, uint32_t frames_since_move, bool reproject) {
  // Both backends' trace pass and the compute passes read and write each other's buffers.
  const VkPipelineStageFlags shaders = VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | path_trace_->stage();
  auto barrier = [&]() {
    vk::buffer_barrier(cmd, shaders, VK_ACCESS_SHADER_WRITE_BIT, shaders, VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT);
  };
  timer_.begin(cmd, "path_trace");
  path_trace_->record(cmd, fc);
  barrier();
  timer_.end(cmd, "path_trace");
  if (reproject) {
    timer_.begin(cmd, "reproject");
    reproject_->record(cmd, settings_.width, settings_.height);
    barrier();
    timer_.end(cmd, "reproject");
  }
  method_->record_frame(cmd, MethodFrame{fc, camera_, settings_.width, settings_.height, temporal_active_, frames_since_move, timer_, shaders});
}

void Renderer::write_camera_parameters() {
  // Every frame of a batch is traced with the same camera, and the previous batch's submit has
  // completed (submit_and_wait), so one buffer written before each submit serves them all.
  *static_cast<gpu::CameraParameters*>(camera_buffer_.mapped()) = camera_parameters(camera_, image_width(), image_height());
}

void Renderer::write_temporal_constants() {
  auto* tc = static_cast<gpu::TemporalConstants*>(temporal_targets_.constants.mapped());
  *tc = gpu::TemporalConstants{};
  tc->current = view_camera(camera_, settings_.width, settings_.height);
  tc->previous = view_camera(previous_camera_, settings_.width, settings_.height);
  tc->width = settings_.width;
  tc->height = settings_.height;
  tc->record_stride = gpu::gather_record_count(settings_.width, settings_.height);
  tc->flags = (trace_flags_ & RFPT_FLAG_RF_SAMPLES ? RFPT_REPROJECT_STATS : 0u) | (trace_flags_ & RFPT_FLAG_SPLIT_ACCUM ? RFPT_REPROJECT_DIRECT_ACCUM : 0u);
  tc->max_history = float(settings_.temporal.max_history);
  tc->history_r2 = settings_.temporal.record_r2;
  method_->write_temporal_constants(*tc, stats_.frames, temporal_active_);
}

std::map<std::string, std::vector<double>> Renderer::time_passes(uint32_t reps) {
  if (needs_clear_) render(1);
  gpu::FrameConstants fc = frame_constants();
  fc.frame_index = stats_.frames - 1;
  write_camera_parameters();
  std::map<std::string, std::vector<double>> ms;
  for (uint32_t i = 0; i < reps; ++i) {
    VkCommandBuffer cmd = cmd_.begin();
    timer_.reset(cmd);
    record_frame(cmd, fc, frames_since_move_, false);
    cmd_.end();
    cmd_.submit_and_wait(ctx_);
    for (auto& [pass, t] : timer_.spans_ms()) ms[pass].push_back(t);
  }
  // The repeated frames added samples the counters and the accumulation do not account for.
  std::memset(trace_.counters.mapped(), 0, sizeof(gpu::Counters));
  reset();
  return ms;
}

void Renderer::render(uint32_t frames) {
  if (scene_->version() != scene_version_) {  // the scene moved (GpuScene::update): the image restarts
    scene_version_ = scene_->version();
    reset();
  }
  // With temporal reuse the host writes each frame's TemporalConstants (ring ages, cameras), so
  // every frame is its own submit.
  uint32_t batch = settings_.temporal.enabled ? 1 : std::max(frames, 1u);
  for (uint32_t done = 0; done < frames; done += batch) render_batch(std::min(batch, frames - done));
}

void Renderer::render_batch(uint32_t frames) {
  if (frames == 0) return;
  if (settings_.temporal.enabled) write_temporal_constants();
  write_camera_parameters();
  VkCommandBuffer cmd = cmd_.begin();
  timer_.reset(cmd);
  if (needs_clear_) {
    trace_.record_clear(cmd);
    vk::buffer_barrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT,
                       VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | path_trace_->stage(), VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT);
    needs_clear_ = false;
  }
  bool reproject = pending_move_;
  if (reproject) temporal_targets_.record_history_copy(cmd, trace_, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | path_trace_->stage());
  gpu::FrameConstants fc = frame_constants();
  // Timestamps bracket every pass of every frame (a batch holds at most 256 frames).
  for (uint32_t i = 0; i < frames; ++i) {
    fc.frame_index = stats_.frames + i;
    record_frame(cmd, fc, frames_since_move_ + i, reproject && i == 0);
  }
  vk::buffer_barrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | path_trace_->stage(), VK_ACCESS_SHADER_WRITE_BIT,
                     VK_PIPELINE_STAGE_HOST_BIT, VK_ACCESS_HOST_READ_BIT);
  cmd_.end();
  cmd_.submit_and_wait(ctx_);
  timer_.collect(stats_.gpu_ms);
  // Counters are read and zeroed every batch so 32-bit GPU counters never wrap.
  auto* c = static_cast<gpu::Counters*>(trace_.counters.mapped());
  stats_.dropped_samples += c->dropped_samples;
  stats_.rays += c->rays;
  std::memset(c, 0, sizeof(gpu::Counters));
  method_->frames_done(stats_.frames, frames, camera_);
  stats_.frames += frames;
  if (temporal_active_) frames_since_move_ += frames;
  pending_move_ = false;
}

void Renderer::run_image_filter() { method_->run_image_filter(settings_.width, settings_.height, stats_.frames, stats_); }

FrameImage Renderer::resolve() {
  run_image_filter();
  size_t n = size_t(settings_.width) * settings_.height;
  std::vector<gpu::AccumPixel> px(n);
  vk::download_buffer(ctx_, trace_.accum, px.data(), n * sizeof(gpu::AccumPixel));
  FrameImage img;
  img.width = settings_.width;
  img.height = settings_.height;
  img.mean.resize(n * 3);
  img.variance.resize(n * 3);
  img.count.resize(n);
  std::vector<gpu::AuxPixel> aux(n);
  vk::download_buffer(ctx_, trace_.aux, aux.data(), n * sizeof(gpu::AuxPixel));
  img.albedo.resize(n * 3);
  img.normal.resize(n * 3);
  img.depth.resize(n);
  for (size_t i = 0; i < n; ++i) {
    float frames = std::max(aux[i].albedo.w, 1.0f);
    glm::vec3 nrm(aux[i].normal);
    float len = glm::length(nrm);
    for (int c = 0; c < 3; ++c) {
      img.albedo[i * 3 + c] = aux[i].albedo[c] / frames;
      img.normal[i * 3 + c] = len > 0.0f ? nrm[c] / len : 0.0f;
    }
    img.depth[i] = aux[i].position.w / frames;
  }
  for (size_t i = 0; i < n; ++i) {
    double cnt = px[i].sum.w;
    img.count[i] = (float)cnt;
    for (int c = 0; c < 3; ++c) {
      double sum = double(px[i].sum[c]) - double(px[i].comp[c]);
      double mean = cnt > 0 ? sum / cnt : 0.0;
      double var = cnt > 1 ? std::max(0.0, (double(px[i].sum_sq[c]) - cnt * mean * mean) / (cnt - 1)) / cnt : 0.0;
      img.mean[i * 3 + c] = (float)mean;
      img.variance[i * 3 + c] = (float)var;
    }
  }
  method_->resolve(img);
  return img;
}

std::unique_ptr<Renderer> make_renderer(const vk::Context& ctx, const Scene& scene, const RenderSettings& settings, const BenchHooks& hooks) {
  const vk::TraceBackend backend = vk::resolve_backend(ctx, settings.backend);
  const uint32_t textures = (uint32_t)std::max<size_t>(1, scene.textures.size());  // GpuScene's array: a white texel when empty
  const uint32_t guessed = hooks.shader_features ? hooks.shader_features : scene.features();
  std::future<TracePipeline> pending = std::async(std::launch::async, [&ctx, shader = hooks.trace_shader, textures, guessed, backend] {
    return TracePipeline::make(ctx, shader, textures, guessed, backend);
  });
  auto gpu_scene = std::make_shared<const GpuScene>(ctx, scene);
  return std::make_unique<Renderer>(ctx, std::move(gpu_scene), settings, hooks, pending.get());
}

}  // namespace rfpt
