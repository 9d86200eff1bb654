#pragma once
// The options `rfpt render` and `rfpt view` share: the scene, what is rendered and how
// (RenderSettings), exposure and the device. One parser, so that both commands take the same
// names with the same defaults and the same messages; each command declares and parses only what
// is its own on top.
#include <set>
#include <string>

#include "apps/args.h"
#include "render/renderer.h"
#include "scene/scene.h"

namespace rfpt {

struct CommonOptions {
  std::string scene_path;
  RenderSettings settings;
  LoadOptions load;  // --camera, --scale, the environment options
  float exposure = 1.0f;
  bool quiet = false, validate = false;
  std::string device;
  std::string animation = "all";  // --animation
  double time = 0.0;              // --time, seconds
  float aperture = 0.0f;          // --aperture: the thin lens's radius (0: a pinhole)
  float focus_distance = 0.0f;    // --focus-distance (0: not given)
};

// Where the two commands differ in the shared options.
struct CommonRules {
  const char* command = "render";  // names the command in the SCENE message
  uint32_t width = 512, height = 512;  // --size default
  // render: a method's options without that --method are usage errors (they would do nothing).
  // The viewer switches methods at run time (M, 1 2 3, path events), so it keeps them for then.
  bool tuning_needs_method = true;
};

// Adds the shared option names to a command's own.
void add_common_options(std::set<std::string>* value_options, std::set<std::string>* flags);
// Throws InputError naming the option on bad input.
CommonOptions parse_common_options(const Args& args, const CommonRules& rules);

// Poses a loaded scene by --animation and --time (default: all animations at t = 0; a file
// without animations stays as loaded). Throws InputError for an animation the scene does not have.
void pose_scene(Scene& scene, const CommonOptions& options);
// The lens of --aperture and --focus-distance on `camera` (a pinhole without --aperture); the
// default focus is the primary-hit distance at the image centre (a host ray cast along the view
// axis, scene/scene_raycast.h), or where that ray misses, the distance along the axis to the
// centre of `scene`'s bounds. *focus_note, if given, gets the one line saying which it chose
// ("focus distance 3.91 (primary hit at the image centre)") when no --focus-distance was given.
// Throws InputError where the ray misses, that centre lies behind the camera and no
// --focus-distance was given.
Camera with_lens(Camera camera, const Scene& scene, const CommonOptions& options, std::string* focus_note = nullptr);

bool parse_method(const std::string& s, Method* m);  // a registered method's --method word
const char* method_word(Method m);                   // the inverse
const char* sampler_word(Sampler s);                 // sobol, independent
const char* rf_mode_word(uint32_t mode);             // copy, mis

// The --help lines of the shared tuning options, the same in both commands.
#define RFPT_SAMPLER_OPTION_USAGE \
         "  --sampler sobol|independent  pixel jitter and primary light sample: Owen-scrambled Sobol points\n" \
         "                       per pixel (default), or i.i.d. (the variance layer is then unbiased)\n"

// --method and every method's options, from the registry (engine/methods/).
std::string method_usage();

#define RFPT_DEVICE_OPTIONS_USAGE \
         "  --validate           enable Vulkan validation layers; any message makes the exit code 3\n" \
         "  --device N|NAME      pick a Vulkan device by index or name substring\n"

}  // namespace rfpt
