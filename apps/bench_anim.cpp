// rfpt_bench_anim: a benchmark, not a test. What playing an animation costs per frame, as the
// viewer plays it (pose, bring the device up to date, render one frame from scratch) against the
// same scene standing still (render one more frame): per file, the host time of posing
// (apply_animations), of GpuScene::update and, for skinned or morphing meshes, of the deform pass
// and the BLAS refits inside it, and the frames per second of both loops, measured in interleaved
// rounds so that the host's drifting load hits both alike.
//   rfpt_bench_anim FILE... [--size WxH] [--frames N] [--rounds R] [--fps F] [--validate]
#include <algorithm>
#include <set>
#include <string>
#include <chrono>
#include <cstdio>
#include <memory>
#include <vector>

#include "apps/args.h"
#include "render/renderer.h"
#include "scene/animation.h"
#include "scene/gpu_scene.h"
#include "scene/scene.h"
#include "util/errors.h"
#include "vk/context.h"

using namespace rfpt;

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); }

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

struct Costs {
  std::vector<double> pose_ms, update_ms, deform_ms, refit_ms, animated_frame_ms, still_frame_ms;
};

}  // namespace

int main(int argc, char** argv) {
  try {
    std::set<std::string> values = {"size", "frames", "rounds", "fps"}, flags = {"validate"};
    Args args(argc, argv, 1, values, flags);
    if (args.positional().empty()) throw InputError("usage: rfpt_bench_anim FILE... [--size WxH] [--frames N] [--rounds R] [--fps F]");
    uint32_t width = 128, height = 128;
    parse_size(args.get("size", "128x128"), &width, &height);
    const int frames = int(args.number("frames", 24)), rounds = int(args.number("rounds", 3));
    const double fps = args.number("fps", 24.0);
    vk::ContextOptions co;
    co.validation = args.has("validate");
    vk::Context ctx(co);
    std::printf("%-28s %9s %9s %9s %9s %11s %11s %8s\n", "file", "pose ms", "update ms", "deform ms", "refit ms", "anim fps", "still fps", "ratio");
    for (const std::string& file : args.positional()) {
      Scene scene = load_scene(file);
      apply_animations(scene, AnimationSelection{}, 0.0);
      auto gpu = std::make_shared<GpuScene>(ctx, scene);
      RenderSettings settings;
      settings.width = width;
      settings.height = height;
      Renderer animated(ctx, gpu, settings), still(ctx, gpu, settings);
      const Camera camera = scene.camera;
      animated.set_camera(camera);
      still.set_camera(camera);
      Costs c;
      int frame = 0;
      for (int r = 0; r < rounds; ++r) {
        for (int k = 0; k < frames; ++k, ++frame) {
          auto t0 = Clock::now();
          apply_animations(scene, AnimationSelection{}, frame / fps);
          c.pose_ms.push_back(ms_since(t0));
          auto t1 = Clock::now();
          gpu->update(scene);
          c.update_ms.push_back(ms_since(t1));
          c.deform_ms.push_back(gpu->deform_timing().deform_ms);
          c.refit_ms.push_back(gpu->deform_timing().refit_ms);
          animated.render(1);  // a new scene version: the renderer restarts, as the viewer's playback does
          c.animated_frame_ms.push_back(ms_since(t0));
        }
        // The still loop renders the pose it was left in, one frame at a time (its accumulation
        // restarts on the first, after the animated loop's updates).
        for (int k = 0; k < frames; ++k) {
          auto t0 = Clock::now();
          still.render(1);
          c.still_frame_ms.push_back(ms_since(t0));
        }
      }
      const double anim = 1000.0 / median(c.animated_frame_ms), st = 1000.0 / median(c.still_frame_ms);
      std::string name = file.substr(file.find_last_of('/') + 1);
      std::printf("%-28s %9.3f %9.3f %9.3f %9.3f %11.1f %11.1f %8.2f\n", name.c_str(), median(c.pose_ms), median(c.update_ms),
                  median(c.deform_ms), median(c.refit_ms), anim, st, anim / st);
    }
    std::printf("(medians over %d rounds of %d frames at %ux%u, 1 spp per frame; update includes deform and refit)\n", rounds, frames, width, height);
    return 0;
  } catch (const InputError& e) {
    std::fprintf(stderr, "rfpt_bench_anim: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rfpt_bench_anim: device error: %s\n", e.what());
    return 3;
  }
}
