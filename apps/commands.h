#pragma once
namespace rfpt {
int render_command(int argc, char** argv);
const char* render_usage();
int diff_command(int argc, char** argv);
const char* diff_usage();
int png_command(int argc, char** argv);
const char* png_usage();
int view_command(int argc, char** argv);
const char* view_usage();
int devices_command(int argc, char** argv);
const char* devices_usage();
int batch_command(int argc, char** argv);
const char* batch_usage();
}  // namespace rfpt
