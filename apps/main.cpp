// rfpt: a radiance-filtered path tracer. Subcommands dispatch to apps/*_command.cpp.
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "apps/commands.h"
#include "util/errors.h"

static const char* kUsage =
    "rfpt - radiance-filtered path tracer (Vulkan ray queries)\n"
    "\n"
    "usage: rfpt <command> [options]\n"
    "\n"
    "commands:\n"
    "  render SCENE --out FILE.exr   render a glTF scene (.gltf/.glb) or builtin:cornell|furnace\n"
    "  view SCENE                    a window in which the scene converges progressively (camera, methods, AOVs)\n"
    "  diff A.exr B.exr              error metrics of A against the reference B (relmse, mse, smape, flip)\n"
    "  png IN.exr --out OUT.png      the PNG rfpt render --png writes for an image, from its EXR\n"
    "  batch SCENE [options]         render frame after frame of one scene from job lines on stdin, the\n"
    "                                scene loaded and built once (what scripts/rfpt-farm's workers run)\n"
    "  devices                       the Vulkan devices, what each offers for tracing, and which rfpt uses\n"
    "  compare SCENE --out DIR       error against time of several methods, with a reference, plots and\n"
    "                                an HTML report (tools/rfpt_compare.py; needs python3 and tools/requirements.txt)\n"
    "\n"
    "rfpt <command> --help describes every option of a command.\n"
    "exit codes: 0 success, 2 bad input or usage, 3 device or driver failure\n";

// rfpt compare: runs python3 TOOLS/rfpt_compare.py with the remaining arguments. TOOLS is found
// from the executable's own path (/proc/self/exe), so build/rfpt works from any directory:
// EXE_DIR/../tools (a build folder in the repository) or EXE_DIR/tools. RFPT_PYTHON overrides the
// interpreter. The script drives this same binary (RFPT_BINARY).
static int compare_command(int argc, char** argv) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) exe = fs::absolute(argv[0], ec);
  fs::path script;
  for (const fs::path& dir : {exe.parent_path() / ".." / "tools", exe.parent_path() / "tools"}) {
    fs::path p = dir / "rfpt_compare.py";
    if (fs::is_regular_file(p, ec)) {
      script = fs::weakly_canonical(p, ec);
      break;
    }
  }
  if (script.empty()) {
    std::fprintf(stderr, "rfpt: error: compare: tools/rfpt_compare.py not found next to %s (looked in %s/../tools and %s/tools)\n",
                 exe.c_str(), exe.parent_path().c_str(), exe.parent_path().c_str());
    return rfpt::kExitBadInput;
  }
  const char* env_python = std::getenv("RFPT_PYTHON");
  std::string python = env_python && *env_python ? env_python : "python3";
  setenv("RFPT_BINARY", exe.c_str(), 1);
  std::vector<std::string> args{python, script.string()};
  for (int i = 2; i < argc; ++i) args.push_back(argv[i]);
  std::vector<char*> cargs;
  for (auto& a : args) cargs.push_back(a.data());
  cargs.push_back(nullptr);
  std::fflush(stdout);
  execvp(python.c_str(), cargs.data());
  int err = errno;
  if (err == ENOENT)
    std::fprintf(stderr, "rfpt: error: compare needs Python 3: '%s' not found (install it: bash scripts/install-deps.sh)\n", python.c_str());
  else
    std::fprintf(stderr, "rfpt: error: compare: cannot run %s: %s\n", python.c_str(), std::strerror(err));
  return rfpt::kExitBadInput;
}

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
  if (cmd == "batch") return rfpt::batch_command(argc, argv);
  if (cmd == "devices") return rfpt::devices_command(argc, argv);
  if (cmd == "diff") return rfpt::diff_command(argc, argv);
  if (cmd == "png") return rfpt::png_command(argc, argv);
  if (cmd == "view") return rfpt::view_command(argc, argv);
  if (cmd == "compare") return compare_command(argc, argv);
  std::fprintf(stderr, "rfpt: unknown command '%s' (see rfpt --help)\n", cmd.c_str());
  return rfpt::kExitBadInput;
}
