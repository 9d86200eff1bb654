// rfpt render: offscreen rendering to EXR (and PNG), with a stats JSON.
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "apps/args.h"
#include "apps/backend_option.h"
#include "apps/command_guard.h"
#include "apps/commands.h"
#include "apps/host_memory_limit.h"
#include "apps/render_options.h"
#include "apps/scene_options.h"
#include "camera/camera_path.h"
#include "scene/light_table.h"
#include "io/image_io.h"
#include "render/renderer.h"
#include "render/tiled_render.h"
#include "scene/scene.h"
#include "vk/context.h"

namespace rfpt {

const char* render_usage() {
  return "usage: rfpt render SCENE --out FILE.exr [options]\n"
         "\n"
         "SCENE is a .gltf/.glb path or builtin:NAME (builtin:cornell, builtin:furnace).\n"
         "\n"
         "  --out FILE.exr       linear RGB float32 EXR (required); written atomically\n"
         "  --png FILE.png       also a tone-mapped PNG (exposure, ACES-like filmic curve, sRGB)\n"
         "  --size WxH           image size (default 512x512, at most 16384x16384); an image larger than the\n"
         "                       device's buffer limits renders in tiles (below), seamlessly\n"
         "  --tile N|WxH         render in tiles of N x N (W x H) pixels even where the image would fit; each\n"
         "                       tile renders with an apron as wide as the method reads neighbours (pt 0,\n"
         "                       rf 4, atrous 64 px by default,\n"
         "                       62 from 4 spp on), so the image equals the untiled one\n"
         "  --spp N              samples per pixel (default 64)\n"
         "  --seconds S          render for S seconds of wall time instead of a fixed spp\n"
         "  --seed N             random seed (default 0); the same seed gives the same image\n"
         RFPT_SAMPLER_OPTION_USAGE
         "  --method pt|rf|atrous  pt: path tracing; rf: radiance filtering of the first indirect bounce;\n"
         "                       atrous: path tracing + an SVGF-style edge-avoiding a-trous filter of the\n"
         "                       albedo-demodulated indirect light (5 iterations, sigma_l 4, sigma_n 128)\n"
         RFPT_TUNING_OPTIONS_USAGE
         "  --stats FILE.json    write spp, timings, GPU ms per pass, samples/s, rays/s, dropped samples, device\n"
         "  --quiet              no progress output\n"
         "  --exposure E         PNG exposure multiplier (default 1)\n"
         "  --camera-path FILE --path-frame K  render from the camera of frame K of a `rfpt view --camera-path`\n"
         "                       file, interpolated as the viewer does (home: the scene camera after --camera and\n"
         "                       --scale); the file's resize, method, view, threshold and exposure events are\n"
         "                       the viewer's and are ignored here. Each needs the other\n"
         "  --camera NAME        use the glTF camera with this name (default: the first camera node)\n"
         "  --scale S            scale the whole scene, camera included (default 1)\n"
         RFPT_ENV_OPTIONS_USAGE
         "  --max-depth N        bounce cap, a guard only: Russian roulette ends paths (default 64, min 32)\n"
         "  --aov LIST           extra EXR layers, comma-separated: variance (of the mean, RGB), count,\n"
         "                       albedo (first-hit base colour), normal (world, X Y Z), depth (camera distance), and for rf:\n"
         "                       radius (kernel radius, pixels), gathered (samples), rfvariance (variance estimate)\n"
         RFPT_DEVICE_OPTIONS_USAGE
         RFPT_BACKEND_OPTION_USAGE
         "\n"
         "exit codes: 0 success, 2 bad input or usage, 3 device or driver failure\n";
}

namespace {

struct Progress {
  bool tty = isatty(STDERR_FILENO);
  bool quiet;
  int last_percent = -1;
  explicit Progress(bool q) : quiet(q) {}
  void update(double fraction, uint32_t spp) {
    if (quiet) return;
    int pct = std::min(100, int(fraction * 100.0));
    if (tty) {
      int bar = pct * 40 / 100;
      std::fprintf(stderr, "\r[%.*s%*s] %3d%% %u spp", bar, "========================================", 40 - bar, "", pct, spp);
      std::fflush(stderr);
    } else if (pct / 10 != last_percent / 10) {
      std::fprintf(stderr, "rfpt: %d%% (%u spp)\n", pct, spp);
    }
    last_percent = pct;
  }
  void done() {
    if (!quiet && tty) std::fprintf(stderr, "\n");
  }
};

std::string json_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '"' || c == '\\') { o += '\\'; o += c; }
    else if ((unsigned char)c < 0x20) { char b[8]; std::snprintf(b, sizeof b, "\\u%04x", c); o += b; }
    else o += c;
  }
  return o;
}

void check_writable(const std::string& path, const char* what) {
  // Checked before rendering, so that these fail fast with one line instead of after the render.
  if (path.empty()) throw InputError(std::string(what) + " needs a file name");
  std::filesystem::path p(path);
  std::filesystem::path dir = p.has_parent_path() ? p.parent_path() : std::filesystem::path(".");
  std::error_code ec;
  if (std::filesystem::is_directory(p, ec)) throw InputError(path + ": " + what + " is a directory, not a file");
  if (!std::filesystem::is_directory(dir, ec)) throw InputError(path + ": " + what + " directory does not exist");
  if (::access(dir.c_str(), W_OK) != 0) throw InputError(path + ": " + what + " directory is not writable");
}

int run(int argc, char** argv) {
  std::set<std::string> value_options{"out", "png", "spp", "seconds", "stats", "max-depth", "aov", "tile", "camera-path", "path-frame"};
  std::set<std::string> flags;
  add_common_options(&value_options, &flags);
  Args args(argc, argv, 2, value_options, flags);
  if (args.flag("help")) {
    std::fputs(render_usage(), stdout);
    return kExitOk;
  }
  CommonRules rules;
  rules.command = "render";
  CommonOptions common = parse_common_options(args, rules);
  const std::string& scene_path = common.scene_path;
  if (!args.has("out")) throw InputError("render needs --out FILE.exr");
  std::string out = args.get("out");
  std::string png = args.get("png");
  std::string stats_path = args.get("stats");
  check_writable(out, "--out");
  if (args.has("png")) check_writable(png, "--png");
  if (args.has("stats")) check_writable(stats_path, "--stats");
  RenderSettings settings = common.settings;
  uint32_t tile_w = 0, tile_h = 0;
  if (args.has("tile")) {
    std::string t = args.get("tile");
    if (t.find('x') == std::string::npos) t += "x" + t;
    try {
      parse_size(t, &tile_w, &tile_h);
    } catch (const InputError&) {
      throw InputError("--tile must be N or WxH with 1 <= N, W, H <= 16384, got '" + args.get("tile") + "'");
    }
  }
  if (args.has("spp") && args.has("seconds")) throw InputError("--spp and --seconds exclude each other");
  uint32_t spp = (uint32_t)args.count("spp", 64, 1, 1u << 24);
  double seconds = args.number("seconds", 0.0);
  if (args.has("seconds") && !(seconds > 0.0)) throw InputError("--seconds must be positive");
  settings.max_depth = (uint32_t)args.count("max-depth", 64, 32, 1024);
  const std::string method = method_word(settings.method);
  float exposure = common.exposure;
  bool aov_variance = false, aov_count = false, aov_radius = false, aov_gathered = false, aov_rfvariance = false;
  bool aov_albedo = false, aov_normal = false, aov_depth = false;
  if (args.has("aov")) {
    std::stringstream ss(args.get("aov"));
    std::string item;
    while (std::getline(ss, item, ',')) {
      if (item == "variance") aov_variance = true;
      else if (item == "count") aov_count = true;
      else if (item == "albedo") aov_albedo = true;
      else if (item == "normal") aov_normal = true;
      else if (item == "depth") aov_depth = true;
      else if (item == "radius") aov_radius = true;
      else if (item == "gathered") aov_gathered = true;
      else if (item == "rfvariance") aov_rfvariance = true;
      else throw InputError("--aov: unknown layer '" + item + "' (have: variance, count, albedo, normal, depth, radius, gathered, rfvariance)");
    }
  }
  if ((aov_radius || aov_gathered || aov_rfvariance) && method != "rf") throw InputError("--aov radius, gathered and rfvariance need --method rf");
  if (args.has("path-frame") && !args.has("camera-path")) throw InputError("--path-frame needs --camera-path FILE");
  if (args.has("camera-path") && !args.has("path-frame")) throw InputError("--camera-path needs --path-frame K (the frame whose camera to render)");
  const uint32_t path_frame = (uint32_t)args.count("path-frame", 0, 0, 100000000);
  CameraPath path;
  if (args.has("camera-path")) path = load_camera_path(args.get("camera-path"));
  bool quiet = common.quiet;

  Scene scene = load_scene(scene_path, common.load);
  // Home is the scene camera after --camera and --scale, as in the viewer; resize, method and the
  // other events are the viewer's and mean nothing to a still render.
  if (args.has("camera-path")) scene.camera = path.camera_at(path_frame, scene.camera);
  if (!quiet) std::fprintf(stderr, "rfpt: %s: lights: %s\n", scene_path.c_str(), describe_lights(scene).c_str());
  if (!quiet)
    for (auto& w : scene.warnings) std::fprintf(stderr, "rfpt: warning: %s\n", w.c_str());

  vk::ContextOptions co;
  co.validation = common.validate;
  co.device = common.device;
  co.backend = settings.backend;
  vk::Context ctx(co);
  const vk::TraceBackend backend = vk::resolve_backend(ctx, settings.backend);
  if (!quiet)
    std::fprintf(stderr, "rfpt: %s on %s (%s), %s backend\n", scene_path.c_str(), ctx.device_name().c_str(), ctx.driver_name().c_str(),
                 vk::backend_name(backend));

  TilePlan plan = plan_tiles(ctx, settings, tile_w, tile_h, args.has("seconds") ? 0 : spp);
  // The whole image lives on the host: only the layers asked for (an 8192^2 image of every layer
  // takes 3.8 GB, of the mean alone 0.8 GB), refused up front if it would not fit.
  ImageLayers layers;
  layers.variance = aov_variance;
  layers.count = aov_count;
  layers.albedo = aov_albedo;
  layers.normal = aov_normal;
  layers.depth = aov_depth;
  layers.rf = aov_radius || aov_gathered || aov_rfvariance || !stats_path.empty();
  {
    uint64_t bytes = plan.tiled() ? host_image_bytes(settings.width, settings.height, layers, settings.method == Method::RadianceFiltering)
                                  : uint64_t(settings.width) * settings.height * (14 + 3) * sizeof(float) +
                                        uint64_t(settings.width) * settings.height * 64;  // resolve(): every layer, and the readback
    if (!png.empty()) bytes += uint64_t(settings.width) * settings.height * 3;
    // The Renderer's per-pixel buffers: host memory too on a CPU device (lavapipe).
    if (ctx.properties().deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU)
      bytes += device_bytes_per_pixel(settings) * plan.capacity_width() * plan.capacity_height();
    if (std::string e = host_memory_error(bytes, "--size " + std::to_string(settings.width) + "x" + std::to_string(settings.height),
                                          host_memory_limit_from_environment());
        !e.empty())
      throw InputError(e);
  }
  if (!quiet && plan.tiled())
    std::fprintf(stderr, "rfpt: %zu tiles of %ux%u (apron %u px, %ux%u rendered at once)\n", plan.tiles.size(), plan.tile_width,
                 plan.tile_height, plan.apron, plan.capacity_width(), plan.capacity_height());
  Progress progress(quiet);
  auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&]() { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  FrameBudget budget;
  budget.spp = spp;
  budget.seconds = args.has("seconds") ? seconds : 0.0;
  RenderStats st;
  FrameImage img = render_tiled(ctx, scene, settings, plan, budget, layers, &st, [&](double f, uint32_t s) { progress.update(f, s); });
  double wall = elapsed();
  progress.done();

  std::vector<ExrLayer> layers_out{{"", {"R", "G", "B"}, img.mean.data()}};
  if (aov_variance) layers_out.push_back({"variance", {"R", "G", "B"}, img.variance.data()});
  if (aov_count) layers_out.push_back({"count", {"Y"}, img.count.data()});
  if (aov_albedo) layers_out.push_back({"albedo", {"R", "G", "B"}, img.albedo.data()});
  if (aov_normal) layers_out.push_back({"normal", {"X", "Y", "Z"}, img.normal.data()});
  if (aov_depth) layers_out.push_back({"depth", {"Z"}, img.depth.data()});
  if (aov_radius) layers_out.push_back({"radius", {"Y"}, img.rf_radius_px.data()});
  if (aov_gathered) layers_out.push_back({"gathered", {"Y"}, img.rf_gathered.data()});
  if (aov_rfvariance) layers_out.push_back({"rfvariance", {"Y"}, img.rf_variance.data()});
  write_exr(out, img.width, img.height, layers_out);
  if (!png.empty()) write_png(png, img.width, img.height, img.mean, exposure);

  double samples = double(st.frames) * settings.width * settings.height;
  if (!stats_path.empty()) {
    std::ostringstream js;
    js.precision(9);
    js << "{\n";
    js << "  \"scene\": \"" << json_escape(scene_path) << "\",\n";
    js << "  \"method\": \"" << method << "\",\n";
    js << "  \"sampler\": \"" << sampler_word(settings.sampler) << "\",\n";
    js << "  \"backend\": \"" << vk::backend_name(backend) << "\",\n";
    js << "  \"width\": " << settings.width << ",\n  \"height\": " << settings.height << ",\n";
    js << "  \"spp\": " << st.frames << ",\n";
    js << "  \"tiles\": " << plan.tiles.size() << ",\n";
    if (plan.tiled()) js << "  \"tile\": [" << plan.tile_width << ", " << plan.tile_height << "],\n  \"tile_apron\": " << plan.apron << ",\n";
    js << "  \"seed\": " << settings.seed << ",\n";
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
    js << "  \"lights\": \"" << json_escape(describe_lights(scene)) << "\",\n";
    if (!img.rf_radius_px.empty()) {
      double sum = 0.0, mx = 0.0;
      for (float r : img.rf_radius_px) {
        sum += r;
        mx = std::max<double>(mx, r);
      }
      js << "  \"rf_mode\": \"" << rf_mode_word(settings.rf.mode) << "\",\n";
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
    write_atomically(stats_path, [&](const std::string& tmp) {
      std::ofstream f(tmp);
      f << js.str();
      if (!f) throw InputError(stats_path + ": cannot write");
    });
  }
  if (!quiet)
    std::fprintf(stderr, "rfpt: %u spp in %.2f s: %.3g samples/s, %.3g rays/s, %llu dropped\n", st.frames, wall, samples / wall,
                 double(st.rays) / wall, (unsigned long long)st.dropped_samples);
  if (ctx.validation_message_count() > 0) {
    std::fprintf(stderr, "rfpt: %u Vulkan validation message(s)\n", ctx.validation_message_count());
    return kExitDevice;
  }
  return kExitOk;
}

}  // namespace

int render_command(int argc, char** argv) { return run_guarded([&] { return run(argc, argv); }); }

}  // namespace rfpt
