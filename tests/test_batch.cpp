// End-to-end tests of `rfpt batch`: one process, job lines on stdin, one JSON answer per line. Each
// frame must be the file `rfpt render` writes for the same command line, byte for byte, including
// frames of animated and skinned scenes posed by --time (the device scene updated, not rebuilt), and a bad
// line must be answered and skipped, not end the process.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "gltf_test_writer.h"
#include "subprocess.h"
#include "test_support.h"

namespace rfpt::test {
namespace {

namespace fs = std::filesystem;

std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  for (std::string l; std::getline(ss, l);) out.push_back(l);
  return out;
}

// RFPT_BINARY batch ARGS < a file of these job lines.
RunResult run_batch(const std::string& name, const std::vector<std::string>& args, const std::vector<std::string>& jobs) {
  const std::string input = output_path(name + "_jobs.txt");
  std::string text;
  for (const std::string& j : jobs) text += j + "\n";
  write_text(input, text);
  std::string cmd = std::string("exec '") + RFPT_BINARY + "' batch";
  for (const std::string& a : args) cmd += " '" + a + "'";
  cmd += " < '" + input + "'";
  return run_process({"/bin/sh", "-c", cmd}, {}, 300.0);
}

RunResult render(const std::vector<std::string>& args) {
  std::vector<std::string> a{"render"};
  a.insert(a.end(), args.begin(), args.end());
  return run_rfpt(a, {}, 300.0);
}

std::vector<std::string> with(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

// The answer lines: the ready line first, then one per job line.
void expect_answers(const RunResult& r, size_t jobs) {
  const std::vector<std::string> l = lines_of(r.out);
  ASSERT_EQ(l.size(), jobs + 1) << r;
  EXPECT_EQ(l[0].rfind("{\"ready\": true", 0), 0u) << r;
  for (size_t i = 0; i < jobs; ++i) EXPECT_EQ(l[i + 1].rfind("{\"job\": " + std::to_string(i) + ",", 0), 0u) << l[i + 1];
}

TEST(Batch, CameraPathFramesAreTheRenderCommandsFiles) {
  const std::string path = std::string(RFPT_SOURCE_DIR) + "/assets/paths/orbit.path";
  const std::vector<std::string> base{"builtin:cornell", "--size", "24x20", "--spp", "2", "--camera-path", path, "--validate", "--quiet"};
  struct Frame {
    std::string name;
    std::vector<std::string> options;  // the job line's, without the outputs
    bool png;
  };
  const std::vector<Frame> frames = {
      {"batch_path_f0", {"--path-frame", "0"}, false},
      {"batch_path_f30", {"--path-frame", "30", "--seed", "5"}, true},
      {"batch_path_f30r", {"--path-frame", "30", "--region", "3,4,10,9"}, false},
      {"batch_path_f63", {"--path-frame", "63"}, false},
  };
  std::vector<std::string> jobs;
  for (const Frame& f : frames) {
    std::string line;
    for (const std::string& o : f.options) line += o + " ";
    line += "--out " + output_path(f.name + ".exr");
    if (f.png) line += " --png '" + output_path(f.name + ".png") + "'";
    jobs.push_back(line);
  }
  RunResult b = run_batch("batch_path", base, jobs);
  ASSERT_EQ(b.exit_code, 0) << b;
  expect_answers(b, frames.size());
  const std::vector<std::string> answers = lines_of(b.out);
  EXPECT_NE(answers[1].find("\"ok\": true"), std::string::npos) << answers[1];
  EXPECT_NE(answers[1].find("\"spp\": 2"), std::string::npos) << answers[1];
  EXPECT_NE(answers[3].find("\"width\": 10, \"height\": 9"), std::string::npos) << answers[3];

  for (const Frame& f : frames) {
    std::vector<std::string> args = with(base, f.options);
    args = with(args, {"--out", output_path(f.name + "_render.exr")});
    if (f.png) args = with(args, {"--png", output_path(f.name + "_render.png")});
    RunResult r = render(args);
    ASSERT_EQ(r.exit_code, 0) << r;
    const std::string batch_exr = slurp(output_path(f.name + ".exr"));
    ASSERT_FALSE(batch_exr.empty()) << f.name;
    EXPECT_EQ(batch_exr, slurp(output_path(f.name + "_render.exr"))) << f.name << ": the batch's frame differs from rfpt render's";
    if (f.png) EXPECT_EQ(slurp(output_path(f.name + ".png")), slurp(output_path(f.name + "_render.png"))) << f.name;
  }
  EXPECT_NE(slurp(output_path("batch_path_f0.exr")), slurp(output_path("batch_path_f63.exr"))) << "the camera path did not move the camera";
}

// Radiance filtering keeps the most state in a Renderer (its kernel's buffers): frames that reuse
// one, restarted, must still be a fresh render's.
TEST(Batch, RadianceFilteringFramesAreTheRenderCommandsFiles) {
  const std::string path = std::string(RFPT_SOURCE_DIR) + "/assets/paths/orbit.path";
  const std::vector<std::string> base{"builtin:cornell", "--size", "20x20", "--spp", "2", "--method", "rf", "--camera-path", path, "--validate", "--quiet"};
  const std::vector<std::string> frames = {"10", "40", "10"};
  std::vector<std::string> jobs;
  for (size_t i = 0; i < frames.size(); ++i) jobs.push_back("--path-frame " + frames[i] + " --out " + output_path("batch_rf_" + std::to_string(i) + ".exr"));
  RunResult b = run_batch("batch_rf", base, jobs);
  ASSERT_EQ(b.exit_code, 0) << b;
  expect_answers(b, frames.size());
  for (size_t i = 0; i < 2; ++i) {
    const std::string name = "batch_rf_" + std::to_string(i);
    RunResult r = render(with(base, {"--path-frame", frames[i], "--out", output_path(name + "_render.exr")}));
    ASSERT_EQ(r.exit_code, 0) << r;
    const std::string got = slurp(output_path(name + ".exr"));
    ASSERT_FALSE(got.empty()) << name;
    EXPECT_EQ(got, slurp(output_path(name + "_render.exr"))) << name << ": the batch's frame differs from rfpt render's";
  }
  EXPECT_EQ(slurp(output_path("batch_rf_2.exr")), slurp(output_path("batch_rf_0.exr"))) << "frame 10 again, after frame 40, differs";
}

// An emissive quad sliding along x in front of a diffuse wall that it lights.
std::string sliding_light_scene() {
  GltfWriter w;
  w.material("{\"pbrMetallicRoughness\":{\"baseColorFactor\":[0,0,0,1]},\"emissiveFactor\":[4,4,4]}");
  w.material("{\"pbrMetallicRoughness\":{\"baseColorFactor\":[0.8,0.8,0.8,1],\"metallicFactor\":0}}");
  const int light = quad_mesh(w, {0, 0, 0}, {0.2f, 0, 0}, {0, 0.2f, 0}, 0);
  const int wall = quad_mesh(w, {0, 0, -0.4f}, {1.5f, 0, 0}, {0, 1.5f, 0}, 1);
  w.camera("{\"type\":\"perspective\",\"perspective\":{\"yfov\":0.9,\"znear\":0.01}}");
  w.root(w.node("{\"camera\":0,\"translation\":[0,0,2.5]}"));
  w.root(w.node("{\"mesh\":" + std::to_string(light) + "}"));  // node 1
  w.root(w.node("{\"mesh\":" + std::to_string(wall) + "}"));
  const std::vector<float> t{0.0f, 1.0f}, v{-0.6f, 0, 0, 0.6f, 0, 0};
  const int input = w.accessor(w.view(t), kFloat, t.size(), "SCALAR"), output = w.accessor(w.view(v), kFloat, 2, "VEC3");
  w.animations.push_back("{\"name\":\"slide\",\"samplers\":[{\"input\":" + std::to_string(input) + ",\"output\":" + std::to_string(output) +
                         ",\"interpolation\":\"LINEAR\"}],\"channels\":[{\"sampler\":0,\"target\":{\"node\":1,\"path\":\"translation\"}}]}");
  return w.write_gltf("batch_sliding_light");
}

// Each job line of `frames` through one batch process against `rfpt render` of the same options.
void expect_frames_are_renders(const std::string& stem, const std::vector<std::string>& base, const std::vector<std::vector<std::string>>& frames) {
  std::vector<std::string> jobs;
  for (size_t i = 0; i < frames.size(); ++i) {
    std::string line;
    for (const std::string& o : frames[i]) line += o + " ";
    jobs.push_back(line + "--out=" + output_path(stem + "_" + std::to_string(i) + ".exr"));
  }
  RunResult b = run_batch(stem, base, jobs);
  ASSERT_EQ(b.exit_code, 0) << b;
  expect_answers(b, frames.size());
  for (size_t i = 0; i < frames.size(); ++i) {
    const std::string name = stem + "_" + std::to_string(i);
    RunResult r = render(with(with(base, frames[i]), {"--out", output_path(name + "_render.exr")}));
    ASSERT_EQ(r.exit_code, 0) << r;
    const std::string got = slurp(output_path(name + ".exr"));
    ASSERT_FALSE(got.empty()) << name;
    EXPECT_EQ(got, slurp(output_path(name + "_render.exr"))) << name << ": the batch's frame differs from rfpt render's";
  }
}

TEST(Batch, AnimatedFramesAreTheRenderCommandsFilesAtEachTime) {
  const std::vector<std::string> base{sliding_light_scene(), "--size", "24x16", "--spp", "2", "--env", "none", "--validate", "--quiet"};
  // Out of order and back to the rest pose (no --time) in between: each line poses the scene anew.
  expect_frames_are_renders("batch_anim", base, {{"--time", "0.75"}, {"--time", "0"}, {}, {"--time", "0.25", "--seed", "2"}, {"--time", "1"}});
  EXPECT_NE(slurp(output_path("batch_anim_1.exr")), slurp(output_path("batch_anim_4.exr"))) << "--time did not move the light";
}

// A skinned mesh: posed by the deform pass, its BLAS refitted, not rebuilt, from frame to frame.
TEST(Batch, SkinnedFramesAreTheRenderCommandsFiles) {
  const std::string scene = std::string(RFPT_SOURCE_DIR) + "/tests/data/khronos/RiggedSimple/RiggedSimple.gltf";
  expect_frames_are_renders("batch_skin", {scene, "--size", "24x24", "--spp", "2", "--validate", "--quiet"},
                            {{"--time", "0.5"}, {"--time", "1"}, {"--time", "0.2"}});
  EXPECT_NE(slurp(output_path("batch_skin_0.exr")), slurp(output_path("batch_skin_1.exr"))) << "--time did not move the skin";
}

TEST(Batch, BadLinesAreAnsweredAndTheNextLineRenders) {
  const std::vector<std::string> base{"builtin:cornell", "--size", "16x16", "--spp", "1", "--validate", "--quiet"};
  const std::string good = output_path("batch_bad_good.exr");
  const std::vector<std::string> names = {"batch_bad_spp", "batch_bad_dir", "batch_bad_frame", "batch_bad_quote", "batch_bad_word", "batch_bad_time"};
  for (const std::string& n : names) fs::remove(output_path(n + ".exr"));
  fs::remove(good);
  const std::vector<std::string> jobs = {
      "--spp 4 --out " + output_path("batch_bad_spp.exr"),  // not a per-frame option
      "--out " + output_path("no_such_dir/batch_bad_dir.exr"),
      "--path-frame 3 --out " + output_path("batch_bad_frame.exr"),  // no --camera-path among the batch's options
      "--out '" + output_path("batch_bad_quote.exr"),
      "frame --out " + output_path("batch_bad_word.exr"),
      "--time soon --out " + output_path("batch_bad_time.exr"),
      "",
      "# a comment",
      "--seed 1 --out " + good,
  };
  RunResult b = run_batch("batch_bad", base, jobs);
  ASSERT_EQ(b.exit_code, 0) << b;
  expect_answers(b, names.size() + 1);
  const std::vector<std::string> l = lines_of(b.out);
  const char* why[] = {"--spp is not a per-frame option", "directory does not exist", "--path-frame needs --camera-path", "unmatched",
                       "unexpected 'frame'", "--time must be a number"};
  for (size_t i = 0; i < names.size(); ++i) {
    EXPECT_NE(l[i + 1].find("\"ok\": false, \"exit\": 2"), std::string::npos) << l[i + 1];
    EXPECT_NE(l[i + 1].find(why[i]), std::string::npos) << l[i + 1];
    EXPECT_FALSE(fs::exists(output_path(names[i] + ".exr"))) << names[i];
  }
  EXPECT_NE(l.back().find("\"ok\": true"), std::string::npos) << l.back();
  EXPECT_TRUE(fs::exists(good));
}

TEST(Batch, CheckAnswersWithoutWritingAndABadSceneExitsTwoBeforeReady) {
  const std::string out = output_path("batch_check.exr");
  fs::remove(out);
  RunResult c = run_batch("batch_check", {"builtin:cornell", "--size", "16x16", "--check", "--quiet"},
                          {"--out " + out, "--region 10,10,10,10 --out " + out});
  ASSERT_EQ(c.exit_code, 0) << c;
  expect_answers(c, 2);
  const std::vector<std::string> l = lines_of(c.out);
  EXPECT_NE(l[1].find("\"ok\": true, \"check\": true"), std::string::npos) << l[1];
  EXPECT_NE(l[2].find("does not lie within"), std::string::npos) << l[2];
  EXPECT_FALSE(fs::exists(out)) << "--check wrote a frame";

  RunResult bad = run_batch("batch_no_scene", {output_path("batch_no_such_scene.gltf"), "--quiet"}, {"--out " + out});
  EXPECT_EQ(bad.exit_code, 2) << bad;
  EXPECT_EQ(bad.out, "") << bad;
  EXPECT_EQ(bad.err.rfind("rfpt: error: ", 0), 0u) << bad;
  EXPECT_EQ(bad.err.find('\n'), bad.err.size() - 1) << bad;
  RunResult unknown = run_batch("batch_unknown", {"builtin:cornell", "--bogus", "--quiet"}, {});
  EXPECT_EQ(unknown.exit_code, 2) << unknown;
  EXPECT_NE(unknown.err.find("--bogus"), std::string::npos) << unknown;
}

}  // namespace
}  // namespace rfpt::test
