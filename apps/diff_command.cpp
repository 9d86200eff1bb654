// rfpt diff A.exr B.exr: the CI image-diff metric for two images (B is the reference).
#include <cstdio>

#include "apps/args.h"
#include "apps/commands.h"
#include "io/image_io.h"
#include "io/metrics.h"

namespace rfpt {

const char* diff_usage() {
  return "usage: rfpt diff A.exr B.exr [--metric relmse|mse|smape] [--out DIFF.exr] [--threshold T]\n"
         "\n"
         "Compares A against the reference B (RGB of the main layer) and prints every metric; the\n"
         "chosen --metric (default relmse) is printed last on its own line as NAME=VALUE.\n"
         "  --out DIFF.exr   write |A - B| per pixel\n"
         "  --threshold T    exit 1 when the chosen metric exceeds T\n"
         "exit codes: 0 success (or within threshold), 1 above threshold, 2 bad input or usage\n";
}

int diff_command(int argc, char** argv) {
  try {
    Args args(argc, argv, 2, {"metric", "out", "threshold"}, {"help"});
    if (args.flag("help")) {
      std::fputs(diff_usage(), stdout);
      return kExitOk;
    }
    if (args.positional().size() != 2) throw InputError("diff needs two EXR files (see rfpt diff --help)");
    std::string metric = args.get("metric", "relmse");
    RgbImage a = read_exr(args.positional()[0]);
    RgbImage b = read_exr(args.positional()[1]);
    if (a.width != b.width || a.height != b.height)
      throw InputError(args.positional()[0] + ": size " + std::to_string(a.width) + "x" + std::to_string(a.height) +
                       " differs from " + args.positional()[1] + " (" + std::to_string(b.width) + "x" + std::to_string(b.height) + ")");
    ImageMetrics m = compare_images(a.rgb, b.rgb);
    double value = metric_value(m, metric);
    std::printf("mse=%.9g relmse=%.9g smape=%.9g nonfinite=%zu\n%s=%.9g\n", m.mse, m.relmse, m.smape, m.nonfinite, metric.c_str(), value);
    if (args.has("out")) {
      std::vector<float> d = difference_image(a.rgb, b.rgb);
      write_exr(args.get("out"), a.width, a.height, {{"", {"R", "G", "B"}, d.data()}});
    }
    if (args.has("threshold") && !(value <= args.number("threshold", 0.0))) return 1;
    return kExitOk;
  } catch (const InputError& e) {
    std::fprintf(stderr, "rfpt: error: %s\n", e.what());
    return kExitBadInput;
  }
}

}  // namespace rfpt
