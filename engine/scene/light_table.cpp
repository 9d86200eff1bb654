#include "scene/light_table.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace rfpt {

namespace {
constexpr double kPi = 3.14159265358979323846;
double luminance(const glm::vec3& c) { return 0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z; }
}  // namespace

std::string describe_lights(const Scene& scene) {
  size_t triangles = 0;
  for (const Instance& inst : scene.instances)
    for (const Primitive& p : scene.meshes[inst.mesh].primitives) {
      const glm::vec4& e = scene.materials[p.material].emission;
      if (e.x > 0.0f || e.y > 0.0f || e.z > 0.0f) triangles += p.index_count / 3;
    }
  size_t kinds[3] = {0, 0, 0};
  for (const gpu::PunctualLight& l : scene.punctual_lights) ++kinds[std::min<uint32_t>((uint32_t)l.direction_type.w, 2u)];
  std::string out;
  auto add = [&](size_t n, const char* one, const char* many) {
    if (n) out += (out.empty() ? "" : ", ") + std::to_string(n) + " " + (n == 1 ? one : many);
  };
  add(triangles, "emissive triangle", "emissive triangles");
  add(kinds[RFPT_LIGHT_POINT], "point light", "point lights");
  add(kinds[RFPT_LIGHT_SPOT], "spot light", "spot lights");
  add(kinds[RFPT_LIGHT_DIRECTIONAL], "directional light", "directional lights");
  if (scene.environment.present) out += (out.empty() ? "" : ", ") + std::string("environment ") + scene.environment.source;
  return out.empty() ? "none" : out;
}

LightTable build_light_table(const Scene& scene, uint32_t emitter_count, double triangle_power) {
  LightTable t;
  t.info.emitter_count = emitter_count;
  // Distant lights deliver their power onto the disk the scene's bounding sphere presents.
  glm::vec3 extent = scene.bounds_max - scene.bounds_min;
  double radius = 0.5 * glm::length(glm::dvec3(extent));
  if (!(radius > 0.0) || !std::isfinite(radius)) radius = 1.0;
  const double disk = kPi * radius * radius;
  t.triangle_power = emitter_count ? kPi * triangle_power : 0.0;

  std::vector<double> power;
  for (const gpu::PunctualLight& l : scene.punctual_lights) {
    double i = luminance(glm::vec3(l.intensity));
    uint32_t type = (uint32_t)l.direction_type.w;
    double p = type == RFPT_LIGHT_POINT ? 4.0 * kPi * i
             : type == RFPT_LIGHT_SPOT  ? 2.0 * kPi * (1.0 - 0.5 * (l.cone.x + l.cone.y)) * i
                                        : disk * i;
    power.push_back(std::isfinite(p) && p > 0.0 ? p : 0.0);
    t.punctual_power += power.back();
  }
  double cdf = 0.0;
  for (size_t k = 0; k < scene.punctual_lights.size(); ++k) {
    gpu::PunctualLight l = scene.punctual_lights[k];
    double pmf = t.punctual_power > 0.0 ? power[k] / t.punctual_power : 0.0;
    cdf += pmf;
    l.intensity.w = (float)pmf;
    l.cone.z = (float)cdf;
    t.punctual.push_back(l);
  }
  // Close the CDF at exactly 1 from the last light with a non-zero pmf on.
  for (size_t k = t.punctual.size(); k-- > 0;)
    if (t.punctual[k].intensity.w > 0.0f) {
      for (size_t j = k; j < t.punctual.size(); ++j) t.punctual[j].cone.z = 1.0f;
      break;
    }
  t.info.punctual_count = t.punctual_power > 0.0 ? (uint32_t)t.punctual.size() : 0u;

  const Environment& env = scene.environment;
  if (env.present && env.width > 0 && env.height > 0) {
    const uint32_t w = env.width, h = env.height;
    t.env_texels.resize(size_t(w) * h);
    t.env_cdf.assign(size_t(h + 1) + size_t(h) * (w + 1), 0.0f);
    std::vector<double> weight(size_t(w) * h), row_sum(h, 0.0);
    double total = 0.0;
    for (uint32_t y = 0; y < h; ++y) {
      double sin_theta = std::sin(kPi * (y + 0.5) / h);
      for (uint32_t x = 0; x < w; ++x) {
        size_t i = size_t(y) * w + x;
        glm::vec3 rgb(env.rgb[i * 3], env.rgb[i * 3 + 1], env.rgb[i * 3 + 2]);
        double l = luminance(rgb * env.tint);
        weight[i] = std::isfinite(l) && l > 0.0 ? l * sin_theta : 0.0;
        row_sum[y] += weight[i];
        t.env_texels[i] = glm::vec4(rgb, 0.0f);
      }
      total += row_sum[y];
    }
    if (total > 0.0) {
      double m = 0.0;
      for (uint32_t y = 0; y < h; ++y) {
        m += row_sum[y] / total;
        t.env_cdf[y + 1] = (float)m;
        float* cond = &t.env_cdf[size_t(h + 1) + size_t(y) * (w + 1)];
        double c = 0.0;
        for (uint32_t x = 0; x < w; ++x) {
          size_t i = size_t(y) * w + x;
          c += row_sum[y] > 0.0 ? weight[i] / row_sum[y] : 1.0 / w;
          cond[x + 1] = (float)c;
          t.env_texels[i].w = (float)(weight[i] / total);
        }
        cond[w] = 1.0f;
      }
      t.env_cdf[h] = 1.0f;
      // Integral of the luminance over the sphere: each texel spans (2 pi / W)(pi / H) sin(theta).
      t.environment_power = disk * total * 2.0 * kPi * kPi / (double(w) * h);
    }
    t.info.env_width = w;
    t.info.env_height = h;
    t.info.env_tint = glm::vec4(env.tint, env.visible ? 1.0f : 0.0f);
    double a = env.rotate_degrees * kPi / 180.0;
    t.info.env_rotation = glm::vec4((float)std::cos(a), (float)std::sin(a), 0.0f, 0.0f);
  }

  double all = t.triangle_power + t.punctual_power + t.environment_power;
  if (all > 0.0 && std::isfinite(all)) {
    double c0 = t.triangle_power / all, c1 = (t.triangle_power + t.punctual_power) / all;
    // The last category with power closes the CDF at exactly 1, so rounding never picks a
    // category that has none (z stays 0 only when the scene has no light at all).
    if (t.environment_power == 0.0) {
      c1 = 1.0;
      if (t.punctual_power == 0.0) c0 = 1.0;
    }
    t.info.category_cdf = glm::vec4((float)c0, (float)c1, 1.0f, 0.0f);
  }
  return t;
}

}  // namespace rfpt
