#include "apps/render_options.h"

#include <cmath>
#include <cstdio>
#include <optional>

#include "apps/backend_option.h"
#include "apps/scene_options.h"
#include "scene/scene_raycast.h"

namespace rfpt {

void add_common_options(std::set<std::string>* value_options, std::set<std::string>* flags) {
  const std::set<std::string>& scene = scene_value_options();
  value_options->insert(scene.begin(), scene.end());
  value_options->insert({"size", "seed", "sampler", "method", "exposure", "device", "backend"});
  flags->insert({"quiet", "validate", "help"});
  std::vector<std::string> method_values, method_flags;
  method_option_names(&method_values, &method_flags);
  value_options->insert(method_values.begin(), method_values.end());
  flags->insert(method_flags.begin(), method_flags.end());
}

bool parse_method(const std::string& s, Method* m) {
  const MethodInfo* info = find_method(s);
  if (info) *m = info->id;
  return info != nullptr;
}

const char* method_word(Method m) { return method_info(m).name; }

const char* sampler_word(Sampler s) { return s == Sampler::Sobol ? "sobol" : "independent"; }
const char* rf_mode_word(uint32_t mode) { return mode == RFPT_RF_MODE_MIS ? "mis" : "copy"; }

CommonOptions parse_common_options(const Args& args, const CommonRules& rules) {
  const std::string command = rules.command;
  if (args.positional().size() != 1) throw InputError(command + " needs exactly one SCENE (see rfpt " + command + " --help)");
  CommonOptions o;
  o.scene_path = args.positional()[0];
  RenderSettings& s = o.settings;
  s.width = rules.width;
  s.height = rules.height;
  if (args.has("size")) parse_size(args.get("size"), &s.width, &s.height);
  s.seed = (uint32_t)args.count("seed", 0, 0, 0xffffffffull);
  std::string sampler = args.get("sampler", "sobol");
  if (sampler != "sobol" && sampler != "independent") throw InputError("--sampler must be sobol or independent, got '" + sampler + "'");
  s.sampler = sampler == "sobol" ? Sampler::Sobol : Sampler::Independent;
  std::string method = args.get("method", "pt");
  if (!parse_method(method, &s.method)) throw InputError("--method must be " + method_choices() + ", got '" + method + "'");
  apply_method_options(
      [&](const char* name) { return args.given(name); },
      s, rules.tuning_needs_method);
  o.exposure = (float)args.number("exposure", 1.0);
  if (!(o.exposure > 0.0f)) throw InputError("--exposure must be positive");
  s.backend = parse_backend(args);
  o.quiet = args.flag("quiet");
  o.validate = args.flag("validate");
  o.device = args.get("device");
  o.load = scene_load_options(args);
  o.animation = args.get("animation", "all");
  o.time = args.number("time", 0.0);
  o.aperture = (float)args.number("aperture", 0.0);
  if (!(o.aperture >= 0.0f) || !std::isfinite(o.aperture)) throw InputError("--aperture must be a radius >= 0, got '" + args.get("aperture") + "'");
  o.focus_distance = (float)args.number("focus-distance", 0.0);
  if (args.has("focus-distance") && !(o.focus_distance > 0.0f && std::isfinite(o.focus_distance)))
    throw InputError("--focus-distance must be positive, got '" + args.get("focus-distance") + "'");
  if (args.has("focus-distance") && !(o.aperture > 0.0f)) throw InputError("--focus-distance needs --aperture R (a pinhole is sharp everywhere)");
  if (!std::isfinite(o.time)) throw InputError("--time must be a finite number of seconds");
  return o;
}

void pose_scene(Scene& scene, const CommonOptions& options) {
  // An animated file renders posed (all of its animations at t = 0 by default), as a player
  // shows it, not its rest pose; a static scene stays exactly as loaded.
  const AnimationSelection selection = select_animation(scene, options.animation);
  if (!scene.animations.empty()) apply_animations(scene, selection, options.time);
}

Camera with_lens(Camera camera, const Scene& scene, const CommonOptions& options, std::string* focus_note) {
  camera.aperture_radius = options.aperture;
  if (!(options.aperture > 0.0f)) return camera;
  float focus = options.focus_distance;
  if (!(focus > 0.0f)) {
    // The image centre's ray is the view axis, so its hit distance is the focal plane's.
    const glm::vec3 axis = glm::normalize(camera.forward);
    const std::optional<RayHit> hit = raycast(scene, camera.position, axis);
    const char* how = "primary hit at the image centre";
    if (hit) {
      focus = hit->distance;
    } else {
      focus = glm::dot(0.5f * (scene.bounds_min + scene.bounds_max) - camera.position, axis);
      how = "the image centre's ray misses the scene: the centre of its bounds";
      if (!(focus > 0.0f))
        throw InputError(scene.source + ": the image centre's ray misses the scene and its centre lies behind the camera; give --focus-distance D");
    }
    if (focus_note) {
      char line[160];
      std::snprintf(line, sizeof line, "focus distance %.4g (%s)", focus, how);
      *focus_note = line;
    }
  }
  camera.focus_distance = focus;
  return camera;
}

std::string method_usage() {
  std::string text;
  for (const MethodInfo* m : all_methods()) text += std::string(text.empty() ? "" : ";\n") + m->name + ": " + m->summary;
  return help_entry("  --method " + method_names("|"), text) + method_options_usage();
}

}  // namespace rfpt
