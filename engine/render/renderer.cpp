#include "render/renderer.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <future>

namespace rfpt {

uint32_t tap_count_within(uint32_t r2) {
  uint32_t n = 0;
  int r = RFPT_GATHER_APRON;
  for (int y = -r; y <= r; ++y)
    for (int x = -r; x <= r; ++x) n += uint32_t(x * x + y * y) <= r2;
  return n;
}

uint32_t tap_radius2_for_budget(uint32_t max_taps) {
  uint32_t r2 = 0;
  for (uint32_t c = 1; c <= RFPT_GATHER_APRON * RFPT_GATHER_APRON; ++c)
    if (tap_count_within(c) <= max_taps) r2 = c;
  return r2;
}

gpu::FrameConstants make_frame_constants(const Camera& cam, uint32_t width, uint32_t height) {
  gpu::FrameConstants fc{};
  glm::vec3 f = glm::normalize(cam.forward);
  glm::vec3 r = glm::cross(f, cam.up);
  if (glm::length(r) < 1e-6f) r = glm::cross(f, std::fabs(f.y) < 0.9f ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0));
  r = glm::normalize(r);
  glm::vec3 u = glm::cross(r, f);
  float th = std::tan(0.5f * cam.yfov);
  float aspect = float(width) / float(height);
  fc.camera_position = glm::vec4(cam.position, 0.0f);
  fc.camera_right = glm::vec4(r * th * aspect, 0.0f);
  fc.camera_up = glm::vec4(u * th, 0.0f);
  fc.camera_forward = glm::vec4(f, 0.0f);
  fc.width = width;
  fc.height = height;
  fc.tile_origin = 0;
  fc.image_width = width;
  fc.image_height = height;
  return fc;
}

std::string image_size_error(const vk::Context& ctx, const RenderSettings& s) {
  const VkPhysicalDeviceLimits& lim = ctx.properties().limits;
  VkDeviceSize pixels = VkDeviceSize(s.width) * s.height;
  struct Need {
    const char* what;
    VkDeviceSize count, bytes_each;
    bool texels;
  };
  std::vector<Need> needs = {{"accumulation buffer", pixels, sizeof(gpu::AccumPixel), false},
                             {"first-hit AOV buffer", pixels, sizeof(gpu::AuxPixel), false}};
  if (s.method == Method::RadianceFiltering) {
    VkDeviceSize records = gpu::gather_record_count(s.width, s.height);
    needs.push_back({"G-buffer", pixels, sizeof(gpu::GBufferGeometry), false});
    needs.push_back({"radiance sample buffer", pixels, sizeof(gpu::RadianceSample), false});
    needs.push_back({"gather record buffer", records, sizeof(gpu::GatherRecord), false});
    needs.push_back({"gather record buffer", records, sizeof(gpu::GatherRecord), true});
    if (s.temporal.enabled && s.temporal.record_frames > 1)
      needs.push_back({"gather record history", records * (s.temporal.record_frames - 1), sizeof(gpu::GatherRecord), true});
  }
  if (s.method == Method::Atrous) needs.push_back({"direct-light accumulation buffer", pixels, sizeof(gpu::AccumPixel), false});
  for (const Need& n : needs) {
    VkDeviceSize bytes = n.count * n.bytes_each;
    bool fits = n.texels ? bytes / 16 <= lim.maxTexelBufferElements : bytes <= lim.maxStorageBufferRange;
    if (fits) continue;
    char msg[512];
    if (n.texels)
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
    : ctx_(ctx), settings_(settings), backend_(vk::resolve_backend(ctx, settings.backend)), capacity_width_(settings.width),
      capacity_height_(settings.height), camera_(scene->camera()), hooks_(hooks), scene_(std::move(scene)), timer_(ctx) {
  if (std::string e = image_size_error(ctx, settings); !e.empty()) throw InputError(e);
  uint32_t iw = settings.image_width ? settings.image_width : settings.width;
  uint32_t ih = settings.image_height ? settings.image_height : settings.height;
  const TemporalSettings& ts = settings.temporal;
  if (ts.enabled && (ts.record_frames < 1 || ts.record_frames > RFPT_TEMPORAL_MAX_RECORDS || ts.max_history < 1 || ts.record_r2 > 16 ||
                     !(ts.record_decay >= 0.0f && ts.record_decay <= 1.0f)))
    throw InputError("temporal settings out of range: record frames 1.." + std::to_string(RFPT_TEMPORAL_MAX_RECORDS) +
                     ", history >= 1, record taps r2 <= 16, decay in [0, 1]");
  if (iw > 65535 || ih > 65535 || settings.tile_x + settings.width > iw || settings.tile_y + settings.height > ih)
    throw InputError("tile " + std::to_string(settings.width) + "x" + std::to_string(settings.height) + " at " + std::to_string(settings.tile_x) +
                     "," + std::to_string(settings.tile_y) + " does not lie within the " + std::to_string(iw) + "x" + std::to_string(ih) + " image");
  // Each method's per-frame targets, made by its pass's header; the methods not in use get 1-element
  // buffers, since the trace shader binds them all.
  VkDeviceSize pixels = VkDeviceSize(settings.width) * settings.height;
  bool rf = settings.method == Method::RadianceFiltering, atrous = settings.method == Method::Atrous, temporal = ts.enabled;
  ring_slots_ = temporal && rf ? ts.record_frames - 1 : 0;
  ring_.assign(ring_slots_, RingSlot{});
  accum_targets_ = AccumTargets::make(ctx, pixels);
  if (rf && settings.rf.filter_direct && settings.rf.mode != RFPT_RF_MODE_COPY)
    throw InputError("--rf-direct needs --rf-mode copy (the MIS mode weighs BSDF samples only)");
  rf_targets_ = RfTargets::make(ctx, settings.width, settings.height, rf, ring_slots_, settings.rf.filter_direct);
  atrous_targets_ = AtrousTargets::make(ctx, pixels, atrous);
  temporal_targets_ = TemporalTargets::make(ctx, pixels, temporal, rf, atrous);
  // The pipeline is specialised for the scene's features; one compiled for a guess of them (from
  // the Scene, before the GpuScene dropped the emissive or punctual bit of lights of zero power)
  // is made again.
  const uint32_t features = hooks.shader_features ? hooks.shader_features : scene_->features();
  const uint32_t textures = (uint32_t)scene_->texture_descriptors().size();
  TracePipeline trace = pipeline && pipeline->features == features && pipeline->texture_count == textures && pipeline->backend == backend_
                            ? std::move(*pipeline)
                            : TracePipeline::make(ctx, hooks.trace_shader, textures, features, backend_);
  path_trace_ = std::make_unique<PathTracePass>(ctx, *scene_, accum_targets_, rf_targets_, atrous_targets_, temporal_targets_, std::move(trace));
  const AccumTargets& a = accum_targets_;
  const RfTargets& r = rf_targets_;
  const AtrousTargets& at = atrous_targets_;
  const TemporalTargets& t = temporal_targets_;
  if (atrous) atrous_ = std::make_unique<AtrousPass>(ctx, AtrousPass::Buffers{a.accum, at.direct_accum, a.aux, at.ping, at.pong, at.output});
  if (temporal)
    reproject_ = std::make_unique<ReprojectPass>(
        ctx, ReprojectPass::Buffers{a.accum, a.aux, r.stats, at.direct_accum, t.history_accum, t.history_aux, t.history_stats, t.history_direct_accum,
                                    t.constants, t.aux_scratch, t.temporal_aux, t.history_temporal_aux, t.temporal_aux_scratch});
  if (rf)
    filter_ = std::make_unique<FilterPass>(
        ctx, FilterBuffers{r.gbuffer_geometry, r.gbuffer_material, r.samples, r.direct, r.stats, a.accum, a.counters, r.aov, r.gather, r.record_history,
                           t.constants, r.direct_records, r.direct_record_history},
        settings.rf.filter_direct);

  cmd_ = vk::CommandBuffer(ctx);
}

Renderer::~Renderer() { vkDeviceWaitIdle(ctx_.device()); }

uint32_t Renderer::trace_features() const { return path_trace_->features(); }

void Renderer::set_camera(const Camera& cam) {
  uint32_t iw = settings_.image_width ? settings_.image_width : settings_.width;
  uint32_t ih = settings_.image_height ? settings_.image_height : settings_.height;
  bool untiled = iw == settings_.width && ih == settings_.height;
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

void Renderer::set_tile(uint32_t x, uint32_t y, uint32_t w, uint32_t h) {
  uint32_t iw = settings_.image_width ? settings_.image_width : settings_.width;
  uint32_t ih = settings_.image_height ? settings_.image_height : settings_.height;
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
  ring_.assign(ring_slots_, RingSlot{});
  filtered_frames_ = ~0u;
  stats_ = RenderStats{};
}

gpu::FrameConstants Renderer::frame_constants() const {
  // The camera spans the whole image; the dispatch covers this tile.
  gpu::FrameConstants fc = make_frame_constants(camera_, settings_.image_width ? settings_.image_width : settings_.width,
                                                settings_.image_height ? settings_.image_height : settings_.height);
  fc.width = settings_.width;
  fc.height = settings_.height;
  fc.tile_origin = settings_.tile_x | (settings_.tile_y << 16);
  fc.seed = settings_.seed;
  fc.emitter_count = scene_->emitter_count();
  fc.max_depth = settings_.max_depth;
  fc.rr_start_depth = settings_.rr_start_depth;
  fc.flags = hooks_.debug_flags | (filter_ ? RFPT_FLAG_RF_SAMPLES : 0u) | (atrous_ ? RFPT_FLAG_SPLIT_ACCUM : 0u) |
             (settings_.sampler == Sampler::Independent ? RFPT_FLAG_INDEPENDENT_SAMPLES : 0u) |
             (settings_.temporal.enabled ? RFPT_FLAG_TEMPORAL_AUX : 0u) | (filter_ && settings_.rf.filter_direct ? RFPT_FLAG_RF_DIRECT : 0u);
  fc.rf_roughness_threshold = settings_.rf.roughness_threshold;
  fc.frame_index = stats_.frames;
  return fc;
}

gpu::FilterConstants Renderer::filter_constants(const gpu::FrameConstants& fc) const {
  gpu::FilterConstants pc{};
  pc.camera_position = fc.camera_position;
  pc.width = settings_.width;
  pc.height = settings_.height;
  pc.mode = settings_.rf.mode;
  pc.threshold = settings_.rf.threshold;
  pc.max_window = settings_.rf.max_window;
  pc.alpha = settings_.rf.alpha;
  pc.tap_radius2 = tap_radius2_for_budget(settings_.rf.max_taps);
  pc.flags = (settings_.rf.surface_tests ? 0u : RFPT_RF_FLAG_NO_SURFACE_TESTS) | (settings_.rf.bias_test ? 0u : RFPT_RF_FLAG_NO_BIAS_TEST) |
             (temporal_active_ ? RFPT_RF_FLAG_TEMPORAL : 0u) | (settings_.rf.filter_direct ? RFPT_RF_FLAG_DIRECT : 0u);
  // Under motion every pixel's kernel follows its own frame count; `frame` then only bounds the
  // loops, and every pixel has accumulated at least the frames since the last move.
  pc.frame = temporal_active_ ? frames_since_move_ : fc.frame_index;
  return pc;
}

void Renderer::record_frame(VkCommandBuffer cmd, const gpu::FrameConstants& fc, const gpu::FilterConstants& pc, bool reproject) {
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
  if (filter_) {
    timer_.begin(cmd, "filter");
    filter_->record(cmd, pc);
    barrier();
    timer_.end(cmd, "filter");
  }
  if (ring_slots_) {
    // This frame's records join the ring (in the oldest slot, which the filter has just read).
    uint32_t slot = fc.frame_index % ring_slots_;
    VkDeviceSize bytes = gpu::gather_record_count(settings_.width, settings_.height) * sizeof(gpu::GatherRecord);
    VkBufferCopy region{0, slot * bytes, bytes};
    vk::buffer_barrier(cmd, shaders, VK_ACCESS_SHADER_WRITE_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_READ_BIT);
    vkCmdCopyBuffer(cmd, rf_targets_.gather.get(), rf_targets_.record_history.get(), 1, &region);
    if (settings_.rf.filter_direct) {
      VkDeviceSize direct_bytes = gpu::gather_record_count(settings_.width, settings_.height) * sizeof(gpu::DirectRecord);
      VkBufferCopy direct_region{0, slot * direct_bytes, direct_bytes};
      vkCmdCopyBuffer(cmd, rf_targets_.direct_records.get(), rf_targets_.direct_record_history.get(), 1, &direct_region);
    }
    vk::buffer_barrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT, shaders, VK_ACCESS_SHADER_READ_BIT);
    // The next frame's trace pass overwrites rf_targets_.gather only after the copy has read it.
    vk::buffer_barrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_READ_BIT, shaders, VK_ACCESS_SHADER_WRITE_BIT);
  }
}

namespace {
gpu::ViewCamera view_camera(const Camera& cam, uint32_t width, uint32_t height) {
  gpu::FrameConstants fc = make_frame_constants(cam, width, height);
  return gpu::ViewCamera{fc.camera_position, fc.camera_right, fc.camera_up, fc.camera_forward};
}
}  // namespace

void Renderer::write_temporal_constants() {
  auto* tc = static_cast<gpu::TemporalConstants*>(temporal_targets_.constants.mapped());
  *tc = gpu::TemporalConstants{};
  tc->current = view_camera(camera_, settings_.width, settings_.height);
  tc->previous = view_camera(previous_camera_, settings_.width, settings_.height);
  tc->width = settings_.width;
  tc->height = settings_.height;
  tc->record_stride = gpu::gather_record_count(settings_.width, settings_.height);
  tc->flags = (filter_ ? RFPT_REPROJECT_STATS : 0u) | (atrous_ ? RFPT_REPROJECT_DIRECT_ACCUM : 0u);
  tc->max_history = float(settings_.temporal.max_history);
  tc->history_r2 = settings_.temporal.record_r2;
  // The ring's records count only once the camera has moved (a still camera renders as without
  // temporal reuse), each weighted by its age in frames.
  for (uint32_t j = 0; j < ring_slots_; ++j) {
    const RingSlot& r = ring_[j];
    tc->records[j] = view_camera(r.camera, settings_.width, settings_.height);
    uint32_t age = stats_.frames - r.frame;
    bool usable = temporal_active_ && r.valid && age >= 1 && age <= ring_slots_;
    tc->records[j].forward.w = usable ? std::pow(settings_.temporal.record_decay, float(age)) : 0.0f;
  }
}

void Renderer::record_history_copy(VkCommandBuffer cmd) {
  // The last frame's sums become the history; this frame starts from zero and the reprojection
  // pass adds the history back where it finds the same surface.
  const VkPipelineStageFlags shaders = VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | path_trace_->stage();
  vk::buffer_barrier(cmd, shaders, VK_ACCESS_SHADER_WRITE_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_READ_BIT);
  auto copy = [&](const vk::Buffer& from, const vk::Buffer& to) {
    VkBufferCopy region{0, 0, std::min(from.size(), to.size())};
    vkCmdCopyBuffer(cmd, from.get(), to.get(), 1, &region);
  };
  copy(accum_targets_.accum, temporal_targets_.history_accum);
  copy(accum_targets_.aux, temporal_targets_.history_aux);
  copy(temporal_targets_.temporal_aux, temporal_targets_.history_temporal_aux);
  if (filter_) copy(rf_targets_.stats, temporal_targets_.history_stats);
  if (atrous_) copy(atrous_targets_.direct_accum, temporal_targets_.history_direct_accum);
  vk::buffer_barrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_READ_BIT | VK_ACCESS_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT,
                     VK_ACCESS_TRANSFER_WRITE_BIT);
  for (const vk::Buffer* b : {&accum_targets_.accum, &accum_targets_.aux, &rf_targets_.stats, &atrous_targets_.direct_accum, &temporal_targets_.temporal_aux}) vkCmdFillBuffer(cmd, b->get(), 0, VK_WHOLE_SIZE, 0);
  vk::buffer_barrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT, shaders, VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT);
}

std::map<std::string, std::vector<double>> Renderer::time_passes(uint32_t reps) {
  if (needs_clear_) render(1);
  gpu::FrameConstants fc = frame_constants();
  fc.frame_index = stats_.frames - 1;
  gpu::FilterConstants pc = filter_constants(fc);
  std::map<std::string, std::vector<double>> ms;
  for (uint32_t i = 0; i < reps; ++i) {
    VkCommandBuffer cmd = cmd_.begin();
    timer_.reset(cmd);
    record_frame(cmd, fc, pc, false);
    cmd_.end();
    cmd_.submit_and_wait(ctx_);
    for (auto& [pass, t] : timer_.spans_ms()) ms[pass].push_back(t);
  }
  // The repeated frames added samples the counters and the accumulation do not account for.
  std::memset(accum_targets_.counters.mapped(), 0, sizeof(gpu::Counters));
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
  VkCommandBuffer cmd = cmd_.begin();
  timer_.reset(cmd);
  if (needs_clear_) {
    vkCmdFillBuffer(cmd, accum_targets_.accum.get(), 0, VK_WHOLE_SIZE, 0);
    vkCmdFillBuffer(cmd, rf_targets_.stats.get(), 0, VK_WHOLE_SIZE, 0);
    vkCmdFillBuffer(cmd, accum_targets_.aux.get(), 0, VK_WHOLE_SIZE, 0);
    vkCmdFillBuffer(cmd, temporal_targets_.temporal_aux.get(), 0, VK_WHOLE_SIZE, 0);
    vkCmdFillBuffer(cmd, atrous_targets_.direct_accum.get(), 0, VK_WHOLE_SIZE, 0);
    vkCmdFillBuffer(cmd, rf_targets_.gather.get(), 0, VK_WHOLE_SIZE, RFPT_GATHER_NONE);  // the apron's empty records
    vkCmdFillBuffer(cmd, rf_targets_.direct_records.get(), 0, VK_WHOLE_SIZE, 0);         // and their zero light
    vk::buffer_barrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT,
                       VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | path_trace_->stage(), VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT);
    needs_clear_ = false;
  }
  bool reproject = pending_move_;
  if (reproject) record_history_copy(cmd);
  gpu::FrameConstants fc = frame_constants();
  // Timestamps bracket every pass of every frame (a batch holds at most 256 frames).
  for (uint32_t i = 0; i < frames; ++i) {
    fc.frame_index = stats_.frames + i;
    gpu::FilterConstants pc = filter_constants(fc);
    if (temporal_active_) pc.frame = frames_since_move_ + i;
    record_frame(cmd, fc, pc, reproject && i == 0);
  }
  vk::buffer_barrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | path_trace_->stage(), VK_ACCESS_SHADER_WRITE_BIT,
                     VK_PIPELINE_STAGE_HOST_BIT, VK_ACCESS_HOST_READ_BIT);
  cmd_.end();
  cmd_.submit_and_wait(ctx_);
  timer_.collect(stats_.gpu_ms);
  // Counters are read and zeroed every batch so 32-bit GPU counters never wrap.
  auto* c = static_cast<gpu::Counters*>(accum_targets_.counters.mapped());
  stats_.dropped_samples += c->dropped_samples;
  stats_.rays += c->rays;
  std::memset(c, 0, sizeof(gpu::Counters));
  for (uint32_t i = 0; i < frames && ring_slots_; ++i) {
    uint32_t f = stats_.frames + i;
    ring_[f % ring_slots_] = RingSlot{true, f, camera_};
  }
  stats_.frames += frames;
  if (temporal_active_) frames_since_move_ += frames;
  pending_move_ = false;
}

void Renderer::run_image_filter() {
  if (!atrous_ || filtered_frames_ == stats_.frames) return;
  vk::GpuTimer timer(ctx_, 2);
  vk::submit_now(ctx_, [&](VkCommandBuffer cmd) {
    timer.reset(cmd);
    vk::buffer_barrier(cmd, VK_PIPELINE_STAGE_ALL_COMMANDS_BIT, VK_ACCESS_MEMORY_WRITE_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                       VK_ACCESS_SHADER_READ_BIT);
    timer.begin(cmd, "atrous");
    atrous_->record(cmd, settings_.width, settings_.height, settings_.atrous);
    timer.end(cmd, "atrous");
  });
  timer.collect(stats_.gpu_ms);
  filtered_frames_ = stats_.frames;
}

FrameImage Renderer::resolve() {
  run_image_filter();
  size_t n = size_t(settings_.width) * settings_.height;
  std::vector<gpu::AccumPixel> px(n);
  vk::download_buffer(ctx_, accum_targets_.accum, px.data(), n * sizeof(gpu::AccumPixel));
  std::vector<glm::vec4> filtered;
  if (atrous_) {
    filtered.resize(n);
    vk::download_buffer(ctx_, atrous_targets_.output, filtered.data(), n * sizeof(glm::vec4));
  }
  FrameImage img;
  img.width = settings_.width;
  img.height = settings_.height;
  img.mean.resize(n * 3);
  img.variance.resize(n * 3);
  img.count.resize(n);
  std::vector<gpu::AuxPixel> aux(n);
  vk::download_buffer(ctx_, accum_targets_.aux, aux.data(), n * sizeof(gpu::AuxPixel));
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
  if (filter_) {
    std::vector<gpu::FilterAov> aov(n);
    vk::download_buffer(ctx_, rf_targets_.aov, aov.data(), n * sizeof(gpu::FilterAov));
    img.rf_radius_px.resize(n);
    img.rf_gathered.resize(n);
    img.rf_variance.resize(n);
    for (size_t i = 0; i < n; ++i) {
      img.rf_radius_px[i] = aov[i].values.x;
      img.rf_gathered[i] = aov[i].values.y;
      img.rf_variance[i] = aov[i].values.z;
    }
  }
  for (size_t i = 0; i < n; ++i) {
    double cnt = px[i].sum.w;
    img.count[i] = (float)cnt;
    for (int c = 0; c < 3; ++c) {
      double sum = double(px[i].sum[c]) - double(px[i].comp[c]);
      double mean = cnt > 0 ? sum / cnt : 0.0;
      double var = cnt > 1 ? std::max(0.0, (double(px[i].sum_sq[c]) - cnt * mean * mean) / (cnt - 1)) / cnt : 0.0;
      img.mean[i * 3 + c] = atrous_ ? filtered[i][c] : (float)mean;
      img.variance[i * 3 + c] = (float)var;
    }
  }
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
