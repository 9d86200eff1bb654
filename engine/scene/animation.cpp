#include "scene/animation.h"

#include <algorithm>
#include <cmath>

#include <glm/gtc/quaternion.hpp>

#include "scene/scene.h"
#include "util/errors.h"

namespace rfpt {

double Animation::duration() const {
  double d = 0.0;
  for (const AnimationSampler& s : samplers)
    if (!s.input.empty()) d = std::max(d, double(s.input.back()));
  return d;
}

namespace {

glm::vec4 normalised(glm::vec4 q) {
  float len = glm::length(q);
  return len > 0.0f ? q / len : glm::vec4(0, 0, 0, 1);
}

// Spherical interpolation along the shorter arc (the two quaternions of one rotation are q and -q).
glm::vec4 slerp_shorter(glm::vec4 a, glm::vec4 b, float u) {
  float d = glm::dot(a, b);
  if (d < 0.0f) {
    b = -b;
    d = -d;
  }
  // Nearly parallel: sin(theta) vanishes and the linear blend is as exact.
  if (d > 0.9995f) return normalised(a + (b - a) * u);
  float theta = std::acos(std::min(d, 1.0f));
  float s = std::sin(theta);
  return normalised(a * (std::sin((1.0f - u) * theta) / s) + b * (std::sin(u * theta) / s));
}

}  // namespace

glm::vec4 sample_animation(const AnimationSampler& s, AnimationPath path, double time) {
  const bool cubic = s.interpolation == Interpolation::CubicSpline;
  const size_t n = s.input.size();
  auto value = [&](size_t k) { return cubic ? s.output[3 * k + 1] : s.output[k]; };
  const bool rotation = path == AnimationPath::Rotation;
  auto finish = [&](glm::vec4 v) { return rotation ? normalised(v) : v; };
  // A weights sampler keeps no values, and a sampler built in memory may lack some.
  if (n == 0 || s.output.size() < n * (cubic ? 3 : 1)) return glm::vec4(0.0f);
  if (!(time > s.input[0])) return finish(value(0));
  if (time >= s.input[n - 1]) return finish(value(n - 1));
  // The key interval [t_k, t_k+1) holding the time.
  size_t k = size_t(std::upper_bound(s.input.begin(), s.input.end(), time, [](double t, float key) { return t < double(key); }) -
                    s.input.begin()) - 1;
  const double t0 = s.input[k], t1 = s.input[k + 1];
  const double dt = t1 - t0;
  const float u = float((time - t0) / dt);
  switch (s.interpolation) {
    case Interpolation::Step: return finish(value(k));
    case Interpolation::Linear:
      if (rotation) return slerp_shorter(value(k), value(k + 1), u);
      return value(k) + (value(k + 1) - value(k)) * u;
    case Interpolation::CubicSpline: {
      const glm::vec4 p0 = value(k), p1 = value(k + 1);
      const glm::vec4 m0 = s.output[3 * k + 2] * float(dt), m1 = s.output[3 * (k + 1)] * float(dt);
      const float u2 = u * u, u3 = u2 * u;
      return finish(p0 * (2 * u3 - 3 * u2 + 1) + m0 * (u3 - 2 * u2 + u) + p1 * (-2 * u3 + 3 * u2) + m1 * (u3 - u2));
    }
  }
  return finish(value(k));
}

std::vector<float> sample_weights(const AnimationSampler& s, double time) {
  const uint32_t w = s.weight_count;
  std::vector<float> out(w, 0.0f);
  const bool cubic = s.interpolation == Interpolation::CubicSpline;
  const size_t n = s.input.size();
  if (n == 0 || w == 0 || s.weights.size() < n * w * (cubic ? 3 : 1)) return out;
  auto at = [&](size_t element, uint32_t i) { return s.weights[element * w + i]; };
  auto value_element = [&](size_t k) { return cubic ? 3 * k + 1 : k; };
  auto copy_key = [&](size_t k) {
    for (uint32_t i = 0; i < w; ++i) out[i] = at(value_element(k), i);
    return out;
  };
  if (!(time > s.input[0])) return copy_key(0);
  if (time >= s.input[n - 1]) return copy_key(n - 1);
  size_t k = size_t(std::upper_bound(s.input.begin(), s.input.end(), time, [](double t, float key) { return t < double(key); }) -
                    s.input.begin()) - 1;
  const double dt = double(s.input[k + 1]) - double(s.input[k]);
  const float u = float((time - s.input[k]) / dt);
  switch (s.interpolation) {
    case Interpolation::Step: return copy_key(k);
    case Interpolation::Linear:
      for (uint32_t i = 0; i < w; ++i) out[i] = at(k, i) + (at(k + 1, i) - at(k, i)) * u;
      return out;
    case Interpolation::CubicSpline: {
      const float u2 = u * u, u3 = u2 * u;
      for (uint32_t i = 0; i < w; ++i) {
        const float p0 = at(3 * k + 1, i), p1 = at(3 * (k + 1) + 1, i);
        const float m0 = at(3 * k + 2, i) * float(dt), m1 = at(3 * (k + 1), i) * float(dt);
        out[i] = p0 * (2 * u3 - 3 * u2 + 1) + m0 * (u3 - 2 * u2 + u) + p1 * (-2 * u3 + 3 * u2) + m1 * (u3 - u2);
      }
      return out;
    }
  }
  return out;
}

AnimationSelection select_animation(const Scene& scene, const std::string& which) {
  if (which == "all") return AnimationSelection{};
  if (which == "none") return AnimationSelection::none();
  for (size_t i = 0; i < scene.animations.size(); ++i)
    if (scene.animations[i].name == which) return AnimationSelection{false, {uint32_t(i)}};
  if (!which.empty() && which.size() <= 9 && which.find_first_not_of("0123456789") == std::string::npos) {
    size_t i = std::stoul(which);
    if (i < scene.animations.size()) return AnimationSelection{false, {uint32_t(i)}};
  }
  std::string have;
  for (size_t i = 0; i < scene.animations.size(); ++i) {
    const std::string& name = scene.animations[i].name;
    have += (i ? ", " : "") + std::to_string(i) + (name.empty() ? "" : " '" + name + "'");
  }
  throw InputError(scene.source + ": no animation '" + which + "' (have: " + (have.empty() ? "none" : have) + ")");
}

void apply_animations(Scene& scene, const AnimationSelection& selection, double time) {
  for (const Animation& a : scene.animations)
    for (const AnimationChannel& c : a.channels) {
      if (c.node >= scene.nodes.size()) continue;
      Node& node = scene.nodes[c.node];
      if (c.path == AnimationPath::Weights) node.weights = node.rest_weights;
      else node.local = node.rest;
    }
  auto play = [&](const Animation& a) {
    for (const AnimationChannel& c : a.channels) {
      if (c.node >= scene.nodes.size() || c.sampler >= a.samplers.size()) continue;
      if (c.path == AnimationPath::Weights) {
        std::vector<float> w = sample_weights(a.samplers[c.sampler], time);
        std::vector<float>& weights = scene.nodes[c.node].weights;
        for (size_t i = 0; i < w.size() && i < weights.size(); ++i) weights[i] = w[i];
        continue;
      }
      const glm::vec4 v = sample_animation(a.samplers[c.sampler], c.path, time);
      NodeTransform& local = scene.nodes[c.node].local;
      switch (c.path) {
        case AnimationPath::Translation: local.translation = glm::vec3(v); break;
        case AnimationPath::Rotation: local.rotation = glm::quat(v.w, v.x, v.y, v.z); break;
        case AnimationPath::Scale: local.scale = glm::vec3(v); break;
        case AnimationPath::Weights: break;
      }
    }
  };
  if (selection.all)
    for (const Animation& a : scene.animations) play(a);
  else
    for (uint32_t i : selection.indices)
      if (i < scene.animations.size()) play(scene.animations[i]);
  scene.update_world();
}

}  // namespace rfpt
