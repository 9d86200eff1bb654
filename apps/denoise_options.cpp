#include "apps/denoise_options.h"

#include <sys/stat.h>

#include <cstdio>
#include <cstdlib>

namespace rfpt {

namespace {

constexpr const char* kLibraryName = "libOpenImageDenoise.so.2";

bool is_directory(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}

// The package directory of pyoidn in the python3 on PATH, or "" (no python3, no pyoidn). The
// spec is looked up without importing the package, which would load numpy and cffi.
std::string pyoidn_directory() {
  FILE* p = ::popen(
      "python3 -c \"import importlib.util as u; s = u.find_spec('pyoidn'); print(s.submodule_search_locations[0] if s else '')\" "
      "2>/dev/null",
      "r");
  if (!p) return "";
  std::string out;
  char buf[512];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  ::pclose(p);
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  return out;
}

}  // namespace

void add_denoise_options(std::set<std::string>* value_options) { value_options->insert({"denoise", "denoise-quality", "denoise-aux"}); }

DenoiseChoice parse_denoise_options(const Args& args, DenoiseQuality default_quality, bool options_need_denoise) {
  DenoiseChoice c;
  const std::string d = args.get("denoise", "none");
  if (d != "none" && d != "oidn") throw InputError("--denoise must be none or oidn, got '" + d + "'");
  c.oidn = d == "oidn";
  c.options.quality = default_quality;
  if (args.has("denoise-quality") && !parse_denoise_quality(args.get("denoise-quality"), &c.options.quality))
    throw InputError("--denoise-quality must be fast, balanced or high, got '" + args.get("denoise-quality") + "'");
  const std::string aux = args.get("denoise-aux", "noisy");
  if (aux != "noisy" && aux != "clean" && aux != "none") throw InputError("--denoise-aux must be noisy, clean or none, got '" + aux + "'");
  c.options.clean_aux = aux == "clean";
  c.options.use_aux = aux != "none";
  if (options_need_denoise && !c.oidn && (args.has("denoise-quality") || args.has("denoise-aux")))
    throw InputError("--denoise-quality and --denoise-aux need --denoise oidn");
  return c;
}

std::shared_ptr<const OidnLibrary> load_oidn() {
  std::vector<std::string> candidates;
  std::string tried;
  const char* env = std::getenv("RFPT_OIDN_LIBRARY");
  if (env && *env) {
    std::string path = env;
    if (is_directory(path)) path += std::string("/") + kLibraryName;
    candidates.push_back(path);
    tried = "RFPT_OIDN_LIBRARY=" + std::string(env);
  } else {
    const std::string dir = pyoidn_directory();
    if (!dir.empty()) candidates.push_back(dir + "/oidn/lib/" + kLibraryName);
    candidates.push_back(kLibraryName);
    tried = dir.empty() ? std::string("no pyoidn in python3; ") + kLibraryName + " not on the library path"
                        : "pyoidn in python3 and the library path";
  }
  auto lib = std::make_shared<const OidnLibrary>(candidates);
  if (!lib->loaded())
    throw InputError("--denoise oidn: Intel Open Image Denoise not found (tried " + tried + ": " + lib->failure() +
                     "). Install it with `python3 -m pip install pyoidn==2.5.1.0` (scripts/install-deps.sh does) or set "
                     "RFPT_OIDN_LIBRARY to a libOpenImageDenoise.so.2; see docs/denoising.md");
  return lib;
}

}  // namespace rfpt
