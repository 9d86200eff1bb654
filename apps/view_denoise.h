#pragma once
// The viewer's denoiser: toggled at run time, it denoises the resolved frame on the host after
// every rendered frame and hands the display pass a host-visible vec4 image to show in place of
// the method's own.
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>

#include "apps/denoise_options.h"
#include "render/renderer.h"
#include "vk/resources.h"

namespace rfpt {

class ViewDenoise {
 public:
  // `library`: loaded at start for --denoise oidn (which then starts on), else null.
  ViewDenoise(const DenoiseChoice& choice, std::shared_ptr<const OidnLibrary> library) : options_(choice.options) {
    if (library) {
      denoiser_ = std::make_unique<Denoiser>(std::move(library));
      on_ = choice.oidn;
    }
  }

  bool on() const { return on_; }
  // Switches it; turning it on the first time loads the library, and where that fails the
  // viewer carries on without it (one line on stderr, the HUD says so).
  void toggle() {
    if (!on_ && !denoiser_ && missing_.empty()) {
      try {
        denoiser_ = std::make_unique<Denoiser>(load_oidn());
      } catch (const InputError& e) {
        missing_ = e.what();
        std::fprintf(stderr, "rfpt: view: %s\n", e.what());
      }
    }
    on_ = denoiser_ && !on_;
    stale_ = true;
  }

  // The image the display shows while on(), sized for the renderer (rebuilt with it).
  const vk::Buffer* target(const vk::Context& ctx, uint32_t width, uint32_t height) {
    if (!on_) return nullptr;
    const VkDeviceSize bytes = VkDeviceSize(width) * height * 4 * sizeof(float);
    if (!image_ || image_.size() != bytes) image_ = vk::Buffer(ctx, bytes, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true);
    width_ = width;
    height_ = height;
    stale_ = true;
    return &image_;
  }

  bool stale() const { return on_ && stale_; }

  // Denoises the renderer's current frame into target(). Call while no display pass reading it is
  // pending (the viewer's loop runs it before recording the frame's).
  void update(Renderer& renderer) {
    if (!on_ || !image_) return;
    FrameImage img = renderer.resolve();
    if (img.width != width_ || img.height != height_) return;
    auto t0 = std::chrono::steady_clock::now();
    last_ = denoiser_->denoise(img, options_);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    ema_ms_ = ema_ms_ > 0.0 ? 0.8 * ema_ms_ + 0.2 * ms : ms;
    float* dst = static_cast<float*>(image_.mapped());
    for (size_t i = 0, n = size_t(width_) * height_; i < n; ++i) {
      for (int c = 0; c < 3; ++c) dst[i * 4 + c] = last_[i * 3 + c];
      dst[i * 4 + 3] = 1.0f;
    }
    stale_ = false;
  }

  // A screenshot's EXR holds what the view shows.
  void apply(FrameImage& img) const {
    if (on_ && last_.size() == img.mean.size()) img.mean = last_;
  }

  // The HUD's phrase: "oidn fast 120 ms", "oidn off" or that the library is missing.
  std::string hud_text() const {
    if (on_) {
      char ms[32] = "";
      if (ema_ms_ > 0.0) std::snprintf(ms, sizeof ms, " %.0f ms", ema_ms_);
      return std::string("oidn ") + denoise_quality_word(options_.quality) + ms;
    }
    return missing_.empty() ? "oidn off (O)" : "oidn not found";
  }

 private:
  DenoiseOptions options_;
  std::unique_ptr<Denoiser> denoiser_;
  bool on_ = false, stale_ = false;
  std::string missing_;
  vk::Buffer image_;
  uint32_t width_ = 0, height_ = 0;
  std::vector<float> last_;
  double ema_ms_ = 0.0;
};

}  // namespace rfpt
