#pragma once
// The glTF extensions rfpt implements: the one list that decides whether a file's
// `extensionsRequired` can be honoured. A required extension missing here (Draco or meshopt
// compression, say) stops the load with a one-line error naming it, before anything reads the
// data it changes. The list is what the loader implements (punctual lights, transmission, IOR, volume, texture
// transform and the other material extensions of docs/materials.md).
// KHR_mesh_quantization is not listed: POSITION and NORMAL must be float here (read_floats takes
// normalized integers for TEXCOORD_0 only).
#include <string>
#include <vector>

namespace rfpt {

inline const std::vector<std::string>& implemented_gltf_extensions() {
  static const std::vector<std::string> list = {
      "KHR_lights_punctual",          "KHR_materials_emissive_strength", "KHR_materials_specular",
      "KHR_materials_transmission",   "KHR_materials_ior",               "KHR_materials_volume",
      "KHR_texture_transform",
  };
  return list;
}

// The entries of `required` that rfpt does not implement, in file order, without repeats.
inline std::vector<std::string> unimplemented_gltf_extensions(const std::vector<std::string>& required) {
  std::vector<std::string> out;
  const auto& have = implemented_gltf_extensions();
  for (const auto& e : required) {
    bool known = false, seen = false;
    for (const auto& h : have) known = known || h == e;
    for (const auto& o : out) seen = seen || o == e;
    if (!known && !seen) out.push_back(e);
  }
  return out;
}

}  // namespace rfpt
