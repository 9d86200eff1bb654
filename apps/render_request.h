#pragma once
// What one `rfpt render` command line asks for: the job, its output files and the camera path.
// `rfpt render` parses one of these per process; `rfpt batch` one per job line, over the same
// option names with the same defaults and messages, so that a frame of a batch is the image of the
// render command line it spells out.
#include <optional>
#include <set>
#include <string>

#include "apps/args.h"
#include "apps/render_options.h"
#include "camera/camera_path.h"
#include "render/job_output.h"
#include "render/render_job.h"

namespace rfpt {

struct RenderRequest {
  CommonOptions common;
  RenderJob job;  // its camera is set by resolve_camera(), once the scene is loaded and posed
  ImageFiles files;
  std::string stats_path;
  std::string camera_path_file;  // --camera-path, empty if none
  uint32_t path_frame = 0;
  std::optional<ShutterInterval> shutter;  // --shutter OPEN,CLOSE: motion blur (the job's shutter once resolved)
};

// The option names of `rfpt render`: the shared ones and its own.
void add_render_options(std::set<std::string>* value_options, std::set<std::string>* flags);
// Parses and checks everything that needs no scene (the output directories are checked for
// writing). Throws InputError naming the option.
RenderRequest parse_render_request(const Args& args, const CommonRules& rules);
// The job's camera: the camera path's frame (loaded from `path`, the file of
// request.camera_path_file) and the lens, on `scene` as loaded and posed.
// With a shutter, the job's shutter and animations too; focus_note, if given, receives the line
// that says where the default focus distance came from.
void resolve_camera(RenderRequest& request, const Scene& scene, const CameraPath* path, std::string* focus_note = nullptr);

// The options a job line of `rfpt batch` may give: what changes from frame to frame (the camera
// path's frame, the time, the window, the seed, the output files). Everything else is the batch's
// and fixed for its process: the scene is loaded and built once.
const std::set<std::string>& batch_frame_options();

// "OPEN,CLOSE": two finite numbers of seconds, OPEN <= CLOSE.
ShutterInterval parse_shutter(const std::string& text);
// "X,Y,W,H" within the width x height image, W and H at least 1.
ImageRegion parse_region(const std::string& text, uint32_t width, uint32_t height);
// Checked before rendering, so that an output that cannot be written fails fast with one line.
void check_writable(const std::string& path, const char* what);

}  // namespace rfpt
