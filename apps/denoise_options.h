#pragma once
// --denoise and its options, shared by `rfpt render` and `rfpt view`, and where the front ends
// look for Intel Open Image Denoise (engine/denoise/oidn.h loads it).
#include <memory>
#include <set>
#include <string>

#include "apps/args.h"
#include "denoise/oidn.h"

namespace rfpt {

struct DenoiseChoice {
  bool oidn = false;  // --denoise oidn
  DenoiseOptions options;
};

void add_denoise_options(std::set<std::string>* value_options);
// `default_quality`: render's is high, the viewer's fast. `options_need_denoise`: the quality and
// aux options without --denoise oidn are usage errors (render); the viewer toggles it at run time.
DenoiseChoice parse_denoise_options(const Args& args, DenoiseQuality default_quality, bool options_need_denoise);

// The library: $RFPT_OIDN_LIBRARY (a file, or a directory holding libOpenImageDenoise.so.2) and
// nothing else where it is set and not empty; otherwise the copy in the pyoidn wheel of the python3 on PATH,
// then the system's dlopen search. Throws InputError, one line saying how to install it, where
// none loads.
std::shared_ptr<const OidnLibrary> load_oidn();

#define RFPT_DENOISE_OPTIONS_USAGE(default_quality) \
         "  --denoise none|oidn  finish the image with Intel Open Image Denoise (the RT filter, hdr, with the\n" \
         "                       albedo and normal AOVs; its CPU device, or a GPU device where OIDN has one);\n" \
         "                       loaded at run time, see docs/denoising.md (default none)\n" \
         "  --denoise-quality fast|balanced|high  OIDN's quality (default " default_quality ")\n" \
         "  --denoise-aux noisy|clean|none  the albedo and normal as OIDN sees them: noisy (default; OIDN\n" \
         "                       prefilters them), clean (cleanAux: used as they are), none (colour only)\n"

}  // namespace rfpt
