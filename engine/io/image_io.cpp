#include "io/image_io.h"

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#define STB_IMAGE_WRITE_IMPLEMENTATION
#include <stb_image_write.h>

#include "util/errors.h"

namespace rfpt {

void write_atomically(const std::string& path, const std::function<void(const std::string&)>& write) {
  std::string tmp = path + ".tmp." + std::to_string(::getpid());
  try {
    write(tmp);
    std::error_code ec;
    std::filesystem::rename(tmp, path, ec);
    if (ec) throw InputError(path + ": cannot write (" + ec.message() + ")");
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw;
  }
}

void write_exr(const std::string& path, int width, int height, const std::vector<ExrLayer>& layers) {
  write_atomically(path, [&](const std::string& tmp) {
    try {
      Imf::Header header(width, height);
      header.compression() = Imf::ZIP_COMPRESSION;
      Imf::FrameBuffer fb;
      for (const ExrLayer& l : layers) {
        size_t nc = l.channels.size();
        for (size_t c = 0; c < nc; ++c) {
          std::string name = l.name.empty() ? l.channels[c] : l.name + "." + l.channels[c];
          header.channels().insert(name, Imf::Channel(Imf::FLOAT));
          fb.insert(name, Imf::Slice(Imf::FLOAT, (char*)(l.data + c), sizeof(float) * nc, sizeof(float) * nc * width));
        }
      }
      Imf::OutputFile file(tmp.c_str(), header);
      file.setFrameBuffer(fb);
      file.writePixels(height);
    } catch (const std::exception& e) {
      throw InputError(path + ": cannot write EXR (" + e.what() + ")");
    }
  });
}


std::vector<float> read_exr_channel(const std::string& path, const std::string& channel, int* width, int* height) {
  try {
    Imf::InputFile file(path.c_str());
    auto dw = file.header().dataWindow();
    int w = dw.max.x - dw.min.x + 1, h = dw.max.y - dw.min.y + 1;
    if (!file.header().channels().findChannel(channel)) throw InputError(path + ": EXR has no channel '" + channel + "'");
    std::vector<float> out(size_t(w) * h, 0.0f);
    Imf::FrameBuffer fb;
    char* base = (char*)(out.data() - dw.min.x - size_t(dw.min.y) * w);
    fb.insert(channel, Imf::Slice(Imf::FLOAT, base, sizeof(float), sizeof(float) * w));
    file.setFrameBuffer(fb);
    file.readPixels(dw.min.y, dw.max.y);
    *width = w;
    *height = h;
    return out;
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(path + ": not a readable EXR (" + std::string(e.what()).substr(0, 120) + ")");
  }
}

RgbImage read_exr(const std::string& path) {
  RgbImage img;
  const char* names[3] = {"R", "G", "B"};
  std::vector<float> ch[3];
  for (int c = 0; c < 3; ++c) ch[c] = read_exr_channel(path, names[c], &img.width, &img.height);
  img.rgb.resize(size_t(img.width) * img.height * 3);
  for (size_t i = 0; i < ch[0].size(); ++i)
    for (int c = 0; c < 3; ++c) img.rgb[i * 3 + c] = ch[c][i];
  return img;
}

// Narkowicz's fit of the ACES filmic curve, then the sRGB transfer function.
float tonemap_channel(float linear, float exposure) {
  float x = std::max(0.0f, linear) * exposure * 0.6f;
  if (!std::isfinite(x)) x = 0.0f;
  float y = (x * (2.51f * x + 0.03f)) / (x * (2.43f * x + 0.59f) + 0.14f);
  y = std::clamp(y, 0.0f, 1.0f);
  return y <= 0.0031308f ? 12.92f * y : 1.055f * std::pow(y, 1.0f / 2.4f) - 0.055f;
}

void write_png(const std::string& path, int width, int height, const std::vector<float>& rgb, float exposure) {
  std::vector<uint8_t> px(size_t(width) * height * 3);
  for (size_t i = 0; i < px.size(); ++i) px[i] = (uint8_t)std::lround(tonemap_channel(rgb[i], exposure) * 255.0f);
  write_png_rgb8(path, width, height, px.data());
}

void write_png_rgb8(const std::string& path, int width, int height, const uint8_t* rgb) {
  write_atomically(path, [&](const std::string& tmp) {
    if (!stbi_write_png(tmp.c_str(), width, height, 3, rgb, width * 3)) throw InputError(path + ": cannot write PNG");
  });
}

}  // namespace rfpt
