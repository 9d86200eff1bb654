// Path tracing: the trace pass's accumulation is the image. The reference every other method is
// measured against, and what radiance filtering converges to.
#include "methods/method.h"
#include "render/render_settings.h"

namespace rfpt {

const MethodInfo& path_tracing_method() {
  static const MethodInfo info = [] {
    MethodInfo m;
    m.id = Method::PathTracing;
    m.name = "pt";
    m.label = "PT";
    m.summary = "path tracing";
    m.trace_flags = [](const RenderSettings&) { return 0u; };
    m.buffers = [](const RenderSettings&, uint32_t, uint32_t, std::vector<BufferNeed>*) {};
    m.dependency_radius = [](const RenderSettings&, uint32_t) { return 0u; };
    m.check = [](const RenderSettings&) { return std::string(); };
    m.create = [](const MethodSetup&) -> std::unique_ptr<RenderMethod> { return std::make_unique<RenderMethod>(); };
    return m;
  }();
  return info;
}

}  // namespace rfpt
