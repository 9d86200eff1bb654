// glTF animations (spec 3.11): samplers and channels checked against the file and kept in
// Scene::animations for engine/scene/animation.cpp to evaluate. The first problem is one
// InputError line naming the animation.
#include <cmath>

#include "scene/gltf_internal.h"

namespace rfpt::gltf {

namespace {

bool finite(const glm::vec4& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z) && std::isfinite(v.w); }

}  // namespace

void Loader::load_animations() {
  for (size_t a = 0; a < model.animations.size(); ++a) {
    const tinygltf::Animation& in = model.animations[a];
    const std::string label = "animation " + std::to_string(a) + (in.name.empty() ? "" : " '" + in.name + "'");
    Animation anim;
    anim.name = in.name;
    // A sampler's output layout depends on the path of the channels that use it.
    std::vector<int> sampler_path(in.samplers.size(), -1);
    std::vector<size_t> sampler_targets(in.samplers.size(), 0);  // weights samplers: the morph targets of the meshes they drive
    for (size_t c = 0; c < in.channels.size(); ++c) {
      const tinygltf::AnimationChannel& ch = in.channels[c];
      const std::string what = label + " channel " + std::to_string(c);
      AnimationChannel out;
      if (ch.target_path == "translation") out.path = AnimationPath::Translation;
      else if (ch.target_path == "rotation") out.path = AnimationPath::Rotation;
      else if (ch.target_path == "scale") out.path = AnimationPath::Scale;
      else if (ch.target_path == "weights") out.path = AnimationPath::Weights;
      else fail(what + ": unknown target path '" + ch.target_path + "' (translation, rotation, scale or weights)");
      if (ch.sampler < 0 || ch.sampler >= (int)in.samplers.size())
        fail(what + ": sampler " + std::to_string(ch.sampler) + " out of range (" + std::to_string(in.samplers.size()) + " samplers)");
      if (ch.target_node < 0 || ch.target_node >= (int)scene.nodes.size())
        fail(what + ": target node " + std::to_string(ch.target_node) + " does not exist (" + std::to_string(scene.nodes.size()) + " nodes)");
      if (out.path != AnimationPath::Weights && scene.nodes[ch.target_node].local.has_matrix)
        fail(what + ": target node " + std::to_string(ch.target_node) + " has a matrix, and glTF animates only translation, rotation and scale");
      int& path = sampler_path[ch.sampler];
      const int this_path = int(out.path);
      // Translation and scale read the same VEC3 layout; rotation and weights each their own.
      auto layout = [](int p) { return p == int(AnimationPath::Scale) ? int(AnimationPath::Translation) : p; };
      if (path >= 0 && layout(path) != layout(this_path))
        fail(what + ": sampler " + std::to_string(ch.sampler) + " is shared by channels of different paths");
      path = this_path;
      if (out.path == AnimationPath::Weights) {
        const tinygltf::Node& target = model.nodes[ch.target_node];
        const size_t targets = target.mesh >= 0 && target.mesh < (int)model.meshes.size() && !model.meshes[target.mesh].primitives.empty()
                                   ? model.meshes[target.mesh].primitives[0].targets.size()
                                   : 0;
        if (targets == 0) fail(what + ": animates the weights of node " + std::to_string(ch.target_node) + ", whose mesh has no morph targets");
        if (sampler_targets[ch.sampler] != 0 && sampler_targets[ch.sampler] != targets)
          fail(what + ": sampler " + std::to_string(ch.sampler) + " drives meshes of different morph-target counts");
        sampler_targets[ch.sampler] = targets;
      }
      out.sampler = uint32_t(ch.sampler);
      out.node = uint32_t(ch.target_node);
      anim.channels.push_back(out);
    }
    for (size_t s = 0; s < in.samplers.size(); ++s) {
      const tinygltf::AnimationSampler& sm = in.samplers[s];
      const std::string what = label + " sampler " + std::to_string(s);
      AnimationSampler out;
      const std::string interp = sm.interpolation.empty() ? "LINEAR" : sm.interpolation;
      if (interp == "STEP") out.interpolation = Interpolation::Step;
      else if (interp == "LINEAR") out.interpolation = Interpolation::Linear;
      else if (interp == "CUBICSPLINE") out.interpolation = Interpolation::CubicSpline;
      else fail(what + ": unknown interpolation '" + interp + "' (STEP, LINEAR or CUBICSPLINE)");
      std::vector<glm::vec4> times = read_floats(sm.input, 1, what + " input", false);
      if (times.empty()) fail(what + ": input has no keys");
      out.input.reserve(times.size());
      for (size_t k = 0; k < times.size(); ++k) {
        const float t = times[k].x;
        if (!std::isfinite(t)) fail(what + ": input time " + std::to_string(k) + " is not finite");
        if (k > 0 && !(t > out.input.back())) fail(what + ": input times are not strictly increasing (key " + std::to_string(k) + ")");
        out.input.push_back(t);
      }
      const int path = sampler_path[s];
      const size_t per_key = out.interpolation == Interpolation::CubicSpline ? 3 : 1;
      if (path < 0) {
        // No channel uses it: nothing says what its outputs hold, so only the input is checked.
      } else if (path == int(AnimationPath::Weights)) {
        std::vector<glm::vec4> w = read_floats(sm.output, 1, what + " output", true);
        const size_t want = times.size() * per_key * sampler_targets[s];
        if (w.size() != want)
          fail(what + ": " + std::to_string(w.size()) + " output weights, but " + std::to_string(times.size()) + " keys" +
               (per_key == 3 ? " x 3 (CUBICSPLINE)" : "") + " x " + std::to_string(sampler_targets[s]) + " morph targets need " + std::to_string(want));
        for (const glm::vec4& v : w) {
          if (!finite(v)) fail(what + ": output has a non-finite value");
          out.weights.push_back(v.x);
        }
        out.weight_count = uint32_t(sampler_targets[s]);
      } else {
        const bool rotation = path == int(AnimationPath::Rotation);
        out.output = read_floats(sm.output, rotation ? 4 : 3, what + " output", rotation);
        if (out.output.size() != times.size() * per_key)
          fail(what + ": " + std::to_string(out.output.size()) + " output values for " + std::to_string(times.size()) + " input keys" +
               (per_key == 3 ? " (CUBICSPLINE needs 3 per key)" : ""));
        for (const glm::vec4& v : out.output)
          if (!finite(v)) fail(what + ": output has a non-finite value");
      }
      anim.samplers.push_back(std::move(out));
    }
    scene.animations.push_back(std::move(anim));
  }
}

}  // namespace rfpt::gltf
