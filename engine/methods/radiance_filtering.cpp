#include "methods/radiance_filtering.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "camera/camera_model.h"
#include "methods/method.h"
#include "methods/method_options.h"
#include "passes/filter_pass.h"
#include "render/frame_image.h"
#include "render/render_settings.h"
#include "util/errors.h"
#include "vk/pipeline.h"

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

namespace {

// Earlier frames' records kept for temporal reuse: record_frames - 1 (the filter reads this
// frame's from the trace outputs).
uint32_t ring_slots(const RenderSettings& s) { return s.temporal.enabled ? s.temporal.record_frames - 1 : 0; }

class RadianceFiltering final : public RenderMethod {
 public:
  explicit RadianceFiltering(const MethodSetup& m)
      : ctx_(m.ctx), settings_(m.settings.rf), record_decay_(m.settings.temporal.record_decay), trace_(m.trace), slots_(ring_slots(m.settings)), ring_(slots_), records_(gpu::gather_record_count(m.settings.width, m.settings.height)) {
    const VkDeviceSize pixels = VkDeviceSize(m.settings.width) * m.settings.height;
    const VkBufferUsageFlags sb = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
    const VkBufferUsageFlags tb = sb | VK_BUFFER_USAGE_UNIFORM_TEXEL_BUFFER_BIT;
    const VkDeviceSize direct_records = settings_.filter_direct ? records_ : 1;
    aov_ = vk::Buffer(m.ctx, pixels * sizeof(gpu::FilterAov), sb, false);
    record_history_ = vk::Buffer(m.ctx, std::max<VkDeviceSize>(1, slots_ * records_) * sizeof(gpu::GatherRecord), tb, false);
    direct_record_history_ = vk::Buffer(m.ctx, std::max<VkDeviceSize>(1, slots_ * direct_records) * sizeof(gpu::DirectRecord), tb, false);
    const TraceOutputs& t = m.trace;
    pass_ = std::make_unique<FilterPass>(
        m.ctx,
        FilterBuffers{t.primary_hit_geometry, t.primary_hit_material, t.radiance_samples, t.direct_light, t.moments, t.accum, t.counters, aov_,
                      t.gather_records, record_history_, m.temporal_constants, t.direct_records, direct_record_history_},
        settings_.filter_direct);
  }

  void record_frame(VkCommandBuffer cmd, const MethodFrame& f) override {
    f.timer.begin(cmd, "filter");
    pass_->record(cmd, constants(f));
    vk::buffer_barrier(cmd, f.shader_stages, VK_ACCESS_SHADER_WRITE_BIT, f.shader_stages, VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT);
    f.timer.end(cmd, "filter");
    if (slots_) record_ring_copy(cmd, f);
  }

  void frames_done(uint32_t first, uint32_t count, const Camera& camera) override {
    for (uint32_t i = 0; i < count && slots_; ++i) ring_[(first + i) % slots_] = RingSlot{true, first + i, camera};
  }

  void reset() override { ring_.assign(slots_, RingSlot{}); }

  void write_temporal_constants(gpu::TemporalConstants& tc, uint32_t frames, bool temporal_active) const override {
    // The ring's records count only once the camera has moved (a still camera renders as without
    // temporal reuse), each weighted by its age in frames.
    for (uint32_t j = 0; j < slots_; ++j) {
      const RingSlot& r = ring_[j];
      tc.records[j] = view_camera(r.camera, tc.width, tc.height);
      uint32_t age = frames - r.frame;
      bool usable = temporal_active && r.valid && age >= 1 && age <= slots_;
      tc.records[j].forward.w = usable ? std::pow(record_decay_, float(age)) : 0.0f;
    }
  }

  void resolve(FrameImage& img) const override {
    const size_t n = size_t(img.width) * img.height;
    std::vector<gpu::FilterAov> aov(n);
    vk::download_buffer(ctx_, aov_, aov.data(), n * sizeof(gpu::FilterAov));
    img.rf_radius_px.resize(n);
    img.rf_gathered.resize(n);
    img.rf_variance.resize(n);
    for (size_t i = 0; i < n; ++i) {
      img.rf_radius_px[i] = aov[i].values.x;
      img.rf_gathered[i] = aov[i].values.y;
      img.rf_variance[i] = aov[i].values.z;
    }
  }

  const vk::Buffer* display_aov() const override { return &aov_; }

 private:
  struct RingSlot {
    bool valid = false;
    uint32_t frame = 0;  // the frame it was traced in
    Camera camera;
  };

  gpu::FilterConstants constants(const MethodFrame& f) const {
    gpu::FilterConstants pc{};
    pc.camera_position = glm::vec4(f.camera.position, 0.0f);
    pc.width = f.width;
    pc.height = f.height;
    pc.mode = settings_.mode;
    pc.threshold = settings_.threshold;
    pc.max_window = settings_.max_window;
    pc.alpha = settings_.alpha;
    pc.tap_radius2 = tap_radius2_for_budget(settings_.max_taps);
    pc.flags = (settings_.surface_tests ? 0u : RFPT_RF_FLAG_NO_SURFACE_TESTS) | (settings_.bias_test ? 0u : RFPT_RF_FLAG_NO_BIAS_TEST) |
               (f.temporal_active ? RFPT_RF_FLAG_TEMPORAL : 0u) | (settings_.filter_direct ? RFPT_RF_FLAG_DIRECT : 0u);
    // Under motion every pixel's kernel follows its own frame count; `frame` then only bounds the
    // loops, and every pixel has accumulated at least the frames since the last move.
    pc.frame = f.temporal_active ? f.frames_since_move : f.constants.frame_index;
    return pc;
  }

  // This frame's records join the ring (in the oldest slot, which the filter has just read).
  void record_ring_copy(VkCommandBuffer cmd, const MethodFrame& f) const {
    uint32_t slot = f.constants.frame_index % slots_;
    VkDeviceSize records = gpu::gather_record_count(f.width, f.height);
    VkDeviceSize bytes = records * sizeof(gpu::GatherRecord);
    VkBufferCopy region{0, slot * bytes, bytes};
    vk::buffer_barrier(cmd, f.shader_stages, VK_ACCESS_SHADER_WRITE_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_READ_BIT);
    vkCmdCopyBuffer(cmd, trace_.gather_records.get(), record_history_.get(), 1, &region);
    if (settings_.filter_direct) {
      VkDeviceSize direct_bytes = records * sizeof(gpu::DirectRecord);
      VkBufferCopy direct_region{0, slot * direct_bytes, direct_bytes};
      vkCmdCopyBuffer(cmd, trace_.direct_records.get(), direct_record_history_.get(), 1, &direct_region);
    }
    vk::buffer_barrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT, f.shader_stages, VK_ACCESS_SHADER_READ_BIT);
    // The next frame's trace pass overwrites the gather records only after the copy has read them.
    vk::buffer_barrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_READ_BIT, f.shader_stages, VK_ACCESS_SHADER_WRITE_BIT);
  }

  const vk::Context& ctx_;
  RfSettings settings_;
  float record_decay_;
  const TraceOutputs& trace_;
  uint32_t slots_;
  std::vector<RingSlot> ring_;
  VkDeviceSize records_;
  vk::Buffer aov_, record_history_, direct_record_history_;
  std::unique_ptr<FilterPass> pass_;
};

MethodInfo make_info() {
  MethodInfo m;
  m.id = Method::RadianceFiltering;
  m.name = "rf";
  m.label = "RF";
  m.summary = "radiance filtering of the first indirect bounce";
  m.options = {
      {"rf-threshold", "T", "relative standard error wanted of the accumulated pixel (default 0.005)",
       [](const std::string& v, RenderSettings& s) {
         s.rf.threshold = (float)option_number("rf-threshold", v);
         if (!(s.rf.threshold > 0.0f)) throw InputError("--rf-threshold must be positive, got '" + v + "'");
       }},
      {"rf-max-window", "W", "cap of the kernel window half-size in pixels (default 8)",
       [](const std::string& v, RenderSettings& s) {
         s.rf.max_window = (float)option_number("rf-max-window", v);
         if (!(s.rf.max_window >= 1.0f) || s.rf.max_window > 64.0f || s.rf.max_window != std::floor(s.rf.max_window))
           throw InputError("--rf-max-window must be an integer in [1, 64], got '" + v + "'");
       }},
      {"rf-mode", "copy|mis",
       "reuse neighbours' samples as they are (copy, default) or combine\n"
       "them by the balance heuristic over the gathered pdfs (mis)",
       [](const std::string& v, RenderSettings& s) {
         if (v != "copy" && v != "mis") throw InputError("--rf-mode must be copy or mis, got '" + v + "'");
         s.rf.mode = v == "mis" ? RFPT_RF_MODE_MIS : RFPT_RF_MODE_COPY;
       }},
      {"rf-roughness", "R", "non-Lambertian surfaces smoother than R pass through unfiltered (default 0.1)",
       [](const std::string& v, RenderSettings& s) {
         s.rf.roughness_threshold = (float)option_number("rf-roughness", v);
         if (!(s.rf.roughness_threshold >= 0.0f) || s.rf.roughness_threshold > 1.0f) throw InputError("--rf-roughness must be in [0, 1]");
       }},
      {"rf-taps", "N",
       "at most N taps per pixel and frame, the nearest whole rings of pixels\n"
       "(1..49, default 49; such disks hold 1, 5, 9, 13, 21, 25, 29, 37, 45 or 49 pixels)",
       [](const std::string& v, RenderSettings& s) { s.rf.max_taps = (uint32_t)option_count("rf-taps", v, 1, RFPT_RF_MAX_TAPS); }},
      {"rf-alpha", "A", "shrink exponent of the kernel's radius bound over frames, in (0, 1) (default 2/3)",
       [](const std::string& v, RenderSettings& s) {
         s.rf.alpha = (float)option_number("rf-alpha", v);
         if (!(s.rf.alpha > 0.0f && s.rf.alpha < 1.0f)) throw InputError("--rf-alpha must be in (0, 1), got '" + v + "'");
       }},
      {"rf-direct", nullptr,
       "also filter the direct light of the primary hit's light sample\n"
       "(default: indirect light only; copy mode only)",
       [](const std::string&, RenderSettings& s) { s.rf.filter_direct = true; }},
  };
  m.trace_flags = [](const RenderSettings& s) { return RFPT_FLAG_RF_SAMPLES | (s.rf.filter_direct ? RFPT_FLAG_RF_DIRECT : 0u); };
  m.buffers = [](const RenderSettings& s, uint32_t w, uint32_t h, std::vector<BufferNeed>* needs) {
    const uint64_t records = gpu::gather_record_count(w, h);
    needs->push_back({"filter AOV buffer", uint64_t(w) * h, sizeof(gpu::FilterAov)});
    if (uint32_t slots = ring_slots(s)) {
      needs->push_back({"gather record history", records * slots, sizeof(gpu::GatherRecord), BufferNeed::Texels, false});
      if (s.rf.filter_direct) needs->push_back({"direct record history", records * slots, sizeof(gpu::DirectRecord), BufferNeed::Unchecked, false});
    }
  };
  m.dependency_radius = [](const RenderSettings& s, uint32_t) {
    // filter_indirect.comp: the tap loops run over |dy| <= r_all, |dx| <= row_half_width(r2_all)
    // with r2_all = min((max_window * min(1, t^((alpha-1)/2)))^2, tap_radius2) <= both caps. Both
    // the taps and the 3x3 pooling of the moments read what the trace pass wrote this frame, which
    // depends on the pixel alone, and nothing reads a neighbour's filtered result, so the radius
    // does not grow over frames.
    double w = s.rf.max_window;
    uint32_t r2 = uint32_t(std::min<double>(w * w, double(tap_radius2_for_budget(s.rf.max_taps))) + RFPT_RF_ROUNDING_GUARD);
    uint32_t reach = uint32_t(std::sqrt(double(r2)) + RFPT_RF_ROUNDING_GUARD);
    return std::max<uint32_t>(1, reach);  // 1: the 3x3 pooling of the moments
  };
  m.check = [](const RenderSettings& s) -> std::string {
    if (s.rf.filter_direct && s.rf.mode != RFPT_RF_MODE_COPY) return "--rf-direct needs --rf-mode copy (the MIS mode weighs BSDF samples only)";
    return {};
  };
  m.create = [](const MethodSetup& setup) -> std::unique_ptr<RenderMethod> { return std::make_unique<RadianceFiltering>(setup); };
  return m;
}

}  // namespace

const MethodInfo& radiance_filtering_method() {
  static const MethodInfo info = make_info();
  return info;
}

}  // namespace rfpt
