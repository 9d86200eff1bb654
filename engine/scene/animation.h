#pragma once
// glTF 2.0 animations of node translation, rotation and scale (spec 3.11, interpolation as in its
// Appendix C), kept in the Scene as the file gives them and evaluated on the CPU into the node
// locals. Channels that target morph-target weights are kept (the loader has checked them) but
// not evaluated yet.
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
  // rotations as x, y, z, w. Weights samplers keep no values here (not evaluated yet).
  std::vector<glm::vec4> output;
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
// (Node::rest) back, then the chosen animations' TRS channels write theirs, then
// Scene::update_world() places everything. Channels targeting weights are skipped.
void apply_animations(Scene& scene, const AnimationSelection& selection, double time);

}  // namespace rfpt
