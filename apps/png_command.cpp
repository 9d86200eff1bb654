// rfpt png IN.exr --out OUT.png: the PNG that `rfpt render --png` writes for an image, from its
// EXR: the same tone mapping of the main RGB layer, so an image assembled from tiles (the farm's
// --tiles) gets the PNG of the untiled render.
#include <cstdio>

#include "apps/args.h"
#include "apps/commands.h"
#include "io/image_io.h"

namespace rfpt {

const char* png_usage() {
  return "usage: rfpt png IN.exr --out OUT.png [--exposure E]\n"
         "\n"
         "Writes the tone-mapped PNG of IN.exr's main RGB layer (exposure E, default 1, then the filmic\n"
         "curve and sRGB), atomically, as `rfpt render --png` does for the image it renders.\n"
         "exit codes: 0 success, 2 bad input or usage\n";
}

int png_command(int argc, char** argv) {
  try {
    Args args(argc, argv, 2, {"out", "exposure"}, {"help"});
    if (args.flag("help")) {
      std::fputs(png_usage(), stdout);
      return kExitOk;
    }
    if (args.positional().size() != 1) throw InputError("png needs one EXR file (see rfpt png --help)");
    if (!args.has("out")) throw InputError("png needs --out FILE.png");
    const double exposure = args.number("exposure", 1.0);
    if (!(exposure > 0.0)) throw InputError("--exposure must be positive, got '" + args.get("exposure") + "'");
    RgbImage img = read_exr(args.positional()[0]);
    write_png(args.get("out"), img.width, img.height, img.rgb, float(exposure));
    return kExitOk;
  } catch (const InputError& e) {
    std::fprintf(stderr, "rfpt: error: %s\n", e.what());
    return kExitBadInput;
  }
}

}  // namespace rfpt
