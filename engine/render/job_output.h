#pragma once
// What a render leaves on disk: the EXR of the mean and its AOV layers, the PNG, and the stats
// JSON. `rfpt render` and the viewer's screenshots write through these, so the files of one are
// the files of the other.
#include <cstdint>
#include <set>
#include <string>
#include <vector>

#include "render/render_job.h"

namespace rfpt {

struct ImageFiles {
  std::string exr;        // the mean as the main RGB layer, then each AOV as a layer of its name
  std::set<Aov> aovs;
  std::string png;        // empty: none
  float exposure = 1.0f;  // the PNG's, when it tone-maps the mean
};

// 8-bit RGB pixels, row by row from the top: what a display showed.
struct Rgb8Pixels {
  uint32_t width = 0, height = 0;
  const uint8_t* data = nullptr;
};

// Writes the EXR, then the PNG, each atomically. The PNG holds `display` if given, else the
// tone-mapped mean. An AOV the image lacks is a caller's error (std::invalid_argument).
void write_image_files(const FrameImage& image, const ImageFiles& files, const Rgb8Pixels* display = nullptr);

// The stats file of a job: spp, timings, GPU ms per pass, samples/s, rays/s, dropped samples,
// lights, the rf kernel's radii (rf), validation messages, device.
std::string stats_json(const RenderSession& session, const RenderJob& job, const JobResult& result);
void write_stats_json(const std::string& path, const RenderSession& session, const RenderJob& job, const JobResult& result);

}  // namespace rfpt
