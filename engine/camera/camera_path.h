#pragma once
// Scripted viewer runs (rfpt view --camera-path FILE): camera keyframes and events by frame. The
// keyframes are not the display's: `rfpt render --camera-path FILE --path-frame K` renders frame
// K's camera, headless.
//
//   # comments and blank lines are ignored; FRAME counts displayed frames from 0
//   FRAME PX PY PZ TX TY TZ [FOV]   camera at P looking at T (world up +Y), FOV in degrees (default:
//                                   the scene camera's); interpolated linearly to the next keyframe
//   FRAME home                      the scene's own camera, exactly (as the R key)
//   FRAME resize W H                resize the window, and with it the render, to W x H
//   FRAME method NAME               switch method (a --method word)
//   FRAME view color|radius|variance|albedo|normal|history
//   FRAME threshold T               radiance filtering threshold
//   FRAME exposure E
//   FRAME key [shift+]K             a key press as the window would deliver it: K is a letter, a digit,
//                                   one of [ ] , . - = ; ' / or the word space (keys that act on
//                                   press; a held key's motion, W A S D, does not apply)
//   FRAME click X Y                 a left click (press and release, no drag) at window pixel X, Y
//                                   (y down): click-to-focus
//
// Before the first camera entry the camera is the scene's. Entries apply before their frame renders.
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "scene/scene.h"

namespace rfpt {

struct PathKey {
  uint32_t frame = 0;
  bool home = false;
  glm::vec3 position{0.0f}, target{0.0f, 0.0f, -1.0f};
  float yfov_deg = 0.0f;  // 0: the scene camera's
};

struct PathEvent {
  enum Kind { Resize, Method, View, Threshold, Exposure, Key, Click };
  uint32_t frame = 0;
  Kind kind = Resize;
  uint32_t width = 0, height = 0;  // Resize
  std::string word;                // Method, View
  float value = 0.0f;              // Threshold, Exposure
  // Key: the key's code, which for these keys is its ASCII character (upper case for letters),
  // as GLFW numbers them; shift held or not.
  int key = 0;
  bool shift = false;
  float x = 0.0f, y = 0.0f;        // Click, window pixels
};

struct CameraPath {
  std::vector<PathKey> keys;      // by frame, no two at one frame
  std::vector<PathEvent> events;  // by frame, file order within a frame

  // The camera for a frame: `home` before the first key and at home keys, else the key's camera,
  // interpolated toward the next key when that is not a home key.
  Camera camera_at(uint32_t frame, const Camera& home) const;
  // This frame's events, in file order.
  std::vector<PathEvent> events_at(uint32_t frame) const;
};

// Throws InputError "NAME:LINE: reason" on a malformed line.
CameraPath parse_camera_path(const std::string& text, const std::string& name);
CameraPath load_camera_path(const std::string& path);

}  // namespace rfpt
