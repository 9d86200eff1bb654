// rfpt_bench_passes: a benchmark, not a test. The GPU time of each pass of one radiance-filtering
// frame, measured on a fixed state so that runs of different builds compare: it renders --frames
// frames, then re-runs the last one --reps times, each in its own submit, and prints every pass's
// minimum and median milliseconds and the filter pass's share of the trace pass. Minima are what
// to compare on a busy host (lavapipe's timestamps are wall time); until t = 64 frames the
// default kernel bound keeps every pixel at its full tap budget, so --frames below that times the
// heaviest filter frames.
// Usage: rfpt_bench_passes [--scene S] [--size WxH] [--frames N] [--reps N] [--rf-taps N]
#include <algorithm>
#include <cstdio>

#include "apps/args.h"
#include "render/renderer.h"
#include "scene/scene.h"
#include "vk/context.h"

using namespace rfpt;

int main(int argc, char** argv) {
  try {
    Args args(argc, argv, 1, {"scene", "size", "frames", "reps", "rf-taps"}, {});
    RenderSettings s;
    s.method = Method::RadianceFiltering;
    if (args.has("size")) parse_size(args.get("size"), &s.width, &s.height);
    uint32_t frames = (uint32_t)args.count("frames", 8, 1, 1u << 16);
    uint32_t reps = (uint32_t)args.count("reps", 15, 1, 1000);
    s.rf.max_taps = (uint32_t)args.count("rf-taps", s.rf.max_taps, 1, RFPT_RF_MAX_TAPS);
    std::string scene_name = args.get("scene", "builtin:cornell");
    Scene scene = load_scene(scene_name);
    vk::Context ctx(vk::ContextOptions{});
    Renderer r(ctx, scene, s);
    r.render(frames);
    auto ms = r.time_passes(reps);
    std::printf("device: %s, scene %s, %ux%u, frame %u, %u taps, %u reps\n", ctx.device_name().c_str(), scene_name.c_str(),
                s.width, s.height, frames, s.rf.max_taps, reps);
    auto stat = [](std::vector<double> v, double q) {
      std::sort(v.begin(), v.end());
      return v[size_t(q * double(v.size() - 1) + 0.5)];
    };
    for (auto& [pass, v] : ms) std::printf("%-12s min %8.2f ms  median %8.2f ms\n", pass.c_str(), stat(v, 0), stat(v, 0.5));
    if (ms.count("filter") && ms.count("path_trace")) {
      std::vector<double> share;
      for (size_t i = 0; i < ms["filter"].size(); ++i) share.push_back(ms["filter"][i] / ms["path_trace"][i]);
      std::printf("filter / trace: %.1f %% (of the minima), %.1f %% (median of the runs' ratios)\n",
                  100.0 * stat(ms["filter"], 0) / stat(ms["path_trace"], 0), 100.0 * stat(share, 0.5));
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rfpt_bench_passes: %s\n", e.what());
    return 2;
  }
}
