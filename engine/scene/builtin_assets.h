#pragma once
// glTF text of the scenes in assets/, embedded at build time so builtin:NAME needs no files.
#include <cstddef>

namespace rfpt {
struct BuiltinAsset {
  const char* name;
  const char* gltf;
};
extern const BuiltinAsset kBuiltinAssets[];
extern const size_t kBuiltinAssetCount;
}  // namespace rfpt
