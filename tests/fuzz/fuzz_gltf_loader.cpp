// libFuzzer target for the glTF loader: each input is a .gltf (JSON) or .glb (it starts with
// "glTF") held in memory, loaded by load_scene_from_memory (embedded buffers and images only;
// nothing is read from disk). A clean InputError is the expected outcome of a bad input; any other
// exception, crash, sanitizer report, leak or hang is a finding.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include "scene/scene.h"
#include "util/errors.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    rfpt::Scene scene = rfpt::load_scene_from_memory(data, size, "fuzz-input");
    // Touch what a renderer would read, so a Scene with inconsistent counts shows up under ASan.
    for (const auto& inst : scene.instances)
      for (const auto& p : scene.meshes.at(inst.mesh).primitives) {
        if (p.index_count % 3 != 0 || p.first_index + size_t(p.index_count) > scene.indices.size() ||
            p.vertex_offset + size_t(p.vertex_count) > scene.vertices.size() || p.material >= scene.materials.size())
          std::abort();
        for (uint32_t i = 0; i < p.index_count; ++i)
          if (scene.indices[p.first_index + i] >= p.vertex_count) std::abort();
      }
    for (const auto& t : scene.textures)
      if (t.image >= scene.images.size() || scene.images[t.image].rgba8.size() != size_t(scene.images[t.image].width) * scene.images[t.image].height * 4)
        std::abort();
    for (const auto& m : scene.materials)
      for (int t : {m.base_color_tex, m.metallic_roughness_tex, m.normal_tex, m.emissive_tex})
        if (t != RFPT_NO_TEXTURE && (t < 0 || size_t(t) >= scene.textures.size())) std::abort();
    // Posing reads every sampler the loader accepted, before, inside and after its keys; a pose
    // that leaves a camera or light without a direction is an InputError like a bad file.
    if (!scene.animations.empty())
      for (double t : {-1.0, 0.37, 1e9}) rfpt::apply_animations(scene, rfpt::AnimationSelection{}, t);
    if (std::getenv("RFPT_FUZZ_VERBOSE")) std::fprintf(stderr, "loaded: %zu triangles, %zu images\n", scene.triangle_count(), scene.images.size());
  } catch (const rfpt::InputError& e) {
    static const bool verbose = std::getenv("RFPT_FUZZ_VERBOSE") != nullptr;  // to see why a seed is rejected
    if (verbose) std::fprintf(stderr, "InputError: %s\n", e.what());
  }
  return 0;
}
