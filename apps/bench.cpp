// rfpt_bench: a benchmark, not a test.
//
// Single scene (the default): renders SCENE (builtin:cornell, 512x512, 64 spp) with the bare
// ray-query loop baseline, the path tracer and radiance filtering, and prints ms per pass,
// samples/s and rays/s.
//   rfpt_bench [--size WxH] [--spp N] [--scene SCENE] [--prep LEVERS] [--backend auto|query|pipeline] [--validate]
// --backend picks how rays are traced; the bare loop is a ray-query shader, so it runs with the
// query backend only.
//
// Scene-complexity suite: the same bare loop and path tracer over the suite's scenes
// (builtin:cornell, then DIR/NAME.gltf for cad, instances, interior, engine, sponza, written by
// tools/make_bench_scenes.py; a scene whose file is absent is reported as such and skipped), at
// 256x256 and 16 spp unless told otherwise, printing per scene the bare loop's and PT's rays/s (GPU
// time), PT/bare, and the BLAS/TLAS build times and sizes before and after compaction. A second
// baseline, the bare loop with a shadow ray per hit toward the scene's emitters (PT's kinds of
// rays without its shading), gives PT/bare+shadow: the shading's cost apart from the ray mix.
//   rfpt_bench --suite DIR [--scenes a,b] [--configs "off;on;nosplit"] [--rounds N] [--size WxH] [--spp N]
//              [--backend B] [--rf] [--shaders path_trace,VARIANT] [--validate]
// --validate runs with the Vulkan validation layers and exits 4 if they say anything.
// --rf also times radiance filtering (ms per frame, trace and filter) per scene.
// --shaders times PT with each named trace shader (any .comp built into the binary, e.g. a local
// variant of path_trace.comp under test) in the same interleaved rounds, one row per shader.
// DIR defaults to $RFPT_BENCH_SCENES. --configs lists lever sets (RFPT_BVH_PREP syntax, see
// engine/scene/bvh_prep.h: on, off, or e.g. "nosplit,nocompact"; without --configs, the one set
// RFPT_BVH_PREP gives, else "on"; --prep likewise for one scene; benchmark-only items: "flatall"
// bakes every instance, "flatN" meshes whose copies have <= N triangles, "boxR" / "edgeF" /
// "growG" set split_min_box_ratio / split_edge_fraction / split_max_growth) measured in interleaved rounds, so a change of the host's load hits all alike; the
// summary gives each configuration's minimum and median over the rounds. Within a round the
// bare loop, bare+shadow, PT (and RF) render one frame each in turn, and a second table gives
// PT/bare from those frame pairs with a jackknife standard error.
#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <sstream>

#include "apps/args.h"
#include "apps/backend_option.h"
#include "apps/scene_options.h"
#include "render/render_job.h"
#include "render/renderer.h"
#include "scene/bvh_prep.h"
#include "scene/scene.h"
#include "util/errors.h"
#include "vk/context.h"
#include "vk/shader_registry.h"

using namespace rfpt;

struct RunResult {
  double wall_s = 0, rays_per_s_gpu = 0, rays_per_s_wall = 0, rays_per_sample = 0, gpu_ms_per_frame = 0;
  AccelBuildStats build;
};

static double gpu_ms_total(const RenderStats& st) {
  double ms = 0;
  for (auto& [pass, v] : st.gpu_ms) ms += v;
  return ms;
}

// What a renderer's frames so far measured, over `wall` seconds of rendering.
static RunResult result_of(const Renderer& r, const RenderSettings& s, double wall) {
  const RenderStats& st = r.stats();
  double samples = double(st.frames) * s.width * s.height;
  double gpu_ms = gpu_ms_total(st);
  RunResult res;
  res.wall_s = wall;
  res.rays_per_s_gpu = gpu_ms > 0 ? st.rays / (gpu_ms * 1e-3) : 0.0;
  res.rays_per_s_wall = wall > 0 ? st.rays / wall : 0.0;
  res.rays_per_sample = double(st.rays) / samples;
  res.gpu_ms_per_frame = st.frames ? gpu_ms / st.frames : 0.0;
  res.build = r.gpu_scene().build_stats();
  return res;
}

static RunResult run(RenderSession& session, RenderSettings s, uint32_t spp, const char* label, bool print, const BenchHooks& hooks = {}) {
  std::unique_ptr<Renderer> renderer = session.make_renderer(s, hooks);
  Renderer& r = *renderer;
  r.render(1);  // warm-up: pipeline compilation and first-touch costs stay out of the numbers
  r.reset();
  auto t0 = std::chrono::steady_clock::now();
  for (uint32_t done = 0; done < spp;) {
    uint32_t n = std::min<uint32_t>(8, spp - done);
    r.render(n);
    done += n;
  }
  RunResult res = result_of(r, s, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  const RenderStats& st = r.stats();
  double samples = double(st.frames) * s.width * s.height;
  double wall = res.wall_s;
  if (print) {
    std::printf("%-16s %ux%u %4u spp  wall %7.2f s  ", label, s.width, s.height, st.frames, wall);
    for (auto& [pass, ms] : st.gpu_ms) std::printf("%s %.1f ms/frame  ", pass.c_str(), ms / st.frames);
    std::printf("%.3g samples/s  %.3g rays/s (%.3g rays/s GPU time)  %.2f rays/sample\n", samples / wall, res.rays_per_s_wall,
                res.rays_per_s_gpu, res.rays_per_sample);
  }
  return res;
}

// The suite's renderers, one frame each in turn (the order rotated every frame), so that the
// shared VM's changes of speed, which move one binary's rays/s by +-10 % within a minute, fall on
// all of them alike: PT/bare is taken from the same seconds of machine time. Per frame it keeps
// each renderer's rays and GPU ms, for the ratio's spread.
struct FrameSeries {
  std::vector<double> rays, gpu_ms;  // per frame, per renderer
};
struct BenchConfig {
  RenderSettings settings;
  BenchHooks hooks;
};
static std::vector<RunResult> run_interleaved(const vk::Context& ctx, const Scene& scene, const std::vector<BenchConfig>& configs,
                                              uint32_t spp, std::vector<FrameSeries>* series) {
  std::vector<std::unique_ptr<Renderer>> rs;
  for (const BenchConfig& c : configs) {
    rs.push_back(make_renderer(ctx, scene, c.settings, c.hooks));
    rs.back()->render(1);  // warm-up: pipeline compilation and first-touch costs stay out of the numbers
    rs.back()->reset();
  }
  const size_t n = rs.size();
  series->assign(n, FrameSeries{});
  std::vector<double> wall(n, 0.0);
  for (uint32_t f = 0; f < spp; ++f)
    for (size_t j = 0; j < n; ++j) {
      size_t k = (j + f) % n;
      uint64_t rays0 = rs[k]->stats().rays;
      double ms0 = gpu_ms_total(rs[k]->stats());
      auto t0 = std::chrono::steady_clock::now();
      rs[k]->render(1);
      wall[k] += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      (*series)[k].rays.push_back(double(rs[k]->stats().rays - rays0));
      (*series)[k].gpu_ms.push_back(gpu_ms_total(rs[k]->stats()) - ms0);
    }
  std::vector<RunResult> out(n);
  for (size_t k = 0; k < n; ++k) out[k] = result_of(*rs[k], configs[k].settings, wall[k]);
  return out;
}

// A ratio of rays/s, num over den, from frame pairs (frame i of each, traced seconds apart): the
// ratio of the totals, and its standard error by the jackknife over the pairs.
struct RatioEstimate {
  double ratio = 0, stderr_ = 0;
  size_t pairs = 0;
};
static RatioEstimate rays_per_s_ratio(const std::vector<const FrameSeries*>& num, const std::vector<const FrameSeries*>& den) {
  std::vector<double> nr, nm, dr, dm;
  for (size_t s = 0; s < num.size(); ++s)
    for (size_t i = 0; i < num[s]->rays.size() && i < den[s]->rays.size(); ++i) {
      nr.push_back(num[s]->rays[i]);
      nm.push_back(num[s]->gpu_ms[i]);
      dr.push_back(den[s]->rays[i]);
      dm.push_back(den[s]->gpu_ms[i]);
    }
  RatioEstimate e;
  e.pairs = nr.size();
  if (e.pairs == 0) return e;
  double snr = 0, snm = 0, sdr = 0, sdm = 0;
  for (size_t i = 0; i < e.pairs; ++i) snr += nr[i], snm += nm[i], sdr += dr[i], sdm += dm[i];
  auto ratio = [](double a, double b, double c, double d) { return (b > 0 && c > 0 && d > 0) ? (a / b) / (c / d) : 0.0; };
  e.ratio = ratio(snr, snm, sdr, sdm);
  if (e.pairs < 2) return e;
  double mean = 0;
  std::vector<double> loo(e.pairs);
  for (size_t i = 0; i < e.pairs; ++i) {
    loo[i] = ratio(snr - nr[i], snm - nm[i], sdr - dr[i], sdm - dm[i]);
    mean += loo[i] / double(e.pairs);
  }
  double ss = 0;
  for (double v : loo) ss += (v - mean) * (v - mean);
  e.stderr_ = std::sqrt(double(e.pairs - 1) / double(e.pairs) * ss);
  return e;
}

static BvhPrepOptions parse_config(const std::string& text) {
  // "flatall" (bake every instance) and "flatN" (bake meshes whose copies have <= N triangles)
  // are benchmark-only spellings on top of RFPT_BVH_PREP's.
  std::string rest;
  uint32_t flat_limit = 0;
  bool has_flat = false;
  float box = -1, edge = -1, grow = -1;
  bool one_geom = false;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item == "flatall") {
      has_flat = true;
      flat_limit = 0xffffffffu;
    } else if (item.rfind("flat", 0) == 0 && item.size() > 4 && std::isdigit((unsigned char)item[4])) {
      has_flat = true;
      flat_limit = (uint32_t)std::stoul(item.substr(4));
    } else if (item == "onegeom") {
      one_geom = true;
    } else if (item.rfind("box", 0) == 0 && item.size() > 3) {
      box = std::stof(item.substr(3));
    } else if (item.rfind("edge", 0) == 0 && item.size() > 4) {
      edge = std::stof(item.substr(4));
    } else if (item.rfind("grow", 0) == 0 && item.size() > 4) {
      grow = std::stof(item.substr(4));
    } else {
      rest += (rest.empty() ? "" : ",") + item;
    }
  }
  BvhPrepOptions o = parse_bvh_prep(rest.empty() ? "on" : rest);
  if (has_flat) {
    o.flatten = true;
    o.flatten_max_triangles = flat_limit;
  }
  if (box >= 0) o.split_min_box_ratio = box;
  o.flatten_one_geometry = one_geom;
  if (edge >= 0) o.split_edge_fraction = edge;
  if (grow >= 0) o.split_max_growth = grow;
  return o;
}

static double mb(uint64_t b) { return double(b) / (1024.0 * 1024.0); }

static void print_build(const AccelBuildStats& b) {
  const BvhPrepStats& p = b.prep;
  std::printf("    geometry: %zu -> %zu triangles, %zu -> %zu TLAS instances (%zu baked), %zu edges split%s, prep %.0f ms\n", p.triangles_in,
              p.triangles_out, p.instances_in, p.instances_out, p.instances_flattened, p.edges_split,
              p.split_budget_hit ? " (budget reached)" : "", p.ms);
  std::printf("    BLAS x%zu: %.0f ms, %.2f MB -> %.2f MB compacted (scratch %.2f MB); TLAS: %.1f ms, %.1f KB -> %.1f KB; vertex+index %.2f MB\n",
              b.blas_count, b.blas_ms, mb(b.blas_bytes), mb(b.blas_compacted_bytes), mb(b.blas_scratch_bytes), b.tlas_ms, b.tlas_bytes / 1024.0,
              b.tlas_compacted_bytes / 1024.0, mb(b.geometry_bytes));
}

static int run_suite(const vk::Context& ctx, const Args& args, vk::TraceBackend backend) {
  std::string dir = args.get("suite", "");
  if (dir.empty() || dir == "env") {
    const char* e = std::getenv("RFPT_BENCH_SCENES");
    if (!e) throw InputError("--suite needs a directory (or RFPT_BENCH_SCENES): python3 tools/make_bench_scenes.py --out DIR writes it");
    dir = e;
  }
  RenderSettings s;
  s.backend = backend;
  s.width = s.height = 256;
  const bool bare_loop = backend == vk::TraceBackend::Query;  // a ray-query shader
  const bool with_rf = args.flag("rf");
  if (args.has("size")) parse_size(args.get("size"), &s.width, &s.height);
  uint32_t spp = (uint32_t)args.count("spp", 16, 1, 1u << 20);
  uint32_t rounds = (uint32_t)args.count("rounds", 1, 1, 100);
  std::vector<std::string> names = {"cornell", "cad", "instances", "interior", "engine", "sponza"};
  if (args.has("scenes")) {
    names.clear();
    std::stringstream ss(args.get("scenes"));
    std::string n;
    while (std::getline(ss, n, ',')) names.push_back(n);
  }
  std::vector<std::string> shaders;
  {
    std::stringstream ss(args.get("shaders", "path_trace"));
    std::string c;
    while (std::getline(ss, c, ',')) {
      find_shader(c);  // an unknown name fails before any scene loads
      shaders.push_back(c);
    }
  }
  std::vector<std::string> configs;
  {
    const char* env = std::getenv("RFPT_BVH_PREP");
    std::stringstream ss(args.get("configs", env ? env : "on"));
    std::string c;
    while (std::getline(ss, c, ';')) configs.push_back(c);
  }
  std::printf("device: %s (%s), %s backend; suite %s; %ux%u, %u spp, %u round(s); configs:", ctx.device_name().c_str(),
              ctx.driver_name().c_str(), vk::backend_name(backend), dir.c_str(), s.width, s.height, spp, rounds);
  for (auto& c : configs) std::printf(" [%s = %s]", c.c_str(), describe(parse_config(c)).c_str());
  if (shaders.size() > 1) {
    std::printf("; trace shaders:");
    for (auto& sh : shaders) std::printf(" %s", sh.c_str());
  }
  std::printf("\n");
  struct Row {
    std::vector<double> bare, bare_shadow, pt, pt_ms, rf_ms;
    std::vector<std::vector<FrameSeries>> series;  // per round: PT, bare, bare+shadow frame by frame
    AccelBuildStats build;
  };
  std::map<std::string, std::map<std::string, Row>> rows;
  std::vector<std::string> present;
  for (const std::string& name : names) {
    std::string file = name == "cornell" ? "builtin:cornell" : (std::filesystem::path(dir) / (name + ".gltf")).string();
    if (name != "cornell" && !std::filesystem::exists(file)) {
      std::printf("== %s: ABSENT (%s not found; python3 tools/make_bench_scenes.py --out %s%s writes it)\n", name.c_str(), file.c_str(),
                  dir.c_str(), name == "engine" || name == "sponza" ? " --assets ASSETS_DIR, with the external asset there," : "");
      continue;
    }
    Scene scene = load_scene(file);
    present.push_back(name);
    std::printf("== %s (%s): %zu triangles, %zu instances, %zu meshes, features 0x%x\n", name.c_str(), file.c_str(), scene.triangle_count(),
                scene.instances.size(), scene.meshes.size(), scene.features());
    std::fflush(stdout);
    for (uint32_t round = 0; round < rounds; ++round)
      for (const std::string& config : configs)
        for (const std::string& shader : shaders) {
          const std::string c = shaders.size() > 1 ? config + "/" + shader : config;
          scene.bvh = parse_config(config);
          BenchConfig bare{s}, bare_shadow{s}, pt{s}, rf{s};
          bare.hooks.trace_shader = "bench_bare_rays";
          bare_shadow.hooks.trace_shader = "bench_bare_shadow_rays";
          pt.hooks.trace_shader = shader.c_str();
          rf.settings.method = Method::RadianceFiltering;
          std::vector<BenchConfig> set = {pt};
          if (bare_loop) set.insert(set.end(), {bare, bare_shadow});
          if (with_rf) set.push_back(rf);
          std::vector<FrameSeries> fs;
          std::vector<RunResult> res = run_interleaved(ctx, scene, set, spp, &fs);
          RunResult p = res[0];
          RunResult b = bare_loop ? res[1] : RunResult{};
          RunResult bs = bare_loop ? res[2] : RunResult{};
          RunResult f = with_rf ? res.back() : RunResult{};
          Row& row = rows[name][c];
          row.bare.push_back(b.rays_per_s_gpu);
          row.bare_shadow.push_back(bs.rays_per_s_gpu);
          row.pt.push_back(p.rays_per_s_gpu);
          row.pt_ms.push_back(p.gpu_ms_per_frame);
          row.rf_ms.push_back(f.gpu_ms_per_frame);
          row.build = p.build;
          if (bare_loop) {
            row.series.push_back(fs);
          }
          std::printf("  round %u [%s]: bare %.3f Mrays/s, PT %.3f Mrays/s (%.2f rays/sample, %.2f s, %.1f ms/frame), PT/bare %.0f %%", round,
                      c.c_str(), b.rays_per_s_gpu * 1e-6, p.rays_per_s_gpu * 1e-6, p.rays_per_sample, p.wall_s, p.gpu_ms_per_frame,
                      bare_loop ? 100.0 * p.rays_per_s_gpu / b.rays_per_s_gpu : 0.0);
          if (bare_loop)
            std::printf(", bare+shadow %.3f Mrays/s (%.2f rays/sample), PT/bare+shadow %.0f %%", bs.rays_per_s_gpu * 1e-6, bs.rays_per_sample,
                        100.0 * p.rays_per_s_gpu / bs.rays_per_s_gpu);
          if (with_rf) std::printf(", RF %.1f ms/frame", f.gpu_ms_per_frame);
          std::printf("\n");
          if (round == 0 && shader == shaders.front()) print_build(p.build);
          std::fflush(stdout);
        }
  }
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  };
  auto best = [](const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); };
  std::printf("\nsummary (Mrays/s of GPU time; best and median of %u round(s); MB of acceleration structures as built -> compacted)\n", rounds);
  if (!bare_loop) std::printf("(no bare loop: it is a ray-query shader and the %s backend traces this run)\n", vk::backend_name(backend));
  std::printf("| scene | config | triangles | TLAS inst. | bare best / median | PT best / median | PT/bare (medians) | bare+shadow median | PT/bare+shadow | PT ms/frame | RF ms/frame | BLAS ms | BLAS MB | TLAS KB |\n");
  std::printf("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
  std::vector<std::string> labels;
  for (const std::string& config : configs)
    for (const std::string& shader : shaders) labels.push_back(shaders.size() > 1 ? config + "/" + shader : config);
  for (const std::string& name : present)
    for (const std::string& c : labels) {
      Row& r = rows[name][c];
      std::printf("| %s | %s | %zu | %zu | %.3f / %.3f | %.3f / %.3f | %.0f %% | %.3f | %.0f %% | %.1f | %.1f | %.0f | %.2f -> %.2f | %.1f -> %.1f |\n",
                  name.c_str(), c.c_str(), r.build.triangles, r.build.instances, best(r.bare) * 1e-6, median(r.bare) * 1e-6, best(r.pt) * 1e-6,
                  median(r.pt) * 1e-6, bare_loop ? 100.0 * median(r.pt) / median(r.bare) : 0.0, median(r.bare_shadow) * 1e-6,
                  bare_loop ? 100.0 * median(r.pt) / median(r.bare_shadow) : 0.0, median(r.pt_ms), median(r.rf_ms),
                  r.build.blas_ms, mb(r.build.blas_bytes), mb(r.build.blas_compacted_bytes), r.build.tlas_bytes / 1024.0,
                  r.build.tlas_compacted_bytes / 1024.0);
    }
  if (bare_loop) {
    // The same ratios from the frames themselves: each PT frame beside the baselines' frame of the
    // same index, traced in turn, over every round; the standard error is the jackknife's.
    std::printf("\nPT/bare from interleaved frames (every round's frames; ratio of summed rays/s, +- jackknife standard error):\n");
    std::printf("| scene | config | frame pairs | PT/bare | PT/bare+shadow | bare+shadow/bare |\n|---|---|---:|---:|---:|---:|\n");
    for (const std::string& name : present)
      for (const std::string& c : labels) {
        Row& r = rows[name][c];
        std::vector<const FrameSeries*> pt, bare, bshadow;
        for (const std::vector<FrameSeries>& fs : r.series) {
          pt.push_back(&fs[0]);
          bare.push_back(&fs[1]);
          bshadow.push_back(&fs[2]);
        }
        RatioEstimate a = rays_per_s_ratio(pt, bare), b = rays_per_s_ratio(pt, bshadow), d = rays_per_s_ratio(bshadow, bare);
        std::printf("| %s | %s | %zu | %.1f +- %.1f %% | %.1f +- %.1f %% | %.1f +- %.1f %% |\n", name.c_str(), c.c_str(), a.pairs, 100 * a.ratio,
                    100 * a.stderr_, 100 * b.ratio, 100 * b.stderr_, 100 * d.ratio, 100 * d.stderr_);
      }
  }
  return 0;
}

int main(int argc, char** argv) {
  try {
    Args args(argc, argv, 1, {"size", "spp", "scene", "suite", "scenes", "configs", "rounds", "prep", "backend", "shaders"}, {"rf", "validate"});
    vk::ContextOptions co;
    co.backend = parse_backend(args);
    co.validation = args.flag("validate");
    vk::Context ctx(co);
    const vk::TraceBackend backend = vk::resolve_backend(ctx, co.backend);
    // --validate: the Vulkan validation layers watch every pass; any message fails the run.
    auto validation_status = [&](int rc) {
      if (rc != 0 || ctx.validation_message_count() == 0) return rc;
      std::fprintf(stderr, "rfpt_bench: %u validation message(s)\n", ctx.validation_message_count());
      return 4;
    };
    if (args.has("suite")) return validation_status(run_suite(ctx, args, backend));
    RenderSettings s;
    s.backend = backend;
    if (args.has("size")) parse_size(args.get("size"), &s.width, &s.height);
    uint32_t spp = (uint32_t)args.count("spp", 64, 1, 1u << 20);
    LoadOptions load;
    load.bvh = bvh_prep_from_environment();
    Scene scene = load_scene(args.get("scene", "builtin:cornell"), load);
    if (args.has("prep")) scene.bvh = parse_config(args.get("prep"));
    std::printf("device: %s (%s), %s backend, scene %s, %zu triangles\n", ctx.device_name().c_str(), ctx.driver_name().c_str(),
                vk::backend_name(backend), args.get("scene", "builtin:cornell").c_str(), scene.triangle_count());
    // One GpuScene for every run: the runs differ in their shaders and passes only.
    RenderSession session(ctx, std::move(scene));
    BenchHooks bare, bare_shadow;
    bare.trace_shader = "bench_bare_rays";
    bare_shadow.trace_shader = "bench_bare_shadow_rays";
    if (backend == vk::TraceBackend::Query) {
      run(session, s, spp, "bare ray loop", true, bare);
      run(session, s, spp, "bare loop + shadow rays", true, bare_shadow);
    }
    RunResult b = run(session, s, spp, "path tracer", true);
    RenderSettings rf = s;
    rf.method = Method::RadianceFiltering;
    run(session, rf, spp, "radiance filter", true);
    print_build(b.build);
    return validation_status(0);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rfpt_bench: %s\n", e.what());
    return 2;
  }
}
