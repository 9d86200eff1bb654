#include "scene/environment.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>

#include "io/hdr_reader.h"
#include "io/image_io.h"
#include "util/errors.h"

namespace rfpt {

namespace {

// Texels the sampling tables may hold: one vec4 per texel must fit one storage buffer
// (128 MiB on lavapipe), so larger maps are box-filtered down by halves.
constexpr size_t kMaxEnvTexels = size_t(4096) * 2048;

bool ends_with_ci(const std::string& s, const std::string& suffix) {
  if (s.size() < suffix.size()) return false;
  for (size_t i = 0; i < suffix.size(); ++i)
    if (std::tolower((unsigned char)s[s.size() - suffix.size() + i]) != suffix[i]) return false;
  return true;
}

void halve(Environment& e) {
  uint32_t w = std::max(1u, e.width / 2), h = std::max(1u, e.height / 2);
  std::vector<float> out(size_t(w) * h * 3, 0.0f);
  for (uint32_t y = 0; y < h; ++y)
    for (uint32_t x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) {
        double s = 0.0;
        int n = 0;
        for (uint32_t dy = 0; dy < 2; ++dy)
          for (uint32_t dx = 0; dx < 2; ++dx) {
            uint32_t sx = std::min(e.width - 1, x * 2 + dx), sy = std::min(e.height - 1, y * 2 + dy);
            s += e.rgb[(size_t(sy) * e.width + sx) * 3 + c];
            ++n;
          }
        out[(size_t(y) * w + x) * 3 + c] = float(s / n);
      }
  e.width = w;
  e.height = h;
  e.rgb.swap(out);
}

}  // namespace

Environment load_environment_image(const std::string& path) {
  Environment e;
  e.source = path;
  if (ends_with_ci(path, ".hdr")) {
    std::ifstream f(path, std::ios::binary);
    if (!f) throw InputError(path + ": cannot open the environment image");
    std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    e.rgb = decode_radiance_hdr(bytes.data(), bytes.size(), path, &e.width, &e.height);
  } else if (ends_with_ci(path, ".exr")) {
    RgbImage img = read_exr(path);
    e.width = (uint32_t)img.width;
    e.height = (uint32_t)img.height;
    e.rgb = std::move(img.rgb);
  } else {
    throw InputError(path + ": unknown environment format (use an equirectangular .hdr or .exr)");
  }
  if (e.width < 1 || e.height < 1) throw InputError(path + ": the environment image is empty");
  for (size_t i = 0; i < e.rgb.size(); ++i)
    if (!std::isfinite(e.rgb[i]) || e.rgb[i] < 0.0f)
      throw InputError(path + ": texel " + std::to_string(i / 3) + " of the environment is negative or not finite");
  size_t original = size_t(e.width) * e.height;
  while (size_t(e.width) * e.height > kMaxEnvTexels) halve(e);
  if (size_t(e.width) * e.height != original)
    e.source += " (box-filtered to " + std::to_string(e.width) + "x" + std::to_string(e.height) + ")";
  e.present = true;
  return e;
}

Environment constant_environment(const glm::vec3& color) {
  Environment e;
  e.present = true;
  e.width = 64;
  e.height = 32;
  e.rgb.resize(size_t(e.width) * e.height * 3);
  for (size_t i = 0; i < size_t(e.width) * e.height; ++i)
    for (int c = 0; c < 3; ++c) e.rgb[i * 3 + c] = color[c];
  char buf[96];
  std::snprintf(buf, sizeof buf, "constant %g,%g,%g", color.x, color.y, color.z);
  e.source = buf;
  return e;
}

void apply_environment(Scene& scene, const EnvironmentOptions& o) {
  if (o.file == "none") {
    scene.environment = Environment{};
    return;
  }
  Environment e;
  if (o.constant) {
    e = constant_environment(o.color);
  } else if (!o.file.empty()) {
    e = load_environment_image(o.file);
  } else {
    bool has_light = (scene.features() & RFPT_FEATURE_EMISSIVE) || !scene.punctual_lights.empty();
    if (has_light) return;
    e = constant_environment(glm::vec3(1.0f));
    e.source = "default";
    scene.warnings.push_back(scene.source + ": the scene has no light (no emissive surface, no KHR_lights_punctual light, no --env): "
                             "lit by a uniform white environment of radiance 1 (--env none turns it off)");
  }
  e.tint = glm::vec3(o.strength);
  e.rotate_degrees = o.rotate_degrees;
  e.visible = o.visible;
  scene.environment = std::move(e);
}

}  // namespace rfpt
