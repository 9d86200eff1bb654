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
};

// Where the two commands differ in the shared options.
struct CommonRules {
  const char* command = "render";  // names the command in the SCENE message
  uint32_t width = 512, height = 512;  // --size default
  // render: --rf-* and --atrous-* without their --method are usage errors (they would do nothing).
  // The viewer switches methods at run time (M, 1 2 3, path events), so it keeps them for then.
  bool tuning_needs_method = true;
};

// Adds the shared option names to a command's own.
void add_common_options(std::set<std::string>* value_options, std::set<std::string>* flags);
// Throws InputError naming the option on bad input.
CommonOptions parse_common_options(const Args& args, const CommonRules& rules);

bool parse_method(const std::string& s, Method* m);  // pt, rf, atrous
const char* method_word(Method m);                   // the inverse
const char* sampler_word(Sampler s);                 // sobol, independent
const char* rf_mode_word(uint32_t mode);             // copy, mis

// The --help lines of the shared tuning options, the same in both commands.
#define RFPT_SAMPLER_OPTION_USAGE \
         "  --sampler sobol|independent  pixel jitter and primary light sample: Owen-scrambled Sobol points\n" \
         "                       per pixel (default), or i.i.d. (the variance layer is then unbiased)\n"

#define RFPT_TUNING_OPTIONS_USAGE \
         "  --rf-threshold T     rf: relative standard error wanted of the accumulated pixel (default 0.005)\n" \
         "  --rf-max-window W    rf: cap of the kernel window half-size in pixels (default 8)\n" \
         "  --rf-mode copy|mis   rf: reuse neighbours' samples as they are (copy, default) or combine\n" \
         "                       them by the balance heuristic over the gathered pdfs (mis)\n" \
         "  --rf-roughness R     rf: non-Lambertian surfaces smoother than R pass through unfiltered (default 0.1)\n" \
         "  --rf-taps N          rf: at most N taps per pixel and frame, the nearest whole rings of pixels\n" \
         "                       (1..49, default 49; such disks hold 1, 5, 9, 13, 21, 25, 29, 37, 45 or 49 pixels)\n" \
         "  --rf-direct          rf: also filter the direct light of the primary hit's light sample\n" \
         "                       (default: indirect light only; copy mode only)\n" \
         "  --atrous-iterations N, --atrous-phi-color S, --atrous-phi-normal E, --atrous-phi-depth D\n" \
         "                       atrous: iterations (default 5), luminance stop in std devs (4), normal\n" \
         "                       exponent (128), relative depth stop per pixel of spacing (0.05)\n"

#define RFPT_DEVICE_OPTIONS_USAGE \
         "  --validate           enable Vulkan validation layers; any message makes the exit code 3\n" \
         "  --device N|NAME      pick a Vulkan device by index or name substring\n"

}  // namespace rfpt
