// rfpt view: scripted runs under xvfb-run on lavapipe. The screenshot of N frames equals
// `rfpt render --spp N` of the same camera and seed (EXR to float tolerance, PNG to one 8-bit
// step), and a run that moves the camera, resizes the window twice (swapchain recreation),
// switches methods and shows AOVs stays validation-clean, leaks included (the layers report
// leaked objects when the device goes). Plus the display pass's tone mapping in-process, and
// the failures that need no display.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>

#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#include <stb_image.h>
#pragma GCC diagnostic pop

#include "apps/temporal_options.h"
#include "display/display_pass.h"
#include "display/playback.h"
#include "gltf_test_writer.h"
#include "io/image_io.h"
#include "io/metrics.h"
#include "test_support.h"

namespace rfpt::test {
namespace {

struct Result {
  int code = -1;
  std::string output;  // stdout and stderr
};

Result run(const std::string& command) {
  Result r;
  FILE* p = popen((command + " 2>&1").c_str(), "r");
  if (!p) return r;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
  int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
  return r;
}

std::string rfpt() { return std::string(RFPT_BINARY); }

// The viewer under a virtual X server. A missing xvfb-run is a broken test machine, not a skip.
// `ctest -j` starts several at once, and xvfb-run -a can hand two of them the same free display
// number, so each test starts its search elsewhere, and a server that failed to start is retried.
Result run_xvfb(const std::string& command) {
  static bool present = run("command -v xvfb-run").code == 0;
  if (!present) {
    ADD_FAILURE() << "xvfb-run is not installed: the viewer tests need it (bash scripts/install-deps.sh installs xvfb and xauth)";
    return {};
  }
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  size_t start = 100 + (std::hash<std::string>()(std::string(info->test_suite_name()) + info->name()) + size_t(getpid())) % 800;
  Result r;
  for (int attempt = 0; attempt < 3; ++attempt) {
    r = run("xvfb-run -a -n " + std::to_string(start + 1000 * attempt) + " -s \"-screen 0 640x480x24\" " + command);
    if (r.output.find("Xvfb failed to start") == std::string::npos) break;
  }
  return r;
}

std::vector<uint8_t> read_png(const std::string& path, int* w, int* h) {
  int c = 0;
  unsigned char* data = stbi_load(path.c_str(), w, h, &c, 3);
  if (!data) return {};
  std::vector<uint8_t> v(data, data + size_t(*w) * *h * 3);
  stbi_image_free(data);
  return v;
}

// The golden-image test's threshold: a tenth of the relMSE of two independent renders.
double golden_threshold(const std::string& reference_exr) {
  RgbImage ref = read_exr(reference_exr);
  double independent = 0.0;
  int w, h;
  for (const char* c : {"R", "G", "B"}) {
    auto var = read_exr_channel(reference_exr, std::string("variance.") + c, &w, &h);
    int k = c[0] == 'R' ? 0 : c[0] == 'G' ? 1 : 2;
    for (size_t i = 0; i < var.size(); ++i) independent += 2.0 * var[i] / (ref.rgb[i * 3 + k] * ref.rgb[i * 3 + k] + 0.01);
  }
  return 0.1 * independent / ref.rgb.size();
}

void expect_no_validation_messages(const Result& r) {
  EXPECT_EQ(r.output.find("validation"), std::string::npos) << r.output;
}

// The viewer's screenshot against `rfpt render` of the same camera, seed and spp. `exact`: the
// method is bit-reproducible (radiance filtering is not: two identical `rfpt render --method rf`
// runs differ by a relMSE of ~1e-7, so it gets the golden-image threshold only).
void expect_matches_render(const std::string& shot, const std::string& render_args, const std::string& name, bool exact) {
  std::string ref = output_path("viewer_" + name + "_render");
  Result r = run(rfpt() + " render builtin:cornell --quiet --seed 1 --aov variance --out " + ref + ".exr --png " + ref + ".png " + render_args);
  ASSERT_EQ(r.code, 0) << r.output;
  RgbImage a = read_exr(shot + ".exr"), b = read_exr(ref + ".exr");
  ASSERT_EQ(a.width, b.width);
  ASSERT_EQ(a.height, b.height);
  ImageMetrics m = compare_images(a.rgb, b.rgb);
  double threshold = golden_threshold(ref + ".exr");
  std::printf("[ viewer %s ] relmse %.3g against rfpt render (threshold %.3g)\n", name.c_str(), m.relmse, threshold);
  EXPECT_EQ(m.nonfinite, 0u);
  EXPECT_LE(m.relmse, threshold);
  if (exact) {
    EXPECT_LE(m.relmse, 1e-10) << "the same seed and camera should give the same samples";
  }
  // The PNG shows what the EXR holds, tone-mapped as `rfpt render --png` does.
  int w1, h1, w2, h2;
  std::vector<uint8_t> p1 = read_png(shot + ".png", &w1, &h1), p2 = read_png(ref + ".png", &w2, &h2);
  ASSERT_FALSE(p1.empty()) << shot << ".png";
  ASSERT_FALSE(p2.empty());
  ASSERT_EQ(w1, a.width);
  ASSERT_EQ(h1, a.height);
  ASSERT_EQ(w2, w1);
  ASSERT_EQ(h2, h1);
  int worst = 0, worst_render = 0;
  size_t differ = 0;
  for (size_t i = 0; i < p1.size(); ++i) {
    int d = std::abs(int(p1[i]) - int(std::lround(tonemap_channel(a.rgb[i], 1.0f) * 255.0f)));
    worst = std::max(worst, d);
    differ += d != 0;
    worst_render = std::max(worst_render, std::abs(int(p1[i]) - int(p2[i])));
  }
  // The GPU's pow may land on the other side of a rounding boundary now and then.
  EXPECT_LE(worst, 1) << "display.comp's tone mapping differs from tonemap_channel";
  EXPECT_LE(differ, p1.size() / 100);
  if (exact) {
    EXPECT_LE(worst_render, 1) << "the PNG differs from rfpt render --png";
  }
}

// A glTF of an emissive quad (node 1) before a white diffuse backdrop at z = 0 (node 2), seen by a
// camera on node 0 at z = 2.5. Animation 0 ("move", 1 s, LINEAR) slides the quad along x from
// -0.6 to 0.6, or, with camera_moves, the camera from x = -0.3 to 0.3 (the quad then stands still,
// to the left of the centre).
std::string write_animated_file(const std::string& name, bool camera_moves) {
  GltfWriter w;
  w.material("{\"pbrMetallicRoughness\":{\"baseColorFactor\":[0,0,0,1]},\"emissiveFactor\":[4,4,4]}");
  w.material("{\"pbrMetallicRoughness\":{\"baseColorFactor\":[0.8,0.8,0.8,1],\"metallicFactor\":0}}");
  int quad = quad_mesh(w, {0, 0, 0}, {0.3f, 0, 0}, {0, 0.3f, 0}, 0);
  int backdrop = quad_mesh(w, {0, 0, 0}, {1.0f, 0, 0}, {0, 1.0f, 0}, 1);
  w.camera("{\"type\":\"perspective\",\"perspective\":{\"yfov\":0.9,\"znear\":0.01}}");
  w.root(w.node("{\"camera\":0,\"translation\":[0,0,2.5]}"));
  w.root(w.node("{\"mesh\":" + std::to_string(quad) + (camera_moves ? ",\"translation\":[-0.6,0,0.3]}" : ",\"translation\":[0,0,0.3]}")));
  w.root(w.node("{\"mesh\":" + std::to_string(backdrop) + "}"));
  const std::vector<float> times{0.0f, 1.0f};
  const std::vector<float> values = camera_moves ? std::vector<float>{-0.3f, 0, 2.5f, 0.3f, 0, 2.5f} : std::vector<float>{-0.6f, 0, 0.3f, 0.6f, 0, 0.3f};
  int in = w.accessor(w.view(times), kFloat, 2, "SCALAR", false, 0, ",\"min\":[0],\"max\":[1]");
  int out = w.accessor(w.view(values), kFloat, 2, "VEC3");
  w.animations.push_back("{\"name\":\"move\",\"samplers\":[{\"input\":" + std::to_string(in) + ",\"output\":" + std::to_string(out) +
                         ",\"interpolation\":\"LINEAR\"}],\"channels\":[{\"sampler\":0,\"target\":{\"node\":" +
                         std::to_string(camera_moves ? 0 : 1) + ",\"path\":\"translation\"}}]}");
  return w.write_gltf(name);
}

std::vector<std::string> sorted_files(const std::string& dir) {
  std::vector<std::string> names;
  for (auto& e : std::filesystem::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

std::string file_bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// The number after `key` in the viewer's summary line (NaN if absent).
double summary_number(const std::string& output, const std::string& key) {
  size_t at = output.find(key);
  if (at == std::string::npos) return std::nan("");
  return std::strtod(output.c_str() + at + key.size(), nullptr);
}

TEST(ViewerCli, HelpDocumentsKeysAndCameraPaths) {
  Result r = run(rfpt() + " view --help");
  EXPECT_EQ(r.code, 0);
  for (const char* s : {"--frames N", "--screenshot FILE", "--camera-path FILE", "FRAME home", "FRAME resize W H", "left drag: orbit",
                        "W A S D", "F: frame", "R: back", "[ ]", "P: screenshot", "--record DIR", "frame_0000.exr",
                        "--temporal on|off", "--temporal-records K", "--temporal-history H", "--temporal-decay D", "--rf-max-window W",
                        "--rf-taps N", "--atrous-iterations N", "--sampler sobol|independent", "--time T", "keeps the reprojected history",
                        "--play", "--fps F", "Space: play / stop", "[ ]: one animation frame", "Shift+[ ]: RF threshold",
                        "--aperture-radius R", "Z X: aperture radius", ", .: focus distance", "left click (no drag): focus",
                        "FRAME key [shift+]K", "FRAME click X Y", "R gives it back"})
    EXPECT_NE(r.output.find(s), std::string::npos) << s;
  EXPECT_NE(run(rfpt() + " --help").output.find("view SCENE"), std::string::npos);
}

TEST(ViewerCli, BadInputIsAUsageError) {
  EXPECT_EQ(run(rfpt() + " view").code, 2);
  Result m = run(rfpt() + " view builtin:cornell --method nope");
  EXPECT_EQ(m.code, 2);
  EXPECT_NE(m.output.find("--method must be pt, rf or atrous"), std::string::npos) << m.output;
  std::string path = output_path("viewer_bad.path");
  std::ofstream(path) << "0 home\n5 resize 10\n";
  Result p = run(rfpt() + " view builtin:cornell --frames 4 --camera-path " + path);
  EXPECT_EQ(p.code, 2);
  EXPECT_NE(p.output.find(path + ":2: 'resize' takes 2 value(s)"), std::string::npos) << p.output;
  EXPECT_EQ(run(rfpt() + " view builtin:cornell --camera-path " + path).code, 2);  // needs --frames
  EXPECT_EQ(run(rfpt() + " view builtin:nothing --frames 1").code, 2);
}

// The animation clock: a scripted frame or a step is exactly 1/fps, steps stop playback, time
// loops once moved and is the start time (even past the last key) until then.
TEST(ViewerPlayback, ClockStepsWholeFramesAndLoops) {
  AnimationClock c(0.5, 2.0, 8.0, true);
  EXPECT_EQ(c.time(), 0.5);
  for (int i = 0; i < 3; ++i) c.advance_frame();
  EXPECT_EQ(c.time(), 0.5 + 3.0 / 8.0);
  c.step(-1);
  EXPECT_FALSE(c.playing());
  EXPECT_EQ(c.time(), 0.5 + 2.0 / 8.0);
  c.advance_frame();  // stopped: no motion
  c.advance_seconds(0.3);
  EXPECT_EQ(c.time(), 0.5 + 2.0 / 8.0);
  EXPECT_EQ(playback_hud_text(c), "anim 0.750 / 2 s, stopped, frame 1/8 s");
  c.toggle();
  c.advance_seconds(0.1);
  EXPECT_NEAR(c.time(), 0.85, 1e-12);
  EXPECT_EQ(playback_hud_text(c), "anim 0.850 / 2 s, playing, frame 1/8 s");
  // 10000 frames of 1/30 s over a 1.5 s loop: frame k at k/30 mod 1.5 to the last bit.
  AnimationClock l(0.0, 1.5, 30.0, true);
  for (int i = 0; i < 10000; ++i) l.advance_frame();
  EXPECT_EQ(l.time(), std::fmod(10000.0 / 30.0, 1.5));
  AnimationClock past(5.0, 2.0, 8.0, false);
  EXPECT_EQ(past.time(), 5.0) << "unmoved, the clock is --time, as rfpt render poses it";
  past.step(1);
  EXPECT_EQ(past.time(), std::fmod(5.125, 2.0));
  AnimationClock back(0.0, 2.0, 8.0, false);
  back.step(-1);
  EXPECT_EQ(back.time(), 2.0 - 0.125) << "stepping back from 0 wraps to the end";
  AnimationClock still(0.0, 0.0, 8.0, true);  // every key at 0 s: one pose, nothing to re-pose
  still.advance_frame();
  still.advance_seconds(1.0);
  EXPECT_EQ(still.time(), 0.0);
}

// Option errors are found before any window opens: without a display they are still exit code 2
// with one line naming the option, and good options get as far as the missing display (3).
Result run_without_display(const std::string& args) { return run("env -u DISPLAY -u WAYLAND_DISPLAY " + rfpt() + " view " + args); }

void expect_usage_error(const std::string& args, const std::string& mentions) {
  Result r = run_without_display(args);
  EXPECT_EQ(r.code, 2) << args << "\n" << r.output;
  EXPECT_NE(r.output.find(mentions), std::string::npos) << args << "\n" << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << "one line: " << r.output;
}

TEST(ViewerCli, SharedAndTemporalOptionsAreValidatedLikeRenders) {
  const std::string scene = "builtin:cornell --frames 2 --size 16x16 ";
  expect_usage_error(scene + "--rf-max-window 2.5", "--rf-max-window must be an integer in [1, 64]");
  expect_usage_error(scene + "--rf-taps 50", "--rf-taps");
  expect_usage_error(scene + "--rf-threshold 0", "--rf-threshold must be positive");
  expect_usage_error(scene + "--atrous-phi-color 0", "--atrous-phi-*");
  expect_usage_error(scene + "--sampler halton", "--sampler must be sobol or independent");
  expect_usage_error(scene + "--temporal maybe", "--temporal must be on or off");
  expect_usage_error(scene + "--temporal-records 0", "--temporal-records");
  expect_usage_error(scene + "--temporal-records 9", "--temporal-records");
  expect_usage_error(scene + "--temporal-history 4097", "--temporal-history");
  expect_usage_error(scene + "--temporal-decay 1.5", "--temporal-decay must be in [0, 1]");
  expect_usage_error(scene + "--temporal off --temporal-records 2", "need --temporal on");
  // The viewer switches methods at run time, so tuning another method's options is no error.
  for (const char* ok : {"--method pt --rf-taps 9 --atrous-iterations 2", "--temporal off", "--sampler independent",
                         "--temporal-records 8 --temporal-history 4096 --temporal-decay 0"}) {
    Result r = run_without_display(scene + ok);
    EXPECT_EQ(r.code, 3) << ok << ": should pass parsing and stop at the missing display\n" << r.output;
    EXPECT_NE(r.output.find("needs a display"), std::string::npos) << ok << "\n" << r.output;
  }
}

TEST(ViewerCli, RecordErrorsComeBeforeTheWindow) {
  std::string dir = output_path("viewer_record_errors");
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/file") << "not a directory\n";
  expect_usage_error("builtin:cornell --record " + dir + "/rec", "--record needs --frames");
  expect_usage_error("builtin:cornell --frames 2 --record " + dir + "/missing/rec", "--record's parent directory does not exist");
  expect_usage_error("builtin:cornell --frames 2 --record " + dir + "/file", "--record is not a directory");
  expect_usage_error("builtin:cornell --frames 2 --record=", "--record needs a directory name");
  EXPECT_FALSE(std::filesystem::exists(dir + "/rec")) << "a refused run creates nothing";
  EXPECT_FALSE(std::filesystem::exists(dir + "/missing"));
}

TEST(ViewerHud, ShowsTheTemporalState) {
  TemporalSettings t;
  t.enabled = true;
  t.record_frames = 4;
  t.max_history = 32;
  EXPECT_EQ(temporal_hud_text(t, Method::RadianceFiltering), "temporal: 4 record frames, history <=32");
  EXPECT_EQ(temporal_hud_text(t, Method::PathTracing), "temporal: history <=32");
  EXPECT_EQ(temporal_hud_text(t, Method::Atrous), "temporal: history <=32");
  t.enabled = false;
  EXPECT_EQ(temporal_hud_text(t, Method::RadianceFiltering), "temporal off");
}

TEST(ViewerCli, WithoutADisplayFailsWithAClearMessage) {
  Result r = run("env -u DISPLAY -u WAYLAND_DISPLAY " + rfpt() + " view builtin:cornell --frames 1 --size 16x16");
  EXPECT_EQ(r.code, 3) << r.output;
  EXPECT_NE(r.output.find("needs a display"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("xvfb-run"), std::string::npos) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << "one line: " << r.output;
}

TEST(ViewerCli, PlaybackAndLensOptionsAreValidatedBeforeTheWindow) {
  const std::string file = write_animated_file("viewer_anim_options", false);
  expect_usage_error(file + " --play --fps 0", "--fps must be in (0, 1000]");
  expect_usage_error(file + " --play --fps x", "--fps must be a number");
  expect_usage_error("builtin:cornell --play", "builtin:cornell: --play: the scene has no animations");
  expect_usage_error(file + " --play --animation none", "--animation none plays nothing");
  expect_usage_error(file + " --play --animation 3", "no animation '3'");
  expect_usage_error(file + " --aperture 0.1 --aperture-radius 0.1", "not both");
  expect_usage_error(file + " --aperture-radius -1", "--aperture-radius must be a radius >= 0");
  const std::string path = output_path("viewer_bad_key.path");
  std::ofstream(path) << "1 key esc\n";
  expect_usage_error(file + " --frames 2 --camera-path " + path, path + ":1: key must be");
  for (const char* ok : {" --play --fps 8", " --aperture-radius 0.05 --focus-distance 2", " --animation move --time 0.5"}) {
    Result r = run_without_display(file + " --frames 2 --size 16x16" + ok);
    EXPECT_EQ(r.code, 3) << ok << ": should pass parsing and stop at the missing display\n" << r.output;
  }
}

class ViewerScreenshot : public ::testing::TestWithParam<std::string> {};

TEST_P(ViewerScreenshot, EqualsRenderOfTheSameCameraAndSpp) {
  std::string method = GetParam();
  std::string shot = output_path("viewer_" + method + "_shot");
  std::remove((shot + ".exr").c_str());
  Result r = run_xvfb(rfpt() + " view builtin:cornell --size 64x64 --frames 12 --seed 1 --validate --quiet --method " + method +
                 " --screenshot " + shot + ".exr");
  ASSERT_EQ(r.code, 0) << r.output;
  expect_no_validation_messages(r);
  EXPECT_NE(r.output.find("view: 12 frames"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("path_trace"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(method + ", 12 spp"), std::string::npos) << r.output;
  expect_matches_render(shot, "--size 64x64 --spp 12 --method " + method, method, method != "rf");
}

INSTANTIATE_TEST_SUITE_P(Methods, ViewerScreenshot, ::testing::Values("pt", "rf", "atrous"), [](const auto& info) { return info.param; });

// --backend in the viewer: frames through the ray-tracing pipeline equal a ray-query render.
TEST(ViewerBackend, PipelineScreenshotEqualsQueryRender) {
  std::string shot = output_path("viewer_pipeline_shot");
  std::remove((shot + ".exr").c_str());
  Result r = run_xvfb(rfpt() + " view builtin:cornell --size 32x32 --frames 4 --seed 1 --validate --backend pipeline --screenshot " +
                      shot + ".exr");
  ASSERT_EQ(r.code, 0) << r.output;
  expect_no_validation_messages(r);
  EXPECT_NE(r.output.find("pipeline backend"), std::string::npos) << r.output;
  expect_matches_render(shot, "--size 32x32 --spp 4 --method pt --backend query", "pipeline", true);
}

TEST(Viewer, ResizeCameraMoveAndMethodSwitchStayCleanAndConverge) {
  std::string path = output_path("viewer_script.path");
  std::ofstream(path) << "# moves, resizes twice, switches methods and views, then comes home\n"
                         "2 0.6 0.3 3.6  0 0 0\n"
                         "4 -0.6 0 3.6  0 0 0 45\n"
                         "5 resize 96 72\n"
                         "7 method rf\n"
                         "8 view radius\n"
                         "9 view variance\n"
                         "10 view albedo\n"
                         "11 resize 64 64\n"
                         "11 view normal\n"
                         "12 threshold 0.05\n"
                         "13 method atrous\n"
                         "13 view color\n"
                         "14 home\n";
  std::string shot = output_path("viewer_script_shot");
  std::remove((shot + ".exr").c_str());
  // --temporal off: this test is about restarts; with reuse the camera's return home would keep history.
  Result r = run_xvfb(rfpt() + " view builtin:cornell --size 64x64 --frames 22 --seed 1 --validate --quiet --temporal off --camera-path " +
                      path + " --screenshot " + shot);
  ASSERT_EQ(r.code, 0) << r.output;
  expect_no_validation_messages(r);
  EXPECT_NE(r.output.find("view: 22 frames"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("(64x64, atrous, 8 spp, "), std::string::npos) << r.output;
  size_t at = r.output.find(" swapchain recreations");
  ASSERT_NE(at, std::string::npos) << r.output;
  EXPECT_GE(std::atoi(r.output.c_str() + r.output.rfind(' ', at - 1) + 1), 2) << "both resizes recreate the swapchain: " << r.output;
  // Resizes, method switches and the threshold change rebuild the renderer over the same GpuScene.
  EXPECT_NE(r.output.find(", 0 acceleration structure rebuilds,"), std::string::npos) << r.output;
  // The last 8 frames accumulate from the scene camera after the last restart.
  expect_matches_render(shot, "--size 64x64 --spp 8 --method atrous", "script", true);
}

// Temporal reuse in the viewer (on by default): a scripted pan, a resize (the renderer is rebuilt at
// the new size), a method switch and a return home, for rf and a-trous; validation-clean, every
// displayed frame finite and non-negative, and the reprojection pass ran (the camera moves kept
// the history instead of restarting). rf_direct: rf with --rf-direct, whose direct-light records
// ride in the ring too.
class ViewerTemporal : public ::testing::TestWithParam<std::string> {};

TEST_P(ViewerTemporal, MovesResizeAndMethodSwitchStayClean) {
  const std::string param = GetParam(), method = param == "rf_direct" ? "rf" : param, other = method == "rf" ? "atrous" : "rf";
  const std::string extra = param == "rf_direct" ? " --rf-direct" : "";
  const std::string path = output_path("viewer_temporal_" + param + ".path");
  std::ofstream(path) << "# pans with reuse, a resize, a method switch, more motion, then home\n"
                         "2 0.0 0.0 3.6  0 0 0\n"
                         "6 0.5 0.2 3.6  0 0 0\n"
                         "8 resize 56 40\n"
                         "11 method " + other + "\n"
                         "12 0.5 0.2 3.6  0 0 0\n"
                         "16 -0.4 0.1 3.4  0 0 0 50\n"
                         "20 home\n";
  const std::string dir = output_path("viewer_temporal_" + param);
  std::filesystem::remove_all(dir);
  // Three record frames: the ring of earlier frames' gather records (off by default) runs too.
  Result r = run_xvfb(rfpt() + " view builtin:cornell --size 48x48 --frames 24 --seed 1 --validate --quiet --temporal-records 3 --method " +
                      method + extra + " --camera-path " + path + " --record " + dir);
  ASSERT_EQ(r.code, 0) << r.output;
  expect_no_validation_messages(r);
  EXPECT_NE(r.output.find("view: 24 frames"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("reproject "), std::string::npos) << "temporal reuse (the default) should have reprojected: " << r.output;
  EXPECT_NE(r.output.find("(56x40, " + std::string(other == "rf" ? "rf" : "atrous") + ", "), std::string::npos) << r.output;
  size_t at = r.output.find(" swapchain recreations");
  ASSERT_NE(at, std::string::npos) << r.output;
  EXPECT_GE(std::atoi(r.output.c_str() + r.output.rfind(' ', at - 1) + 1), 1) << "the resize recreates the swapchain: " << r.output;
  size_t files = 0;
  for (auto& e : std::filesystem::directory_iterator(dir)) {
    ++files;
    RgbImage img = read_exr(e.path().string());
    size_t bad = 0;
    for (float v : img.rgb) bad += !(std::isfinite(v) && v >= 0.0f);
    EXPECT_EQ(bad, 0u) << e.path().filename() << ": non-finite or negative values";
  }
  EXPECT_EQ(files, 24u);
}

INSTANTIATE_TEST_SUITE_P(Methods, ViewerTemporal, ::testing::Values("rf", "atrous", "rf_direct"), [](const auto& info) { return info.param; });

// --record DIR: one EXR per displayed frame, and with a still camera and no reuse the last is the
// render of as many samples from the same camera (given by --path-frame, from a non-home key so
// that the path's camera, not only the scene's, is what both sides use).
class ViewerRecord : public ::testing::TestWithParam<std::string> {};

TEST_P(ViewerRecord, WritesEveryFrameAndTheLastEqualsRender) {
  const std::string method = GetParam();
  const std::string path = output_path("viewer_record_" + method + ".path");
  std::ofstream(path) << "0 0.5 0.2 3.6  0 0 0\n";
  const std::string dir = output_path("viewer_record_" + method);
  std::filesystem::remove_all(dir);  // the run creates it
  Result r = run_xvfb(rfpt() + " view builtin:cornell --size 32x32 --frames 3 --seed 1 --validate --quiet --temporal off --method " +
                      method + " --camera-path " + path + " --record " + dir);
  ASSERT_EQ(r.code, 0) << r.output;
  expect_no_validation_messages(r);
  std::vector<std::string> names;
  for (auto& e : std::filesystem::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  ASSERT_EQ(names, (std::vector<std::string>{"frame_0000.exr", "frame_0001.exr", "frame_0002.exr"}));
  std::vector<RgbImage> frames;
  for (const std::string& n : names) {
    frames.push_back(read_exr(dir + "/" + n));
    EXPECT_EQ(frames.back().width, 32) << n;
    EXPECT_EQ(frames.back().height, 32) << n;
    int w = 0, h = 0;
    EXPECT_EQ(read_exr_channel(dir + "/" + n, "variance.R", &w, &h).size(), size_t(32 * 32)) << n;
  }
  EXPECT_NE(std::memcmp(frames[0].rgb.data(), frames[2].rgb.data(), frames[0].rgb.size() * sizeof(float)), 0)
      << "frames 0 and 2 should hold one and three samples";

  std::string ref = output_path("viewer_record_" + method + "_render.exr");
  Result rr = run(rfpt() + " render builtin:cornell --quiet --validate --size 32x32 --spp 3 --seed 1 --method " + method +
                  " --camera-path " + path + " --path-frame 2 --out " + ref);
  ASSERT_EQ(rr.code, 0) << rr.output;
  RgbImage b = read_exr(ref);
  ASSERT_EQ(b.rgb.size(), frames[2].rgb.size());
  ImageMetrics m = compare_images(frames[2].rgb, b.rgb);
  EXPECT_EQ(m.nonfinite, 0u);
  EXPECT_LE(m.relmse, 1e-10) << "the last recorded frame differs from rfpt render of the same camera, seed and spp";
}

INSTANTIATE_TEST_SUITE_P(Methods, ViewerRecord, ::testing::Values("pt", "atrous"), [](const auto& info) { return info.param; });

// Playback in a scripted run: the exact command of the viewer's recording (--animation 0 --play
// --fps 8 --frames 4 --record DIR), twice: the same files bit for bit, consecutive frames differ
// (the quad slides), validation-clean; and with --temporal off (each pose restarts the
// accumulation) frame k is `rfpt render --time k/8 --spp 1`.
std::string render_at(const std::string& file, const std::string& stem, const std::string& args) {
  const std::string out = output_path(stem + ".exr");
  Result r = run(rfpt() + " render " + file + " --quiet --validate --size 32x24 --spp 1 --seed 0 --method pt --out " + out + " " + args);
  EXPECT_EQ(r.code, 0) << r.output;
  return out;
}

void expect_same_image(const std::string& a_path, const std::string& b_path) {
  RgbImage a = read_exr(a_path), b = read_exr(b_path);
  ASSERT_EQ(a.rgb.size(), b.rgb.size()) << a_path << " " << b_path;
  ASSERT_FALSE(a.rgb.empty());
  ImageMetrics m = compare_images(a.rgb, b.rgb);
  EXPECT_EQ(m.nonfinite, 0u);
  EXPECT_LE(m.relmse, 1e-10) << a_path << " differs from " << b_path;
}

TEST(ViewerPlay, RecordingIsReproducibleAndEachFrameIsItsTime) {
  const std::string file = write_animated_file("viewer_play", false);
  const std::string dirs[3] = {output_path("viewer_play_a"), output_path("viewer_play_b"), output_path("viewer_play_off")};
  for (const std::string& dir : dirs) {
    std::filesystem::remove_all(dir);
    Result r = run_xvfb(rfpt() + " view " + file + " --animation 0 --play --fps 8 --frames 4 --record " + dir +
                        " --size 32x24 --validate --quiet --method pt" + (dir == dirs[2] ? " --temporal off" : ""));
    ASSERT_EQ(r.code, 0) << r.output;
    expect_no_validation_messages(r);
    EXPECT_NE(r.output.find("view: 4 frames"), std::string::npos) << r.output;
    // Frame 0 is the pose of --animation 0 at start; frames 1-3 pose again, each rewriting the
    // TLAS in place and building no BLAS.
    EXPECT_NE(r.output.find("; animation at 0.5 s (3 poses, 3 TLAS rebuilds, 0 BLAS builds, "), std::string::npos) << r.output;
  }
  const std::vector<std::string> names{"frame_0000.exr", "frame_0001.exr", "frame_0002.exr", "frame_0003.exr"};
  ASSERT_EQ(sorted_files(dirs[0]), names);
  ASSERT_EQ(sorted_files(dirs[1]), names);
  for (size_t k = 0; k < names.size(); ++k) {
    const std::string a = file_bytes(dirs[0] + "/" + names[k]), b = file_bytes(dirs[1] + "/" + names[k]);
    EXPECT_FALSE(a.empty());
    EXPECT_TRUE(a == b) << names[k] << " differs between two identical runs";
    if (k > 0) {
      RgbImage x = read_exr(dirs[0] + "/" + names[k - 1]), y = read_exr(dirs[0] + "/" + names[k]);
      EXPECT_GT(compare_images(x.rgb, y.rgb).relmse, 1e-3) << names[k - 1] << " and " << names[k] << ": the quad should have moved";
    }
  }
  for (int k : {0, 2, 3})
    expect_same_image(dirs[2] + "/" + names[k], render_at(file, "viewer_play_t" + std::to_string(k), "--animation 0 --time " + std::to_string(k / 8.0)));
}

// Motion blur in the viewer: --shutter poses every accumulated frame at its instant of the
// shutter, as rfpt render does, so a still viewer's last recorded frame after N frames is
// `rfpt render --shutter` at N spp.
TEST(ViewerPlay, ShutterAccumulatesTheRendersExposure) {
  const std::string file = write_animated_file("viewer_shutter", false);
  const std::string dir = output_path("viewer_shutter_frames");
  std::filesystem::remove_all(dir);
  Result r = run_xvfb(rfpt() + " view " + file + " --animation 0 --shutter 0,0.5 --frames 4 --record " + dir +
                      " --size 32x24 --validate --method pt --seed 0");
  ASSERT_EQ(r.code, 0) << r.output;
  expect_no_validation_messages(r);
  EXPECT_NE(r.output.find("--shutter turns temporal reuse off"), std::string::npos) << r.output;
  const std::string blurred = render_at(file, "viewer_shutter_render", "--animation 0 --spp 4 --shutter 0,0.5");
  expect_same_image(dir + "/frame_0003.exr", blurred);
  // Against the still at the shutter's opening: the blur must show.
  RgbImage a = read_exr(dir + "/frame_0003.exr"), still = read_exr(render_at(file, "viewer_shutter_still", "--animation 0 --spp 4 --time 0"));
  EXPECT_GT(compare_images(a.rgb, still.rgb).relmse, 1e-3) << "the shutter should blur the sliding quad";
}

// The playback keys through a path's key events: Space stops at 0.25 s, ] steps to 0.375 s, two [
// back to 0.125 s, where the frame equals the one first played there. The start pose is the
// loader's (every animated file is posed at --time), so the clock poses four times.
TEST(ViewerPlay, SpaceAndBracketsStopAndStepByAFrame) {
  const std::string file = write_animated_file("viewer_play_keys", false);
  const std::string path = output_path("viewer_play_keys.path");
  std::ofstream(path) << "2 key space\n4 key ]\n5 key [\n5 key [\n";
  const std::string dir = output_path("viewer_play_keys");
  std::filesystem::remove_all(dir);
  Result r = run_xvfb(rfpt() + " view " + file + " --play --fps 8 --frames 6 --size 32x24 --validate --quiet --method pt --temporal off " +
                      "--camera-path " + path + " --record " + dir);
  ASSERT_EQ(r.code, 0) << r.output;
  expect_no_validation_messages(r);
  EXPECT_NE(r.output.find("; animation at 0.125 s (4 poses, 4 TLAS rebuilds"), std::string::npos) << r.output;
  ASSERT_EQ(sorted_files(dir).size(), 6u);
  EXPECT_TRUE(file_bytes(dir + "/frame_0001.exr") == file_bytes(dir + "/frame_0005.exr")) << "both show t = 0.125 s at 1 spp";
  expect_same_image(dir + "/frame_0004.exr", render_at(file, "viewer_play_keys_t375", "--time 0.375"));
  // Stopped at 0.25 s, frames 2 and 3 accumulate one pose: frame 3 holds two samples.
  RgbImage f2 = read_exr(dir + "/frame_0002.exr"), f3 = read_exr(dir + "/frame_0003.exr");
  EXPECT_NE(f2.rgb, f3.rgb);
  expect_same_image(dir + "/frame_0002.exr", render_at(file, "viewer_play_keys_t25", "--time 0.25"));
}

// An animated glTF camera drives the view while it plays; a camera the user sets wins (here a
// path's key at frame 0: every frame is then the same image, with --temporal off restarting at
// each pose), and the path's home hands the view back to the file's camera at its current time.
TEST(ViewerPlay, AnimatedCameraDrivesTheViewUntilTheUserMovesIt) {
  const std::string file = write_animated_file("viewer_play_camera", true);
  const std::string at_t25 = render_at(file, "viewer_play_camera_t25", "--time 0.25");
  auto play = [&](const std::string& name, const std::string& path_text) {
    std::string dir = output_path(name), extra;
    std::filesystem::remove_all(dir);
    if (!path_text.empty()) {
      std::ofstream(dir + ".path") << path_text;
      extra = " --camera-path " + dir + ".path";
    }
    Result r = run_xvfb(rfpt() + " view " + file + " --play --fps 8 --frames 4 --size 32x24 --validate --quiet --method pt --temporal off --record " +
                        dir + extra);
    EXPECT_EQ(r.code, 0) << r.output;
    expect_no_validation_messages(r);
    return std::make_pair(r, dir);
  };
  auto [follow, follow_dir] = play("viewer_play_camera_follow", "");
  EXPECT_NE(follow.output.find("ms per pose, the file's animated camera)"), std::string::npos) << follow.output;
  EXPECT_GT(compare_images(read_exr(follow_dir + "/frame_0000.exr").rgb, read_exr(follow_dir + "/frame_0001.exr").rgb).relmse, 1e-3);
  expect_same_image(follow_dir + "/frame_0002.exr", at_t25);

  auto [user, user_dir] = play("viewer_play_camera_user", "0 0 0 2.5  0 0 0\n");
  EXPECT_NE(user.output.find("ms per pose, the user's camera)"), std::string::npos) << user.output;
  for (const char* n : {"frame_0001.exr", "frame_0002.exr", "frame_0003.exr"})
    EXPECT_TRUE(file_bytes(user_dir + "/frame_0000.exr") == file_bytes(user_dir + "/" + n)) << n << ": the user's camera should hold";

  auto [back, back_dir] = play("viewer_play_camera_home", "0 0 0 2.5  0 0 0\n2 home\n");
  EXPECT_TRUE(file_bytes(user_dir + "/frame_0001.exr") == file_bytes(back_dir + "/frame_0001.exr"));
  expect_same_image(back_dir + "/frame_0002.exr", at_t25);
}

// Depth-of-field keys and click-to-focus through path events: a click on the background changes
// nothing, a click on the backdrop (z = 0, the camera at z = 2.5) focuses at 2.5, '.' takes it
// 10 % farther, X and Z scale the aperture radius by 1.5 and back, Z once more by 1/1.5.
TEST(ViewerLens, KeysAndClickToFocus) {
  const std::string file = write_animated_file("viewer_lens", false);
  const std::string path = output_path("viewer_lens.path");
  std::ofstream(path) << "1 click 0 0\n2 click 16 12\n3 key .\n4 key x\n5 key z\n5 key z\n";
  Result r = run_xvfb(rfpt() + " view " + file + " --animation 0 --time 0 --aperture-radius 0.05 --focus-distance 1 --frames 6 --size 32x24 " +
                      "--validate --method pt --camera-path " + path);
  ASSERT_EQ(r.code, 0) << r.output;
  expect_no_validation_messages(r);
  EXPECT_NE(r.output.find("click-to-focus: no surface at pixel 0, 0"), std::string::npos) << r.output;
  const double clicked = summary_number(r.output, "focus distance ");
  EXPECT_NEAR(clicked, 2.5, 1e-4) << r.output;
  EXPECT_NEAR(summary_number(r.output, "; lens: aperture radius "), 0.05 / 1.5, 1e-6) << r.output;
  EXPECT_NEAR(summary_number(r.output, ", focus distance "), 2.75, 1e-4) << r.output;
}

// The display pass in-process: the colour view is tonemap_channel at any exposure, and the AOV
// views run validation-clean.
class DisplayPassTest : public GpuTest {};

TEST_F(DisplayPassTest, ColorViewIsTheRenderToneMapping) {
  Scene scene = load_scene("builtin:cornell");
  RenderSettings s;
  s.width = 40;
  s.height = 24;
  s.seed = 3;
  s.method = Method::RadianceFiltering;
  Renderer r(ctx(), upload(ctx(), scene), s);
  r.render(4);
  DisplaySources src;
  src.width = s.width;
  src.height = s.height;
  src.accum = &r.accum_buffer();
  src.aux = &r.aux_buffer();
  src.rf_aov = r.method_aov_buffer();
  src.has_rf_aov = true;
  DisplayPass pass(ctx(), src);
  FrameImage img = r.resolve();
  for (float exposure : {1.0f, 3.0f}) {
    DisplaySettings ds;
    ds.exposure = exposure;
    std::vector<uint8_t> got = pass.capture(ds);
    ASSERT_EQ(got.size(), img.mean.size());
    int worst = 0;
    for (size_t i = 0; i < got.size(); ++i)
      worst = std::max(worst, std::abs(int(got[i]) - int(std::lround(tonemap_channel(img.mean[i], exposure) * 255.0f))));
    EXPECT_LE(worst, 1) << "exposure " << exposure;
  }
  for (DisplayView v : {DisplayView::Radius, DisplayView::Variance, DisplayView::Albedo, DisplayView::Normal, DisplayView::History}) {
    DisplaySettings ds;
    ds.view = v;
    std::vector<uint8_t> got = pass.capture(ds);
    size_t lit = 0;
    for (uint8_t b : got) lit += b > 0;
    EXPECT_GT(lit, got.size() / 4) << display_view_name(v);
  }
  std::vector<uint8_t> text(30 * 10, 255);
  pass.set_overlay(text, 30, 10, 2, 2);
  vk::submit_now(ctx(), [&](VkCommandBuffer cmd) { pass.record(cmd, DisplaySettings{}, true); });
}

}  // namespace
}  // namespace rfpt::test
