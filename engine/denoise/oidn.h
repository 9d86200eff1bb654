#pragma once
// The denoiser stage: Intel Open Image Denoise's "RT" filter run on a resolved FrameImage, with
// its albedo and normal AOVs as auxiliary images. The library is loaded at run time (dlopen), so
// rfpt neither builds nor links against it and everything else works without it; the front ends
// say where to look (engine/ reads no environment variables).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "render/frame_image.h"

namespace rfpt {

enum class DenoiseQuality : int { Fast = 4, Balanced = 5, High = 6 };  // OIDN_QUALITY_*
const char* denoise_quality_word(DenoiseQuality q);                    // fast, balanced, high
bool parse_denoise_quality(const std::string& s, DenoiseQuality* q);

struct DenoiseOptions {
  DenoiseQuality quality = DenoiseQuality::High;
  // Tell OIDN the albedo and normal are noise-free. They are means of the first hit's attributes
  // over the same samples as the colour, so they carry only anti-aliasing and texture noise.
  bool clean_aux = false;
  bool use_aux = true;  // false: colour only
};

struct OidnApi;  // the entry points, resolved from the loaded library

// One loaded copy of the library. Loading never throws: a failure leaves !loaded() and a reason.
class OidnLibrary {
 public:
  // Tries each candidate in order (a path, or a bare name for the system's dlopen search) and
  // keeps the first that loads and has every entry point.
  explicit OidnLibrary(const std::vector<std::string>& candidates);
  ~OidnLibrary();
  OidnLibrary(const OidnLibrary&) = delete;
  OidnLibrary& operator=(const OidnLibrary&) = delete;
  bool loaded() const { return api_ != nullptr; }
  const std::string& path() const { return path_; }      // what was loaded
  const std::string& failure() const { return failure_; }  // why nothing was, one line
  const OidnApi& api() const { return *api_; }

 private:
  void* handle_ = nullptr;
  std::unique_ptr<OidnApi> api_;
  std::string path_, failure_;
};

// A device and an "RT" filter, kept across calls of the same size and options (the filter's
// commit loads the network's weights, which a viewer should not pay per frame). Device errors
// throw DeviceError naming OIDN's message.
class Denoiser {
 public:
  explicit Denoiser(std::shared_ptr<const OidnLibrary> library);
  ~Denoiser();
  Denoiser(const Denoiser&) = delete;
  Denoiser& operator=(const Denoiser&) = delete;

  // The denoised mean of `image` (w*h*3, linear HDR); `image` must hold mean, albedo and normal.
  std::vector<float> denoise(const FrameImage& image, const DenoiseOptions& options);
  std::string device_name() const;  // "CPU", "CUDA", ...: what OIDN_DEVICE_TYPE_DEFAULT picked
  double last_seconds() const { return last_seconds_; }  // wall time of the last denoise(), set-up included

 private:
  void check(const char* what) const;
  void release_filter();
  std::shared_ptr<const OidnLibrary> lib_;
  void* device_ = nullptr;
  void* filter_ = nullptr;
  void* buffers_[4] = {};  // color, albedo, normal, output
  uint32_t width_ = 0, height_ = 0;
  DenoiseOptions options_;
  double last_seconds_ = 0.0;
};

}  // namespace rfpt
