// rfpt_bench_rf: a benchmark, not a test. Error against time for radiance filtering and path
// tracing: for each size, a path-traced reference at high spp (cached under the build folder),
// then RF and PT from cold starts at 1, 2, 4, ... spp, with GPU time, relMSE against the
// reference (minus the reference's own noise term) and the filter pass's share of frame time.
// "PT time x" is the equal-error time ratio: the GPU time PT needs to reach RF's error (log-log
// interpolation of PT's own error curve, extrapolated along its last segment) over RF's time.
// The reference uses i.i.d. samples so that its variance layer, and the noise term removed, are
// unbiased.
// Usage: rfpt_bench_rf [--scene S] [--sizes 256,512] [--max-spp 256] [--ref-spp 1024] [--rf-taps N]
//                     [--rf-threshold T] [--rf-alpha A] [--rf-mode copy|mis]
#include <cmath>
#include <vector>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <set>
#include <sstream>

#include "apps/args.h"
#include "apps/scene_options.h"
#include "io/image_io.h"
#include "io/metrics.h"
#include "render/job_output.h"
#include "render/render_job.h"
#include "scene/scene.h"
#include "vk/context.h"

using namespace rfpt;

namespace {

struct Run {
  double seconds = 0, gpu_seconds = 0, relmse = 0, trace_ms = 0, filter_ms = 0;
};

// GPU seconds PT needs for error e, from its measured (seconds, relMSE) curve.
double pt_time_for(const std::vector<Run>& pt, double e) {
  size_t n = pt.size();
  if (n < 2 || !(e > 0)) return 0;
  // Segment whose error range holds e, else the last (or first) segment, extended.
  size_t k = n - 2;
  for (size_t i = 0; i + 1 < n; ++i)
    if (pt[i + 1].relmse <= e) { k = i; break; }
  double x0 = std::log(pt[k].gpu_seconds), x1 = std::log(pt[k + 1].gpu_seconds);
  double y0 = std::log(pt[k].relmse), y1 = std::log(pt[k + 1].relmse);
  if (!(y1 < y0)) return 0;
  return std::exp(x0 + (std::log(e) - y0) * (x1 - x0) / (y1 - y0));
}

// A cold start: accumulation from zero, over the session's acceleration structures.
FrameImage render(RenderSession& session, const RenderSettings& s, uint32_t spp, Run* run) {
  RenderJob job;
  job.settings = s;
  job.budget.spp = spp;
  job.aovs = {Aov::Variance};
  JobResult res = session.render(job);
  if (run) {
    run->seconds = res.wall_seconds;
    auto& ms = res.stats.gpu_ms;
    run->trace_ms = ms.count("path_trace") ? ms.at("path_trace") / spp : 0;
    run->filter_ms = ms.count("filter") ? ms.at("filter") / spp : 0;
    run->gpu_seconds = (run->trace_ms + run->filter_ms) * spp * 1e-3;
  }
  return std::move(res.image);
}

}  // namespace

int main(int argc, char** argv) {
  try {
    // The rf options as `rfpt render` takes them (one table: engine/methods/radiance_filtering.cpp).
    std::set<std::string> value_options{"scene", "sizes", "max-spp", "ref-spp"}, flag_options;
    for (const MethodOption& o : radiance_filtering_method().options) (o.value ? value_options : flag_options).insert(o.name);
    Args args(argc, argv, 1, value_options, flag_options);
    std::string scene_name = args.get("scene", "builtin:cornell");
    uint32_t max_spp = (uint32_t)args.count("max-spp", 256, 1, 1 << 16);
    uint32_t ref_spp = (uint32_t)args.count("ref-spp", 1024, 16, 1 << 20);
    LoadOptions load;
    load.bvh = bvh_prep_from_environment();
    Scene scene = load_scene(scene_name, load);
    vk::Context ctx(vk::ContextOptions{});
    RenderSession session(ctx, std::move(scene));
    std::printf("device: %s; scene %s; reference: PT %u spp\n", ctx.device_name().c_str(), scene_name.c_str(), ref_spp);
    std::stringstream sizes(args.get("sizes", "256,512"));
    std::string item;
    while (std::getline(sizes, item, ',')) {
      uint32_t size = std::stoul(item);
      RenderSettings base;
      base.width = base.height = size;
      base.seed = 1000;
      std::string tag = scene_name;
      for (auto& c : tag)
        if (!isalnum(c)) c = '_';
      std::filesystem::create_directories("bench_cache");
      std::string ref_path = "bench_cache/" + tag + "_" + std::to_string(size) + "_pt" + std::to_string(ref_spp) + ".exr";
      std::vector<float> ref, ref_var;
      if (std::filesystem::exists(ref_path)) {
        ref = read_exr(ref_path).rgb;
        int w, h;
        for (const char* c : {"R", "G", "B"}) {
          auto ch = read_exr_channel(ref_path, std::string("variance.") + c, &w, &h);
          if (ref_var.empty()) ref_var.resize(ch.size() * 3);
          for (size_t i = 0; i < ch.size(); ++i) ref_var[i * 3 + (c[0] == 'R' ? 0 : c[0] == 'G' ? 1 : 2)] = ch[i];
        }
      } else {
        std::fprintf(stderr, "rendering reference %s ...\n", ref_path.c_str());
        RenderSettings rs = base;
        rs.seed = 77;
        rs.sampler = Sampler::Independent;
        FrameImage img = render(session, rs, ref_spp, nullptr);
        ImageFiles files;
        files.exr = ref_path;
        files.aovs = {Aov::Variance};
        write_image_files(img, files);
        ref = img.mean;
        ref_var = img.variance;
      }
      // The reference's own noise adds E[var_ref / (ref^2 + eps)] to every relMSE: remove it.
      double ref_noise = 0;
      for (size_t i = 0; i < ref.size(); ++i) ref_noise += ref_var[i] / (double(ref[i]) * ref[i] + 0.01);
      ref_noise /= ref.size();
      std::printf("\n%ux%u (reference noise term %.2e)\n", size, size, ref_noise);
      std::vector<Run> pts, rfs;
      std::vector<uint32_t> spps;
      for (uint32_t spp = 1; spp <= max_spp; spp *= 2) {
        Run pt, rf;
        FrameImage a = render(session, base, spp, &pt);
        RenderSettings r = base;
        r.method = Method::RadianceFiltering;
        apply_method_options(
            [&](const char* name) { return args.given(name); },
            r, true);
        FrameImage b = render(session, r, spp, &rf);
        pt.relmse = compare_images(a.mean, ref).relmse - ref_noise;
        rf.relmse = compare_images(b.mean, ref).relmse - ref_noise;
        pts.push_back(pt);
        rfs.push_back(rf);
        spps.push_back(spp);
        std::fprintf(stderr, "  %u spp done\n", spp);
      }
      // Lavapipe's timings swing by tens of percent between runs on a shared machine: time each
      // row by the method's mean GPU ms per frame over all rows, so the time ratio does not
      // jump with the noise of one run.
      auto per_frame = [&](std::vector<Run>& runs) {
        double ms = 0, frames = 0;
        for (size_t i = 0; i < runs.size(); ++i) ms += runs[i].gpu_seconds, frames += spps[i];
        for (size_t i = 0; i < runs.size(); ++i) runs[i].gpu_seconds = ms / frames * spps[i];
        return 1e3 * ms / frames;
      };
      double filter_ms = 0, trace_ms = 0;
      for (size_t i = 0; i < rfs.size(); ++i) filter_ms += rfs[i].filter_ms * spps[i], trace_ms += rfs[i].trace_ms * spps[i];
      double pt_frame_ms = per_frame(pts), rf_frame_ms = per_frame(rfs);
      std::printf("GPU ms per frame: PT %.1f, RF %.1f (trace + filter); filter pass %.1f %% of the trace pass over all RF frames\n",
                  pt_frame_ms, rf_frame_ms, 100.0 * filter_ms / trace_ms);
      std::printf("%6s | %9s %9s %10s | %9s %9s %10s | %8s %9s %10s\n", "spp", "PT gpu s", "PT wall s", "PT relMSE", "RF gpu s",
                  "RF wall s", "RF relMSE", "PT/RF", "filter %", "PT time x");
      for (size_t i = 0; i < spps.size(); ++i) {
        const Run &pt = pts[i], &rf = rfs[i];
        double t_pt = pt_time_for(pts, rf.relmse);
        std::printf("%6u | %9.3f %9.3f %10.5f | %9.3f %9.3f %10.5f | %8.2f %8.1f%% %10.2f\n", spps[i], pt.gpu_seconds, pt.seconds, pt.relmse,
                    rf.gpu_seconds, rf.seconds, rf.relmse, pt.relmse / rf.relmse, 100.0 * rf.filter_ms / rf.trace_ms,
                    t_pt / rf.gpu_seconds);
      }
      std::fflush(stdout);
    }
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rfpt_bench_rf: %s\n", e.what());
    return 2;
  }
}
