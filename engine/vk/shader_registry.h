#pragma once
// Shaders are compiled by glslangValidator at build time and linked in (cmake/EmbedShaders.cmake).
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace rfpt {
struct EmbeddedShader {
  const char* name;
  const uint32_t* words;
  size_t word_count;
};
extern const EmbeddedShader kEmbeddedShaders[];
extern const size_t kEmbeddedShaderCount;

// Throws std::runtime_error when no shader of that name was built.
const EmbeddedShader& find_shader(const std::string& name);
}  // namespace rfpt
