#pragma once
// --backend auto|query|pipeline, shared by `rfpt render`, `rfpt view` and the benchmarks.
#include <string>

#include "args.h"
#include "vk/context.h"

namespace rfpt {

#define RFPT_BACKEND_OPTION_USAGE \
         "  --backend auto|query|pipeline  how rays are traced: ray queries in a compute shader (query)\n" \
         "                       or a ray-tracing pipeline (pipeline: VK_KHR_ray_tracing_pipeline); auto\n" \
         "                       (default): query where the device has ray queries, else pipeline. Both\n" \
         "                       give the same image; a backend the device lacks is exit code 3\n"

inline vk::TraceBackend parse_backend(const Args& args) {
  std::string b = args.get("backend", "auto");
  if (b == "auto") return vk::TraceBackend::Auto;
  if (b == "query") return vk::TraceBackend::Query;
  if (b == "pipeline") return vk::TraceBackend::Pipeline;
  throw InputError("--backend must be auto, query or pipeline, got '" + b + "'");
}

}  // namespace rfpt
