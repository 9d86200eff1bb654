#pragma once
// What a Renderer renders: the method and its settings, the sampler, the image or tile, temporal
// reuse and the trace backend.
#include <cstdint>

#include "methods/atrous.h"
#include "methods/radiance_filtering.h"
#include "vk/context.h"

namespace rfpt {

// The registered methods (engine/methods/methods.cpp), by the --method word each declares.
enum class Method : uint32_t { PathTracing, RadianceFiltering, Atrous };
// Sobol: the pixel jitter and the primary hit's light sample are Owen-scrambled Sobol points, so
// the per-pixel noise falls faster than 1/N. Independent: i.i.d. samples, for statistical tests
// whose per-pixel variance estimates assume them.
enum class Sampler { Sobol, Independent };

// Reuse across camera motion (rfpt view): instead of restarting, set_camera() keeps each pixel's
// accumulated estimate where reprojection by its primary hit finds the same surface in the previous
// frame (a bounded history), and radiance filtering also gathers the radiance samples of the last
// frames, found by their world positions. A camera that never moves renders exactly as without it.
struct TemporalSettings {
  bool enabled = false;       // off: every camera change restarts accumulation
  uint32_t record_frames = 1; // rf: frames of gather records the filter reads, this one included (1..RFPT_TEMPORAL_MAX_RECORDS); 1 by measurement (notes/temporal)
  float record_decay = 0.5f;  // rf: weight of a history record per frame of its age
  uint32_t max_history = 8;   // frames a reprojected accumulation may count (an exponential average beyond); 8 by measurement (notes/temporal)
  uint32_t record_r2 = 2;     // rf: a history frame's taps are the pixels within this squared distance (<= 16) of the point's pixel there
};

struct RenderSettings {
  Method method = Method::PathTracing;
  TemporalSettings temporal;
  RfSettings rf;
  AtrousSettings atrous;
  uint32_t width = 512, height = 512;  // what one Renderer renders: the image, or one tile of it
  // A tile of a larger image (engine/render/tiled_render.h): the whole image's size (0: the image is
  // width x height) and the tile's origin in it. Pixels draw their samples and camera rays from their
  // global coordinate, so a tile renders exactly the pixels an untiled render would.
  uint32_t image_width = 0, image_height = 0;
  uint32_t tile_x = 0, tile_y = 0;
  uint32_t seed = 0;
  uint32_t max_depth = 64;     // a guard only: Russian roulette ends paths long before
  uint32_t rr_start_depth = 3;
  Sampler sampler = Sampler::Sobol;
  // How the trace pass traces: Auto = ray queries where the device has them, else a ray-tracing
  // pipeline. Either gives the same image (tests/test_backends.cpp).
  vk::TraceBackend backend = vk::TraceBackend::Auto;
};

}  // namespace rfpt
