// End-to-end tests of `rfpt render`: the built binary runs as a subprocess (stdout and stderr
// captured), and its exit code, messages and output files are checked. Every run that can reach
// the device passes --validate, so any Vulkan validation message turns into exit code 3.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "io/image_io.h"
#include "subprocess.h"
#include "test_support.h"

extern char** environ;

namespace fs = std::filesystem;

namespace {

using rfpt::test::Env;
using rfpt::test::RunResult;
using rfpt::test::run_rfpt;

// ---------------------------------------------------------------------------------------------
// Subprocess

// ---------------------------------------------------------------------------------------------
// Files

std::string read_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

void write_file(const std::string& path, const std::string& content) {
  std::ofstream f(path, std::ios::binary);
  f << content;
  ASSERT_TRUE(f.good()) << "cannot write " << path;
}

std::vector<std::string> list_dir(const std::string& dir) {
  std::vector<std::string> names;
  std::error_code ec;
  for (auto& e : fs::directory_iterator(dir, ec)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

std::string join(const std::vector<std::string>& v, const char* sep = " ") {
  std::string s;
  for (auto& x : v) s += (s.empty() ? "" : sep) + x;
  return s;
}

std::vector<std::string> stray_temporaries(const std::string& dir) {
  std::vector<std::string> tmp;
  for (auto& n : list_dir(dir))
    if (n.find(".tmp.") != std::string::npos) tmp.push_back(n);
  return tmp;
}

// ---------------------------------------------------------------------------------------------
// A small strict JSON parser: enough to prove the stats file is valid JSON and to read it.

struct Json {
  enum Type { Null, Bool, Number, String, Array, Object } type = Null;
  bool b = false;
  double num = 0.0;
  std::string str;
  std::vector<Json> arr;
  std::map<std::string, Json> obj;
  bool has(const std::string& k) const { return type == Object && obj.count(k) > 0; }
  const Json& at(const std::string& k) const { return obj.at(k); }
};

class JsonParser {
 public:
  explicit JsonParser(const std::string& s) : s_(s) {}
  // Returns false (and sets error) unless the whole text is one valid JSON value.
  bool parse(Json* out, std::string* error) {
    try {
      ws();
      *out = value(0);
      ws();
      if (i_ != s_.size()) fail("trailing characters");
      return true;
    } catch (const std::runtime_error& e) {
      *error = e.what();
      return false;
    }
  }

 private:
  [[noreturn]] void fail(const std::string& what) { throw std::runtime_error(what + " at offset " + std::to_string(i_)); }
  void ws() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\t' || s_[i_] == '\n' || s_[i_] == '\r')) ++i_;
  }
  char peek() { return i_ < s_.size() ? s_[i_] : '\0'; }
  void expect(char c) {
    if (peek() != c) fail(std::string("expected '") + c + "'");
    ++i_;
  }
  void literal(const char* w) {
    size_t n = std::strlen(w);
    if (s_.compare(i_, n, w) != 0) fail(std::string("expected ") + w);
    i_ += n;
  }
  Json value(int depth) {
    if (depth > 64) fail("nesting too deep");
    Json j;
    char c = peek();
    if (c == '{') {
      j.type = Json::Object;
      ++i_;
      ws();
      if (peek() == '}') { ++i_; return j; }
      while (true) {
        ws();
        std::string k = string();
        ws();
        expect(':');
        ws();
        if (j.obj.count(k)) fail("duplicate key '" + k + "'");
        j.obj[k] = value(depth + 1);
        ws();
        if (peek() == ',') { ++i_; continue; }
        expect('}');
        return j;
      }
    }
    if (c == '[') {
      j.type = Json::Array;
      ++i_;
      ws();
      if (peek() == ']') { ++i_; return j; }
      while (true) {
        ws();
        j.arr.push_back(value(depth + 1));
        ws();
        if (peek() == ',') { ++i_; continue; }
        expect(']');
        return j;
      }
    }
    if (c == '"') {
      j.type = Json::String;
      j.str = string();
      return j;
    }
    if (c == 't') { literal("true"); j.type = Json::Bool; j.b = true; return j; }
    if (c == 'f') { literal("false"); j.type = Json::Bool; return j; }
    if (c == 'n') { literal("null"); return j; }
    if (c == '-' || (c >= '0' && c <= '9')) {
      j.type = Json::Number;
      j.num = number();
      return j;
    }
    fail("unexpected character");
  }
  // JSON grammar: -?(0|[1-9][0-9]*)(\.[0-9]+)?([eE][+-]?[0-9]+)? (so no inf, nan, hex, '+').
  double number() {
    size_t start = i_;
    auto digits = [&]() {
      size_t d = i_;
      while (i_ < s_.size() && s_[i_] >= '0' && s_[i_] <= '9') ++i_;
      if (i_ == d) fail("expected digit");
    };
    if (peek() == '-') ++i_;
    if (peek() == '0') ++i_;
    else digits();
    if (peek() == '.') { ++i_; digits(); }
    if (peek() == 'e' || peek() == 'E') {
      ++i_;
      if (peek() == '+' || peek() == '-') ++i_;
      digits();
    }
    return std::strtod(s_.substr(start, i_ - start).c_str(), nullptr);
  }
  std::string string() {
    expect('"');
    std::string o;
    while (true) {
      if (i_ >= s_.size()) fail("unterminated string");
      char c = s_[i_++];
      if (c == '"') return o;
      if ((unsigned char)c < 0x20) fail("control character in string");
      if (c != '\\') { o += c; continue; }
      if (i_ >= s_.size()) fail("unterminated escape");
      char e = s_[i_++];
      switch (e) {
        case '"': o += '"'; break;
        case '\\': o += '\\'; break;
        case '/': o += '/'; break;
        case 'b': o += '\b'; break;
        case 'f': o += '\f'; break;
        case 'n': o += '\n'; break;
        case 'r': o += '\r'; break;
        case 't': o += '\t'; break;
        case 'u': {
          if (i_ + 4 > s_.size()) fail("short \\u escape");
          for (int k = 0; k < 4; ++k)
            if (!std::isxdigit((unsigned char)s_[i_ + k])) fail("bad \\u escape");
          o += '?';  // the code point itself does not matter here
          i_ += 4;
          break;
        }
        default: fail("bad escape");
      }
    }
  }
  const std::string& s_;
  size_t i_ = 0;
};

bool valid_json(const std::string& text) {
  Json j;
  std::string error;
  return JsonParser(text).parse(&j, &error);
}

// ---------------------------------------------------------------------------------------------
// Fixture: a fresh, empty output directory per test (tests may run in parallel under ctest).

class RenderCli : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string(info->test_suite_name()) + "." + info->name();
    for (char& c : name)
      if (!std::isalnum((unsigned char)c) && c != '.' && c != '_') c = '_';
    dir_ = rfpt::test::output_path("render_cli/" + name);
    std::error_code ec;
    fs::remove_all(dir_, ec);
    fs::create_directories(dir_);
  }
  std::string path(const std::string& name) const { return dir_ + "/" + name; }
  // The arguments of a small, fast, validated render of builtin:cornell into this test's directory.
  std::vector<std::string> tiny_render(const std::string& stem, std::vector<std::string> extra = {}) const {
    std::vector<std::string> a{"render", "builtin:cornell", "--out", path(stem + ".exr"), "--size", "16x16", "--validate", "--quiet"};
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  }
  // Checks the directory holds exactly `expected` (sorted) and no temporaries.
  void expect_dir_contents(const std::vector<std::string>& expected) const {
    EXPECT_EQ(join(list_dir(dir_)), join(expected)) << "in " << dir_;
    EXPECT_TRUE(stray_temporaries(dir_).empty()) << "stray temporaries: " << join(stray_temporaries(dir_));
  }
  std::string dir_;
};

// The stderr of a usage or input error: exactly one line, "rfpt: error: ...".
void expect_one_line_error(const RunResult& r) {
  EXPECT_EQ(r.exit_code, 2) << r;
  ASSERT_FALSE(r.err.empty()) << r;
  EXPECT_EQ(r.err.rfind("rfpt: error: ", 0), 0u) << r;
  EXPECT_EQ(r.err.back(), '\n') << r;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "more than one line on stderr:\n" << r;
  EXPECT_GT(r.err.size(), std::strlen("rfpt: error: ") + 5) << "message says nothing: " << r;
}

// ---------------------------------------------------------------------------------------------
// Success

TEST_F(RenderCli, RendersCornellToExrAndPng) {
  RunResult r = run_rfpt(tiny_render("cornell", {"--spp", "2", "--png", path("cornell.png")}));
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_EQ(r.err.find("validation"), std::string::npos) << r;

  ASSERT_TRUE(fs::is_regular_file(path("cornell.exr")));
  rfpt::RgbImage img = rfpt::read_exr(path("cornell.exr"));
  EXPECT_EQ(img.width, 16);
  EXPECT_EQ(img.height, 16);
  ASSERT_EQ(img.rgb.size(), size_t(16 * 16 * 3));
  size_t non_finite = 0, negative = 0, lit_pixels = 0;
  double sum = 0.0;
  for (size_t p = 0; p < img.rgb.size() / 3; ++p) {
    float lum = 0.0f;
    for (int c = 0; c < 3; ++c) {
      float v = img.rgb[p * 3 + c];
      if (!std::isfinite(v)) ++non_finite;
      else if (v < 0.0f) ++negative;
      else lum += v;
    }
    if (lum > 0.0f) ++lit_pixels;
    sum += lum;
  }
  EXPECT_EQ(non_finite, 0u);
  EXPECT_EQ(negative, 0u);
  EXPECT_GT(sum, 0.0) << "the image is black";
  // The Cornell box fills the frame: nearly every pixel sees some light even at 2 spp.
  EXPECT_GT(lit_pixels, size_t(16 * 16) / 2) << "only " << lit_pixels << " of 256 pixels are positive";

  ASSERT_TRUE(fs::is_regular_file(path("cornell.png")));
  std::string png = read_file(path("cornell.png"));
  const std::string signature("\x89PNG\r\n\x1a\n", 8);
  ASSERT_GE(png.size(), signature.size());
  EXPECT_EQ(png.substr(0, 8), signature);
  // The IHDR chunk holds the size (big endian) right after the signature and chunk header.
  ASSERT_GE(png.size(), size_t(24));
  auto be32 = [&](size_t o) {
    return (uint32_t((unsigned char)png[o]) << 24) | (uint32_t((unsigned char)png[o + 1]) << 16) |
           (uint32_t((unsigned char)png[o + 2]) << 8) | uint32_t((unsigned char)png[o + 3]);
  };
  EXPECT_EQ(png.substr(12, 4), "IHDR");
  EXPECT_EQ(be32(16), 16u);
  EXPECT_EQ(be32(20), 16u);

  expect_dir_contents({"cornell.exr", "cornell.png"});
}

TEST_F(RenderCli, NonSquareSizeIsHonoured) {
  RunResult r = run_rfpt(tiny_render("wide", {"--spp", "1", "--size", "24x8"}));
  ASSERT_EQ(r.exit_code, 0) << r;
  rfpt::RgbImage img = rfpt::read_exr(path("wide.exr"));
  EXPECT_EQ(img.width, 24);
  EXPECT_EQ(img.height, 8);
}

TEST_F(RenderCli, StatsJsonIsValidAndComplete) {
  RunResult r = run_rfpt(tiny_render("stats", {"--spp", "3", "--stats", path("stats.json")}));
  ASSERT_EQ(r.exit_code, 0) << r;
  ASSERT_TRUE(fs::is_regular_file(path("stats.json")));
  std::string text = read_file(path("stats.json"));
  Json js;
  std::string error;
  ASSERT_TRUE(JsonParser(text).parse(&js, &error)) << "invalid JSON (" << error << "):\n" << text;
  ASSERT_EQ(js.type, Json::Object) << text;

  auto number = [&](const char* key) -> double {
    EXPECT_TRUE(js.has(key)) << "missing key " << key << " in\n" << text;
    if (!js.has(key)) return std::nan("");
    EXPECT_EQ(js.at(key).type, Json::Number) << key << " is not a number in\n" << text;
    return js.at(key).num;
  };
  auto string = [&](const char* key) -> std::string {
    EXPECT_TRUE(js.has(key)) << "missing key " << key << " in\n" << text;
    if (!js.has(key)) return "";
    EXPECT_EQ(js.at(key).type, Json::String) << key << " is not a string in\n" << text;
    return js.at(key).str;
  };
  EXPECT_EQ(number("spp"), 3.0);
  EXPECT_GT(number("wall_seconds"), 0.0);
  EXPECT_GT(number("samples_per_second"), 0.0);
  EXPECT_GT(number("rays_per_second"), 0.0);
  EXPECT_EQ(number("dropped_samples"), 0.0);
  EXPECT_EQ(number("validation_messages"), 0.0);
  EXPECT_FALSE(string("device").empty());
  EXPECT_FALSE(string("driver").empty());
  EXPECT_EQ(string("backend"), "query");  // auto, on lavapipe (which has ray queries)
  ASSERT_TRUE(js.has("gpu_ms")) << text;
  const Json& gpu = js.at("gpu_ms");
  ASSERT_EQ(gpu.type, Json::Object) << text;
  ASSERT_TRUE(gpu.has("path_trace")) << text;
  ASSERT_EQ(gpu.at("path_trace").type, Json::Number) << text;
  EXPECT_GT(gpu.at("path_trace").num, 0.0) << text;
  // Throughput agrees with the counts it is derived from.
  if (js.has("width") && js.has("height") && js.has("wall_seconds") && js.has("samples_per_second")) {
    double samples = js.at("width").num * js.at("height").num * 3.0;
    EXPECT_NEAR(js.at("samples_per_second").num * js.at("wall_seconds").num, samples, samples * 1e-3) << text;
  }
  expect_dir_contents({"stats.exr", "stats.json"});
}

TEST_F(RenderCli, RadianceFilteringStatsAndAovs) {
  RunResult r = run_rfpt(tiny_render("rf", {"--spp", "2", "--method", "rf", "--stats", path("rf.json"), "--aov", "radius,gathered,rfvariance"}));
  ASSERT_EQ(r.exit_code, 0) << r;
  std::string text = read_file(path("rf.json"));
  Json js;
  std::string error;
  ASSERT_TRUE(JsonParser(text).parse(&js, &error)) << "invalid JSON (" << error << "):\n" << text;
  ASSERT_TRUE(js.has("gpu_ms") && js.at("gpu_ms").has("filter")) << text;
  EXPECT_GT(js.at("gpu_ms").at("filter").num, 0.0) << text;
  ASSERT_TRUE(js.has("rf_kernel_radius_px_mean") && js.has("rf_kernel_radius_px_max")) << text;
  EXPECT_GT(js.at("rf_kernel_radius_px_max").num, 0.0) << text;
  EXPECT_LE(js.at("rf_kernel_radius_px_mean").num, js.at("rf_kernel_radius_px_max").num) << text;
  int w = 0, h = 0;
  for (const char* layer : {"radius.Y", "gathered.Y", "rfvariance.Y"}) {
    std::vector<float> v = rfpt::read_exr_channel(path("rf.exr"), layer, &w, &h);
    EXPECT_EQ(w, 16) << layer;
    double mx = 0;
    for (float x : v) mx = std::max<double>(mx, x);
    EXPECT_GT(mx, 0.0) << layer << " is empty";
  }
}

// The checker used above is strict enough to catch what a hand-written JSON writer gets wrong.
TEST(RenderCliJsonChecker, RejectsInvalidJson) {
  EXPECT_TRUE(valid_json("{\"a\": 1.5e-3, \"b\": {\"c\": [true, null, \"x\\\"y\"]}, \"d\": -0}"));
  EXPECT_FALSE(valid_json("{\"a\": nan}"));
  EXPECT_FALSE(valid_json("{\"a\": inf}"));
  EXPECT_FALSE(valid_json("{\"a\": 1,}"));
  EXPECT_FALSE(valid_json("{\"a\": 1"));
  EXPECT_FALSE(valid_json("{\"a\": 01}"));
  EXPECT_FALSE(valid_json("{\"a\": \"tab\there\"}"));
  EXPECT_FALSE(valid_json("{\"a\": 1, \"a\": 2}"));
  EXPECT_FALSE(valid_json("{\"a\": 1} x"));
  EXPECT_FALSE(valid_json("{a: 1}"));
}

TEST_F(RenderCli, SameSeedIsBitIdenticalAndSeedsDiffer) {
  ASSERT_EQ(run_rfpt(tiny_render("a", {"--spp", "2", "--seed", "7"})).exit_code, 0);
  ASSERT_EQ(run_rfpt(tiny_render("b", {"--spp", "2", "--seed", "7"})).exit_code, 0);
  ASSERT_EQ(run_rfpt(tiny_render("c", {"--spp", "2", "--seed", "8"})).exit_code, 0);
  rfpt::RgbImage a = rfpt::read_exr(path("a.exr")), b = rfpt::read_exr(path("b.exr")), c = rfpt::read_exr(path("c.exr"));
  ASSERT_EQ(a.rgb.size(), b.rgb.size());
  ASSERT_EQ(a.rgb.size(), c.rgb.size());
  ASSERT_FALSE(a.rgb.empty());
  EXPECT_EQ(std::memcmp(a.rgb.data(), b.rgb.data(), a.rgb.size() * sizeof(float)), 0) << "same seed, different pixels";
  size_t differing = 0;
  for (size_t i = 0; i < a.rgb.size(); ++i)
    if (std::memcmp(&a.rgb[i], &c.rgb[i], sizeof(float)) != 0) ++differing;
  EXPECT_GT(differing, a.rgb.size() / 4) << "seeds 7 and 8 give (nearly) the same image";
}

// --aperture turns the pinhole into a thin lens (MitsubaReference.ThinLens... checks the image it
// makes); with rf and the pipeline backend too, validation-clean; bad lens options are usage errors.
TEST_F(RenderCli, ApertureChangesTheImageAndBadLensOptionsAreUsageErrors) {
  ASSERT_EQ(run_rfpt(tiny_render("pin", {"--spp", "4", "--seed", "3"})).exit_code, 0);
  for (const char* extra : {"", "--method rf", "--backend pipeline"}) {
    std::vector<std::string> a{"--spp", "4", "--seed", "3", "--aperture", "0.3", "--focus-distance", "3.9"};
    if (*extra) {
      std::string e = extra;
      a.push_back(e.substr(0, e.find(' ')));
      a.push_back(e.substr(e.find(' ') + 1));
    }
    RunResult r = run_rfpt(tiny_render("lens", a));
    ASSERT_EQ(r.exit_code, 0) << extra << ": " << r;
    rfpt::RgbImage pin = rfpt::read_exr(path("pin.exr")), lens = rfpt::read_exr(path("lens.exr"));
    ASSERT_EQ(pin.rgb.size(), lens.rgb.size());
    if (!*extra) EXPECT_NE(std::memcmp(pin.rgb.data(), lens.rgb.data(), pin.rgb.size() * sizeof(float)), 0) << "the lens changed nothing";
  }
  for (auto [args, message] : std::vector<std::pair<std::vector<std::string>, std::string>>{
           {{"--aperture", "-1"}, "--aperture must be a radius >= 0"},
           {{"--aperture", "0.2", "--focus-distance", "0"}, "--focus-distance must be positive"},
           {{"--focus-distance", "2"}, "--focus-distance needs --aperture"}}) {
    RunResult r = run_rfpt(tiny_render("bad_lens", args));
    EXPECT_EQ(r.exit_code, 2) << r;
    EXPECT_NE(r.err.find(message), std::string::npos) << r;
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "one line: " << r;
  }
}

TEST_F(RenderCli, SecondsBudgetRendersAtLeastOneSample) {
  auto t0 = std::chrono::steady_clock::now();
  RunResult r = run_rfpt(tiny_render("timed", {"--seconds", "1", "--stats", path("timed.json")}), {}, 60.0);
  double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_EQ(r.exit_code, 0) << r;
  std::string text = read_file(path("timed.json"));
  Json js;
  std::string error;
  ASSERT_TRUE(JsonParser(text).parse(&js, &error)) << error << "\n" << text;
  ASSERT_TRUE(js.has("spp")) << text;
  EXPECT_GE(js.at("spp").num, 1.0) << text;
  EXPECT_TRUE(fs::is_regular_file(path("timed.exr")));
  // Informational only (no timed assertion): the run should stop soon after its budget.
  RecordProperty("wall_seconds", std::to_string(wall));
}

// ---------------------------------------------------------------------------------------------
// Help

const char* kOptions[] = {"--out",   "--png",  "--size", "--spp",  "--seconds",     "--seed",      "--method",
                          "--stats", "--quiet", "--tile", "--backend", "--camera-path", "--path-frame", "--rf-taps", "--rf-direct",
                          "--region", "--animation", "--time", "--shutter"};

TEST_F(RenderCli, RenderHelpListsEveryOption) {
  RunResult r = run_rfpt({"render", "--help"});
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_TRUE(r.err.empty()) << r;
  for (const char* o : kOptions) EXPECT_NE(r.out.find(o), std::string::npos) << "render --help does not mention " << o << "\n" << r;
  EXPECT_NE(r.out.find("builtin:cornell"), std::string::npos) << r;
  EXPECT_NE(r.out.find("exit codes"), std::string::npos) << r;
  expect_dir_contents({});
}

TEST_F(RenderCli, TopLevelHelp) {
  RunResult r = run_rfpt({"--help"});
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_TRUE(r.err.empty()) << r;
  EXPECT_NE(r.out.find("render"), std::string::npos) << r;
  EXPECT_NE(r.out.find("--help"), std::string::npos) << r;
  EXPECT_NE(r.out.find("exit codes"), std::string::npos) << r;
  // The top-level help names the commands and defers their options to `rfpt <command> --help`;
  // together the two cover every option.
  RunResult sub = run_rfpt({"render", "--help"});
  for (const char* o : kOptions)
    EXPECT_NE((r.out + sub.out).find(o), std::string::npos) << "neither --help mentions " << o;
}

// ---------------------------------------------------------------------------------------------
// Usage and input errors: exit code 2, one line on stderr, nothing written.

struct ErrorCase {
  const char* name;
  std::vector<std::string> args;  // after "render"; OUT, PNG, STATS, DIR are replaced by paths
  const char* mentions;           // a substring the message must contain ("" for none)
};

const char kMalformedGltf[] = "{ \"asset\": {\"version\": \"2.0\"}, \"meshes\": [ this is not json ";
// Valid JSON but an invalid glTF: the accessor and buffer it points at do not exist.
const char kBrokenGltf[] =
    "{\"asset\":{\"version\":\"2.0\"},\"scene\":0,\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{\"mesh\":0}],"
    "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":3}}]}]}";

// A Draco-compressed mesh: an extension rfpt does not implement, required by the file.
const char kDracoGltf[] =
    "{\"asset\":{\"version\":\"2.0\"},\"extensionsUsed\":[\"KHR_draco_mesh_compression\"],"
    "\"extensionsRequired\":[\"KHR_draco_mesh_compression\"],\"scene\":0,\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{\"mesh\":0}],"
    "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0},\"extensions\":{\"KHR_draco_mesh_compression\":"
    "{\"bufferView\":0,\"attributes\":{\"POSITION\":0}}}}]}],"
    "\"accessors\":[{\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"}],"
    "\"bufferViews\":[{\"buffer\":0,\"byteLength\":4}],\"buffers\":[{\"byteLength\":4,\"uri\":\"data:application/octet-stream;base64,AAAAAA==\"}]}";

const std::vector<ErrorCase>& error_cases() {
  static const std::vector<ErrorCase> cases = {
      {"NoArguments", {}, "SCENE"},
      {"NoSceneOnlyOptions", {"--out", "OUT", "--validate"}, "SCENE"},
      {"TwoScenes", {"builtin:cornell", "builtin:furnace", "--out", "OUT", "--validate"}, "SCENE"},
      {"MissingOut", {"builtin:cornell", "--png", "PNG", "--stats", "STATS", "--size", "16x16", "--spp", "2", "--validate"}, "--out"},
      {"UnknownOption", {"builtin:cornell", "--out", "OUT", "--frobnicate", "--validate"}, "--frobnicate"},
      {"OptionWithoutValue", {"builtin:cornell", "--validate", "--out"}, "--out"},
      {"OptionValueIsAnOption", {"builtin:cornell", "--out", "--quiet", "--validate"}, "--out"},
      {"FlagWithValue", {"builtin:cornell", "--out", "OUT", "--quiet=yes", "--validate"}, "--quiet"},
      {"SizeZeroWidth", {"builtin:cornell", "--out", "OUT", "--size", "0x16", "--validate"}, "--size"},
      {"SizeMissingHeight", {"builtin:cornell", "--out", "OUT", "--size", "16x", "--validate"}, "--size"},
      {"SizeNotNumbers", {"builtin:cornell", "--out", "OUT", "--size", "abc", "--validate"}, "--size"},
      {"SizeTooLarge", {"builtin:cornell", "--out", "OUT", "--size", "99999x99999", "--validate"}, "--size"},
      {"SizeNegative", {"builtin:cornell", "--out", "OUT", "--size", "-16x16", "--validate"}, "--size"},
      // An image past the device's limits renders in tiles, but a tile must fit: 16384^2 pixels of
      // 48-byte accumulation texels exceed any device's maxStorageBufferRange (a uint32).
      {"TileBeyondDeviceLimits", {"builtin:cornell", "--out", "OUT", "--size", "16384x16384", "--tile", "16384", "--method", "rf", "--quiet", "--validate"}, "maxStorageBufferRange"},
      {"TileZero", {"builtin:cornell", "--out", "OUT", "--tile", "0", "--validate"}, "--tile"},
      {"TileNotNumbers", {"builtin:cornell", "--out", "OUT", "--tile", "32xabc", "--validate"}, "--tile"},
      {"RegionOutsideTheImage", {"builtin:cornell", "--out", "OUT", "--size", "16x16", "--region", "8,8,9,4", "--validate"}, "--region"},
      {"RegionEmpty", {"builtin:cornell", "--out", "OUT", "--size", "16x16", "--region", "0,0,0,4", "--validate"}, "--region"},
      {"RegionThreeNumbers", {"builtin:cornell", "--out", "OUT", "--region", "1,2,3", "--validate"}, "--region"},
      {"RegionNegative", {"builtin:cornell", "--out", "OUT", "--region", "-1,0,4,4", "--validate"}, "--region"},
      {"SppZero", {"builtin:cornell", "--out", "OUT", "--spp", "0", "--validate"}, "--spp"},
      {"SppNegative", {"builtin:cornell", "--out", "OUT", "--spp", "-3", "--validate"}, "--spp"},
      {"SppNotANumber", {"builtin:cornell", "--out", "OUT", "--spp", "2x", "--validate"}, "--spp"},
      {"SppAndSeconds", {"builtin:cornell", "--out", "OUT", "--spp", "2", "--seconds", "1", "--validate"}, "--seconds"},
      {"SecondsNegative", {"builtin:cornell", "--out", "OUT", "--seconds", "-1", "--validate"}, "--seconds"},
      {"SecondsZero", {"builtin:cornell", "--out", "OUT", "--seconds", "0", "--validate"}, "--seconds"},
      {"SecondsNotANumber", {"builtin:cornell", "--out", "OUT", "--seconds", "soon", "--validate"}, "--seconds"},
      {"UnknownMethod", {"builtin:cornell", "--out", "OUT", "--method", "bdpt", "--validate"}, "bdpt"},
      {"UnknownBackend", {"builtin:cornell", "--out", "OUT", "--backend", "optix", "--validate"}, "--backend"},
      {"NonexistentSceneFile", {"DIR/missing/nothing.gltf", "--out", "OUT", "--validate"}, "nothing.gltf"},
      {"MalformedGltf", {"DIR/malformed.gltf", "--out", "OUT", "--validate"}, "malformed.gltf"},
      {"BrokenGltf", {"DIR/broken.gltf", "--out", "OUT", "--validate"}, "broken.gltf"},
      {"RequiredExtensionNotImplemented", {"DIR/draco.gltf", "--out", "OUT", "--validate"}, "KHR_draco_mesh_compression"},
      {"NotAGltfFile", {"DIR/scene.txt", "--out", "OUT", "--validate"}, "scene.txt"},
      {"UnknownBuiltin", {"builtin:teapot", "--out", "OUT", "--validate"}, "teapot"},
      {"OutIntoMissingDirectory", {"builtin:cornell", "--out", "DIR/missing/out.exr", "--validate"}, "missing"},
      {"PngIntoMissingDirectory", {"builtin:cornell", "--out", "OUT", "--png", "DIR/missing/out.png", "--validate"}, "missing"},
      {"StatsIntoMissingDirectory", {"builtin:cornell", "--out", "OUT", "--stats", "DIR/missing/s.json", "--validate"}, "missing"},
      {"OutIsADirectory", {"builtin:cornell", "--out", "DIR", "--size", "16x16", "--spp", "1", "--validate"}, ""},
      {"OutEmpty", {"builtin:cornell", "--out=", "--size", "16x16", "--spp", "1", "--validate"}, "--out"},
      {"PngEmpty", {"builtin:cornell", "--out", "OUT", "--png=", "--size", "16x16", "--spp", "1", "--validate"}, "--png"},
      {"StatsEmpty", {"builtin:cornell", "--out", "OUT", "--stats=", "--size", "16x16", "--spp", "1", "--validate"}, "--stats"},
      {"RfNegativeThreshold", {"builtin:cornell", "--out", "OUT", "--method", "rf", "--rf-threshold", "-0.1", "--validate"}, "--rf-threshold"},
      {"RfZeroThreshold", {"builtin:cornell", "--out", "OUT", "--method", "rf", "--rf-threshold", "0", "--validate"}, "--rf-threshold"},
      {"RfZeroWindow", {"builtin:cornell", "--out", "OUT", "--method", "rf", "--rf-max-window", "0", "--validate"}, "--rf-max-window"},
      {"RfFractionalWindow", {"builtin:cornell", "--out", "OUT", "--method", "rf", "--rf-max-window", "2.5", "--validate"}, "--rf-max-window"},
      {"RfUnknownMode", {"builtin:cornell", "--out", "OUT", "--method", "rf", "--rf-mode", "blur", "--validate"}, "--rf-mode"},
      {"RfZeroTaps", {"builtin:cornell", "--out", "OUT", "--method", "rf", "--rf-taps", "0", "--validate"}, "--rf-taps"},
      {"RfTooManyTaps", {"builtin:cornell", "--out", "OUT", "--method", "rf", "--rf-taps", "50", "--validate"}, "--rf-taps"},
      {"RfDirectWithMis", {"builtin:cornell", "--out", "OUT", "--method", "rf", "--rf-direct", "--rf-mode", "mis", "--validate"}, "--rf-direct"},
      {"RfDirectWithoutRf", {"builtin:cornell", "--out", "OUT", "--rf-direct", "--validate"}, "--method rf"},
      {"UnknownSampler", {"builtin:cornell", "--out", "OUT", "--sampler", "halton", "--validate"}, "--sampler"},
      {"RfOptionWithoutRf", {"builtin:cornell", "--out", "OUT", "--rf-threshold", "0.1", "--validate"}, "--method rf"},
      {"RfAovWithoutRf", {"builtin:cornell", "--out", "OUT", "--aov", "radius", "--validate"}, "--method rf"},
      {"PathFrameWithoutCameraPath", {"builtin:cornell", "--out", "OUT", "--path-frame", "0", "--validate"}, "--camera-path"},
      {"CameraPathWithoutPathFrame", {"builtin:cornell", "--out", "OUT", "--camera-path", "DIR/camera.path", "--validate"}, "--path-frame"},
      {"PathFrameNegative", {"builtin:cornell", "--out", "OUT", "--camera-path", "DIR/camera.path", "--path-frame", "-1", "--validate"}, "--path-frame"},
      {"PathFrameNotANumber", {"builtin:cornell", "--out", "OUT", "--camera-path", "DIR/camera.path", "--path-frame", "x", "--validate"}, "--path-frame"},
      {"CameraPathMissing", {"builtin:cornell", "--out", "OUT", "--camera-path", "DIR/missing.path", "--path-frame", "0", "--validate"}, "missing.path"},
      {"CameraPathMalformed", {"builtin:cornell", "--out", "OUT", "--camera-path", "DIR/bad.path", "--path-frame", "0", "--validate"}, "bad.path:2:"},
  };
  return cases;
}

class RenderCliUsageError : public RenderCli, public ::testing::WithParamInterface<ErrorCase> {};

TEST_P(RenderCliUsageError, ExitsTwoWithOneLineAndWritesNothing) {
  write_file(path("malformed.gltf"), kMalformedGltf);
  write_file(path("broken.gltf"), kBrokenGltf);
  write_file(path("scene.txt"), "not a scene\n");
  write_file(path("draco.gltf"), kDracoGltf);
  write_file(path("camera.path"), "0 home\n");
  write_file(path("bad.path"), "0 home\n3 0 0 4  0 0\n");
  const std::vector<std::string> inputs{"bad.path", "broken.gltf", "camera.path", "draco.gltf", "malformed.gltf", "scene.txt"};

  std::vector<std::string> args;
  bool has_out = false;
  for (std::string a : GetParam().args) {
    if (a == "OUT") a = path("out.exr");
    else if (a == "PNG") a = path("out.png");
    else if (a == "STATS") a = path("out.json");
    else if (a.rfind("DIR", 0) == 0) a = dir_ + a.substr(3);
    has_out = has_out || a.rfind("--out", 0) == 0;
    args.push_back(a);
  }
  // Whatever else a case tests, ask for every kind of output so that "nothing written" covers all
  // (in front, so that a case's last argument stays last).
  auto present = [&](const std::string& o) {
    return std::any_of(args.begin(), args.end(), [&](const std::string& a) { return a == o || a.rfind(o + "=", 0) == 0; });
  };
  std::vector<std::string> front{"render"};
  if (has_out && !present("--png")) { front.push_back("--png"); front.push_back(path("out.png")); }
  if (has_out && !present("--stats")) { front.push_back("--stats"); front.push_back(path("out.json")); }
  args.insert(args.begin(), front.begin(), front.end());

  RunResult r = run_rfpt(args, {}, 60.0);
  expect_one_line_error(r);
  if (*GetParam().mentions) {
    EXPECT_NE(r.err.find(GetParam().mentions), std::string::npos) << "message should mention '" << GetParam().mentions << "'\n" << r;
  }
  expect_dir_contents(inputs);
}

INSTANTIATE_TEST_SUITE_P(RenderCli, RenderCliUsageError, ::testing::ValuesIn(error_cases()),
                         [](const ::testing::TestParamInfo<ErrorCase>& i) { return std::string(i.param.name); });

// An image whose host copy would not fit the memory this process may use is refused up front, with
// one line naming the size and the limit, before anything renders or is written. The limit here
// comes from RFPT_HOST_MEMORY_LIMIT (the least of it, MemAvailable, RLIMIT_AS and RLIMIT_DATA):
// 64 MiB cannot hold 3840x2160 of three floats (95 MiB).
TEST_F(RenderCli, ImageBeyondHostMemoryIsRefusedWithOneLine) {
  RunResult r = run_rfpt({"render", "builtin:cornell", "--out", path("out.exr"), "--png", path("out.png"), "--stats", path("out.json"),
                          "--size", "3840x2160", "--spp", "1", "--validate", "--quiet"},
                         {{"RFPT_HOST_MEMORY_LIMIT", std::to_string(64 << 20)}}, 60.0);
  expect_one_line_error(r);
  EXPECT_NE(r.err.find("--size 3840x2160"), std::string::npos) << r;
  EXPECT_NE(r.err.find("host memory"), std::string::npos) << r;
  EXPECT_NE(r.err.find("RFPT_HOST_MEMORY_LIMIT"), std::string::npos) << r;
  expect_dir_contents({});
}

// 3840x2160 passes lavapipe's 128 MiB storage-buffer range for every method (2.8 Mpixels of
// accumulation), so it renders in tiles: path tracing at 1 spp, the EXR and PNG of the full size,
// validation-clean. (rf and a-trous at this size take 35-70 s here: notes/measurements.md; their
// tiling is checked pixel for pixel by tests/test_tiled_render.cpp, and end to end below at a
// smaller size with forced tiles.)
TEST_F(RenderCli, Renders3840x2160InTiles) {
  RunResult r = run_rfpt({"render", "builtin:cornell", "--out", path("uhd.exr"), "--png", path("uhd.png"), "--stats", path("uhd.json"),
                          "--size", "3840x2160", "--spp", "1", "--validate"},
                         {}, 300.0);
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_NE(r.err.find(" tiles of "), std::string::npos) << "the render should say it is tiled\n" << r;
  rfpt::RgbImage img = rfpt::read_exr(path("uhd.exr"));
  EXPECT_EQ(img.width, 3840);
  EXPECT_EQ(img.height, 2160);
  // Every tile rendered: the black columns and rows are only those beside, above and below the box
  // (the scene's own at 16:9), two runs of equal width at the image's edges; a tile left black
  // would break either.
  std::vector<double> rows(img.height, 0.0), cols(img.width, 0.0);
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x)
      for (int c = 0; c < 3; ++c) {
        double v = img.rgb[(size_t(y) * img.width + x) * 3 + c];
        rows[y] += v;
        cols[x] += v;
      }
  for (const std::vector<double>* v : {&cols, &rows}) {
    const char* what = v == &cols ? "columns" : "rows";
    long first = std::find_if(v->begin(), v->end(), [](double x) { return x != 0.0; }) - v->begin();
    long last = long(v->size()) - 1 - (std::find_if(v->rbegin(), v->rend(), [](double x) { return x != 0.0; }) - v->rbegin());
    ASSERT_LT(first, last) << what;
    EXPECT_EQ(std::count(v->begin() + first, v->begin() + last + 1, 0.0), 0) << what << " left black inside the box";
    EXPECT_LE(std::abs(first - (long(v->size()) - 1 - last)), 2) << what << ": black borders of " << first << " and "
                                                                  << long(v->size()) - 1 - last;
  }
  std::string png = read_file(path("uhd.png"));
  ASSERT_GT(png.size(), 24u);
  auto be32 = [&](size_t o) { return (uint32_t(uint8_t(png[o])) << 24) | (uint32_t(uint8_t(png[o + 1])) << 16) | (uint32_t(uint8_t(png[o + 2])) << 8) | uint8_t(png[o + 3]); };
  EXPECT_EQ(be32(16), 3840u);  // IHDR width and height
  EXPECT_EQ(be32(20), 2160u);
  std::string stats = read_file(path("uhd.json"));
  EXPECT_NE(stats.find("\"tiles\": 3"), std::string::npos) << stats;
  expect_dir_contents({"uhd.exr", "uhd.json", "uhd.png"});
}

// Forced tiles through the command line for every method: the same image as untiled, bit for bit.
TEST_F(RenderCli, ForcedTilesGiveTheUntiledImage) {
  for (const char* method : {"pt", "rf", "atrous"}) {
    std::vector<std::string> base{"render", "builtin:cornell", "--size", "150x100", "--spp", "2", "--method", method, "--validate", "--quiet",
                                  "--atrous-iterations", "2"};
    if (std::string(method) != "atrous") base.resize(base.size() - 2);
    std::vector<std::string> whole = base, tiled = base;
    whole.insert(whole.end(), {"--out", path(std::string(method) + "_whole.exr")});
    // The tiles go through the ray-tracing pipeline: tile origins reach both backends alike.
    tiled.insert(tiled.end(), {"--out", path(std::string(method) + "_tiled.exr"), "--tile", "48x40", "--stats", path(std::string(method) + ".json"),
                               "--backend", "pipeline"});
    RunResult a = run_rfpt(whole, {}, 120.0), b = run_rfpt(tiled, {}, 120.0);
    ASSERT_EQ(a.exit_code, 0) << a;
    ASSERT_EQ(b.exit_code, 0) << b;
    rfpt::RgbImage ia = rfpt::read_exr(path(std::string(method) + "_whole.exr")), ib = rfpt::read_exr(path(std::string(method) + "_tiled.exr"));
    ASSERT_EQ(ib.width, 150);
    ASSERT_EQ(ib.height, 100);
    EXPECT_TRUE(ia.rgb == ib.rgb) << method << ": the tiled image differs from the untiled one";
    EXPECT_NE(read_file(path(std::string(method) + ".json")).find("\"tiles\": 12"), std::string::npos) << method;
  }
}

// --region: the window's pixels are those of the whole image, bit for bit, though rf reads
// neighbours beyond the window's edge (its apron); the stats file is the window's.
TEST_F(RenderCli, RegionIsTheWindowOfTheWholeImage) {
  std::vector<std::string> base{"render", "builtin:cornell", "--size", "40x32", "--spp", "3", "--method", "rf", "--validate", "--quiet"};
  std::vector<std::string> whole = base, window = base;
  whole.insert(whole.end(), {"--out", path("whole.exr")});
  window.insert(window.end(), {"--out", path("window.exr"), "--png", path("window.png"), "--region", "5,3,20,17", "--stats", path("window.json")});
  RunResult a = run_rfpt(whole, {}, 120.0), b = run_rfpt(window, {}, 120.0);
  ASSERT_EQ(a.exit_code, 0) << a;
  ASSERT_EQ(b.exit_code, 0) << b;
  rfpt::RgbImage ia = rfpt::read_exr(path("whole.exr")), ib = rfpt::read_exr(path("window.exr"));
  ASSERT_EQ(ib.width, 20);
  ASSERT_EQ(ib.height, 17);
  size_t differing = 0;
  for (int y = 0; y < ib.height; ++y)
    for (int x = 0; x < ib.width; ++x)
      for (int c = 0; c < 3; ++c)
        if (std::memcmp(&ib.rgb[(size_t(y) * ib.width + x) * 3 + c], &ia.rgb[(size_t(y + 3) * ia.width + x + 5) * 3 + c], sizeof(float)) != 0)
          ++differing;
  EXPECT_EQ(differing, 0u) << "values of the window differ from the whole image's";
  std::string stats = read_file(path("window.json"));
  EXPECT_TRUE(valid_json(stats)) << stats;
  EXPECT_NE(stats.find("\"width\": 20,\n  \"height\": 17,"), std::string::npos) << stats;
  EXPECT_NE(stats.find("\"region\": [5, 3, 20, 17]"), std::string::npos) << stats;
  expect_dir_contents({"whole.exr", "window.exr", "window.json", "window.png"});
}

// A time budget over tiles: the first tile takes its share of the time and the others render the
// frames it reached, so every pixel of the image holds the same number of samples.
TEST_F(RenderCli, SecondsBudgetOverTilesGivesOneSppEverywhere) {
  RunResult r = run_rfpt(tiny_render("budget", {"--size", "64x48", "--tile", "24x20", "--seconds", "0.5", "--aov", "count", "--stats",
                                                path("budget.json")}),
                         {}, 120.0);
  ASSERT_EQ(r.exit_code, 0) << r;
  std::string stats = read_file(path("budget.json"));
  EXPECT_NE(stats.find("\"tiles\": 9"), std::string::npos) << stats;
  int w = 0, h = 0;
  std::vector<float> count = rfpt::read_exr_channel(path("budget.exr"), "count.Y", &w, &h);
  ASSERT_EQ(w, 64);
  ASSERT_EQ(h, 48);
  ASSERT_GE(count[0], 1.0f);
  EXPECT_EQ(std::count(count.begin(), count.end(), count[0]), std::ptrdiff_t(count.size())) << "pixels of different spp";
  EXPECT_NE(stats.find("\"spp\": " + std::to_string(int(count[0])) + ","), std::string::npos) << stats;
}

// ---------------------------------------------------------------------------------------------
// Device failure: exit code 3, a message naming the problem, nothing written.

const Env kNoDriver = {{"VK_ICD_FILENAMES", "/nonexistent.json"}, {"VK_DRIVER_FILES", "/nonexistent.json"}};

// Exit code 3, no crash, and a device error on stderr (after the loader's own messages, if any).
void expect_device_error(const RunResult& r) {
  EXPECT_EQ(r.exit_code, 3) << r;
  EXPECT_FALSE(r.signaled) << r;
  EXPECT_NE(r.err.find("rfpt: device error: "), std::string::npos) << r;
}

TEST_F(RenderCli, NoDriverExitsThree) {
  std::vector<std::string> args = tiny_render("out", {"--spp", "2", "--png", path("out.png"), "--stats", path("out.json")});
  args.erase(std::find(args.begin(), args.end(), "--quiet"));
  RunResult r = run_rfpt(args, kNoDriver, 60.0);
  expect_device_error(r);
  EXPECT_NE(r.err.find("driver"), std::string::npos) << "the message should say the driver is missing\n" << r;
  expect_dir_contents({});
}

// A device without ray queries (NVIDIA's H100 drivers have only a ray-tracing pipeline): the test
// layer hides VK_KHR_ray_query and the rayQuery feature from lavapipe. The render goes through the
// ray-tracing-pipeline backend and writes what a render with ray queries writes.
// Without --validate: the loader warns through the debug messenger that an environment variable
// forced a layer on, which --validate would count.
const Env kNoRayQueries = {{"VK_ADD_LAYER_PATH", RFPT_TEST_LAYER_DIR}, {"VK_INSTANCE_LAYERS", "VK_LAYER_RFPT_hide_ray_query"}};
// A device that cannot trace rays at all (Debian 12's own Mesa 22.3 is one): the layer hides the
// ray-tracing pipeline too.
const Env kNoRayTracing = {{"VK_ADD_LAYER_PATH", RFPT_TEST_LAYER_DIR},
                           {"VK_INSTANCE_LAYERS", "VK_LAYER_RFPT_hide_ray_query"},
                           {"RFPT_HIDE_RAY_TRACING_PIPELINE", "1"}};

TEST_F(RenderCli, DeviceWithoutRayQueriesRendersThroughThePipeline) {
  std::vector<std::string> args =
      tiny_render("hidden", {"--spp", "2", "--seed", "4", "--png", path("hidden.png"), "--stats", path("hidden.json")});
  args.erase(std::find(args.begin(), args.end(), "--validate"));
  args.erase(std::find(args.begin(), args.end(), "--quiet"));
  RunResult r = run_rfpt(args, kNoRayQueries, 60.0);
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_NE(r.err.find("pipeline backend"), std::string::npos) << "the device line should name the backend\n" << r;
  EXPECT_NE(read_file(path("hidden.json")).find("\"backend\": \"pipeline\""), std::string::npos) << read_file(path("hidden.json"));
  expect_dir_contents({"hidden.exr", "hidden.json", "hidden.png"});
  // The same render with ray queries (the layer path alone hides nothing) gives the same image.
  Env layer_path_only = {{"VK_ADD_LAYER_PATH", RFPT_TEST_LAYER_DIR}};
  ASSERT_EQ(run_rfpt(tiny_render("query", {"--spp", "2", "--seed", "4", "--backend", "query"}), layer_path_only, 60.0).exit_code, 0);
  rfpt::RgbImage a = rfpt::read_exr(path("hidden.exr")), b = rfpt::read_exr(path("query.exr"));
  ASSERT_EQ(a.rgb.size(), b.rgb.size());
  double max_diff = 0.0, sum = 0.0;
  for (size_t i = 0; i < a.rgb.size(); ++i) {
    max_diff = std::max(max_diff, double(std::fabs(a.rgb[i] - b.rgb[i])));
    sum += b.rgb[i];
  }
  EXPECT_GT(sum, 0.0);
  EXPECT_LE(max_diff, 1e-5) << "pipeline and query renders differ";
}

// Neither: the render must refuse with one line that names the device and what it lacks, exit 3,
// and write nothing.
TEST_F(RenderCli, DeviceWithoutRayTracingExitsThreeNamingIt) {
  std::vector<std::string> args = tiny_render("out", {"--spp", "2", "--png", path("out.png"), "--stats", path("out.json")});
  args.erase(std::find(args.begin(), args.end(), "--validate"));
  RunResult r = run_rfpt(args, kNoRayTracing, 60.0);
  expect_device_error(r);
  EXPECT_EQ(r.err.rfind("rfpt: device error: no usable Vulkan device", 0), 0u) << r;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "more than one line on stderr:\n" << r;
  EXPECT_NE(r.err.find("llvmpipe"), std::string::npos) << "the message should name the device\n" << r;
  EXPECT_NE(r.err.find(VK_KHR_RAY_QUERY_EXTENSION_NAME), std::string::npos) << "the message should name what it lacks\n" << r;
  EXPECT_NE(r.err.find(VK_KHR_RAY_TRACING_PIPELINE_EXTENSION_NAME), std::string::npos) << "the message should name what it lacks\n" << r;
  expect_dir_contents({});
  // The same environment without the layer renders: the layer, not the environment, hid them.
  Env layer_path_only = {{"VK_ADD_LAYER_PATH", RFPT_TEST_LAYER_DIR}, {"RFPT_HIDE_RAY_TRACING_PIPELINE", "1"}};
  RunResult plain = run_rfpt(args, layer_path_only, 60.0);
  EXPECT_EQ(plain.exit_code, 0) << plain;
}

// rfpt devices says what each device offers and which backend rfpt picks: queries where the
// device has them, the pipeline where only it is there, and exit 3 where neither is.
TEST_F(RenderCli, DevicesCommandNamesTheBackendItPicks) {
  RunResult all = run_rfpt({"devices"}, {}, 60.0);
  EXPECT_EQ(all.exit_code, 0) << all;
  EXPECT_NE(all.out.find("ray queries: yes, ray-tracing pipeline: yes"), std::string::npos) << all;
  EXPECT_NE(all.out.find("with the query backend"), std::string::npos) << all;
  RunResult no_query = run_rfpt({"devices"}, kNoRayQueries, 60.0);
  EXPECT_EQ(no_query.exit_code, 0) << no_query;
  EXPECT_NE(no_query.out.find("ray queries: no, ray-tracing pipeline: yes"), std::string::npos) << no_query;
  EXPECT_NE(no_query.out.find("with the pipeline backend"), std::string::npos) << no_query;
  RunResult neither = run_rfpt({"devices"}, kNoRayTracing, 60.0);
  EXPECT_EQ(neither.exit_code, 3) << neither;
  EXPECT_NE(neither.out.find("unusable: lacks both"), std::string::npos) << neither;
  EXPECT_EQ(neither.out.find("rfpt uses"), std::string::npos) << neither;
  RunResult pick = run_rfpt({"devices", "--backend", "pipeline"}, {}, 60.0);
  EXPECT_NE(pick.out.find("with the pipeline backend"), std::string::npos) << pick;
}

// An explicit backend the device lacks is a device error naming the device and what it lacks.
TEST_F(RenderCli, BackendQueryWithoutRayQueriesExitsThreeNamingIt) {
  std::vector<std::string> args =
      tiny_render("out", {"--spp", "2", "--backend", "query", "--png", path("out.png"), "--stats", path("out.json")});
  args.erase(std::find(args.begin(), args.end(), "--validate"));
  RunResult r = run_rfpt(args, kNoRayQueries, 60.0);
  expect_device_error(r);
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "more than one line on stderr:\n" << r;
  EXPECT_NE(r.err.find("llvmpipe"), std::string::npos) << "the message should name the device\n" << r;
  EXPECT_NE(r.err.find(VK_KHR_RAY_QUERY_EXTENSION_NAME), std::string::npos) << "the message should name what it lacks\n" << r;
  EXPECT_NE(r.err.find("--backend query"), std::string::npos) << "the message should say what needs it\n" << r;
  expect_dir_contents({});
}

// ---------------------------------------------------------------------------------------------
// --camera-path FILE --path-frame K: the camera the viewer has at frame K.

TEST_F(RenderCli, CameraPathFrameIsTheViewersCamera) {
  // Home holds until the next key (frames 0..3); the viewer-only events must change nothing.
  write_file(path("walk.path"),
             "0 home\n"
             "1 resize 8 8\n"
             "2 method rf\n"
             "4 0.6 0.3 3.6  0 0 0\n"
             "8 -0.6 0 3.6  0 0 0 45\n");
  auto render = [&](const std::string& stem, std::vector<std::string> extra) {
    extra.insert(extra.begin(), {"--spp", "2", "--seed", "3"});
    RunResult r = run_rfpt(tiny_render(stem, extra));
    EXPECT_EQ(r.exit_code, 0) << r;
    return rfpt::read_exr(path(stem + ".exr"));
  };
  auto frame = [&](const char* k) { return render(std::string("frame") + k, {"--camera-path", path("walk.path"), "--path-frame", k}); };
  rfpt::RgbImage plain = render("plain", {}), f0 = frame("0"), f2 = frame("2"), f4 = frame("4"), f6 = frame("6");
  for (const rfpt::RgbImage* img : {&plain, &f0, &f2, &f4, &f6}) {
    ASSERT_EQ(img->width, 16);
    ASSERT_EQ(img->height, 16);
    ASSERT_EQ(img->rgb.size(), plain.rgb.size());
  }
  auto same = [](const rfpt::RgbImage& a, const rfpt::RgbImage& b) {
    return std::memcmp(a.rgb.data(), b.rgb.data(), a.rgb.size() * sizeof(float)) == 0;
  };
  EXPECT_TRUE(same(f0, plain)) << "frame 0 of a path that starts at home is the scene camera";
  EXPECT_TRUE(same(f2, plain)) << "a home key holds until the next key";
  EXPECT_FALSE(same(f4, plain)) << "frame 4's key moves the camera";
  EXPECT_FALSE(same(f6, f4)) << "frame 6 lies between two keys";
  expect_dir_contents({"frame0.exr", "frame2.exr", "frame4.exr", "frame6.exr", "plain.exr", "walk.path"});
}

// ---------------------------------------------------------------------------------------------
// A failed render leaves an existing output alone.

TEST_F(RenderCli, FailedRenderDoesNotClobberExistingOutputs) {
  const std::string sentinel = "sentinel: not an EXR\n";
  write_file(path("out.exr"), sentinel);
  write_file(path("out.png"), sentinel);
  write_file(path("out.json"), sentinel);
  write_file(path("malformed.gltf"), kMalformedGltf);
  const std::vector<std::string> outputs{"--out", path("out.exr"), "--png", path("out.png"), "--stats", path("out.json"),
                                         "--size", "16x16", "--validate"};

  std::vector<std::string> bad_scene{"render", path("malformed.gltf"), "--spp", "2"};
  bad_scene.insert(bad_scene.end(), outputs.begin(), outputs.end());
  expect_one_line_error(run_rfpt(bad_scene, {}, 60.0));

  std::vector<std::string> no_driver{"render", "builtin:cornell", "--spp", "2"};
  no_driver.insert(no_driver.end(), outputs.begin(), outputs.end());
  EXPECT_EQ(run_rfpt(no_driver, kNoDriver, 60.0).exit_code, 3);

  std::vector<std::string> bad_option{"render", "builtin:cornell", "--spp", "0"};
  bad_option.insert(bad_option.end(), outputs.begin(), outputs.end());
  expect_one_line_error(run_rfpt(bad_option, {}, 60.0));

  for (const char* f : {"out.exr", "out.png", "out.json"}) EXPECT_TRUE(read_file(path(f)) == sentinel) << f << " was clobbered";
  expect_dir_contents({"malformed.gltf", "out.exr", "out.json", "out.png"});

  // And a successful render does replace it.
  std::vector<std::string> good{"render", "builtin:cornell", "--spp", "2", "--quiet"};
  good.insert(good.end(), outputs.begin(), outputs.end());
  RunResult ok = run_rfpt(good, {}, 60.0);
  ASSERT_EQ(ok.exit_code, 0) << ok;
  EXPECT_EQ(rfpt::read_exr(path("out.exr")).width, 16);
  expect_dir_contents({"malformed.gltf", "out.exr", "out.json", "out.png"});
}

}  // namespace
