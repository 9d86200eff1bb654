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
    "  diff A.exr B.exr              error metrics of A against the reference B (relmse, mse, smape)\n"
    "\n"
    "rfpt <command> --help describes every option of a command.\n"
    "exit codes: 0 success, 2 bad input or usage, 3 device or driver failure\n";

int main(int argc, char** argv) {
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h") || !std::strcmp(argv[1], "help")) {
    std::FILE* out = argc < 2 ? stderr : stdout;
    std::fputs(kUsage, out);
    std::fputs("\n", out);
    std::fputs(rfpt::render_usage(), out);
    std::fputs("\n", out);
    std::fputs(rfpt::diff_usage(), out);
    return argc < 2 ? rfpt::kExitBadInput : rfpt::kExitOk;
  }
  std::string cmd = argv[1];
  if (cmd == "render") return rfpt::render_command(argc, argv);
  if (cmd == "diff") return rfpt::diff_command(argc, argv);
  std::fprintf(stderr, "rfpt: unknown command '%s' (see rfpt --help)\n", cmd.c_str());
  return rfpt::kExitBadInput;
}
