#include "apps/render_options.h"

#include <cmath>

#include "apps/backend_option.h"
#include "apps/scene_options.h"

namespace rfpt {

void add_common_options(std::set<std::string>* value_options, std::set<std::string>* flags) {
  const std::set<std::string>& scene = scene_value_options();
  value_options->insert(scene.begin(), scene.end());
  value_options->insert({"size", "seed", "sampler", "method", "rf-threshold", "rf-max-window", "rf-mode", "rf-roughness", "rf-taps",
                         "atrous-iterations", "atrous-phi-color", "atrous-phi-normal", "atrous-phi-depth", "exposure", "device",
                         "backend"});
  flags->insert({"quiet", "validate", "help", "rf-direct"});
}

bool parse_method(const std::string& s, Method* m) {
  if (s == "pt") *m = Method::PathTracing;
  else if (s == "rf") *m = Method::RadianceFiltering;
  else if (s == "atrous") *m = Method::Atrous;
  else return false;
  return true;
}

const char* method_word(Method m) {
  switch (m) {
    case Method::RadianceFiltering: return "rf";
    case Method::Atrous: return "atrous";
    default: return "pt";
  }
}

const char* sampler_word(Sampler s) { return s == Sampler::Sobol ? "sobol" : "independent"; }
const char* rf_mode_word(uint32_t mode) { return mode == RFPT_RF_MODE_MIS ? "mis" : "copy"; }

namespace {

void parse_rf(const Args& args, RfSettings& rf) {
  rf.threshold = (float)args.number("rf-threshold", rf.threshold);
  if (!(rf.threshold > 0.0f)) throw InputError("--rf-threshold must be positive, got '" + args.get("rf-threshold") + "'");
  rf.max_window = (float)args.number("rf-max-window", rf.max_window);
  if (!(rf.max_window >= 1.0f) || rf.max_window > 64.0f || rf.max_window != std::floor(rf.max_window))
    throw InputError("--rf-max-window must be an integer in [1, 64], got '" + args.get("rf-max-window") + "'");
  std::string mode = args.get("rf-mode", "copy");
  if (mode != "copy" && mode != "mis") throw InputError("--rf-mode must be copy or mis, got '" + mode + "'");
  rf.mode = mode == "mis" ? RFPT_RF_MODE_MIS : RFPT_RF_MODE_COPY;
  rf.roughness_threshold = (float)args.number("rf-roughness", rf.roughness_threshold);
  if (!(rf.roughness_threshold >= 0.0f) || rf.roughness_threshold > 1.0f) throw InputError("--rf-roughness must be in [0, 1]");
  rf.max_taps = (uint32_t)args.count("rf-taps", rf.max_taps, 1, RFPT_RF_MAX_TAPS);
  rf.filter_direct = args.flag("rf-direct");
  if (rf.filter_direct && rf.mode != RFPT_RF_MODE_COPY) throw InputError("--rf-direct needs --rf-mode copy");
}

void parse_atrous(const Args& args, AtrousSettings& a) {
  a.iterations = (uint32_t)args.count("atrous-iterations", a.iterations, 1, 8);
  a.phi_color = (float)args.number("atrous-phi-color", a.phi_color);
  a.phi_normal = (float)args.number("atrous-phi-normal", a.phi_normal);
  a.phi_depth = (float)args.number("atrous-phi-depth", a.phi_depth);
  if (!(a.phi_color > 0.0f) || !(a.phi_normal >= 0.0f) || !(a.phi_depth > 0.0f)) throw InputError("--atrous-phi-* must be positive");
}

}  // namespace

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
  if (!parse_method(method, &s.method)) throw InputError("--method must be pt, rf or atrous, got '" + method + "'");
  parse_rf(args, s.rf);
  parse_atrous(args, s.atrous);
  if (rules.tuning_needs_method) {
    if (s.method != Method::Atrous && (args.has("atrous-iterations") || args.has("atrous-phi-color") || args.has("atrous-phi-normal") ||
                                       args.has("atrous-phi-depth")))
      throw InputError("--atrous-* options need --method atrous");
    if (s.method != Method::RadianceFiltering && (args.has("rf-threshold") || args.has("rf-max-window") || args.has("rf-mode") ||
                                                  args.has("rf-roughness") || args.has("rf-taps") || args.flag("rf-direct")))
      throw InputError("--rf-* options need --method rf");
  }
  o.exposure = (float)args.number("exposure", 1.0);
  if (!(o.exposure > 0.0f)) throw InputError("--exposure must be positive");
  s.backend = parse_backend(args);
  o.quiet = args.flag("quiet");
  o.validate = args.flag("validate");
  o.device = args.get("device");
  o.load = scene_load_options(args);
  return o;
}

}  // namespace rfpt
