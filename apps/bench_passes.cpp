// rfpt_bench_passes: a benchmark, not a test. The GPU time of each pass of one radiance-filtering
// frame, measured on a fixed state so that runs of different builds compare: it renders --frames
// frames, then re-runs the last one --reps times, each in its own submit, and prints every pass's
// minimum and median milliseconds and the filter pass's share of the trace pass. Minima are what
// to compare on a busy host (lavapipe's timestamps are wall time); until t = 64 frames the
// default kernel bound keeps every pixel at its full tap budget, so --frames below that times the
// heaviest filter frames.
// --all-features also times the trace shader compiled for every feature (RFPT_FEATURES_ALL)
// instead of only those the scene uses, to show what the specialisation saves.
// --backend auto|query|pipeline picks how the trace pass traces; --backend both times the
// ray-query and the ray-tracing-pipeline backends in interleaved rounds.
// Usage: rfpt_bench_passes [--scene S] [--size WxH] [--frames N] [--reps N] [--rf-taps N] [--method rf|pt] [--all-features]
//                          [--backend auto|query|pipeline|both]
#include <algorithm>
#include <cstdio>
#include <map>
#include <utility>

#include "apps/args.h"
#include "apps/backend_option.h"
#include "apps/scene_options.h"
#include "render/renderer.h"
#include "scene/scene.h"
#include "vk/context.h"

using namespace rfpt;

int main(int argc, char** argv) {
  try {
    Args args(argc, argv, 1, {"scene", "size", "frames", "reps", "rf-taps", "method", "backend"}, {"all-features"});
    RenderSettings s;
    std::string method = args.get("method", "rf");
    if (method != "rf" && method != "pt") throw InputError("--method must be rf or pt");
    s.method = method == "rf" ? Method::RadianceFiltering : Method::PathTracing;
    if (args.has("size")) parse_size(args.get("size"), &s.width, &s.height);
    uint32_t frames = (uint32_t)args.count("frames", 8, 1, 1u << 16);
    uint32_t reps = (uint32_t)args.count("reps", 15, 1, 1000);
    s.rf.max_taps = (uint32_t)args.count("rf-taps", s.rf.max_taps, 1, RFPT_RF_MAX_TAPS);
    std::string scene_name = args.get("scene", "builtin:cornell");
    LoadOptions load;
    load.bvh = bvh_prep_from_environment();
    Scene scene = load_scene(scene_name, load);
    bool both = args.get("backend") == "both";
    vk::ContextOptions co;
    co.backend = both ? vk::TraceBackend::Auto : parse_backend(args);
    vk::Context ctx(co);
    std::vector<vk::TraceBackend> backends;
    if (both) backends = {vk::TraceBackend::Query, vk::TraceBackend::Pipeline};
    else backends = {vk::resolve_backend(ctx, co.backend)};
    for (vk::TraceBackend b : backends) vk::resolve_backend(ctx, b);  // a backend the device lacks fails here
    auto stat = [](std::vector<double> v, double q) {
      std::sort(v.begin(), v.end());
      return v[size_t(q * double(v.size() - 1) + 0.5)];
    };
    std::printf("device: %s, scene %s, %s, %ux%u, frame %u, %u taps, %u reps, scene features 0x%x\n", ctx.device_name().c_str(),
                scene_name.c_str(), method.c_str(), s.width, s.height, frames, s.rf.max_taps, reps, scene.features());
    std::vector<std::pair<vk::TraceBackend, uint32_t>> variants;
    for (vk::TraceBackend b : backends) {
      variants.push_back({b, 0u});
      if (args.flag("all-features")) variants.push_back({b, RFPT_FEATURES_ALL});
    }
    // Interleaved rounds: a change in the host's load hits every variant alike.
    std::map<std::pair<vk::TraceBackend, uint32_t>, std::map<std::string, std::vector<double>>> all;
    for (uint32_t round = 0; round < 3; ++round)
      for (auto variant : variants) {
        s.backend = variant.first;
        BenchHooks hooks;
        hooks.shader_features = variant.second;
        std::unique_ptr<Renderer> renderer = make_renderer(ctx, scene, s, hooks);
        Renderer& r = *renderer;
        r.render(frames);
        for (auto& [pass, v] : r.time_passes((reps + 2) / 3)) all[variant][pass].insert(all[variant][pass].end(), v.begin(), v.end());
      }
    for (auto variant : variants) {
      auto& ms = all[variant];
      std::printf("%s backend, %s:\n", vk::backend_name(variant.first),
                  variant.second ? "shader compiled for every feature" : "shader specialised to the scene");
      for (auto& [pass, v] : ms) std::printf("  %-12s min %8.2f ms  median %8.2f ms\n", pass.c_str(), stat(v, 0), stat(v, 0.5));
      if (ms.count("filter") && ms.count("path_trace")) {
        std::vector<double> share;
        for (size_t i = 0; i < ms["filter"].size(); ++i) share.push_back(ms["filter"][i] / ms["path_trace"][i]);
        std::printf("  filter / trace: %.1f %% (of the minima), %.1f %% (median of the runs' ratios)\n",
                    100.0 * stat(ms["filter"], 0) / stat(ms["path_trace"], 0), 100.0 * stat(share, 0.5));
      }
    }
    for (vk::TraceBackend b : backends)
      if (args.flag("all-features"))
        std::printf("%s backend: path_trace, every feature / specialised: %.3f (minima)\n", vk::backend_name(b),
                    stat(all[{b, RFPT_FEATURES_ALL}]["path_trace"], 0) / stat(all[{b, 0u}]["path_trace"], 0));
    if (both)
      std::printf("path_trace, pipeline / query: %.3f (minima), %.3f (medians)\n",
                  stat(all[{vk::TraceBackend::Pipeline, 0u}]["path_trace"], 0) / stat(all[{vk::TraceBackend::Query, 0u}]["path_trace"], 0),
                  stat(all[{vk::TraceBackend::Pipeline, 0u}]["path_trace"], 0.5) / stat(all[{vk::TraceBackend::Query, 0u}]["path_trace"], 0.5));
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rfpt_bench_passes: %s\n", e.what());
    return 2;
  }
}
