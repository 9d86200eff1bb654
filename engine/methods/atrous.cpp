#include "methods/atrous.h"

#include <algorithm>

#include "methods/method.h"
#include "methods/method_options.h"
#include "render/frame_image.h"
#include "render/render_settings.h"
#include "util/errors.h"
#include "vk/pipeline.h"

namespace rfpt {

namespace {

class Atrous final : public RenderMethod {
 public:
  explicit Atrous(const MethodSetup& m) : ctx_(m.ctx), settings_(m.settings.atrous) {
    const VkDeviceSize pixels = VkDeviceSize(m.settings.width) * m.settings.height;
    const VkBufferUsageFlags sb = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;
    ping_ = vk::Buffer(m.ctx, pixels * sizeof(glm::vec4), sb, false);
    pong_ = vk::Buffer(m.ctx, pixels * sizeof(glm::vec4), sb, false);
    output_ = vk::Buffer(m.ctx, pixels * sizeof(glm::vec4), sb, false);
    const auto SB = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
    pipeline_ = vk::ComputePipeline(m.ctx, "atrous",
                                    {{RFPT_ATROUS_BINDING_ACCUM, SB},
                                     {RFPT_ATROUS_BINDING_DIRECT_ACCUM, SB},
                                     {RFPT_ATROUS_BINDING_AUX, SB},
                                     {RFPT_ATROUS_BINDING_PING, SB},
                                     {RFPT_ATROUS_BINDING_PONG, SB},
                                     {RFPT_ATROUS_BINDING_OUTPUT, SB}},
                                    sizeof(gpu::AtrousConstants));
    set_ = vk::DescriptorSet(m.ctx, pipeline_);
    set_.buffer(RFPT_ATROUS_BINDING_ACCUM, m.trace.accum);
    set_.buffer(RFPT_ATROUS_BINDING_DIRECT_ACCUM, m.trace.direct_accum);
    set_.buffer(RFPT_ATROUS_BINDING_AUX, m.trace.aux);
    set_.buffer(RFPT_ATROUS_BINDING_PING, ping_);
    set_.buffer(RFPT_ATROUS_BINDING_PONG, pong_);
    set_.buffer(RFPT_ATROUS_BINDING_OUTPUT, output_);
  }

  void reset() override { filtered_frames_ = ~0u; }

  // The filter runs on the accumulation when asked, not per frame: before resolve(), and for each
  // frame the viewer displays.
  void run_image_filter(uint32_t width, uint32_t height, uint32_t frames, RenderStats& stats) override {
    if (filtered_frames_ == frames) return;
    vk::GpuTimer timer(ctx_, 2);
    vk::submit_now(ctx_, [&](VkCommandBuffer cmd) {
      timer.reset(cmd);
      vk::buffer_barrier(cmd, VK_PIPELINE_STAGE_ALL_COMMANDS_BIT, VK_ACCESS_MEMORY_WRITE_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                         VK_ACCESS_SHADER_READ_BIT);
      timer.begin(cmd, "atrous");
      record_filter(cmd, width, height);
      timer.end(cmd, "atrous");
    });
    timer.collect(stats.gpu_ms);
    filtered_frames_ = frames;
  }

  void resolve(FrameImage& img) const override {
    const size_t n = size_t(img.width) * img.height;
    std::vector<glm::vec4> filtered(n);
    vk::download_buffer(ctx_, output_, filtered.data(), n * sizeof(glm::vec4));
    for (size_t i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c) img.mean[i * 3 + c] = filtered[i][c];
  }

  const vk::Buffer* display_image() const override { return &output_; }

 private:
  // Demodulate, `iterations` edge-avoiding B3-spline passes of doubling spacing, re-modulate.
  void record_filter(VkCommandBuffer cmd, uint32_t width, uint32_t height) const {
    gpu::AtrousConstants pc{};
    pc.width = width;
    pc.height = height;
    pc.phi_color = settings_.phi_color;
    pc.phi_normal = settings_.phi_normal;
    pc.phi_depth = settings_.phi_depth;
    auto dispatch = [&]() {
      pipeline_.dispatch(cmd, set_.get(), &pc, sizeof(pc), width, height, RFPT_WORKGROUP_X, RFPT_WORKGROUP_Y);
      vk::buffer_barrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_WRITE_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                         VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT);
    };
    pc.mode = RFPT_ATROUS_PREPARE;
    dispatch();
    bool in_ping = true;  // PREPARE wrote ping
    for (uint32_t i = 0; i < settings_.iterations; ++i) {
      pc.mode = RFPT_ATROUS_STEP;
      pc.step = 1u << i;
      pc.src_is_ping = in_ping ? 1u : 0u;
      dispatch();
      in_ping = !in_ping;
    }
    pc.mode = RFPT_ATROUS_COMPOSE;
    pc.src_is_ping = in_ping ? 1u : 0u;
    dispatch();
  }

  const vk::Context& ctx_;
  AtrousSettings settings_;
  vk::Buffer ping_, pong_, output_;  // vec4 per pixel
  vk::ComputePipeline pipeline_;
  vk::DescriptorSet set_;
  uint32_t filtered_frames_ = ~0u;  // frames the output reflects
};

MethodInfo make_info() {
  MethodInfo m;
  m.id = Method::Atrous;
  m.name = "atrous";
  m.label = "a-trous";
  m.summary =
      "path tracing + an SVGF-style edge-avoiding a-trous filter of the\n"
      "albedo-demodulated indirect light (5 iterations, sigma_l 4, sigma_n 128)";
  auto positive = [](const char* name, float AtrousSettings::*field, bool zero_ok) {
    return [name, field, zero_ok](const std::string& v, RenderSettings& s) {
      float x = (float)option_number(name, v);
      if (!(zero_ok ? x >= 0.0f : x > 0.0f)) throw InputError("--atrous-phi-* must be positive");
      s.atrous.*field = x;
    };
  };
  m.options = {
      {"atrous-iterations", "N", "filter passes, spacing 1, 2, 4, ... (default 5)",
       [](const std::string& v, RenderSettings& s) { s.atrous.iterations = (uint32_t)option_count("atrous-iterations", v, 1, 8); }},
      {"atrous-phi-color", "S", "luminance stop in standard deviations (default 4)", positive("atrous-phi-color", &AtrousSettings::phi_color, false)},
      {"atrous-phi-normal", "E", "normal stop exponent (default 128)", positive("atrous-phi-normal", &AtrousSettings::phi_normal, true)},
      {"atrous-phi-depth", "D", "relative depth stop per pixel of spacing (default 0.05)", positive("atrous-phi-depth", &AtrousSettings::phi_depth, false)},
  };
  m.trace_flags = [](const RenderSettings&) { return RFPT_FLAG_SPLIT_ACCUM; };
  m.buffers = [](const RenderSettings&, uint32_t w, uint32_t h, std::vector<BufferNeed>* needs) {
    for (const char* what : {"filter ping buffer", "filter pong buffer", "filtered image"}) needs->push_back({what, uint64_t(w) * h, sizeof(glm::vec4)});
  };
  m.dependency_radius = [](const RenderSettings& s, uint32_t frames) {
    // atrous.comp, per channel of the ping-pong texel: how far the filtered colour (rgb) and its
    // variance (w) of each stage reach. PREPARE: rgb 0, w 3 (the 7x7 spatial variance while fewer
    // than RFPT_ATROUS_SPATIAL_VARIANCE_FRAMES frames exist; then the pixel's own, 0). STEP of
    // spacing s: its colour reads colours 2s away and variances 1 away (the 3x3 prefilter of
    // sigma); its variance reads both 2s away. COMPOSE reads the last colour only. 8 for 2
    // iterations, 64 for the default 5 (a plain sum over iterations, 3 + 62 = 65, is one too
    // many: the last iteration's variance is never read).
    uint32_t rgb = 0, var = frames >= RFPT_ATROUS_SPATIAL_VARIANCE_FRAMES ? 0 : 3;
    for (uint32_t i = 0; i < s.atrous.iterations; ++i) {
      uint32_t reach = 2u << i;  // the 5x5 B3 taps at spacing 2^i
      uint32_t next_rgb = std::max(reach + rgb, 1 + var);
      var = reach + std::max(rgb, var);
      rgb = next_rgb;
    }
    return rgb;
  };
  m.check = [](const RenderSettings&) { return std::string(); };
  m.create = [](const MethodSetup& setup) -> std::unique_ptr<RenderMethod> { return std::make_unique<Atrous>(setup); };
  return m;
}

}  // namespace

const MethodInfo& atrous_method() {
  static const MethodInfo info = make_info();
  return info;
}

}  // namespace rfpt
