#pragma once
// rfpt view --record DIR: every displayed frame's linear image (the current method's, before tone
// mapping) as DIR/frame_NNNN.exr, numbered from 0 by displayed frame, with a variance layer.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "render/job_output.h"
#include "render/renderer.h"
#include "util/errors.h"

namespace rfpt {

class FrameRecorder {
 public:
  // Checks, before any window opens, that DIR is or can become a writable directory.
  static void check(const std::string& dir) {
    if (dir.empty()) throw InputError("--record needs a directory name");
    namespace fs = std::filesystem;
    std::error_code ec;
    fs::path p = strip(dir);
    if (fs::exists(p, ec)) {
      if (!fs::is_directory(p, ec)) throw InputError(dir + ": --record is not a directory");
      if (::access(p.c_str(), W_OK) != 0) throw InputError(dir + ": --record directory is not writable");
      return;
    }
    fs::path parent = p.has_parent_path() ? p.parent_path() : fs::path(".");
    if (!fs::is_directory(parent, ec)) throw InputError(dir + ": --record's parent directory does not exist");
    if (::access(parent.c_str(), W_OK) != 0) throw InputError(dir + ": --record cannot be created: its parent is not writable");
  }

  // Creates DIR if missing (its parent only; check() has vetted it).
  explicit FrameRecorder(const std::string& dir) : dir_(strip(dir)) {
    std::error_code ec;
    std::filesystem::create_directory(dir_, ec);
    if (ec && !std::filesystem::is_directory(dir_)) throw InputError(dir + ": --record cannot create the directory (" + ec.message() + ")");
  }

  void write(uint32_t frame, const FrameImage& img) {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%04u.exr", frame);
    ImageFiles files;
    files.exr = (dir_ / name).string();
    files.aovs = {Aov::Variance};
    write_image_files(img, files);
    ++written_;
  }
  uint32_t written() const { return written_; }
  std::string dir() const { return dir_.string(); }

 private:
  // "out/rec/" names the directory out/rec, whose parent is out.
  static std::filesystem::path strip(std::string d) {
    while (d.size() > 1 && d.back() == '/') d.pop_back();
    return d;
  }
  std::filesystem::path dir_;
  uint32_t written_ = 0;
};

}  // namespace rfpt
