// rfpt: a radiance-filtered path tracer. Subcommands dispatch to apps/*_command.cpp.
#include <cstdio>
#include <cstring>
#include <string>

#include "apps/commands.h"
#include "util/errors.h"

static const char* kUsage =
    "rfpt - radiance-filtered path tracer (Vulkan ray queries)\n"
    "\n"
    "usage: rfpt <command> [options]\n"
    "\n"
    "commands:\n"
    "  render SCENE --out FILE.exr   render a glTF scene (.gltf/.glb) or builtin:cornell|furnace\n"
    "\n"
    "rfpt <command> --help describes every option of a command.\n"
    "exit codes: 0 success, 2 bad input or usage, 3 device or driver failure\n";

int main(int argc, char** argv) {
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h") || !std::strcmp(argv[1], "help")) {
    std::fputs(kUsage, argc < 2 ? stderr : stdout);
    return argc < 2 ? rfpt::kExitBadInput : rfpt::kExitOk;
  }
  std::string cmd = argv[1];
  if (cmd == "render") return rfpt::render_command(argc, argv);
  std::fprintf(stderr, "rfpt: unknown command '%s' (see rfpt --help)\n", cmd.c_str());
  return rfpt::kExitBadInput;
}
