#pragma once
// The options that say what is loaded and how it is lit, shared by `rfpt render` and `rfpt view`.
#include <cstdlib>
#include <set>
#include <string>

#include "args.h"
#include "scene/bvh_prep.h"
#include "scene/scene.h"

namespace rfpt {

// RFPT_BVH_PREP in the environment ("off", "on", or levers as in "nosplit,nocompact", see
// engine/scene/bvh_prep.h) replaces the default BVH preparation levers of every scene the tools
// load; unset, the defaults. Throws InputError for an unknown lever.
inline BvhPrepOptions bvh_prep_from_environment() {
  const char* env = std::getenv("RFPT_BVH_PREP");
  return env ? parse_bvh_prep(env) : BvhPrepOptions{};
}

inline const std::set<std::string>& scene_value_options() {
  static const std::set<std::string> names = {"camera", "scale", "env", "env-strength", "env-rotate", "env-color", "env-visible", "animation", "time",
                                                 "aperture", "focus-distance"};
  return names;
}

// The lighting options' lines of --help.
#define RFPT_ENV_OPTIONS_USAGE \
         "  --env FILE|none      equirectangular environment light: Radiance .hdr or OpenEXR .exr (+Y up, the\n" \
         "                       image's centre column looks along +Z, u = 0.75 along -X); none: no environment.\n" \
         "                       A scene without any light gets a uniform white environment of radiance 1\n" \
         "  --env-color R,G,B    a constant environment of this radiance instead of a file\n" \
         "  --env-strength S     environment radiance multiplier (default 1)\n" \
         "  --env-rotate DEG     rotate the environment about +Y (default 0)\n" \
         "  --env-visible on|off camera rays that escape see the environment (on, default) or black\n"

#define RFPT_LENS_OPTIONS_USAGE \
         "  --aperture R         a thin lens of aperture radius R (scene units; default 0, a pinhole):\n" \
         "                       depth of field, sharp on the plane at --focus-distance\n" \
         "  --focus-distance D   distance along the view axis to the plane in focus (default: the\n" \
         "                       primary hit at the image centre, printed; the bounds' centre if it misses)\n"

#define RFPT_ANIMATION_OPTIONS_USAGE \
         "  --animation all|none|NAME|INDEX  which glTF animations pose the scene: all of them played\n" \
         "                       together (default), none (the rest pose), or one by name or index\n" \
         "  --time T             pose the scene at T seconds of its animations (default 0; before the\n" \
         "                       first key the first value, after the last the last)\n"

inline LoadOptions scene_load_options(const Args& args) {
  LoadOptions lo;
  lo.bvh = bvh_prep_from_environment();
  lo.camera_name = args.get("camera");
  lo.scale = (float)args.number("scale", 1.0);
  EnvironmentOptions& e = lo.environment;
  e.file = args.get("env");
  if (args.has("env") && e.file.empty()) throw InputError("--env needs a file name or none");
  if (args.has("env-color")) {
    if (args.has("env")) throw InputError("--env and --env-color exclude each other");
    const std::string s = args.get("env-color");
    float c[3];
    size_t pos = 0;
    for (int k = 0; k < 3; ++k) {
      size_t end = s.find(',', pos);
      std::string part = s.substr(pos, end == std::string::npos ? std::string::npos : end - pos);
      char* stop = nullptr;
      c[k] = std::strtof(part.c_str(), &stop);
      if (part.empty() || *stop != '\0' || !std::isfinite(c[k]) || c[k] < 0.0f || (k < 2) == (end == std::string::npos))
        throw InputError("--env-color must be R,G,B with three finite non-negative numbers, got '" + s + "'");
      pos = end + 1;
    }
    e.constant = true;
    e.color = glm::vec3(c[0], c[1], c[2]);
  }
  e.strength = (float)args.number("env-strength", 1.0);
  if (e.strength < 0.0f) throw InputError("--env-strength must not be negative");
  e.rotate_degrees = (float)args.number("env-rotate", 0.0);
  std::string vis = args.get("env-visible", "on");
  if (vis != "on" && vis != "off") throw InputError("--env-visible must be on or off, got '" + vis + "'");
  e.visible = vis == "on";
  if (e.file == "none" && (args.has("env-strength") || args.has("env-rotate") || args.has("env-visible")))
    throw InputError("--env none takes no --env-strength, --env-rotate or --env-visible");
  return lo;
}

}  // namespace rfpt
