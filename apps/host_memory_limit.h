#pragma once
// RFPT_HOST_MEMORY_LIMIT: a cap, in bytes, on the host memory a render may plan for, below what
// the system reports (tests use it to be refused without exhausting the machine). Read here, in
// the commands; the engine takes it as a setting.
#include <cstdlib>

#include "render/tiled_render.h"

namespace rfpt {

// A value that is not a whole number of bytes sets no cap.
inline HostMemoryLimit host_memory_limit_from_environment() {
  HostMemoryLimit limit;
  if (const char* env = std::getenv("RFPT_HOST_MEMORY_LIMIT"); env && *env) {
    char* end = nullptr;
    unsigned long long v = std::strtoull(env, &end, 10);
    if (end && *end == '\0') {
      limit.bytes = v;
      limit.name = "RFPT_HOST_MEMORY_LIMIT";
    }
  }
  return limit;
}

}  // namespace rfpt
