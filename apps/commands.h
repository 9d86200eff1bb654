#pragma once
namespace rfpt {
int render_command(int argc, char** argv);
const char* render_usage();
}  // namespace rfpt
