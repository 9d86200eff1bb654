#include "camera/camera_path.h"

#include "methods/method.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

// A path's view events name the viewer's views; they are checked at load, so that a bad one fails
// with its line before anything renders.
#include "display/display_pass.h"
#include "util/errors.h"

namespace rfpt {

namespace {

bool parse_float(const std::string& s, float* out) {
  char* end = nullptr;
  double v = std::strtod(s.c_str(), &end);
  if (s.empty() || *end != '\0' || !std::isfinite(v)) return false;
  *out = float(v);
  return true;
}

bool parse_uint(const std::string& s, uint32_t max_value, uint32_t* out) {
  if (s.empty() || s.size() > 9 || !std::all_of(s.begin(), s.end(), ::isdigit)) return false;
  unsigned long v = std::stoul(s);
  if (v > max_value) return false;
  *out = uint32_t(v);
  return true;
}

}  // namespace

CameraPath parse_camera_path(const std::string& text, const std::string& name) {
  CameraPath path;
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    auto fail = [&](const std::string& why) { return InputError(name + ":" + std::to_string(line_no) + ": " + why); };
    size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream ls(line);
    std::vector<std::string> tok;
    for (std::string t; ls >> t;) tok.push_back(t);
    if (tok.empty()) continue;
    uint32_t frame = 0;
    if (!parse_uint(tok[0], 100000000u, &frame)) throw fail("expected a frame number, got '" + tok[0] + "'");
    if (tok.size() < 2) throw fail("frame " + tok[0] + " has nothing after it");
    const std::string& kind = tok[1];
    auto want_args = [&](size_t n) {
      if (tok.size() != n + 2) throw fail("'" + kind + "' takes " + std::to_string(n) + " value(s)");
    };
    PathEvent e;
    e.frame = frame;
    if (kind == "home") {
      want_args(0);
      PathKey k;
      k.frame = frame;
      k.home = true;
      path.keys.push_back(k);
    } else if (kind == "resize") {
      want_args(2);
      e.kind = PathEvent::Resize;
      if (!parse_uint(tok[2], 16384, &e.width) || !parse_uint(tok[3], 16384, &e.height) || e.width == 0 || e.height == 0)
        throw fail("resize needs W H in [1, 16384]");
      path.events.push_back(e);
    } else if (kind == "method") {
      want_args(1);
      e.kind = PathEvent::Method;
      e.word = tok[2];
      if (!find_method(e.word)) throw fail("method must be " + method_choices() + ", got '" + e.word + "'");
      path.events.push_back(e);
    } else if (kind == "view") {
      want_args(1);
      e.kind = PathEvent::View;
      e.word = tok[2];
      DisplayView v;
      if (!parse_display_view(e.word, &v)) throw fail("unknown view '" + e.word + "' (have: " + display_view_names() + ")");
      path.events.push_back(e);
    } else if (kind == "threshold" || kind == "exposure") {
      want_args(1);
      e.kind = kind == "threshold" ? PathEvent::Threshold : PathEvent::Exposure;
      if (!parse_float(tok[2], &e.value) || !(e.value > 0.0f)) throw fail(kind + " must be a positive number, got '" + tok[2] + "'");
      path.events.push_back(e);
    } else if (kind == "key") {
      want_args(1);
      e.kind = PathEvent::Key;
      std::string k = tok[2];
      if (k.rfind("shift+", 0) == 0) {
        e.shift = true;
        k = k.substr(6);
      }
      static const std::string kPunctuation = "[],.-=;'/";
      if (k == "space") e.key = ' ';
      else if (k.size() == 1 && k[0] >= 'a' && k[0] <= 'z') e.key = k[0] - 'a' + 'A';
      else if (k.size() == 1 && ((k[0] >= '0' && k[0] <= '9') || kPunctuation.find(k[0]) != std::string::npos)) e.key = k[0];
      else throw fail("key must be a letter, a digit, one of " + kPunctuation + " or space (optionally shift+), got '" + tok[2] + "'");
      path.events.push_back(e);
    } else if (kind == "click") {
      want_args(2);
      e.kind = PathEvent::Click;
      if (!parse_float(tok[2], &e.x) || !parse_float(tok[3], &e.y) || e.x < 0.0f || e.y < 0.0f)
        throw fail("click needs X Y, window pixels >= 0");
      path.events.push_back(e);
    } else {
      if (tok.size() != 7 && tok.size() != 8)
        throw fail("expected 'FRAME PX PY PZ TX TY TZ [FOV]' or FRAME home|resize|method|view|threshold|exposure|key|click");
      PathKey k;
      k.frame = frame;
      float v[7] = {0};
      for (size_t i = 1; i < tok.size(); ++i)
        if (!parse_float(tok[i], &v[i - 1])) throw fail("not a number: '" + tok[i] + "'");
      k.position = glm::vec3(v[0], v[1], v[2]);
      k.target = glm::vec3(v[3], v[4], v[5]);
      k.yfov_deg = tok.size() == 8 ? v[6] : 0.0f;
      if (glm::length(k.target - k.position) < 1e-6f) throw fail("camera position and target coincide");
      if (tok.size() == 8 && !(k.yfov_deg > 0.0f && k.yfov_deg < 180.0f)) throw fail("field of view must be in (0, 180) degrees");
      path.keys.push_back(k);
    }
  }
  std::stable_sort(path.keys.begin(), path.keys.end(), [](auto& a, auto& b) { return a.frame < b.frame; });
  std::stable_sort(path.events.begin(), path.events.end(), [](auto& a, auto& b) { return a.frame < b.frame; });
  for (size_t i = 1; i < path.keys.size(); ++i)
    if (path.keys[i].frame == path.keys[i - 1].frame)
      throw InputError(name + ": two camera entries at frame " + std::to_string(path.keys[i].frame));
  return path;
}

CameraPath load_camera_path(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw InputError(path + ": cannot read camera path");
  std::stringstream ss;
  ss << f.rdbuf();
  return parse_camera_path(ss.str(), path);
}

Camera CameraPath::camera_at(uint32_t frame, const Camera& home) const {
  auto it = std::upper_bound(keys.begin(), keys.end(), frame, [](uint32_t f, const PathKey& k) { return f < k.frame; });
  if (it == keys.begin()) return home;
  const PathKey& a = *(it - 1);
  if (a.home) return home;
  auto make = [&](glm::vec3 p, glm::vec3 t, float fov_deg) {
    Camera c;
    c.name = "path";
    c.position = p;
    c.forward = glm::normalize(t - p);
    c.up = glm::vec3(0.0f, 1.0f, 0.0f);
    c.yfov = fov_deg > 0.0f ? glm::radians(fov_deg) : home.yfov;
    return c;
  };
  if (it == keys.end() || it->home || frame == a.frame) return make(a.position, a.target, a.yfov_deg);
  const PathKey& b = *it;
  float t = float(frame - a.frame) / float(b.frame - a.frame);
  float fa = a.yfov_deg > 0.0f ? a.yfov_deg : glm::degrees(home.yfov);
  float fb = b.yfov_deg > 0.0f ? b.yfov_deg : glm::degrees(home.yfov);
  return make(glm::mix(a.position, b.position, t), glm::mix(a.target, b.target, t), glm::mix(fa, fb, t));
}

std::vector<PathEvent> CameraPath::events_at(uint32_t frame) const {
  std::vector<PathEvent> out;
  for (const PathEvent& e : events)
    if (e.frame == frame) out.push_back(e);
  return out;
}

}  // namespace rfpt
