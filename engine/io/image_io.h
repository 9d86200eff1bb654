#pragma once
// EXR (linear float32, OpenEXR) and PNG (exposure + ACES-like filmic curve + sRGB) output,
// written atomically: a temporary file beside the target, renamed into place only when complete.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace rfpt {

struct ExrLayer {
  std::string name;               // "" for the main RGB layer; otherwise channels are "name.R" ...
  std::vector<std::string> channels;  // e.g. {"R","G","B"} or {"Y"}
  const float* data;              // interleaved, width*height*channels.size()
};

void write_exr(const std::string& path, int width, int height, const std::vector<ExrLayer>& layers);

struct RgbImage {
  int width = 0, height = 0;
  std::vector<float> rgb;  // interleaved
};
// Reads the R, G, B channels of the main layer. Throws InputError naming the file on failure.
RgbImage read_exr(const std::string& path);
// Reads one named layer's channels (e.g. "radius" -> "radius.Y"), or throws.
std::vector<float> read_exr_channel(const std::string& path, const std::string& channel, int* width, int* height);

float tonemap_channel(float linear, float exposure);
void write_png(const std::string& path, int width, int height, const std::vector<float>& rgb, float exposure);
// 8-bit RGB as given, row by row from the top.
void write_png_rgb8(const std::string& path, int width, int height, const uint8_t* rgb);

// Picks a temporary path beside `path`, runs write(tmp), renames it over `path`; removes the
// temporary on any failure.
void write_atomically(const std::string& path, const std::function<void(const std::string&)>& write);

}  // namespace rfpt
