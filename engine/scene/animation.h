#pragma once
// glTF 2.0 animations of node translation, rotation, scale and morph-target weights (spec 3.11,
// interpolation as in its Appendix C), kept in the Scene as the file gives them and evaluated on
// the CPU into the node locals and weights.
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace rfpt {

struct Scene;

enum class AnimationPath { Translation, Rotation, Scale, Weights };
enum class Interpolation { Step, Linear, CubicSpline };

struct AnimationSampler {
  Interpolation interpolation = Interpolation::Linear;
  std::vector<float> input;  // key times in seconds, strictly increasing, at least one
  // One value per key (CUBICSPLINE: in-tangent, value, out-tangent per key), unused components 0;
  // rotations as x, y, z, w. Empty for a weights sampler, which keeps its values in `weights`.
  std::vector<glm::vec4> output;
  // A weights sampler's values: weight_count floats per value, in the order of `output`.
  std::vector<float> weights;
  uint32_t weight_count = 0;
};

struct AnimationChannel {
  uint32_t sampler = 0;  // into Animation::samplers
  uint32_t node = 0;     // into Scene::nodes
  AnimationPath path = AnimationPath::Translation;
};

struct Animation {
  std::string name;  // as in the file; may be empty
  std::vector<AnimationChannel> channels;
  std::vector<AnimationSampler> samplers;
  double duration() const;  // the last key time over all samplers
};

// The value of a translation, scale or rotation sampler at `time` (seconds): the first value
// before the first key, the last after the last. A rotation comes back normalised (x, y, z, w).
glm::vec4 sample_animation(const AnimationSampler& sampler, AnimationPath path, double time);
// The morph-target weights of a weights sampler at `time` (weight_count of them), interpolated
// component by component as a translation is.
std::vector<float> sample_weights(const AnimationSampler& sampler, double time);

// Which of Scene::animations play. Every chosen one plays at the same time; where two write the
// same node property, the later one in the file wins.
struct AnimationSelection {
  bool all = true;
  std::vector<uint32_t> indices;  // with all false; empty: none, the rest pose
  static AnimationSelection none() { return AnimationSelection{false, {}}; }
};

// "all", "none", an animation's name or its index in the file. Throws InputError
// ("SOURCE: no animation 'X' (have: ...)") for one the scene does not have.
AnimationSelection select_animation(const Scene& scene, const std::string& which);

// Poses the scene at `time`: every node that some animation targets gets its rest local
// (Node::rest) and rest weights back, then the chosen animations' channels write theirs, then
// Scene::update_world() places everything.
void apply_animations(Scene& scene, const AnimationSelection& selection, double time);

}  // namespace rfpt
