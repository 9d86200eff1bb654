#include "denoise/oidn.h"

#include <dlfcn.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>

#include "util/errors.h"

namespace rfpt {

// The few entry points of OIDN 2.x's C API that rfpt uses (include/OpenImageDenoise/oidn.h),
// declared here so that the build needs no OIDN headers. Handles are opaque pointers; the enums
// are ints with OIDN's values.
struct OidnApi {
  using Device = void*;
  using Filter = void*;
  using Buffer = void*;
  Device (*oidnNewDevice)(int type);
  void (*oidnCommitDevice)(Device);
  void (*oidnReleaseDevice)(Device);
  int (*oidnGetDeviceError)(Device, const char** message);
  int (*oidnGetDeviceInt)(Device, const char* name);
  Buffer (*oidnNewBuffer)(Device, size_t bytes);
  void (*oidnWriteBuffer)(Buffer, size_t offset, size_t bytes, const void* src);
  void (*oidnReadBuffer)(Buffer, size_t offset, size_t bytes, void* dst);
  void (*oidnReleaseBuffer)(Buffer);
  Filter (*oidnNewFilter)(Device, const char* type);
  void (*oidnSetFilterImage)(Filter, const char* name, Buffer, int format, size_t width, size_t height, size_t byte_offset,
                             size_t pixel_stride, size_t row_stride);
  void (*oidnSetFilterBool)(Filter, const char* name, bool value);
  void (*oidnSetFilterInt)(Filter, const char* name, int value);
  void (*oidnCommitFilter)(Filter);
  void (*oidnExecuteFilter)(Filter);
  void (*oidnReleaseFilter)(Filter);
};

namespace {
constexpr int kDeviceTypeDefault = 0;  // OIDN_DEVICE_TYPE_DEFAULT: the best device OIDN finds
constexpr int kFormatFloat3 = 3;       // OIDN_FORMAT_FLOAT3
}  // namespace

const char* denoise_quality_word(DenoiseQuality q) {
  switch (q) {
    case DenoiseQuality::Fast: return "fast";
    case DenoiseQuality::Balanced: return "balanced";
    case DenoiseQuality::High: return "high";
  }
  return "high";
}

bool parse_denoise_quality(const std::string& s, DenoiseQuality* q) {
  for (DenoiseQuality c : {DenoiseQuality::Fast, DenoiseQuality::Balanced, DenoiseQuality::High})
    if (s == denoise_quality_word(c)) {
      *q = c;
      return true;
    }
  return false;
}

OidnLibrary::OidnLibrary(const std::vector<std::string>& candidates) {
  for (const std::string& name : candidates) {
    dlerror();
    void* h = dlopen(name.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!h) {
      const char* e = dlerror();
      failure_ += std::string(failure_.empty() ? "" : "; ") + (e ? e : name + ": cannot be loaded");
      continue;
    }
    auto api = std::make_unique<OidnApi>();
    std::string missing;
    auto bind = [&](auto& fn, const char* symbol) {
      void* p = dlsym(h, symbol);
      if (!p && missing.empty()) missing = symbol;
      std::memcpy(&fn, &p, sizeof p);  // object to function pointer, as POSIX allows
    };
#define RFPT_OIDN_BIND(fn) bind(api->fn, #fn)
    RFPT_OIDN_BIND(oidnNewDevice);
    RFPT_OIDN_BIND(oidnCommitDevice);
    RFPT_OIDN_BIND(oidnReleaseDevice);
    RFPT_OIDN_BIND(oidnGetDeviceError);
    RFPT_OIDN_BIND(oidnGetDeviceInt);
    RFPT_OIDN_BIND(oidnNewBuffer);
    RFPT_OIDN_BIND(oidnWriteBuffer);
    RFPT_OIDN_BIND(oidnReadBuffer);
    RFPT_OIDN_BIND(oidnReleaseBuffer);
    RFPT_OIDN_BIND(oidnNewFilter);
    RFPT_OIDN_BIND(oidnSetFilterImage);
    RFPT_OIDN_BIND(oidnSetFilterBool);
    RFPT_OIDN_BIND(oidnSetFilterInt);
    RFPT_OIDN_BIND(oidnCommitFilter);
    RFPT_OIDN_BIND(oidnExecuteFilter);
    RFPT_OIDN_BIND(oidnReleaseFilter);
#undef RFPT_OIDN_BIND
    if (!missing.empty()) {
      failure_ += std::string(failure_.empty() ? "" : "; ") + name + " has no " + missing + " (not OIDN 2.x)";
      dlclose(h);
      continue;
    }
    handle_ = h;
    api_ = std::move(api);
    path_ = name;
    failure_.clear();
    return;
  }
  if (candidates.empty()) failure_ = "no library to try";
}

OidnLibrary::~OidnLibrary() {
  // OIDN's device modules keep threads and static state; unloading them while the process runs
  // on gains nothing and has crashed some TBB versions at exit, so the handle stays open.
  api_.reset();
}

Denoiser::Denoiser(std::shared_ptr<const OidnLibrary> library) : lib_(std::move(library)) {
  if (!lib_ || !lib_->loaded()) throw InputError("Intel Open Image Denoise is not loaded");
  const OidnApi& a = lib_->api();
  device_ = a.oidnNewDevice(kDeviceTypeDefault);
  if (!device_) throw DeviceError("Intel Open Image Denoise: no device could be created");
  a.oidnCommitDevice(device_);
  check("creating its device");
}

Denoiser::~Denoiser() {
  release_filter();
  if (device_) lib_->api().oidnReleaseDevice(device_);
}

void Denoiser::release_filter() {
  const OidnApi& a = lib_->api();
  if (filter_) a.oidnReleaseFilter(filter_);
  filter_ = nullptr;
  for (void*& b : buffers_) {
    if (b) a.oidnReleaseBuffer(b);
    b = nullptr;
  }
  width_ = height_ = 0;
}

void Denoiser::check(const char* what) const {
  const char* message = nullptr;
  int code = lib_->api().oidnGetDeviceError(device_, &message);
  if (code != 0)
    throw DeviceError(std::string("Intel Open Image Denoise failed ") + what + ": " + (message && *message ? message : "error " + std::to_string(code)));
}

std::string Denoiser::device_name() const {
  switch (lib_->api().oidnGetDeviceInt(device_, "type")) {
    case 1: return "CPU";
    case 2: return "SYCL";
    case 3: return "CUDA";
    case 4: return "HIP";
    case 5: return "Metal";
    default: return "unknown";
  }
}

std::vector<float> Denoiser::denoise(const FrameImage& image, const DenoiseOptions& options) {
  const size_t n = size_t(image.width) * image.height * 3;
  if (n == 0 || image.mean.size() != n) throw std::invalid_argument("denoise: the image has no mean of its size");
  if (options.use_aux && (image.albedo.size() != n || image.normal.size() != n))
    throw std::invalid_argument("denoise: the image lacks its albedo or normal AOV");
  const auto t0 = std::chrono::steady_clock::now();
  const OidnApi& a = lib_->api();
  const size_t bytes = n * sizeof(float);
  if (!filter_ || image.width != width_ || image.height != height_ || options.quality != options_.quality ||
      options.clean_aux != options_.clean_aux || options.use_aux != options_.use_aux) {
    release_filter();
    for (int k = 0; k < 4; ++k) {
      buffers_[k] = a.oidnNewBuffer(device_, bytes);
      check("allocating its buffers");
    }
    filter_ = a.oidnNewFilter(device_, "RT");
    check("creating the RT filter");
    auto image_arg = [&](const char* name, void* buffer) {
      a.oidnSetFilterImage(filter_, name, buffer, kFormatFloat3, image.width, image.height, 0, 0, 0);
    };
    image_arg("color", buffers_[0]);
    if (options.use_aux) {
      image_arg("albedo", buffers_[1]);
      image_arg("normal", buffers_[2]);
    }
    image_arg("output", buffers_[3]);
    a.oidnSetFilterBool(filter_, "hdr", true);
    a.oidnSetFilterBool(filter_, "cleanAux", options.use_aux && options.clean_aux);
    a.oidnSetFilterInt(filter_, "quality", int(options.quality));
    a.oidnCommitFilter(filter_);
    check("setting up the RT filter");
    width_ = image.width;
    height_ = image.height;
    options_ = options;
  }
  // OIDN expects finite, non-negative colour, albedo in [0, 1] and normals in [-1, 1]; a pixel
  // outside that (a NaN a light gave, an estimator's negative value) would smear into its
  // neighbourhood.
  std::vector<float> staged(n);
  auto stage = [&](void* buffer, const std::vector<float>& src, float lo, float hi) {
    for (size_t i = 0; i < n; ++i) staged[i] = std::isfinite(src[i]) ? std::clamp(src[i], lo, hi) : 0.0f;
    a.oidnWriteBuffer(buffer, 0, bytes, staged.data());
  };
  stage(buffers_[0], image.mean, 0.0f, std::numeric_limits<float>::max());
  if (options.use_aux) {
    stage(buffers_[1], image.albedo, 0.0f, 1.0f);
    stage(buffers_[2], image.normal, -1.0f, 1.0f);
  }
  a.oidnExecuteFilter(filter_);
  check("denoising");
  std::vector<float> out(n);
  a.oidnReadBuffer(buffers_[3], 0, bytes, out.data());
  check("reading its output");
  last_seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace rfpt
