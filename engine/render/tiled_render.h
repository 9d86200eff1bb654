#pragma once
// Images larger than one Renderer may bind (every per-pixel buffer is bound whole, and lavapipe's
// maxStorageBufferRange of 128 MiB holds 2.8 Mpixels of accumulation) render in tiles. Each tile is
// rendered with an apron as wide as the method's dependency radius (how far a pixel's result reads
// other pixels' data, worked out from the shaders below), for all its frames, resolved, and its
// inner region copied into the whole image. Pixels draw their samples and camera rays from their
// global coordinate (FrameConstants::tile_origin), so a tiled image equals the untiled one wherever
// both can be rendered: bit for bit (tests/test_tiled_render.cpp).
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "render/renderer.h"

namespace rfpt {

// How many pixels away a pixel's final value may read another pixel's data: the method's own
// reach (MethodInfo::dependency_radius; 0 for path tracing). `frames`: the spp to be rendered, 0
// if not known yet (a time budget). At the image's border a tile's rendered region ends where the
// image does, so clamped and skipped taps behave as they do untiled.
uint32_t dependency_radius(const RenderSettings& settings, uint32_t frames = 0);

struct Tile {
  uint32_t x, y, w, h;      // the region of the image this tile provides
  uint32_t rx, ry, rw, rh;  // the region it renders: the inner one plus the apron, within the image
};

// A window of the image: x, y, width x height; all 0 (unset) stands for the whole image.
struct ImageRegion {
  uint32_t x = 0, y = 0, width = 0, height = 0;
  bool unset() const { return x == 0 && y == 0 && width == 0 && height == 0; }
};

struct TilePlan {
  uint32_t image_width = 0, image_height = 0;
  // The window of the image the plan provides (the whole image unless a region was asked for):
  // the tiles' inner regions cover it, their aprons may reach beyond it, within the image.
  uint32_t region_x = 0, region_y = 0, region_width = 0, region_height = 0;
  uint32_t tile_width = 0, tile_height = 0;  // inner size of all but the last column and row
  uint32_t apron = 0;
  std::vector<Tile> tiles;  // row by row; one tile providing and rendering the whole image = untiled
  bool tiled() const {
    return tiles.size() != 1 || tiles[0].rw != image_width || tiles[0].rh != image_height || tiles[0].w != image_width ||
           tiles[0].h != image_height;
  }
  uint32_t capacity_width() const;   // the largest rendered region: what the one Renderer is built for
  uint32_t capacity_height() const;
};

// The per-pixel device memory one Renderer of these settings allocates, in bytes.
uint64_t device_bytes_per_pixel(const RenderSettings& settings);

// Splits settings.width x settings.height (or the region of it) into tiles whose rendered regions
// each pass image_size_error() and half of the largest device-local memory heap. tile_width/height
// 0: untiled if the whole image fits, else the fewest tiles that fit (then the least rendered
// area); otherwise tiles of that inner size (the user's --tile), refused with the reason when one
// with its apron would not fit. `frames`: the spp to be rendered, 0 if not known
// (dependency_radius). A region renders its tiles with their aprons as the whole image's tiles
// would, so its pixels are the whole image's. Throws InputError with a one-line reason.
TilePlan plan_tiles(const vk::Context& ctx, const RenderSettings& settings, uint32_t tile_width = 0, uint32_t tile_height = 0,
                    uint32_t frames = 0, const ImageRegion& region = {});
// A plan with a chosen apron (tests: one pixel short of dependency_radius must show seams).
TilePlan plan_tiles_with_apron(const vk::Context& ctx, const RenderSettings& settings, uint32_t tile_width, uint32_t tile_height,
                               uint32_t apron, const ImageRegion& region = {});

// Which FrameImage layers the whole image keeps (mean always): an 8192^2 image of every layer
// takes 3.8 GB of host memory, of the mean alone 0.8 GB.
struct ImageLayers {
  bool variance = true, count = true, albedo = true, normal = true, depth = true, rf = true;
};
// Host bytes the whole image of these layers takes (RF's layers only for radiance filtering).
uint64_t host_image_bytes(uint32_t width, uint32_t height, const ImageLayers& layers, bool rf);
// A cap on the host memory a process allows itself below what the system reports (`rfpt render`:
// the environment variable RFPT_HOST_MEMORY_LIMIT), named by what set it.
struct HostMemoryLimit {
  std::optional<uint64_t> bytes;
  std::string name;
};
// Empty if `bytes` fit the host memory this process may use (MemAvailable, RLIMIT_AS, RLIMIT_DATA
// and `limit`, whichever is least), else the one-line reason naming `what` and the limit's source.
std::string host_memory_error(uint64_t bytes, const std::string& what, const HostMemoryLimit& limit = {});

// How many frames: `spp`, or for `seconds` > 0 as many as fit that wall time. Tiled, the first
// tile gets its share of the time (by rendered area) and every other tile renders the frames it
// reached, so the image has one spp.
struct FrameBudget {
  uint32_t spp = 64;
  double seconds = 0.0;
};
using ProgressFn = std::function<void(double fraction, uint32_t spp)>;

// Makes the one Renderer a render_tiled() call renders with, for the settings it is handed (the
// plan's largest rendered region, within the whole image): RenderSession's shares its GpuScene
// between calls and sets the job's camera.
using RendererFactory = std::function<std::unique_ptr<Renderer>(const RenderSettings&)>;
// Called before each frame of each tile with the frame's index in that tile's accumulation
// (motion blur poses the scene there); with one, frames render one per submit.
using FrameHook = std::function<void(Renderer&, uint32_t frame)>;

// Renders the plan's tiles with one Renderer and assembles the image of the plan's region (layers
// as asked; an untiled plan returns the Renderer's resolve() as it is). `stats` sums rays, dropped
// samples and GPU times over the tiles (aprons included); frames is the image's spp.
FrameImage render_tiled(const RendererFactory& make_renderer, const RenderSettings& settings, const TilePlan& plan, const FrameBudget& budget,
                        const ImageLayers& layers, RenderStats* stats = nullptr, const ProgressFn& progress = {},
                        const FrameHook& before_frame = {});
// Over a GpuScene the caller shares between calls.
FrameImage render_tiled(const vk::Context& ctx, std::shared_ptr<const GpuScene> scene, const RenderSettings& settings, const TilePlan& plan,
                        const FrameBudget& budget, const ImageLayers& layers, RenderStats* stats = nullptr,
                        const ProgressFn& progress = {});
// Builds the GpuScene of `scene` for this call.
FrameImage render_tiled(const vk::Context& ctx, const Scene& scene, const RenderSettings& settings, const TilePlan& plan,
                        const FrameBudget& budget, const ImageLayers& layers, RenderStats* stats = nullptr,
                        const ProgressFn& progress = {});

}  // namespace rfpt
