// rfpt render: offscreen rendering to EXR (and PNG), with a stats JSON.
#include <unistd.h>

#include <cstdio>

#include "apps/args.h"
#include "apps/backend_option.h"
#include "apps/command_guard.h"
#include "apps/commands.h"
#include "apps/host_memory_limit.h"
#include "apps/render_options.h"
#include "apps/render_request.h"
#include "apps/scene_options.h"
#include "camera/camera_path.h"
#include "denoise/oidn.h"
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
         RFPT_DENOISE_OPTIONS_USAGE("high")
         "  --noisy-out FILE.exr with --denoise: also the image before denoising (the same layers as --out);\n"
         "                       --out, --png and the variance layer hold the denoised mean and its noisy variance\n" +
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
                    "motion blur over [OPEN, CLOSE], animation seconds: each frame (one path\n"
                    "per pixel) is posed at its own instant t_i, a radical inverse of the frame\n"
                    "index shifted by --seed, so N spp take N distinct times stratified over the\n"
                    "shutter and the image is the time integral in expectation; the camera is the\n"
                    "(animated) scene camera at t_i, so its motion blurs too. OPEN == CLOSE is the\n"
                    "still at OPEN. Excludes --time; the default focus distance is taken at the\n"
                    "shutter's middle. Each frame updates the scene on the device (the TLAS; the\n"
                    "deform pass for skinned and morphed meshes)") +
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

int run(int argc, char** argv) {
  std::set<std::string> value_options, flags;
  add_render_options(&value_options, &flags);
  value_options.insert("noisy-out");  // with --denoise
  Args args(argc, argv, 2, value_options, flags);
  if (args.flag("help")) {
    std::fputs(render_usage(), stdout);
    return kExitOk;
  }
  CommonRules rules;
  rules.command = "render";
  RenderRequest request = parse_render_request(args, rules);
  const CommonOptions& common = request.common;
  const std::string& scene_path = common.scene_path;
  RenderJob& job = request.job;
  const RenderSettings& settings = job.settings;
  const ImageFiles& files = request.files;
  const std::string& stats_path = request.stats_path;
  const std::string noisy_path = args.get("noisy-out");
  if (args.has("noisy-out") && !common.denoise.oidn) throw InputError("--noisy-out needs --denoise oidn");
  if (args.has("noisy-out")) check_writable(noisy_path, "--noisy-out");
  // Loaded before anything renders, so that a missing library costs no render and leaves no file.
  std::unique_ptr<Denoiser> denoiser;
  if (common.denoise.oidn) denoiser = std::make_unique<Denoiser>(load_oidn());
  if (denoiser) job.aovs.insert({Aov::Albedo, Aov::Normal});  // the denoiser's auxiliary images
  CameraPath path;
  if (!request.camera_path_file.empty()) path = load_camera_path(request.camera_path_file);
  bool quiet = common.quiet;

  Scene scene = load_scene(scene_path, common.load);
  // Under a shutter the session's scene stands at its middle: what the lights line, the default
  // focus and the stats describe; the frames pose their own copy.
  CommonOptions pose = common;
  if (request.shutter) pose.time = 0.5 * (request.shutter->open + request.shutter->close);
  pose_scene(scene, pose);
  std::string focus_note;
  resolve_camera(request, scene, request.camera_path_file.empty() ? nullptr : &path, &focus_note);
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

  if (denoiser) {
    if (!noisy_path.empty()) {
      ImageFiles noisy;
      noisy.exr = noisy_path;
      noisy.aovs = files.aovs;
      write_image_files(result.image, noisy);
    }
    result.image.mean = denoiser->denoise(result.image, common.denoise.options);
  }
  write_image_files(result.image, files);
  if (!stats_path.empty()) write_stats_json(stats_path, session, job, result);
  if (!quiet) {
    const RenderStats& st = result.stats;
    double wall = result.wall_seconds;
    double samples = double(st.frames) * result.image.width * result.image.height;
    std::fprintf(stderr, "rfpt: %u spp in %.2f s: %.3g samples/s, %.3g rays/s, %llu dropped\n", st.frames, wall, samples / wall,
                 double(st.rays) / wall, (unsigned long long)st.dropped_samples);
    if (denoiser)
      std::fprintf(stderr, "rfpt: denoised by Intel Open Image Denoise (%s device, %s quality, %s aux) in %.2f s\n",
                   denoiser->device_name().c_str(), denoise_quality_word(common.denoise.options.quality),
                   !common.denoise.options.use_aux ? "no" : common.denoise.options.clean_aux ? "clean" : "noisy", denoiser->last_seconds());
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
