#include "render/job_output.h"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "io/image_io.h"
#include "scene/light_table.h"

namespace rfpt {

namespace {

struct LayerData {
  const std::vector<float>* values;
  std::vector<std::string> channels;
};

LayerData layer_of(const FrameImage& img, Aov aov) {
  switch (aov) {
    case Aov::Variance: return {&img.variance, {"R", "G", "B"}};
    case Aov::Count: return {&img.count, {"Y"}};
    case Aov::Albedo: return {&img.albedo, {"R", "G", "B"}};
    case Aov::Normal: return {&img.normal, {"X", "Y", "Z"}};
    case Aov::Depth: return {&img.depth, {"Z"}};
    case Aov::RfRadius: return {&img.rf_radius_px, {"Y"}};
    case Aov::RfGathered: return {&img.rf_gathered, {"Y"}};
    case Aov::RfVariance: return {&img.rf_variance, {"Y"}};
  }
  throw std::invalid_argument("unknown AOV");
}

std::string json_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '"' || c == '\\') { o += '\\'; o += c; }
    else if ((unsigned char)c < 0x20) { char b[8]; std::snprintf(b, sizeof b, "\\u%04x", c); o += b; }
    else o += c;
  }
  return o;
}

}  // namespace

void write_image_files(const FrameImage& img, const ImageFiles& files, const Rgb8Pixels* display) {
  const size_t pixels = size_t(img.width) * img.height;
  if (img.mean.size() != pixels * 3) throw std::invalid_argument("write_image_files: the image has no mean of its size");
  std::vector<ExrLayer> layers{{"", {"R", "G", "B"}, img.mean.data()}};
  for (Aov a : files.aovs) {
    LayerData d = layer_of(img, a);
    if (d.values->size() != pixels * d.channels.size())
      throw std::invalid_argument(std::string("write_image_files: the image has no ") + aov_name(a) + " layer");
    layers.push_back({aov_name(a), d.channels, d.values->data()});
  }
  write_exr(files.exr, int(img.width), int(img.height), layers);
  if (files.png.empty()) return;
  if (display) write_png_rgb8(files.png, int(display->width), int(display->height), display->data);
  else write_png(files.png, int(img.width), int(img.height), img.mean, files.exposure);
}

std::string stats_json(const RenderSession& session, const RenderJob& job, const JobResult& result) {
  const RenderSettings& settings = job.settings;
  const RenderStats& st = result.stats;
  const TilePlan& plan = result.tiles;
  const FrameImage& img = result.image;
  const vk::Context& ctx = session.context();
  const double wall = result.wall_seconds;
  const double samples = double(st.frames) * img.width * img.height;
  std::ostringstream js;
  js.precision(9);
  js << "{\n";
  js << "  \"scene\": \"" << json_escape(session.options().scene_name) << "\",\n";
  js << "  \"method\": \"" << method_info(settings).name << "\",\n";
  js << "  \"sampler\": \"" << (settings.sampler == Sampler::Sobol ? "sobol" : "independent") << "\",\n";
  js << "  \"backend\": \"" << vk::backend_name(result.backend) << "\",\n";
  js << "  \"width\": " << img.width << ",\n  \"height\": " << img.height << ",\n";
  if (!job.region.unset())
    js << "  \"region\": [" << job.region.x << ", " << job.region.y << ", " << job.region.width << ", " << job.region.height << "],\n"
       << "  \"frame\": [" << settings.width << ", " << settings.height << "],\n";
  js << "  \"spp\": " << st.frames << ",\n";
  js << "  \"tiles\": " << plan.tiles.size() << ",\n";
  if (plan.tiled()) js << "  \"tile\": [" << plan.tile_width << ", " << plan.tile_height << "],\n  \"tile_apron\": " << plan.apron << ",\n";
  js << "  \"seed\": " << settings.seed << ",\n";
  if (job.shutter) js << "  \"shutter\": [" << job.shutter->open << ", " << job.shutter->close << "],\n";
  js << "  \"wall_seconds\": " << wall << ",\n";
  js << "  \"gpu_ms\": {";
  bool first = true;
  double gpu_total = 0.0;
  for (auto& [pass, ms] : st.gpu_ms) {
    js << (first ? "" : ", ") << "\"" << pass << "\": " << ms;
    gpu_total += ms;
    first = false;
  }
  js << "},\n";
  js << "  \"gpu_ms_per_frame\": {";
  first = true;
  for (auto& [pass, ms] : st.gpu_ms) {
    js << (first ? "" : ", ") << "\"" << pass << "\": " << ms / std::max<uint32_t>(st.frames, 1);
    first = false;
  }
  js << "},\n";
  js << "  \"gpu_ms_total\": " << gpu_total << ",\n";
  js << "  \"samples_per_second\": " << samples / wall << ",\n";
  js << "  \"rays\": " << st.rays << ",\n";
  js << "  \"rays_per_second\": " << double(st.rays) / wall << ",\n";
  js << "  \"dropped_samples\": " << st.dropped_samples << ",\n";
  js << "  \"lights\": \"" << json_escape(describe_lights(session.scene())) << "\",\n";
  if (!img.rf_radius_px.empty()) {
    double sum = 0.0, mx = 0.0;
    for (float r : img.rf_radius_px) {
      sum += r;
      mx = std::max<double>(mx, r);
    }
    js << "  \"rf_mode\": \"" << (settings.rf.mode == RFPT_RF_MODE_MIS ? "mis" : "copy") << "\",\n";
    js << "  \"rf_threshold\": " << settings.rf.threshold << ",\n";
    js << "  \"rf_max_window\": " << settings.rf.max_window << ",\n";
    js << "  \"rf_taps\": " << settings.rf.max_taps << ",\n";
    js << "  \"rf_direct\": " << (settings.rf.filter_direct ? "true" : "false") << ",\n";
    js << "  \"rf_kernel_radius_px_mean\": " << sum / img.rf_radius_px.size() << ",\n";
    js << "  \"rf_kernel_radius_px_max\": " << mx << ",\n";
  }
  js << "  \"validation_messages\": " << ctx.validation_message_count() << ",\n";
  js << "  \"device\": \"" << json_escape(ctx.device_name()) << "\",\n";
  js << "  \"driver\": \"" << json_escape(ctx.driver_name()) << "\"\n";
  js << "}\n";
  return js.str();
}

void write_stats_json(const std::string& path, const RenderSession& session, const RenderJob& job, const JobResult& result) {
  const std::string text = stats_json(session, job, result);
  write_atomically(path, [&](const std::string& tmp) {
    std::ofstream f(tmp);
    f << text;
    if (!f) throw InputError(path + ": cannot write");
  });
}

}  // namespace rfpt
