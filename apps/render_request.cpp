#include "apps/render_request.h"

#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <sstream>

namespace rfpt {

void check_writable(const std::string& path, const char* what) {
  if (path.empty()) throw InputError(std::string(what) + " needs a file name");
  std::filesystem::path p(path);
  std::filesystem::path dir = p.has_parent_path() ? p.parent_path() : std::filesystem::path(".");
  std::error_code ec;
  if (std::filesystem::is_directory(p, ec)) throw InputError(path + ": " + what + " is a directory, not a file");
  if (!std::filesystem::is_directory(dir, ec)) throw InputError(path + ": " + what + " directory does not exist");
  if (::access(dir.c_str(), W_OK) != 0) throw InputError(path + ": " + what + " directory is not writable");
}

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

const std::set<std::string>& batch_frame_options() {
  // One list: an option that varies per frame (a shutter interval, say) is added here and is then
  // accepted on job lines; its parsing is render's.
  static const std::set<std::string> names = {"path-frame", "time", "shutter", "region", "seed", "out", "png", "stats"};
  return names;
}

void add_render_options(std::set<std::string>* value_options, std::set<std::string>* flags) {
  value_options->insert({"out", "png", "spp", "seconds", "stats", "max-depth", "aov", "tile", "camera-path", "path-frame", "region", "shutter"});
  add_common_options(value_options, flags);
}

RenderRequest parse_render_request(const Args& args, const CommonRules& rules) {
  RenderRequest r;
  r.common = parse_common_options(args, rules);
  const CommonOptions& common = r.common;
  const std::string command = rules.command;
  if (!args.has("out")) throw InputError(command + " needs --out FILE.exr");
  ImageFiles& files = r.files;
  files.exr = args.get("out");
  files.png = args.get("png");
  files.exposure = common.exposure;
  r.stats_path = args.get("stats");
  check_writable(files.exr, "--out");
  if (args.has("png")) check_writable(files.png, "--png");
  if (args.has("stats")) check_writable(r.stats_path, "--stats");
  RenderJob& job = r.job;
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
  job.keep_rf_layers = !r.stats_path.empty();  // the stats' kernel radii
  job.output_bytes_per_pixel = files.png.empty() ? 0 : 3;
  if (args.has("path-frame") && !args.has("camera-path")) throw InputError("--path-frame needs --camera-path FILE");
  if (args.has("camera-path") && !args.has("path-frame")) throw InputError("--camera-path needs --path-frame K (the frame whose camera to render)");
  r.path_frame = (uint32_t)args.count("path-frame", 0, 0, 100000000);
  r.camera_path_file = args.get("camera-path");
  if (args.has("shutter")) {
    r.shutter = parse_shutter(args.get("shutter"));
    if (args.has("time")) throw InputError("--shutter and --time exclude each other (the shutter gives the times)");
  }
  return r;
}

void resolve_camera(RenderRequest& request, const Scene& scene, const CameraPath* path, std::string* focus_note) {
  RenderJob& job = request.job;
  job.camera.reset();
  job.shutter.reset();
  // Home is the scene camera after --camera and --scale, as in the viewer; resize, method and the
  // other events are the viewer's and mean nothing to a still render.
  if (path) job.camera = path->camera_at(request.path_frame, scene.camera);
  if (request.common.aperture > 0.0f) {
    Camera lens = with_lens(job.camera.value_or(scene.camera), scene, request.common, focus_note);
    if (request.shutter && !job.camera) {
      job.aperture_radius = lens.aperture_radius;  // on the camera of each frame's instant
      job.focus_distance = lens.focus_distance;
    } else {
      job.camera = lens;
    }
  }
  if (request.shutter) {
    job.shutter = request.shutter;
    job.animations = select_animation(scene, request.common.animation);
  }
}

}  // namespace rfpt
