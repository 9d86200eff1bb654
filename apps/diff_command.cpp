// rfpt diff A.exr B.exr: the CI image-diff metrics for two images (B is the reference). The
// numbers come from io/metrics.cpp, the code the golden-image tests and `rfpt compare` use.
#include <cstdio>

#include "apps/args.h"
#include "apps/commands.h"
#include "io/image_io.h"
#include "io/metrics.h"

namespace rfpt {

const char* diff_usage() {
  return "usage: rfpt diff A.exr B.exr [--metric relmse|mse|smape|flip] [--out DIFF.exr] [--flip-map MAP.exr] [--threshold T]\n"
         "\n"
         "Compares A against the reference B (RGB of the main layer) and prints every metric; the\n"
         "chosen --metric (default relmse) is printed last on its own line as NAME=VALUE.\n"
         "  relmse  mean (a - b)^2 / (b^2 + 0.01) over the values   mse    mean (a - b)^2\n"
         "  smape   mean |a - b| / (|a| + |b|), 0 where both are 0   flip   mean HDR-FLIP (NVIDIA's perceptual\n"
         "          metric; port of flip-evaluator 1.7 with its defaults: 67 pixels/degree, ACES, automatic exposures)\n"
         "NaN/Inf values are skipped and counted (nonfinite=); FLIP leaves their pixels out of its mean.\n"
         "  --out DIFF.exr      write |A - B| per pixel\n"
         "  --flip-map MAP.exr  write the per-pixel FLIP error (channel Y, in [0, 1])\n"
         "  --threshold T       exit 1 when the chosen metric exceeds T\n"
         "exit codes: 0 success (or within threshold), 1 above threshold, 2 bad input or usage\n";
}

int diff_command(int argc, char** argv) {
  try {
    Args args(argc, argv, 2, {"metric", "out", "threshold", "flip-map"}, {"help"});
    if (args.flag("help")) {
      std::fputs(diff_usage(), stdout);
      return kExitOk;
    }
    if (args.positional().size() != 2) throw InputError("diff needs two EXR files (see rfpt diff --help)");
    std::string metric = args.get("metric", "relmse");
    if (!known_metric(metric)) throw InputError("unknown metric '" + metric + "' (have: " + metric_names() + ")");
    double threshold = args.number("threshold", 0.0);
    RgbImage a = read_exr(args.positional()[0]);
    RgbImage b = read_exr(args.positional()[1]);
    if (a.width != b.width || a.height != b.height)
      throw InputError(args.positional()[0] + ": size " + std::to_string(a.width) + "x" + std::to_string(a.height) +
                       " differs from " + args.positional()[1] + " (" + std::to_string(b.width) + "x" + std::to_string(b.height) + ")");
    std::vector<float> flip_map;
    ImageMetrics m = compare_images(a.rgb, b.rgb, a.width, a.height, &flip_map);
    double value = metric_value(m, metric);
    std::printf("mse=%.9g relmse=%.9g smape=%.9g flip=%.9g nonfinite=%zu\n%s=%.9g\n", m.mse, m.relmse, m.smape, m.flip, m.nonfinite,
                metric.c_str(), value);
    if (args.has("out")) {
      std::vector<float> d = difference_image(a.rgb, b.rgb);
      write_exr(args.get("out"), a.width, a.height, {{"", {"R", "G", "B"}, d.data()}});
    }
    if (args.has("flip-map")) write_exr(args.get("flip-map"), a.width, a.height, {{"", {"Y"}, flip_map.data()}});
    if (args.has("threshold") && !(value <= threshold)) return 1;
    return kExitOk;
  } catch (const InputError& e) {
    std::fprintf(stderr, "rfpt: error: %s\n", e.what());
    return kExitBadInput;
  }
}

}  // namespace rfpt
