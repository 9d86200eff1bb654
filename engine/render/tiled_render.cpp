#include "render/tiled_render.h"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <new>
#include <stdexcept>

namespace rfpt {

uint32_t dependency_radius(const RenderSettings& s, uint32_t frames) { return method_info(s).dependency_radius(s, frames); }

uint32_t TilePlan::capacity_width() const {
  uint32_t w = 0;
  for (const Tile& t : tiles) w = std::max(w, t.rw);
  return w;
}
uint32_t TilePlan::capacity_height() const {
  uint32_t h = 0;
  for (const Tile& t : tiles) h = std::max(h, t.rh);
  return h;
}

uint64_t device_bytes_per_pixel(const RenderSettings& s) {
  uint64_t b = 0;
  for (const BufferNeed& n : device_buffers(s))
    if (n.per_pixel) b += n.bytes_each;
  return b;
}

namespace {

uint64_t device_memory_budget(const vk::Context& ctx) {
  VkPhysicalDeviceMemoryProperties mp;
  vkGetPhysicalDeviceMemoryProperties(ctx.physical(), &mp);
  uint64_t heap = 0;
  for (uint32_t i = 0; i < mp.memoryHeapCount; ++i)
    if (mp.memoryHeaps[i].flags & VK_MEMORY_HEAP_DEVICE_LOCAL_BIT) heap = std::max<uint64_t>(heap, mp.memoryHeaps[i].size);
  return heap ? heap / 2 : ~0ull;
}

// Empty if one Renderer of w x h fits the device, else why not.
std::string region_error(const vk::Context& ctx, const RenderSettings& s, uint32_t w, uint32_t h, uint64_t budget) {
  RenderSettings t = s;
  t.width = w;
  t.height = h;
  if (std::string e = image_size_error(ctx, t); !e.empty()) return e;
  uint64_t bytes = device_bytes_per_pixel(s) * w * h;
  if (bytes > budget) {
    char msg[256];
    std::snprintf(msg, sizeof msg, "%ux%u would take %llu MiB of device memory, more than half of %s's largest heap (%llu MiB)", w, h,
                  (unsigned long long)(bytes >> 20), ctx.device_name().c_str(), (unsigned long long)(budget * 2 >> 20));
    return msg;
  }
  return {};
}

// Tiles of inner size tw x th over the region r of a W x H image.
TilePlan make_plan(uint32_t W, uint32_t H, const ImageRegion& r, uint32_t tw, uint32_t th, uint32_t apron) {
  TilePlan p;
  p.image_width = W;
  p.image_height = H;
  p.region_x = r.x;
  p.region_y = r.y;
  p.region_width = r.width;
  p.region_height = r.height;
  p.tile_width = tw;
  p.tile_height = th;
  p.apron = apron;
  for (uint32_t y = r.y; y < r.y + r.height; y += th)
    for (uint32_t x = r.x; x < r.x + r.width; x += tw) {
      Tile t;
      t.x = x;
      t.y = y;
      t.w = std::min(tw, r.x + r.width - x);
      t.h = std::min(th, r.y + r.height - y);
      t.rx = x > apron ? x - apron : 0;
      t.ry = y > apron ? y - apron : 0;
      t.rw = std::min(W, x + t.w + apron) - t.rx;
      t.rh = std::min(H, y + t.h + apron) - t.ry;
      p.tiles.push_back(t);
    }
  return p;
}

std::string size_text(uint32_t w, uint32_t h) { return std::to_string(w) + "x" + std::to_string(h); }

}  // namespace

TilePlan plan_tiles_with_apron(const vk::Context& ctx, const RenderSettings& s, uint32_t tw, uint32_t th, uint32_t apron,
                               const ImageRegion& region) {
  const uint32_t W = s.width, H = s.height;
  const ImageRegion r = region.unset() ? ImageRegion{0, 0, W, H} : region;
  if (r.width == 0 || r.height == 0 || r.x >= W || r.y >= H || r.width > W - r.x || r.height > H - r.y)
    throw InputError("region " + std::to_string(r.x) + "," + std::to_string(r.y) + "," + std::to_string(r.width) + "," + std::to_string(r.height) +
                     " does not lie within the " + size_text(W, H) + " image");
  // Tile sizes and counts are those of the region; a rendered region may reach across the
  // region's edges, by the apron, up to the image's.
  const uint32_t RW = r.width, RH = r.height;
  const uint64_t budget = device_memory_budget(ctx);
  if (tw || th) {
    tw = std::min(std::max(tw, 1u), RW);
    th = std::min(std::max(th, 1u), RH);
    TilePlan p = make_plan(W, H, r, tw, th, apron);
    if (std::string e = region_error(ctx, s, p.capacity_width(), p.capacity_height(), budget); !e.empty())
      throw InputError("--tile " + size_text(tw, th) + " (rendered with its apron of " + std::to_string(apron) + " px as " +
                       size_text(p.capacity_width(), p.capacity_height()) + " pixels at once) does not fit: " + e);
    return p;
  }
  if (TilePlan one = make_plan(W, H, r, RW, RH, apron); region_error(ctx, s, one.capacity_width(), one.capacity_height(), budget).empty())
    return one;
  // The fewest tiles whose rendered regions fit, then the least rendered area. For each row count,
  // the widest inner width that fits (fitting is monotone in either side), then balanced widths.
  TilePlan best;
  uint64_t best_count = ~0ull, best_area = ~0ull;
  for (uint32_t ny = 1; ny <= RH; ++ny) {
    uint32_t th_n = (RH + ny - 1) / ny;
    if (ny > 1 && (RH + ny - 2) / (ny - 1) == th_n) continue;  // the same tile height as ny - 1 rows
    uint32_t rh = std::min(H, th_n + 2 * apron);
    uint32_t lo = 0, hi = RW;  // the widest inner width tw in [1, RW] with min(W, tw + 2 apron) x rh fitting
    while (lo < hi) {
      uint32_t mid = lo + (hi - lo + 1) / 2;
      if (region_error(ctx, s, std::min(W, mid + 2 * apron), rh, budget).empty()) lo = mid;
      else hi = mid - 1;
    }
    if (lo == 0) continue;
    uint32_t nx = (RW + lo - 1) / lo;
    uint64_t count = uint64_t(nx) * ny;
    if (count > best_count) {
      if (ny > best_count) break;  // more rows than the best plan has tiles
      continue;
    }
    TilePlan p = make_plan(W, H, r, (RW + nx - 1) / nx, th_n, apron);
    uint64_t area = 0;
    for (const Tile& t : p.tiles) area += uint64_t(t.rw) * t.rh;
    if (count < best_count || area < best_area) {
      best = p;
      best_count = count;
      best_area = area;
    }
  }
  if (best.tiles.empty()) {
    std::string e = region_error(ctx, s, std::min(W, 1 + 2 * apron), std::min(H, 1 + 2 * apron), budget);
    throw InputError("--size " + size_text(W, H) + " cannot be tiled for " + ctx.device_name() + ": even one pixel with the method's apron of " +
                     std::to_string(apron) + " px does not fit (" + e + ")");
  }
  return best;
}

TilePlan plan_tiles(const vk::Context& ctx, const RenderSettings& s, uint32_t tw, uint32_t th, uint32_t frames, const ImageRegion& region) {
  return plan_tiles_with_apron(ctx, s, tw, th, dependency_radius(s, frames), region);
}

uint64_t host_image_bytes(uint32_t width, uint32_t height, const ImageLayers& l, bool rf) {
  uint64_t floats = 3 + (l.variance ? 3 : 0) + (l.count ? 1 : 0) + (l.albedo ? 3 : 0) + (l.normal ? 3 : 0) + (l.depth ? 1 : 0) +
                    (rf && l.rf ? 3 : 0);
  return uint64_t(width) * height * floats * sizeof(float);
}

std::string host_memory_error(uint64_t bytes, const std::string& what, const HostMemoryLimit& cap) {
  uint64_t limit = ~0ull;
  const char* source = "";
  std::ifstream meminfo("/proc/meminfo");
  std::string key;
  uint64_t kb = 0;
  while (meminfo >> key >> kb) {
    if (key == "MemAvailable:") {
      limit = kb * 1024;
      source = "MemAvailable";
      break;
    }
    meminfo.ignore(1 << 10, '\n');
  }
  struct rlimit rl;
  for (auto [res, name] : {std::pair{RLIMIT_AS, "RLIMIT_AS"}, std::pair{RLIMIT_DATA, "RLIMIT_DATA"}})
    if (getrlimit(res, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY && uint64_t(rl.rlim_cur) < limit) {
      limit = rl.rlim_cur;
      source = name;
    }
  if (cap.bytes && *cap.bytes < limit) {
    limit = *cap.bytes;
    source = cap.name.c_str();
  }
  if (bytes <= limit) return {};
  char msg[512];
  std::snprintf(msg, sizeof msg, "%s needs %.2f GiB of host memory, more than this process may use (%.2f GiB, %s)", what.c_str(),
                bytes / 1073741824.0, limit / 1073741824.0, source);
  return msg;
}

namespace {

// Frames for one Renderer: spp, or until `seconds` of wall time; batches of about a quarter
// second keep progress live and submits cheap. progress(fraction of this run, spp).
void render_frames(Renderer& r, uint32_t spp, double seconds, const std::function<void(double, uint32_t)>& progress,
                   const FrameHook& before_frame) {
  auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&]() { return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  uint32_t batch = 1;
  while (true) {
    uint32_t done = r.stats().frames;
    uint32_t n = batch;
    if (seconds <= 0.0) n = std::min(n, spp - done);
    double tb = elapsed();
    if (before_frame) {
      for (uint32_t i = 0; i < n; ++i) {
        before_frame(r, r.stats().frames);
        r.render(1);
      }
    } else {
      r.render(n);
    }
    double dt = std::max(elapsed() - tb, 1e-6);
    batch = std::clamp<uint32_t>(uint32_t(0.25 * n / dt), 1, 256);
    done = r.stats().frames;
    if (seconds > 0.0) {
      double e = elapsed();
      if (progress) progress(e / seconds, done);
      if (e >= seconds) break;
      // Do not overshoot the budget by a whole batch.
      batch = std::clamp<uint32_t>(uint32_t((seconds - e) / (dt / n)), 1, batch);
    } else {
      if (progress) progress(double(done) / spp, done);
      if (done >= spp) break;
    }
  }
}

void add_stats(RenderStats& total, const RenderStats& s) {
  total.dropped_samples += s.dropped_samples;
  total.rays += s.rays;
  for (auto& [pass, ms] : s.gpu_ms) total.gpu_ms[pass] += ms;
}

std::vector<float> sized(bool keep, uint64_t n) {
  std::vector<float> v;
  if (keep) v.resize(n);
  return v;
}

// Rows [t.y, t.y + t.h) x [t.x, t.x + t.w) of `src` (laid out as the rendered region) into `dst`
// (laid out as the plan's region).
void copy_inner(const std::vector<float>& src, std::vector<float>& dst, const Tile& t, const TilePlan& p, int channels) {
  if (dst.empty()) return;
  for (uint32_t y = 0; y < t.h; ++y) {
    size_t s = (size_t(t.y - t.ry + y) * t.rw + (t.x - t.rx)) * channels;
    size_t d = (size_t(t.y - p.region_y + y) * p.region_width + (t.x - p.region_x)) * channels;
    std::copy_n(src.begin() + s, size_t(t.w) * channels, dst.begin() + d);
  }
}

}  // namespace

FrameImage render_tiled(const RendererFactory& make_renderer, const RenderSettings& settings, const TilePlan& plan, const FrameBudget& budget,
                        const ImageLayers& layers, RenderStats* stats, const ProgressFn& progress, const FrameHook& before_frame) {
  if (plan.image_width != settings.width || plan.image_height != settings.height || plan.tiles.empty())
    throw std::invalid_argument("render_tiled: the plan is not one of these settings' image");
  if (!plan.tiled()) {
    // Untiled: exactly the single Renderer of before.
    std::unique_ptr<Renderer> r = make_renderer(settings);
    render_frames(*r, budget.spp, budget.seconds, progress, before_frame);
    FrameImage img = r->resolve();  // runs the method's image filter, if any, whose time lands in the stats
    if (stats) *stats = r->stats();
    return img;
  }
  const uint32_t W = plan.image_width, H = plan.image_height;
  const bool rf = settings.method == Method::RadianceFiltering;
  RenderSettings rs = settings;
  rs.image_width = W;
  rs.image_height = H;
  rs.width = plan.capacity_width();
  rs.height = plan.capacity_height();
  rs.tile_x = rs.tile_y = 0;
  std::unique_ptr<Renderer> renderer = make_renderer(rs);
  Renderer& r = *renderer;

  FrameImage img;
  img.width = plan.region_width;
  img.height = plan.region_height;
  const uint64_t n = uint64_t(img.width) * img.height;
  try {
    img.mean = sized(true, n * 3);
    img.variance = sized(layers.variance, n * 3);
    img.count = sized(layers.count, n);
    img.albedo = sized(layers.albedo, n * 3);
    img.normal = sized(layers.normal, n * 3);
    img.depth = sized(layers.depth, n);
    img.rf_radius_px = sized(rf && layers.rf, n);
    img.rf_gathered = sized(rf && layers.rf, n);
    img.rf_variance = sized(rf && layers.rf, n);
  } catch (const std::bad_alloc&) {
    throw InputError("--size " + std::to_string(W) + "x" + std::to_string(H) + ": cannot allocate the host image (" +
                     std::to_string(host_image_bytes(img.width, img.height, layers, rf) >> 20) + " MiB)");
  }

  uint64_t total_area = 0;
  for (const Tile& t : plan.tiles) total_area += uint64_t(t.rw) * t.rh;
  RenderStats total;
  uint32_t spp = budget.spp;
  double seconds = budget.seconds;
  uint64_t area_done = 0;
  for (size_t i = 0; i < plan.tiles.size(); ++i) {
    const Tile& t = plan.tiles[i];
    r.set_tile(t.rx, t.ry, t.rw, t.rh);
    double share = double(t.rw) * t.rh / double(total_area);
    // With a time budget the first tile takes its share of the time; the others then render the
    // frames it reached.
    double tile_seconds = i == 0 && seconds > 0.0 ? seconds * share : 0.0;
    render_frames(r, spp, tile_seconds, [&](double f, uint32_t s) {
      if (progress) progress((double(area_done) + std::min(f, 1.0) * t.rw * t.rh) / double(total_area), s);
    }, before_frame);
    if (i == 0) spp = r.stats().frames;
    area_done += uint64_t(t.rw) * t.rh;
    FrameImage ti = r.resolve();  // runs the method's image filter, if any, whose time lands in the stats
    add_stats(total, r.stats());
    copy_inner(ti.mean, img.mean, t, plan, 3);
    copy_inner(ti.variance, img.variance, t, plan, 3);
    copy_inner(ti.count, img.count, t, plan, 1);
    copy_inner(ti.albedo, img.albedo, t, plan, 3);
    copy_inner(ti.normal, img.normal, t, plan, 3);
    copy_inner(ti.depth, img.depth, t, plan, 1);
    copy_inner(ti.rf_radius_px, img.rf_radius_px, t, plan, 1);
    copy_inner(ti.rf_gathered, img.rf_gathered, t, plan, 1);
    copy_inner(ti.rf_variance, img.rf_variance, t, plan, 1);
  }
  total.frames = spp;
  if (stats) *stats = total;
  return img;
}

FrameImage render_tiled(const vk::Context& ctx, std::shared_ptr<const GpuScene> scene, const RenderSettings& settings, const TilePlan& plan,
                        const FrameBudget& budget, const ImageLayers& layers, RenderStats* stats, const ProgressFn& progress) {
  return render_tiled([&](const RenderSettings& s) { return std::make_unique<Renderer>(ctx, scene, s); }, settings, plan, budget, layers, stats,
                      progress);
}

FrameImage render_tiled(const vk::Context& ctx, const Scene& scene, const RenderSettings& settings, const TilePlan& plan,
                        const FrameBudget& budget, const ImageLayers& layers, RenderStats* stats, const ProgressFn& progress) {
  return render_tiled([&](const RenderSettings& s) { return make_renderer(ctx, scene, s); }, settings, plan, budget, layers, stats, progress);
}

}  // namespace rfpt
