// rfpt devices: every Vulkan device the loader shows, what it offers for tracing, and which
// device and backend `rfpt render` would use, so a user (or scripts/gpu-check.sh) can tell at
// a glance why a machine renders, or why not.
#include <cstdio>
#include <cstring>

#include "apps/args.h"
#include "apps/backend_option.h"
#include "apps/command_guard.h"
#include "apps/commands.h"
#include "vk/context.h"

namespace rfpt {

const char* devices_usage() {
  return "usage: rfpt devices [--device N|NAME] [--backend auto|query|pipeline]\n"
         "  lists every Vulkan device with its driver and whether it has ray queries and a ray-tracing\n"
         "  pipeline, then the device and backend that rfpt render would pick with these options.\n"
         "  Exit code 3 when no device can render.\n";
}

int devices_command(int argc, char** argv) {
  if (argc >= 3 && (!std::strcmp(argv[2], "--help") || !std::strcmp(argv[2], "-h"))) {
    std::fputs(devices_usage(), stdout);
    return kExitOk;
  }
  return run_guarded([&] {
    Args args(argc, argv, 2, {"device", "backend"}, {});
    std::vector<vk::DeviceReport> devices = vk::describe_devices();
    for (size_t i = 0; i < devices.size(); ++i) {
      const vk::DeviceReport& d = devices[i];
      std::printf("device %zu: %s (%s), Vulkan %s, driver %s\n", i, d.name.c_str(), d.type.c_str(), d.api_version.c_str(), d.driver.c_str());
      std::printf("  ray queries: %s, ray-tracing pipeline: %s%s%s\n", d.ray_query ? "yes" : "no", d.ray_tracing_pipeline ? "yes" : "no",
                  d.missing.empty() ? "" : "; unusable: lacks ", d.missing.c_str());
    }
    if (devices.empty()) std::printf("no Vulkan devices\n");
    vk::ContextOptions o;
    o.device = args.get("device", "");
    o.backend = parse_backend(args);
    o.quiet = true;
    vk::Context ctx(o);
    std::printf("rfpt uses: %s with the %s backend\n", ctx.device_name().c_str(), vk::backend_name(vk::resolve_backend(ctx, o.backend)));
    return kExitOk;
  });
}

}  // namespace rfpt
