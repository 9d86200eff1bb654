// rfpt_bench: a benchmark, not a test. Renders builtin:cornell (default 512x512, 64 spp) with the
// bare ray-query loop baseline, the path tracer and radiance filtering, and prints ms per pass,
// samples/s and
// rays/s. --backend auto|query|pipeline picks how rays are traced (the bare loop is a ray-query
// shader: it runs with the query backend only).
// Usage: rfpt_bench [--size WxH] [--spp N] [--scene SCENE] [--backend auto|query|pipeline]
#include <chrono>
#include <cstdio>

#include "apps/args.h"
#include "apps/backend_option.h"
#include "render/renderer.h"
#include "scene/scene.h"
#include "vk/context.h"

using namespace rfpt;

static void run(const vk::Context& ctx, const Scene& scene, RenderSettings s, uint32_t spp, const char* label) {
  Renderer r(ctx, scene, s);
  r.render(1);  // warm-up: pipeline compilation and first-touch costs stay out of the numbers
  r.reset();
  auto t0 = std::chrono::steady_clock::now();
  for (uint32_t done = 0; done < spp;) {
    uint32_t n = std::min<uint32_t>(8, spp - done);
    r.render(n);
    done += n;
  }
  double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const RenderStats& st = r.stats();
  double samples = double(st.frames) * s.width * s.height;
  double gpu_ms = 0;
  for (auto& [pass, ms] : st.gpu_ms) gpu_ms += ms;
  std::printf("%-16s %ux%u %4u spp  wall %7.2f s  ", label, s.width, s.height, st.frames, wall);
  for (auto& [pass, ms] : st.gpu_ms) std::printf("%s %.1f ms/frame  ", pass.c_str(), ms / st.frames);
  std::printf("%.3g samples/s  %.3g rays/s (%.3g rays/s GPU time)  %.2f rays/sample\n", samples / wall, st.rays / wall,
              gpu_ms > 0 ? st.rays / (gpu_ms * 1e-3) : 0.0, double(st.rays) / samples);
}

int main(int argc, char** argv) {
  try {
    Args args(argc, argv, 1, {"size", "spp", "scene", "backend"}, {});
    RenderSettings s;
    s.backend = parse_backend(args);
    if (args.has("size")) parse_size(args.get("size"), &s.width, &s.height);
    uint32_t spp = (uint32_t)args.count("spp", 64, 1, 1u << 20);
    Scene scene = load_scene(args.get("scene", "builtin:cornell"));
    vk::ContextOptions co;
    co.backend = s.backend;
    vk::Context ctx(co);
    s.backend = vk::resolve_backend(ctx, s.backend);
    std::printf("device: %s (%s), %s backend, scene %s, %zu triangles\n", ctx.device_name().c_str(), ctx.driver_name().c_str(),
                vk::backend_name(s.backend), args.get("scene", "builtin:cornell").c_str(), scene.triangle_count());
    if (s.backend == vk::TraceBackend::Query) {
      RenderSettings bare = s;
      bare.trace_shader = "bench_bare_rays";
      run(ctx, scene, bare, spp, "bare ray loop");
    }
    run(ctx, scene, s, spp, "path tracer");
    RenderSettings rf = s;
    rf.method = Method::RadianceFiltering;
    run(ctx, scene, rf, spp, "radiance filter");
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rfpt_bench: %s\n", e.what());
    return 2;
  }
}
