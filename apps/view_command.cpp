// rfpt view: a window in which the scene converges progressively. The rendering is the same
// Renderer as `rfpt render`; this file adds only windowing (GLFW), input and display
// (engine/display/: swapchain, the tone-map/AOV pass, the camera controller and the overlay).
#define GLFW_INCLUDE_VULKAN
#include <GLFW/glfw3.h>

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <optional>
#include <memory>

#include "apps/args.h"
#include "apps/backend_option.h"
#include "apps/command_guard.h"
#include "apps/commands.h"
#include "apps/frame_recorder.h"
#include "apps/render_options.h"
#include "apps/render_request.h"
#include "apps/scene_options.h"
#include "apps/temporal_options.h"
#include "apps/view_denoise.h"
#include "camera/camera_path.h"
#include "scene/light_table.h"
#include "display/camera_controller.h"
#include "display/display_pass.h"
#include "display/overlay.h"
#include "display/playback.h"
#include "display/swapchain.h"
#include "render/job_output.h"
#include "render/renderer.h"
#include "render/shutter.h"
#include "scene/animation.h"
#include "scene/scene.h"
#include "vk/context.h"
#include "vk/resources.h"
#include "vk/timer.h"

namespace rfpt {

namespace {
// "1 PT, 2 RF, ...": the number keys of the methods.
std::string method_keys() {
  std::string s;
  for (size_t i = 0; i < all_methods().size(); ++i) s += (i ? ", " : "") + std::to_string(i + 1) + " " + all_methods()[i]->label;
  return s;
}
}  // namespace

const char* view_usage() {
  static const std::string usage = std::string() +
         "usage: rfpt view SCENE [options]\n"
         "\n"
         "A window in which SCENE (a .gltf/.glb path or builtin:NAME) converges progressively, one\n"
         "sample per pixel and frame. The render follows the window's size. With --temporal on (the\n"
         "default) a camera change keeps the reprojected history; with --temporal off it restarts\n"
         "accumulation. Any change of method, size or threshold restarts it (exposure and the view do not).\n"
         "\n"
         "  --size WxH           initial window and render size (default 256x256)\n" +
         method_usage() +
         "                       (a method's options apply whenever that method is shown)\n"
         RFPT_DENOISE_OPTIONS_USAGE("fast")
         RFPT_TEMPORAL_OPTIONS_USAGE
         "  --seed N             random seed (default 0): frames equal `rfpt render --seed N` ones\n"
         RFPT_SAMPLER_OPTION_USAGE
         "  --exposure E         display exposure multiplier (default 1)\n"
         "  --view V             color (default), radius (RF kernel radius, heat map 0..window cap),\n"
         "                       variance (log10 variance of the mean, heat map 1e-6..1), albedo, normal,\n"
         "                       history (frames each pixel's estimate holds, heat map 0..--temporal-history)\n"
         "  --max-spp N          interactive: stop accumulating at N samples per pixel (default: never)\n"
         "  --no-hud             start with the heads-up display hidden\n"
         "  --camera NAME        the glTF camera to start from (default: the first)\n"
         "  --scale S            scale the whole scene, camera included (default 1)\n"
         RFPT_ENV_OPTIONS_USAGE
         RFPT_ANIMATION_OPTIONS_USAGE
         "  --play               start playing the animations (Space plays and stops them). Playback\n"
         "                       loops over the longest playing animation; an animated glTF camera\n"
         "                       drives the view until you move the camera (R gives it back)\n"
         "  --fps F              animation frames per second (default 30): [ ] step by 1/F, and a\n"
         "                       scripted run (--frames) that plays moves by exactly 1/F per displayed\n"
         "                       frame, whatever the wall clock, so --record is reproducible\n"
         "  --shutter OPEN,CLOSE motion blur as in rfpt render: each accumulated frame is posed at its own\n"
         "                       instant of [OPEN, CLOSE] (animation seconds), which moves with the\n"
         "                       clock while playing (by the time played since --time); turns temporal\n"
         "                       reuse off (its reprojection assumes a still scene within a frame)\n"
         RFPT_LENS_OPTIONS_USAGE
         "  --screenshot FILE    where screenshots go: FILE.exr (linear mean RGB + variance layer) and\n"
         "                       FILE.png (what the view shows, without the HUD); a .exr or .png suffix\n"
         "                       is dropped. Default: rfpt-view-NNN in the current directory\n"
         "  --frames N           scripted: render N frames, write the screenshot (if asked), print a\n"
         "                       summary line and exit; input is ignored\n"
         "  --camera-path FILE   scripted: camera keyframes and events per frame, one per line:\n"
         "                         FRAME PX PY PZ TX TY TZ [FOV]  camera at P looking at T (+Y up), FOV in\n"
         "                                                        degrees; linear to the next keyframe\n"
         "                         FRAME home                     the scene's camera exactly (as R)\n"
         "                         FRAME resize W H               resize the window (and render)\n"
         "                         FRAME method NAME              FRAME view V\n"
         "                         FRAME threshold T              FRAME exposure E\n"
         "                         FRAME key [shift+]K            a key press: K a letter, a digit, one of\n"
         "                                                        [ ] , . - = ; ' / or space\n"
         "                         FRAME click X Y                a left click at window pixels (y down)\n"
         "                       '#' starts a comment; entries apply before their frame renders\n"
         "                       (`rfpt render --camera-path FILE --path-frame K` renders frame K's camera)\n"
         "  --record DIR         scripted (needs --frames): every displayed frame's linear image, the\n"
         "                       current method's before tone mapping, as DIR/frame_0000.exr, frame_0001.exr,\n"
         "                       ... (RGB + variance layer; numbered from 0 by displayed frame). DIR is\n"
         "                       created if missing; its parent must exist. The writes are not counted in\n"
         "                       the summary's fps and ms/frame\n"
         RFPT_DEVICE_OPTIONS_USAGE
         RFPT_BACKEND_OPTION_USAGE
         "  --quiet              no messages but errors and the summary line\n"
         "\n"
         "keys and mouse:\n"
         "  left drag: orbit   middle drag: pan   wheel: zoom   right drag: look, with W A S D (move),\n"
         "  Q E (down, up), Shift (4x faster): fly   F: frame the scene   R: back to the scene's camera\n"
         "  (an animated glTF camera: follow it again)\n"
         "  M: next method (" + method_keys() + ")   Shift+[ ]: RF threshold / or x 1.5\n"
         "  V / Shift+V: next / previous view   - =: exposure down / up half a stop\n"
         "  P: screenshot (EXR + PNG)   H: heads-up display   Esc: quit\n"
         "  O: denoiser (Intel Open Image Denoise) on / off\n"
         "  Space: play / stop the animations (a scene without any: pause accumulation)\n"
         "  [ ]: one animation frame (1/fps) back / on (a scene without animations: the RF threshold)\n"
         "  Z X: aperture radius / or x 1.5 (Z from the smallest step: a pinhole; X from a pinhole: 1%\n"
         "  of the scene's radius)   , .: focus distance / or x 1.1   left click (no drag): focus on\n"
         "  the surface under the cursor (its distance along the view axis, from the primary hits)\n"
         "\n"
         "The summary line (stdout, at exit): view: N frames, X fps, M ms/frame, then the mean GPU ms per\n"
         "frame of every pass over the frames it ran in (path_trace, the method's, display; oidn: the\n"
         "denoiser's host ms); with animations, '; animation at T s (N poses, ...)', with a lens,\n"
         "'; lens: aperture radius R, focus distance D'.\n"
         "Needs a display (X11 or Wayland); without one it fails with exit code 3 (xvfb-run gives one).\n"
         "exit codes: 0 success, 2 bad input or usage, 3 device, driver or display failure\n";
  return usage.c_str();
}

namespace {

std::string g_glfw_error;  // GLFW reports errors through a callback; the last one explains a failure

struct GlfwSession {
  GlfwSession() {
    glfwSetErrorCallback([](int, const char* description) { g_glfw_error = description ? description : "unknown GLFW error"; });
    if (!glfwInit())
      throw DeviceError("rfpt view needs a display, and none could be opened (" + g_glfw_error +
                        "); `rfpt render` renders without one, and `xvfb-run -a rfpt view ...` provides a virtual one");
  }
  ~GlfwSession() { glfwTerminate(); }
};

const char* method_label(Method m) { return method_info(m).label; }

// The passes in the order a frame runs them (the method's own between reprojection and display).
std::vector<std::string> pass_order(const std::map<std::string, double>& ms) {
  std::vector<std::string> order{"path_trace", "reproject"};
  for (auto& [pass, t] : ms)
    if (pass != "path_trace" && pass != "reproject" && pass != "display") order.push_back(pass);
  order.push_back("display");
  return order;
}

std::string format(const char* fmt, double v) {
  char b[64];
  std::snprintf(b, sizeof b, fmt, v);
  return b;
}

std::string lens_hud_text(float aperture, float focus) {
  if (!(aperture > 0.0f)) return "pinhole (X: a lens)";
  char b[96];
  std::snprintf(b, sizeof b, "lens r %.3g, focus %.3g (Z X , . click)", aperture, focus);
  return b;
}

void check_writable_dir(const std::string& stem) {
  std::filesystem::path p(stem);
  std::filesystem::path dir = p.has_parent_path() ? p.parent_path() : std::filesystem::path(".");
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) throw InputError(stem + ": --screenshot directory does not exist");
  if (::access(dir.c_str(), W_OK) != 0) throw InputError(stem + ": --screenshot directory is not writable");
}

struct Options {
  std::string scene_path;
  RenderSettings settings;
  DisplaySettings display;
  uint32_t frames = 0;  // scripted when > 0
  uint32_t max_spp = 0;
  bool hud = true, quiet = false, validate = false;
  std::string device;
  std::string screenshot;  // stem
  std::string record;      // directory; empty: no recording
  bool has_path = false;
  CameraPath path;
  CommonOptions lens;  // --aperture-radius and the focus distance (resolved at start); keys and clicks change them
  // Playback: which animations pose the scene, and from when (engine/display/playback.h).
  AnimationSelection animations = AnimationSelection::none();
  bool animated = false;  // a chosen animation exists: Space and [ ] act on playback
  bool play = false;      // --play
  double fps = 30.0, start_time = 0.0, duration = 0.0;
  bool posed_at_start = false;  // pose_scene() posed the scene at start_time
  std::optional<ShutterInterval> shutter;  // --shutter: every frame posed at its own instant
  DenoiseChoice denoise;
  std::shared_ptr<const OidnLibrary> oidn;  // loaded at start for --denoise oidn
};

// Whether an animation among the chosen ones moves the node or one of its ancestors.
bool node_animated(const Scene& scene, const AnimationSelection& selection, int node) {
  std::vector<bool> moved(scene.nodes.size(), false);
  for (size_t a = 0; a < scene.animations.size(); ++a) {
    if (!selection.all && std::find(selection.indices.begin(), selection.indices.end(), uint32_t(a)) == selection.indices.end()) continue;
    for (const AnimationChannel& c : scene.animations[a].channels)
      if (c.path != AnimationPath::Weights && c.node < moved.size()) moved[c.node] = true;
  }
  for (int n = node; n >= 0 && size_t(n) < scene.nodes.size(); n = scene.nodes[n].parent)
    if (moved[n]) return true;
  return false;
}

bool same_view(const Camera& a, const Camera& b) {
  return a.position == b.position && a.forward == b.forward && a.up == b.up && a.yfov == b.yfov;
}

// Everything the window's callbacks change; the loop applies it once per frame.
struct Viewer {
  const vk::Context& ctx;
  Scene& scene;  // posed by the playing animations
  Options& o;
  CameraController controller;
  std::shared_ptr<GpuScene> gpu_scene;  // moved by GpuScene::update() as the animations play
  uint64_t scene_builds = 0;  // acceleration structures built by the time the GpuScene was
  uint64_t scene_blas_builds = 0, scene_tlas_rebuilds = 0;  // the same, by kind
  std::unique_ptr<Renderer> renderer;
  std::unique_ptr<DisplayPass> pass;
  uint64_t camera_version = 0;
  bool rebuild = true, quit = false, paused = false, screenshot = false;
  std::pair<uint32_t, uint32_t> built_for{0, 0};  // the framebuffer size the renderer was built for
  int screenshots = 0;
  std::map<std::string, double> ema_ms;  // per pass, smoothed for the HUD
  double ema_frame_ms = 0.0;
  ViewDenoise denoise;

  AnimationClock clock;
  double posed_time = 0.0;  // the time the scene is posed at; NaN: not posed by the clock yet
  uint32_t poses = 0;       // times the clock posed the scene
  double pose_seconds = 0.0;  // host time of posing and GpuScene::update (in the frame times)
  // An animated glTF camera drives the view until the user moves it (R hands it back).
  bool camera_animated = false, follow_camera = false;
  uint64_t followed_version = 0;  // the controller's version when the file's camera was last applied
  bool lens_changed = false;
  bool update_failed = false;  // GpuScene::update refused this motion: every pose rebuilds the GpuScene

  Viewer(Scene& s, const vk::Context& c, Options& opts)
      : ctx(c), scene(s), o(opts), controller(s.camera, s.bounds_min, s.bounds_max), clock(opts.start_time, opts.duration, opts.fps, opts.play),
        denoise(opts.denoise, opts.oidn) {
    posed_time = o.posed_at_start || !o.play ? clock.time() : std::nan("");
    camera_animated = o.animated && scene.camera_node >= 0 && node_animated(scene, o.animations, scene.camera_node);
    follow_camera = camera_animated;
  }

  // Poses the scene at the clock's time, if it moved: the node locals, then the device's TLAS and
  // tables (GpuScene::update keeps every handle; the Renderer restarts at its next frame), and the
  // view where the file's camera drives it.
  void pose() {
    if (follow_camera && controller.version() != followed_version) follow_camera = false;  // the user moved the camera
    const double t = clock.time();
    if (!o.animated || t == posed_time) return;
    const auto t0 = std::chrono::steady_clock::now();
    apply_animations(scene, o.animations, t);
    posed_time = t;
    ++poses;
    if (gpu_scene && !update_failed) {
      try {
        gpu_scene->update(scene);
      } catch (const std::logic_error& e) {
        // A motion that update() cannot express (an instance baked into world space, lights
        // switching on or off): a fresh GpuScene per pose, slow but right.
        if (!o.quiet) std::fprintf(stderr, "rfpt: view: warning: %s; rebuilding the scene for every pose\n", e.what());
        update_failed = true;
      }
    }
    if (update_failed) {
      gpu_scene.reset();
      rebuild = true;
    }
    if (follow_camera) follow_file_camera();
    pose_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }

  // Motion blur: poses the scene at this frame's instant of the shutter (moved by the time played)
  // and tells the renderer that the motion lies within its exposure; a clock that moved since
  // the last frame starts a new exposure.
  double exposure_clock = std::nan("");
  void expose() {
    const ShutterInterval& sh = *o.shutter;
    const double shift = clock.time() - o.start_time;
    if (clock.time() != exposure_clock) {
      renderer->reset();
      exposure_clock = clock.time();
    }
    const double t = shutter_time(ShutterInterval{sh.open + shift, sh.close + shift}, renderer->stats().frames, o.settings.seed);
    apply_animations(scene, o.animations, t);
    posed_time = clock.time();  // pose() leaves the exposure alone until the clock moves
    if (gpu_scene) gpu_scene->update(scene);
    renderer->continue_exposure(lens_camera(follow_camera ? scene.camera : controller.camera()));
  }

  void follow_file_camera() {
    if (!same_view(controller.camera(), scene.camera)) controller.set_camera(scene.camera);
    followed_version = controller.version();
  }

  // The lens of o.lens on a view; a lens change restarts accumulation (history blurred by another
  // lens is no history of this one).
  Camera lens_camera(const Camera& view) const { return with_lens(view, scene, o.lens); }
  void set_aperture(bool larger) {
    const float first = 0.01f * controller.scene_radius();
    float& r = o.lens.aperture;
    if (larger) r = r > 0.0f ? std::min(r * 1.5f, 10.0f * controller.scene_radius()) : first;
    else r = r > first * 1.001f ? r / 1.5f : 0.0f;
    lens_changed = true;
  }
  void set_focus(float distance) {
    if (!(distance > 0.0f) || !std::isfinite(distance)) return;
    o.lens.focus_distance = distance;
    lens_changed = true;
  }

  // Click-to-focus: the focus distance becomes the distance along the view axis to the primary
  // hits' mean position at the clicked pixel, read from the renderer's AuxPixel sums (what the
  // device hit, posed and deformed as rendered). x, y: window pixels, y down.
  void click(double x, double y, int window_w, int window_h) {
    if (!renderer || renderer->stats().frames == 0) {
      if (!o.quiet) std::fprintf(stderr, "rfpt: view: click-to-focus: no image yet\n");
      return;
    }
    const uint32_t w = renderer->settings().width, h = renderer->settings().height;
    if (x < 0.0 || y < 0.0 || x >= window_w || y >= window_h) {
      if (!o.quiet) std::fprintf(stderr, "rfpt: view: click-to-focus: (%.0f, %.0f) is outside the %dx%d window\n", x, y, window_w, window_h);
      return;
    }
    const uint32_t px = std::min(w - 1, uint32_t(x * w / std::max(window_w, 1)));
    const uint32_t py = std::min(h - 1, uint32_t(y * h / std::max(window_h, 1)));
    std::vector<gpu::AuxPixel> aux(size_t(w) * h);
    vk::download_buffer(ctx, renderer->aux_buffer(), aux.data(), aux.size() * sizeof(gpu::AuxPixel));
    const gpu::AuxPixel& a = aux[size_t(py) * w + px];
    if (!(a.normal.w > 0.0f)) {
      if (!o.quiet) std::fprintf(stderr, "rfpt: view: click-to-focus: no surface at pixel %u, %u\n", px, py);
      return;
    }
    const Camera& cam = renderer->camera();
    const glm::vec3 hit = glm::vec3(a.position) / a.normal.w;
    const float d = glm::dot(hit - cam.position, glm::normalize(cam.forward));
    if (!(d > 0.0f)) return;
    set_focus(d);
    if (!o.quiet) std::fprintf(stderr, "rfpt: view: focus distance %.4g (the surface at pixel %u, %u)\n", d, px, py);
  }

  // Renders at the window's size, or, where that passes the device's buffer limits (a large
  // window on lavapipe), at the largest size of the same shape that fits; the blit scales it up.
  void build(uint32_t w, uint32_t h) {
    pass.reset();
    renderer.reset();
    o.settings.width = w;
    o.settings.height = h;
    if (fit_image_to_device(ctx, o.settings) && !o.quiet)
      std::fprintf(stderr, "rfpt: a %ux%u window passes this device's buffer limits; rendering at %ux%u\n", w, h, o.settings.width,
                   o.settings.height);
    w = o.settings.width;
    h = o.settings.height;
    // The GpuScene outlives the Renderers: a change of method, size or threshold rebuilds the
    // per-pixel buffers and passes, not the acceleration structures.
    if (gpu_scene) {
      renderer = std::make_unique<Renderer>(ctx, gpu_scene, o.settings);
    } else {
      renderer = make_renderer(ctx, scene, o.settings, &gpu_scene);
      scene_builds = vk::AccelerationStructure::builds_so_far();
      scene_blas_builds = vk::AccelerationStructure::blas_builds_so_far();
      scene_tlas_rebuilds = vk::AccelerationStructure::tlas_rebuilds_so_far();
    }
    renderer->set_camera(lens_camera(controller.camera()));
    camera_version = controller.version();
    make_pass();
    o.display.heat_max = o.settings.rf.max_window;
    o.display.history_max = float(o.settings.temporal.max_history);
    ema_ms.clear();
    rebuild = false;
  }

  // The display pass reads the denoiser's image while it is on, else the renderer's buffers.
  void make_pass() {
    const uint32_t w = o.settings.width, h = o.settings.height;
    pass.reset();
    DisplaySources src;
    src.width = w;
    src.height = h;
    src.accum = &renderer->accum_buffer();
    src.aux = &renderer->aux_buffer();
    src.rf_aov = renderer->method_aov_buffer();
    src.has_rf_aov = src.rf_aov != nullptr;
    // A method that filters the image shows its output, straight from the device.
    src.filtered = renderer->method_image_buffer();
    if (const vk::Buffer* denoised = denoise.target(ctx, w, h)) src.filtered = denoised;
    pass = std::make_unique<DisplayPass>(ctx, src);
  }

  void set_method(Method m) {
    if (m == o.settings.method) return;
    o.settings.method = m;
    rebuild = true;
  }
  void set_threshold(float t) {
    o.settings.rf.threshold = std::clamp(t, 1e-4f, 1.0f);
    if (o.settings.method == Method::RadianceFiltering) rebuild = true;
  }

  void on_key(int key, int action, int mods) {
    bool press = action == GLFW_PRESS, repeat = action == GLFW_REPEAT;
    controller.set_fast(mods & GLFW_MOD_SHIFT);
    const std::pair<int, FlyKey> fly[] = {{GLFW_KEY_W, FlyKey::Forward}, {GLFW_KEY_S, FlyKey::Back}, {GLFW_KEY_A, FlyKey::Left},
                                          {GLFW_KEY_D, FlyKey::Right},   {GLFW_KEY_Q, FlyKey::Down}, {GLFW_KEY_E, FlyKey::Up}};
    for (auto& [k, f] : fly)
      if (key == k && action != GLFW_REPEAT) controller.key(f, press);
    if (!press && !repeat) return;
    switch (key) {
      case GLFW_KEY_ESCAPE: quit = true; break;
      case GLFW_KEY_F: if (press) controller.frame_scene(); break;
      case GLFW_KEY_R:
        if (press && camera_animated) {
          follow_camera = true;
          follow_file_camera();
        } else if (press) {
          controller.home();
        }
        break;
      case GLFW_KEY_M:
        if (press) {
          const auto& all = all_methods();
          size_t i = 0;
          while (i < all.size() && all[i]->id != o.settings.method) ++i;
          set_method(all[(i + 1) % all.size()]->id);
        }
        break;
      case GLFW_KEY_1: case GLFW_KEY_2: case GLFW_KEY_3: case GLFW_KEY_4: case GLFW_KEY_5:
      case GLFW_KEY_6: case GLFW_KEY_7: case GLFW_KEY_8: case GLFW_KEY_9:
        if (size_t(key - GLFW_KEY_1) < all_methods().size()) set_method(all_methods()[key - GLFW_KEY_1]->id);
        break;
      case GLFW_KEY_LEFT_BRACKET:
        if (o.animated && !(mods & GLFW_MOD_SHIFT)) clock.step(-1);
        else set_threshold(o.settings.rf.threshold / 1.5f);
        break;
      case GLFW_KEY_RIGHT_BRACKET:
        if (o.animated && !(mods & GLFW_MOD_SHIFT)) clock.step(1);
        else set_threshold(o.settings.rf.threshold * 1.5f);
        break;
      case GLFW_KEY_Z: set_aperture(false); break;
      case GLFW_KEY_X: set_aperture(true); break;
      case GLFW_KEY_COMMA: set_focus(o.lens.focus_distance / 1.1f); break;
      case GLFW_KEY_PERIOD: set_focus(o.lens.focus_distance * 1.1f); break;
      case GLFW_KEY_V: o.display.view = next_display_view(o.display.view, (mods & GLFW_MOD_SHIFT) ? -1 : 1); break;
      case GLFW_KEY_MINUS: case GLFW_KEY_KP_SUBTRACT: o.display.exposure /= std::sqrt(2.0f); break;
      case GLFW_KEY_EQUAL: case GLFW_KEY_KP_ADD: o.display.exposure *= std::sqrt(2.0f); break;
      case GLFW_KEY_P: if (press) screenshot = true; break;
      case GLFW_KEY_H: if (press) o.hud = !o.hud; break;
      case GLFW_KEY_O:
        if (press) {
          denoise.toggle();
          if (renderer) make_pass();
        }
        break;
      case GLFW_KEY_SPACE:
        if (press && o.animated) clock.toggle();
        else if (press) paused = !paused;
        break;
      default: break;
    }
  }

  std::vector<std::vector<std::string>> hud_lines(uint32_t spp) const {
    std::vector<std::string> l1{method_label(o.settings.method)};
    if (o.settings.method == Method::RadianceFiltering) l1[0] += format(" t=%.3g", o.settings.rf.threshold);
    l1.push_back(std::to_string(spp) + " spp");
    l1.push_back(denoise.hud_text());
    if (paused) l1.push_back("paused");
    else if (o.max_spp && spp >= o.max_spp) l1.push_back("done");
    std::vector<std::string> l1b{temporal_hud_text(o.settings.temporal, o.settings.method)};
    std::vector<std::string> l2;
    if (ema_frame_ms > 0.0) l2 = {format("%.1f fps", 1000.0 / ema_frame_ms), format("%.1f ms/frame", ema_frame_ms)};
    std::vector<std::string> l3;
    for (const std::string& p : pass_order(ema_ms)) {
      auto it = ema_ms.find(p);
      if (it != ema_ms.end()) l3.push_back(p + format(" %.1f ms", it->second));
    }
    std::vector<std::string> l4{std::string("view ") + display_view_name(o.display.view)};
    if (o.display.view == DisplayView::Radius) l4[0] += format(" 0-%.0f px", o.display.heat_max);
    if (o.display.view == DisplayView::History) l4[0] += format(" 0-%.0f frames", o.display.history_max);
    if (o.display.view == DisplayView::Variance) l4[0] += " 1e-6..1";
    if (o.display.view == DisplayView::Color) l4.push_back(format("exposure %.2f", o.display.exposure));
    std::vector<std::string> l5{lens_hud_text(o.lens.aperture, o.lens.focus_distance)};
    if (o.animated) {
      l5.push_back(playback_hud_text(clock));
      if (camera_animated) l5.push_back(follow_camera ? "camera: the file's, animated" : "camera: yours (R: the file's)");
    }
    return {l1, l1b, l2, l3, l4, l5};
  }

  std::string next_screenshot_stem() {
    if (!o.screenshot.empty()) return o.screenshot;
    for (;;) {
      char b[32];
      std::snprintf(b, sizeof b, "rfpt-view-%03d", ++screenshots);
      std::error_code ec;
      if (!std::filesystem::exists(std::string(b) + ".exr", ec) && !std::filesystem::exists(std::string(b) + ".png", ec)) return b;
    }
  }

  void write_screenshot(const std::string& stem) {
    FrameImage img = renderer->resolve();
    denoise.apply(img);
    std::vector<uint8_t> rgb = pass->capture(o.display);
    ImageFiles files;
    files.exr = stem + ".exr";
    files.aovs = {Aov::Variance};
    files.png = stem + ".png";
    const Rgb8Pixels shown{pass->width(), pass->height(), rgb.data()};
    write_image_files(img, files, &shown);
    if (!o.quiet)
      std::fprintf(stderr, "rfpt: view: wrote %s.exr and %s.png (%ux%u, %s, %u spp)\n", stem.c_str(), stem.c_str(), img.width, img.height,
                   method_word(o.settings.method), renderer->stats().frames);
  }
};

Viewer* viewer_of(GLFWwindow* w) { return static_cast<Viewer*>(glfwGetWindowUserPointer(w)); }

// A left press and release this close together is a click (click-to-focus), not a drag.
constexpr double kClickSlopPx = 3.0;
double g_press_x = -1e9, g_press_y = -1e9;

void install_input(GLFWwindow* window, Viewer* v) {
  glfwSetWindowUserPointer(window, v);
  glfwSetKeyCallback(window, [](GLFWwindow* w, int key, int, int action, int mods) { viewer_of(w)->on_key(key, action, mods); });
  glfwSetMouseButtonCallback(window, [](GLFWwindow* w, int button, int action, int) {
    double x, y;
    glfwGetCursorPos(w, &x, &y);
    MouseButton b = button == GLFW_MOUSE_BUTTON_MIDDLE ? MouseButton::Middle : button == GLFW_MOUSE_BUTTON_RIGHT ? MouseButton::Right : MouseButton::Left;
    if (button <= GLFW_MOUSE_BUTTON_MIDDLE) viewer_of(w)->controller.mouse_button(b, action == GLFW_PRESS, x, y);
    if (button != GLFW_MOUSE_BUTTON_LEFT) return;
    if (action == GLFW_PRESS) {
      g_press_x = x;
      g_press_y = y;
    } else if (std::abs(x - g_press_x) <= kClickSlopPx && std::abs(y - g_press_y) <= kClickSlopPx) {
      int ww, wh;
      glfwGetWindowSize(w, &ww, &wh);
      viewer_of(w)->click(x, y, ww, wh);
    }
  });
  glfwSetCursorPosCallback(window, [](GLFWwindow* w, double x, double y) { viewer_of(w)->controller.cursor(x, y); });
  glfwSetScrollCallback(window, [](GLFWwindow* w, double, double dy) { viewer_of(w)->controller.scroll(dy); });
}

// Scripted resizes wait until the window system has applied them, so a scripted run renders the
// same frames every time.
void resize_window(GLFWwindow* window, uint32_t w, uint32_t h, bool quiet) {
  glfwSetWindowSize(window, int(w), int(h));
  auto t0 = std::chrono::steady_clock::now();
  for (;;) {
    glfwPollEvents();
    int fw, fh;
    glfwGetFramebufferSize(window, &fw, &fh);
    if (fw == int(w) && fh == int(h)) return;
    if (std::chrono::steady_clock::now() - t0 > std::chrono::seconds(3)) {
      if (!quiet) std::fprintf(stderr, "rfpt: view: warning: the window system kept the window at %dx%d instead of %ux%u\n", fw, fh, w, h);
      return;
    }
    glfwWaitEventsTimeout(0.01);
  }
}

int run_viewer(GLFWwindow* window, const vk::Context& ctx, Scene& scene, Options& o) {
  VkSurfaceKHR raw_surface;
  vk::check(glfwCreateWindowSurface(ctx.instance(), window, nullptr, &raw_surface), "glfwCreateWindowSurface");
  VkInstance instance = ctx.instance();
  vk::Unique<VkSurfaceKHR> surface(raw_surface, [instance](VkSurfaceKHR s) { vkDestroySurfaceKHR(instance, s, nullptr); });
  Swapchain swapchain(ctx, surface);
  vk::GpuTimer display_timer(ctx, 4);
  Viewer v(scene, ctx, o);
  bool scripted = o.frames > 0;
  std::unique_ptr<FrameRecorder> recorder;
  if (!o.record.empty()) recorder = std::make_unique<FrameRecorder>(o.record);
  if (!scripted) install_input(window, &v);

  uint32_t frame = 0, swap_w = 0, swap_h = 0;
  std::map<std::string, double> total_ms;  // per pass, over the frames it ran in (methods may switch)
  std::map<std::string, uint32_t> pass_frames;
  double build_seconds = 0.0;  // renderer (re)builds: pipelines and acceleration structures, not frames
  double record_seconds = 0.0;
  auto clock = std::chrono::steady_clock::now;
  auto t_start = clock(), t_last = clock(), t_title = clock(), t_anim = clock();
  while (!v.quit && !glfwWindowShouldClose(window)) {
    if (scripted) {
      if (frame >= o.frames) break;
      if (o.has_path) {
        for (const PathEvent& e : o.path.events_at(frame)) {
          switch (e.kind) {
            case PathEvent::Resize: resize_window(window, e.width, e.height, o.quiet); break;
            case PathEvent::Method: {
              Method m;
              parse_method(e.word, &m);
              v.set_method(m);
              break;
            }
            case PathEvent::View: parse_display_view(e.word, &o.display.view); break;
            case PathEvent::Threshold: v.set_threshold(e.value); break;
            case PathEvent::Exposure: o.display.exposure = e.value; break;
            case PathEvent::Key:
              v.on_key(e.key, GLFW_PRESS, e.shift ? GLFW_MOD_SHIFT : 0);
              v.on_key(e.key, GLFW_RELEASE, e.shift ? GLFW_MOD_SHIFT : 0);
              break;
            case PathEvent::Click: {
              int ww, wh;
              glfwGetWindowSize(window, &ww, &wh);
              v.click(e.x, e.y, ww, wh);
              break;
            }
          }
        }
      }
      // Posed before the path's camera, so that its home (the file's camera) is this frame's.
      v.pose();
      if (o.has_path) {
        Camera want = o.path.camera_at(frame, scene.camera);
        if (!same_view(want, v.controller.camera())) v.controller.set_camera(want);
      }
      glfwPollEvents();
    } else {
      if (!v.clock.playing() && (v.paused || (o.max_spp && v.renderer && v.renderer->stats().frames >= o.max_spp)))
        glfwWaitEventsTimeout(0.1);  // nothing to accumulate: leave the CPU (lavapipe's device) alone
      else
        glfwPollEvents();
      // Interactive playback runs on the wall clock.
      auto now = clock();
      v.clock.advance_seconds(std::chrono::duration<double>(now - t_anim).count());
      t_anim = now;
      v.pose();
    }

    int fw = 0, fh = 0;
    glfwGetFramebufferSize(window, &fw, &fh);
    // Minimised: keep everything and wait. Some window systems report a zero framebuffer, X11
    // keeps the size and says iconified; presenting then could block on some compositors.
    if (fw <= 0 || fh <= 0 || glfwGetWindowAttrib(window, GLFW_ICONIFIED)) {
      glfwWaitEventsTimeout(0.1);
      t_last = clock();
      continue;
    }
    int ww, wh;
    glfwGetWindowSize(window, &ww, &wh);
    v.controller.set_viewport(uint32_t(std::max(ww, 1)), uint32_t(std::max(wh, 1)));
    if (!swapchain.valid() || swapchain.out_of_date() || swap_w != uint32_t(fw) || swap_h != uint32_t(fh)) {
      swap_w = uint32_t(fw);
      swap_h = uint32_t(fh);
      if (!swapchain.resize(swap_w, swap_h)) {
        glfwWaitEventsTimeout(0.05);
        continue;
      }
    }
    o.display.linear_out = swapchain.srgb();
    if (v.rebuild || !v.renderer || v.built_for != std::make_pair(uint32_t(fw), uint32_t(fh))) {
      auto tb = clock();
      v.build(uint32_t(fw), uint32_t(fh));
      v.built_for = {uint32_t(fw), uint32_t(fh)};
      build_seconds += std::chrono::duration<double>(clock() - tb).count();
      t_last = clock();
    }

    auto now = clock();
    v.controller.update(std::chrono::duration<double>(now - t_last).count());
    double frame_ms = std::chrono::duration<double, std::milli>(now - t_last).count();
    t_last = now;
    if (v.controller.version() != v.camera_version || v.lens_changed) {
      v.renderer->set_camera(v.lens_camera(v.controller.camera()));
      if (v.lens_changed) v.renderer->reset();
      v.camera_version = v.controller.version();
      v.lens_changed = false;
    }

    std::map<std::string, double> pass_ms;
    bool rendering = scripted || v.clock.playing() || !(v.paused || (o.max_spp && v.renderer->stats().frames >= o.max_spp));
    if (rendering) {
      std::map<std::string, double> before = v.renderer->stats().gpu_ms;
      if (o.shutter) v.expose();
      v.renderer->render(1);
      v.renderer->run_image_filter();  // a method that filters the image: the displayed frame shows its output
      // A restart inside render() (the scene moved) zeroed the sums: they hold this frame alone.
      const bool restarted = v.renderer->stats().frames == 1;
      for (auto& [pass, ms] : v.renderer->stats().gpu_ms) pass_ms[pass] = restarted ? ms : ms - before[pass];
      if (recorder) {  // resolve() reuses the filtered image; the readback and write are no frame time
        auto tr = clock();
        recorder->write(frame, v.renderer->resolve());
        record_seconds += std::chrono::duration<double>(clock() - tr).count();
      }
    }
    if (v.denoise.on() && (rendering || v.denoise.stale())) {  // host work: the denoised image is shown with this frame
      auto td = clock();
      v.denoise.update(*v.renderer);
      pass_ms["oidn"] = std::chrono::duration<double, std::milli>(clock() - td).count();
    }

    uint32_t spp = v.renderer->stats().frames;
    if (o.hud) {
      OverlayMask m = rasterize_overlay(v.hud_lines(spp), std::min(uint32_t(fw), DisplayPass::kOverlayMaxWidth),
                                        std::min(uint32_t(fh), DisplayPass::kOverlayMaxHeight));
      v.pass->set_overlay(m.coverage, m.width, m.height, 0, 0);
    }
    DisplayPass& pass = *v.pass;
    bool shown = swapchain.present([&](VkCommandBuffer cmd, VkImage image, VkExtent2D extent) {
      display_timer.reset(cmd);
      display_timer.begin(cmd, "display");
      pass.record(cmd, o.display, o.hud);
      VkImageBlit blit{};
      blit.srcSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
      blit.srcOffsets[1] = {int32_t(pass.width()), int32_t(pass.height()), 1};
      blit.dstSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
      blit.dstOffsets[1] = {int32_t(extent.width), int32_t(extent.height), 1};
      vkCmdBlitImage(cmd, pass.image(), VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, image, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &blit,
                     VK_FILTER_NEAREST);
      display_timer.end(cmd, "display");
    });
    if (shown) display_timer.collect(pass_ms);

    if (rendering) {
      for (auto& [pass_name, ms] : pass_ms) {
        auto it = v.ema_ms.find(pass_name);
        v.ema_ms[pass_name] = it == v.ema_ms.end() ? ms : 0.8 * it->second + 0.2 * ms;
        total_ms[pass_name] += ms;
        ++pass_frames[pass_name];
      }
      if (frame_ms > 0.0 && frame > 0) v.ema_frame_ms = v.ema_frame_ms > 0.0 ? 0.8 * v.ema_frame_ms + 0.2 * frame_ms : frame_ms;
      ++frame;
      if (scripted) v.clock.advance_frame();  // exactly 1/fps per displayed frame, whatever it took
    }
    if (v.screenshot) {
      v.screenshot = false;
      try {
        v.write_screenshot(v.next_screenshot_stem());
      } catch (const InputError& e) {  // a full disk should not end the session
        std::fprintf(stderr, "rfpt: view: screenshot failed: %s\n", e.what());
      }
    }
    if (std::chrono::duration<double>(clock() - t_title).count() > 0.5) {
      t_title = clock();
      std::string title = "rfpt view - " + o.scene_path + " - " + method_label(o.settings.method) + " - " + std::to_string(spp) + " spp";
      if (v.ema_frame_ms > 0.0) title += format(" - %.1f fps", 1000.0 / v.ema_frame_ms);
      glfwSetWindowTitle(window, title.c_str());
    }
  }
  double seconds = std::chrono::duration<double>(clock() - t_start).count() - build_seconds - record_seconds;
  if (scripted && !o.screenshot.empty() && v.renderer) v.write_screenshot(o.screenshot);
  if (recorder && !o.quiet) std::fprintf(stderr, "rfpt: view: recorded %u frames in %s\n", recorder->written(), recorder->dir().c_str());

  std::string summary = "view: " + std::to_string(frame) + " frames, " + format("%.2f fps", frame / std::max(seconds, 1e-9)) + ", " +
                        format("%.1f ms/frame", 1000.0 * seconds / std::max(frame, 1u));
  for (const std::string& p : pass_order(total_ms))
    if (total_ms.count(p)) summary += std::string(", ") + p + format(" %.2f ms", total_ms[p] / std::max(pass_frames[p], 1u));
  if (v.renderer)
    summary += " (" + std::to_string(v.renderer->settings().width) + "x" + std::to_string(v.renderer->settings().height) + ", " +
               method_word(o.settings.method) + ", " + std::to_string(v.renderer->stats().frames) + " spp, " +
               std::to_string(swapchain.recreations()) + " swapchain recreations, " +
               std::to_string(vk::AccelerationStructure::builds_so_far() - v.scene_builds) + " acceleration structure rebuilds, " +
               format("%.2f s", build_seconds) + " of renderer builds not counted)";
  if (o.animated)
    summary += format("; animation at %.6g s", v.clock.time()) + " (" + std::to_string(v.poses) + " poses, " +
               std::to_string(vk::AccelerationStructure::tlas_rebuilds_so_far() - v.scene_tlas_rebuilds) + " TLAS rebuilds, " +
               std::to_string(vk::AccelerationStructure::blas_builds_so_far() - v.scene_blas_builds) + " BLAS builds, " +
               format("%.2f ms per pose", 1000.0 * v.pose_seconds / std::max(v.poses, 1u)) +
               (v.camera_animated ? std::string(v.follow_camera ? ", the file's animated camera" : ", the user's camera") : std::string()) + ")";
  if (o.lens.aperture > 0.0f) summary += "; lens: aperture radius " + format("%.6g", o.lens.aperture) + format(", focus distance %.6g", o.lens.focus_distance);
  std::printf("%s\n", summary.c_str());
  std::fflush(stdout);
  return kExitOk;
}

int run(int argc, char** argv) {
  std::set<std::string> value_options{"view", "max-spp", "screenshot", "frames", "camera-path", "record", "fps", "shutter"};
  std::set<std::string> flags{"no-hud", "play"};
  add_common_options(&value_options, &flags);
  add_temporal_options(&value_options);
  Args args(argc, argv, 2, value_options, flags);
  if (args.flag("help")) {
    std::fputs(view_usage(), stdout);
    return kExitOk;
  }
  CommonRules rules;
  rules.command = "view";
  rules.width = rules.height = 256;
  rules.tuning_needs_method = false;
  rules.denoise_quality = DenoiseQuality::Fast;  // interactive
  CommonOptions common = parse_common_options(args, rules);
  Options o;
  o.scene_path = common.scene_path;
  o.settings = common.settings;
  o.settings.temporal = parse_temporal_options(args);
  o.display.exposure = common.exposure;
  o.quiet = common.quiet;
  o.validate = common.validate;
  o.device = common.device;
  o.denoise = common.denoise;
  if (o.denoise.oidn) o.oidn = load_oidn();  // before the window: a missing library is one line, exit 2
  if (args.has("view") && !parse_display_view(args.get("view"), &o.display.view))
    throw InputError("--view must be one of " + display_view_names() + ", got '" + args.get("view") + "'");
  o.max_spp = (uint32_t)args.count("max-spp", 0, 1, 1u << 24);
  o.frames = (uint32_t)args.count("frames", 0, 1, 1u << 24);
  o.hud = !args.flag("no-hud");
  if (args.has("screenshot")) {
    o.screenshot = args.get("screenshot");
    for (const char* ext : {".exr", ".png"})
      if (o.screenshot.size() > 4 && o.screenshot.compare(o.screenshot.size() - 4, 4, ext) == 0) o.screenshot.resize(o.screenshot.size() - 4);
    if (o.screenshot.empty()) throw InputError("--screenshot needs a file name");
    check_writable_dir(o.screenshot);
  }
  if (args.has("camera-path")) {
    if (!o.frames) throw InputError("--camera-path needs --frames N");
    o.path = load_camera_path(args.get("camera-path"));
    o.has_path = true;
  }
  if (args.has("record")) {
    if (!o.frames) throw InputError("--record needs --frames N (it records scripted runs)");
    o.record = args.get("record");
    FrameRecorder::check(o.record);
  }
  o.play = args.flag("play");
  if (args.has("shutter")) {
    o.shutter = parse_shutter(args.get("shutter"));
    if (args.has("time")) throw InputError("--shutter and --time exclude each other (the shutter gives the times)");
    if (o.settings.temporal.enabled) {
      o.settings.temporal.enabled = false;
      if (!common.quiet) std::fprintf(stderr, "rfpt: view: --shutter turns temporal reuse off\n");
    }
  }
  o.fps = args.number("fps", 30.0);
  if (!(o.fps > 0.0 && o.fps <= 1000.0)) throw InputError("--fps must be in (0, 1000], got '" + args.get("fps") + "'");
  Scene scene = load_scene(o.scene_path, common.load);
  CommonOptions start_pose = common;
  if (o.shutter) start_pose.time = o.shutter->open;
  pose_scene(scene, start_pose);
  o.posed_at_start = true;  // pose_scene() poses every animated file, at --time (0 by default)
  o.start_time = start_pose.time;
  o.animations = scene.animations.empty() ? AnimationSelection::none() : select_animation(scene, common.animation);
  for (size_t i = 0; i < scene.animations.size(); ++i)
    if (o.animations.all || std::find(o.animations.indices.begin(), o.animations.indices.end(), uint32_t(i)) != o.animations.indices.end()) {
      o.animated = true;
      o.duration = std::max(o.duration, scene.animations[i].duration());
    }
  if (o.play && !o.animated)
    throw InputError(o.scene_path + ": --play: " + (scene.animations.empty() ? "the scene has no animations" : "--animation none plays nothing"));
  // The focus stays where it was at start while the view moves. Without a lens it is resolved
  // too, for the aperture keys: the distance along the view axis to the centre of the bounds, or
  // the scene's radius where that centre lies behind the camera.
  o.lens = common;
  if (common.aperture > 0.0f) {
    o.lens.focus_distance = with_lens(scene.camera, scene, common).focus_distance;
  } else {
    const glm::vec3 centre = 0.5f * (scene.bounds_min + scene.bounds_max);
    const float along = glm::dot(centre - scene.camera.position, glm::normalize(scene.camera.forward));
    const float radius = 0.5f * glm::length(scene.bounds_max - scene.bounds_min);
    o.lens.focus_distance = along > 0.0f ? along : std::isfinite(radius) && radius > 0.0f ? radius : 1.0f;
  }
  if (!o.quiet)
    for (auto& w : scene.warnings) std::fprintf(stderr, "rfpt: warning: %s\n", w.c_str());

  GlfwSession glfw;
  if (!glfwVulkanSupported()) throw DeviceError("rfpt view: GLFW finds no Vulkan loader for this display (" + g_glfw_error + ")");
  uint32_t n_ext = 0;
  const char** exts = glfwGetRequiredInstanceExtensions(&n_ext);
  if (!exts) throw DeviceError("rfpt view: this display has no Vulkan surface extension (" + g_glfw_error + ")");
  vk::ContextOptions co;
  co.validation = o.validate;
  co.device = o.device;
  co.backend = o.settings.backend;
  co.instance_extensions.assign(exts, exts + n_ext);
  std::atomic<uint32_t> messages{0};
  co.message_counter = &messages;
  co.present_support = [](VkInstance inst, VkPhysicalDevice pd, uint32_t family) {
    return glfwGetPhysicalDevicePresentationSupport(inst, pd, family) == GLFW_TRUE;
  };
  glfwWindowHint(GLFW_CLIENT_API, GLFW_NO_API);
  glfwWindowHint(GLFW_RESIZABLE, GLFW_TRUE);
  std::unique_ptr<GLFWwindow, void (*)(GLFWwindow*)> window(
      glfwCreateWindow(int(o.settings.width), int(o.settings.height), ("rfpt view - " + o.scene_path).c_str(), nullptr, nullptr),
      glfwDestroyWindow);
  if (!window) throw DeviceError("rfpt view: cannot open a window (" + g_glfw_error + ")");
  auto ctx = std::make_unique<vk::Context>(co);
  if (!o.quiet)
    std::fprintf(stderr, "rfpt: view %s on %s (%s), %s backend; lights: %s\n", o.scene_path.c_str(), ctx->device_name().c_str(),
                 ctx->driver_name().c_str(), vk::backend_name(vk::resolve_backend(*ctx, o.settings.backend)), describe_lights(scene).c_str());
  int code = run_viewer(window.get(), *ctx, scene, o);
  // Counted after the context is gone: the layers report leaked objects while the device is destroyed.
  ctx.reset();
  if (messages.load() > 0) {
    std::fprintf(stderr, "rfpt: %u Vulkan validation message(s)\n", messages.load());
    return kExitDevice;
  }
  return code;
}

}  // namespace

int view_command(int argc, char** argv) { return run_guarded([&] { return run(argc, argv); }); }

}  // namespace rfpt
