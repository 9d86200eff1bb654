// rfpt render: offscreen rendering to EXR (and PNG), with a stats JSON.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <sstream>

#include "apps/args.h"
#include "apps/backend_option.h"
#include "apps/command_guard.h"
#include "apps/commands.h"
#include "apps/host_memory_limit.h"
#include "apps/render_options.h"
#include "apps/scene_options.h"
#include "camera/camera_path.h"
#include "render/job_output.h"
#include "render/render_job.h"
#include "scene/light_table.h"
#include "scene/scene.h"
#include "vk/context.h"

namespace rfpt {

const char* render_usage() {
  static const std::string usage = std::string() +
         "usage: rfpt render SCENE --out FILE.exr [options]\n"
         "\n"
         "SCENE is a .gltf/.glb path or builtin:NAME (builtin:cornell, builtin:furnace).\n"
         "\n"
         "  --out FILE.exr       linear RGB float32 EXR (required); written atomically\n"
         "  --png FILE.png       also a tone-mapped PNG (exposure, ACES-like filmic curve, sRGB)\n"
         "  --size WxH           image size (default 512x512, at most 16384x16384); an image larger than the\n"
         "                       device's buffer limits renders in tiles (below), seamlessly\n"
         "  --tile N|WxH         render in tiles of N x N (W x H) pixels even where the image would fit; each\n"
         "                       tile renders with an apron as wide as the method reads neighbours (none\n"
         "                       for path tracing, 4 px for radiance filtering by default), so the image\n"
         "                       equals the untiled one\n"
         "  --region X,Y,W,H     render only the W x H window at X, Y of the --size image (the EXR, PNG and\n"
         "                       stats are the window's); its pixels equal those of the whole image\n"
         "  --spp N              samples per pixel (default 64)\n"
         "  --seconds S          render for S seconds of wall time instead of a fixed spp\n"
         "  --seed N             random seed (default 0); the same seed gives the same image\n"
         RFPT_SAMPLER_OPTION_USAGE +
         method_usage() +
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
         RFPT_ANIMATION_OPTIONS_USAGE +
         help_entry("  --shutter OPEN,CLOSE",
                    "motion blur over [OPEN, CLOSE], animation seconds: each frame (one path per pixel)\n"
                    "is posed at its own instant t_i, a radical inverse of the frame index shifted by --seed,\n"
                    "so any N spp take N distinct times stratified over the shutter and the image is the\n"
                    "time integral in expectation; the camera is the (animated) scene camera at t_i, so its\n"
                    "motion blurs too. OPEN == CLOSE renders the still at OPEN. Excludes --time; the default\n"
                    "focus distance is taken at the shutter's middle. Each frame rebuilds the TLAS") +
         RFPT_LENS_OPTIONS_USAGE
         "  --max-depth N        bounce cap, a guard only: Russian roulette ends paths (default 64, min 32)\n"
         "  --aov LIST           extra EXR layers, comma-separated: variance (of the mean, RGB), count,\n"
         "                       albedo (first-hit base colour), normal (world, X Y Z), depth (camera distance), and for rf:\n"
         "                       radius (kernel radius, pixels), gathered (samples), rfvariance (variance estimate)\n"
         RFPT_DEVICE_OPTIONS_USAGE
         RFPT_BACKEND_OPTION_USAGE
         "\n"
         "exit codes: 0 success, 2 bad input or usage, 3 device or driver failure\n";
  return usage.c_str();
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

// "OPEN,CLOSE": two finite numbers of seconds, OPEN <= CLOSE.
ShutterInterval parse_shutter(const std::string& text) {
  auto number = [&](const std::string& part, double* v) {
    char* end = nullptr;
    *v = part.empty() ? 0.0 : std::strtod(part.c_str(), &end);
    return !part.empty() && end && *end == '\0' && std::isfinite(*v);
  };
  const size_t comma = text.find(',');
  ShutterInterval sh;
  if (comma == std::string::npos || !number(text.substr(0, comma), &sh.open) || !number(text.substr(comma + 1), &sh.close))
    throw InputError("--shutter must be OPEN,CLOSE (two numbers of animation seconds), got '" + text + "'");
  if (sh.close < sh.open) throw InputError("--shutter " + text + ": CLOSE must not be before OPEN");
  return sh;
}

// "X,Y,W,H" within the width x height image, W and H at least 1.
ImageRegion parse_region(const std::string& text, uint32_t width, uint32_t height) {
  auto bad = [&]() { return InputError("--region must be X,Y,W,H (whole numbers, W and H >= 1), got '" + text + "'"); };
  uint64_t v[4];
  size_t pos = 0;
  for (int k = 0; k < 4; ++k) {
    size_t end = text.find(',', pos);
    if ((k < 3) == (end == std::string::npos)) throw bad();
    std::string part = text.substr(pos, end == std::string::npos ? std::string::npos : end - pos);
    if (part.empty() || part.size() > 6 || part.find_first_not_of("0123456789") != std::string::npos) throw bad();
    v[k] = std::stoull(part);
    pos = end + 1;
  }
  if (v[2] < 1 || v[3] < 1) throw bad();
  if (v[0] + v[2] > width || v[1] + v[3] > height)
    throw InputError("--region " + text + " does not lie within the " + std::to_string(width) + "x" + std::to_string(height) + " image of --size");
  return ImageRegion{uint32_t(v[0]), uint32_t(v[1]), uint32_t(v[2]), uint32_t(v[3])};
}

int run(int argc, char** argv) {
  std::set<std::string> value_options{"out",         "png",        "spp",    "seconds", "stats",  "max-depth",
                                      "aov",         "tile",       "camera-path", "path-frame", "region", "shutter"};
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
  ImageFiles files;
  files.exr = args.get("out");
  files.png = args.get("png");
  files.exposure = common.exposure;
  std::string stats_path = args.get("stats");
  check_writable(files.exr, "--out");
  if (args.has("png")) check_writable(files.png, "--png");
  if (args.has("stats")) check_writable(stats_path, "--stats");
  RenderJob job;
  RenderSettings& settings = job.settings;
  settings = common.settings;
  if (args.has("tile")) {
    std::string t = args.get("tile");
    if (t.find('x') == std::string::npos) t += "x" + t;
    try {
      parse_size(t, &job.tile_width, &job.tile_height);
    } catch (const InputError&) {
      throw InputError("--tile must be N or WxH with 1 <= N, W, H <= 16384, got '" + args.get("tile") + "'");
    }
  }
  if (args.has("region")) job.region = parse_region(args.get("region"), settings.width, settings.height);
  if (args.has("spp") && args.has("seconds")) throw InputError("--spp and --seconds exclude each other");
  job.budget.spp = (uint32_t)args.count("spp", 64, 1, 1u << 24);
  double seconds = args.number("seconds", 0.0);
  if (args.has("seconds") && !(seconds > 0.0)) throw InputError("--seconds must be positive");
  job.budget.seconds = args.has("seconds") ? seconds : 0.0;
  settings.max_depth = (uint32_t)args.count("max-depth", 64, 32, 1024);
  if (args.has("aov")) {
    std::stringstream ss(args.get("aov"));
    std::string item;
    while (std::getline(ss, item, ',')) {
      Aov a;
      if (!parse_aov(item, &a)) throw InputError("--aov: unknown layer '" + item + "' (have: " + aov_names() + ")");
      files.aovs.insert(a);
    }
  }
  for (Aov a : files.aovs)
    if (aov_needs_rf(a) && settings.method != Method::RadianceFiltering) throw InputError("--aov radius, gathered and rfvariance need --method rf");
  job.aovs = files.aovs;
  job.keep_rf_layers = !stats_path.empty();  // the stats' kernel radii
  job.output_bytes_per_pixel = files.png.empty() ? 0 : 3;
  if (args.has("path-frame") && !args.has("camera-path")) throw InputError("--path-frame needs --camera-path FILE");
  if (args.has("camera-path") && !args.has("path-frame")) throw InputError("--camera-path needs --path-frame K (the frame whose camera to render)");
  const uint32_t path_frame = (uint32_t)args.count("path-frame", 0, 0, 100000000);
  CameraPath path;
  if (args.has("camera-path")) path = load_camera_path(args.get("camera-path"));
  bool quiet = common.quiet;
  std::optional<ShutterInterval> shutter;
  if (args.has("shutter")) {
    shutter = parse_shutter(args.get("shutter"));
    if (args.has("time")) throw InputError("--shutter and --time exclude each other (the shutter gives the times)");
  }

  Scene scene = load_scene(scene_path, common.load);
  // Under a shutter the session's scene stands at its middle: what the lights line, the default
  // focus and the stats describe; the frames pose their own copy.
  CommonOptions pose = common;
  if (shutter) pose.time = 0.5 * (shutter->open + shutter->close);
  pose_scene(scene, pose);
  // Home is the scene camera after --camera and --scale, as in the viewer; resize, method and the
  // other events are the viewer's and mean nothing to a still render.
  if (args.has("camera-path")) job.camera = path.camera_at(path_frame, scene.camera);
  std::string focus_note;
  if (common.aperture > 0.0f) {
    Camera lens = with_lens(job.camera.value_or(scene.camera), scene, common, &focus_note);
    if (shutter && !job.camera) {
      job.aperture_radius = lens.aperture_radius;  // on the camera of each frame's instant
      job.focus_distance = lens.focus_distance;
    } else {
      job.camera = lens;
    }
  }
  if (shutter) {
    job.shutter = shutter;
    job.animations = select_animation(scene, common.animation);
  }
  if (!quiet && !focus_note.empty()) std::fprintf(stderr, "rfpt: %s\n", focus_note.c_str());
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

  SessionOptions so;
  so.scene_name = scene_path;
  so.host_memory = host_memory_limit_from_environment();
  RenderSession session(ctx, std::move(scene), so);
  JobPlan plan = session.plan(job);
  const TilePlan& tiles = plan.tiles;
  if (!quiet && tiles.tiled())
    std::fprintf(stderr, "rfpt: %zu tiles of %ux%u (apron %u px, %ux%u rendered at once)\n", tiles.tiles.size(), tiles.tile_width,
                 tiles.tile_height, tiles.apron, tiles.capacity_width(), tiles.capacity_height());
  Progress progress(quiet);
  JobResult result = session.render(plan, [&](double f, uint32_t s) { progress.update(f, s); });
  progress.done();

  write_image_files(result.image, files);
  if (!stats_path.empty()) write_stats_json(stats_path, session, job, result);
  if (!quiet) {
    const RenderStats& st = result.stats;
    double wall = result.wall_seconds;
    double samples = double(st.frames) * result.image.width * result.image.height;
    std::fprintf(stderr, "rfpt: %u spp in %.2f s: %.3g samples/s, %.3g rays/s, %llu dropped\n", st.frames, wall, samples / wall,
                 double(st.rays) / wall, (unsigned long long)st.dropped_samples);
  }
  if (ctx.validation_message_count() > 0) {
    std::fprintf(stderr, "rfpt: %u Vulkan validation message(s)\n", ctx.validation_message_count());
    return kExitDevice;
  }
  return kExitOk;
}

}  // namespace

int render_command(int argc, char** argv) { return run_guarded([&] { return run(argc, argv); }); }

}  // namespace rfpt
