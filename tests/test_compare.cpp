// End-to-end tests of `rfpt compare` (tools/rfpt_compare.py behind apps/main.cpp) and of
// `rfpt diff --metric flip`. The built binary runs as a subprocess. Python 3 and the packages of
// tools/requirements.txt are required: when they are missing these tests FAIL (with the tool's
// message naming what is missing), they never skip.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#include <stb_image.h>

#include "io/image_io.h"
#include "subprocess.h"
#include "test_support.h"

extern char** environ;

namespace fs = std::filesystem;

namespace {

using Result = rfpt::test::RunResult;

// RFPT_BINARY with args; env entries override the inherited environment. Killed after timeout_s.
Result run(const std::vector<std::string>& args, const rfpt::test::Env& env = {}, double timeout_s = 300.0) {
  return rfpt::test::run_rfpt(args, env, timeout_s);
}

std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::string item;
  std::stringstream ss(s);
  while (std::getline(ss, item, sep)) out.push_back(item);
  return out;
}

std::string fresh_dir(const std::string& name) {
  std::string d = rfpt::test::output_path(name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

size_t count_lines(const std::string& s, const std::string& needle) {
  size_t n = 0;
  for (auto& l : split(s, '\n'))
    if (l.find(needle) != std::string::npos) ++n;
  return n;
}

struct Png {
  int w = 0, h = 0;
  std::vector<unsigned char> px;  // RGB
};

Png decode_png(const std::string& path) {
  Png p;
  int n = 0;
  unsigned char* data = stbi_load(path.c_str(), &p.w, &p.h, &n, 3);
  if (!data) return p;
  p.px.assign(data, data + size_t(p.w) * p.h * 3);
  stbi_image_free(data);
  return p;
}

// A decoded PNG that is not blank: several colours, and a fair share of pixels not the background.
void expect_not_blank(const std::string& path, int min_w, int min_h) {
  Png p = decode_png(path);
  ASSERT_GT(p.w, 0) << path << " does not decode as PNG: " << stbi_failure_reason();
  EXPECT_GE(p.w, min_w) << path;
  EXPECT_GE(p.h, min_h) << path;
  std::set<uint32_t> colours;
  std::map<uint32_t, size_t> hist;
  for (size_t i = 0; i < p.px.size(); i += 3) {
    uint32_t c = (uint32_t(p.px[i]) << 16) | (uint32_t(p.px[i + 1]) << 8) | p.px[i + 2];
    colours.insert(c);
    ++hist[c];
  }
  size_t most = 0;
  for (auto& [c, n] : hist) most = std::max(most, n);
  EXPECT_GT(colours.size(), 8u) << path << " has only " << colours.size() << " colours";
  EXPECT_LT(double(most) / (p.w * p.h), 0.995) << path << " is (nearly) one colour";
}

double parse_double(const std::string& s) {
  char* end = nullptr;
  double v = std::strtod(s.c_str(), &end);
  EXPECT_TRUE(!s.empty() && *end == '\0') << "not a number: '" << s << "'";
  return v;
}

const char* kCsvHead[] = {"scene", "method", "budget", "spp", "seconds", "relmse", "mse", "smape", "flip"};

// ---------------------------------------------------------------------------------------------

TEST(Compare, TinyRunWritesEveryFileWellFormed) {
  std::string out = fresh_dir("compare_tiny"), cache = fresh_dir("compare_tiny_cache");
  Result r = run({"compare", "builtin:cornell", "--methods", "pt,rf,oidn", "--spp", "1,2", "--size", "32x32", "--reference-spp", "64",
                  "--out", out, "--cache-dir", cache});
  ASSERT_EQ(r.exit_code, 0) << r;

  // metrics.csv: the header, then one row per method and budget.
  std::vector<std::string> lines = split(slurp(out + "/metrics.csv"), '\n');
  ASSERT_GE(lines.size(), 1u) << "metrics.csv missing or empty";
  std::vector<std::string> head = split(lines[0], ',');
  ASSERT_GE(head.size(), 9u) << lines[0];
  for (int i = 0; i < 9; ++i) EXPECT_EQ(head[i], kCsvHead[i]);
  auto col = [&](const std::string& name) { return size_t(std::find(head.begin(), head.end(), name) - head.begin()); };
  ASSERT_LT(col("image"), head.size());
  std::set<std::pair<std::string, std::string>> seen;
  size_t rows = 0;
  for (size_t i = 1; i < lines.size(); ++i) {
    if (lines[i].empty()) continue;
    ++rows;
    std::vector<std::string> f = split(lines[i], ',');
    ASSERT_EQ(f.size(), head.size()) << lines[i];
    EXPECT_EQ(f[0], "builtin:cornell");
    EXPECT_TRUE(f[1] == "pt" || f[1] == "rf" || f[1] == "oidn") << f[1];
    EXPECT_TRUE(f[2] == "1" || f[2] == "2") << f[2];
    EXPECT_TRUE(seen.insert({f[1], f[2]}).second) << "duplicate row " << lines[i];
    EXPECT_EQ(f[3], f[2]) << "spp budget: the spp rendered is the budget";
    EXPECT_GT(parse_double(f[4]), 0.0);
    for (int m = 5; m <= 8; ++m) {
      double v = parse_double(f[m]);
      EXPECT_TRUE(std::isfinite(v) && v >= 0.0) << head[m] << " = " << f[m];
    }
    EXPECT_LE(parse_double(f[8]), 1.0) << "FLIP is in [0, 1]";
    std::string img = out + "/" + f[col("image")];
    rfpt::RgbImage exr = rfpt::read_exr(img);
    EXPECT_EQ(exr.width, 32);
    EXPECT_EQ(exr.height, 32);
    // The CSV's numbers are `rfpt diff`'s (one code path).
    Result d = run({"diff", img, out + "/reference.exr", "--metric", "relmse"});
    ASSERT_EQ(d.exit_code, 0) << d;
    double relmse = parse_double(split(split(d.out, '\n')[1], '=')[1]);
    EXPECT_NEAR(parse_double(f[5]), relmse, 1e-5 * relmse + 1e-12);
  }
  EXPECT_EQ(rows, 6u) << "3 methods x 2 budgets";
  // The rendered reference has a variance layer: its noise floor is reported.
  ASSERT_LT(col("ref_relmse_floor"), head.size());
  ASSERT_GE(lines.size(), 2u);
  EXPECT_GT(parse_double(split(lines[1], ',')[col("ref_relmse_floor")]), 0.0);
  // Denoising adds time to oidn: its seconds are its render's wall time plus the denoiser's.
  for (size_t i = 1; i < lines.size(); ++i) {
    std::vector<std::string> f = split(lines[i], ',');
    if (f.size() == head.size() && f[1] == "oidn") EXPECT_GT(parse_double(f[col("denoise_seconds")]), 0.0);
  }

  // The plot decodes and is not blank; so do the crops and the reference.
  expect_not_blank(out + "/error_vs_time.png", 400, 300);
  expect_not_blank(out + "/reference.png", 32, 32);
  rfpt::RgbImage ref = rfpt::read_exr(out + "/reference.exr");
  EXPECT_EQ(ref.width, 32);
  int crops = 0;
  for (int k = 1; fs::exists(out + "/crops/region" + std::to_string(k) + ".png"); ++k) {
    ++crops;
    Png p = decode_png(out + "/crops/region" + std::to_string(k) + ".png");
    ASSERT_GT(p.w, 0);
    // reference | pt | rf | oidn, each 8 x 8 pixels (a quarter of 32) magnified 4x, 4-pixel gaps.
    EXPECT_EQ(p.w, 4 * 32 + 3 * 4);
    EXPECT_EQ(p.h, 32);
  }
  EXPECT_EQ(crops, 3);

  // index.html: every link and image resolves, relative to the folder, and every file is linked.
  std::string page = slurp(out + "/index.html");
  ASSERT_FALSE(page.empty()) << "index.html missing";
  EXPECT_NE(page.find("</html>"), std::string::npos);
  std::regex link("(?:href|src)=\"([^\"]*)\"");
  std::set<std::string> targets;
  for (auto it = std::sregex_iterator(page.begin(), page.end(), link); it != std::sregex_iterator(); ++it) {
    std::string t = (*it)[1];
    targets.insert(t);
    EXPECT_FALSE(t.empty());
    EXPECT_NE(t[0], '/') << "absolute link " << t;
    EXPECT_EQ(t.find("://"), std::string::npos) << "external link " << t;
    EXPECT_TRUE(fs::is_regular_file(out + "/" + t)) << "broken link " << t;
  }
  for (const char* must : {"metrics.csv", "error_vs_time.png", "reference.exr", "reference.png", "crops/region1.png"})
    EXPECT_TRUE(targets.count(must)) << "index.html does not link " << must;
  for (size_t i = 1; i < lines.size(); ++i) {
    std::vector<std::string> f = split(lines[i], ',');
    if (f.size() == head.size()) EXPECT_TRUE(targets.count(f[col("image")])) << "index.html does not link " << f[col("image")];
  }

  // The reference is cached: a second run finds it.
  EXPECT_EQ(count_lines(r.err, "rendering the reference"), 1u) << r;
  std::string out2 = fresh_dir("compare_tiny_again");
  Result r2 = run({"compare", "builtin:cornell", "--methods", "pt", "--spp", "1", "--size", "32x32", "--reference-spp", "64",
                   "--out", out2, "--cache-dir", cache});
  ASSERT_EQ(r2.exit_code, 0) << r2;
  EXPECT_NE(r2.err.find("reference from the cache"), std::string::npos) << r2;
  EXPECT_EQ(slurp(out2 + "/reference.exr"), slurp(out + "/reference.exr"));
}

TEST(Compare, BadReferenceGetsAClearError) {
  std::string dir = fresh_dir("compare_badref");
  auto attempt = [&](const std::string& ref, const std::string& size) {
    std::vector<std::string> a{"compare", "builtin:cornell", "--methods", "pt", "--spp", "1", "--reference", ref, "--out", dir + "/out"};
    if (!size.empty()) {
      a.push_back("--size");
      a.push_back(size);
    }
    return run(a, {}, 120.0);
  };
  auto expect_error = [&](const Result& r, const std::string& ref, const std::string& what) {
    EXPECT_EQ(r.exit_code, 2) << r;
    EXPECT_NE(r.err.find(what), std::string::npos) << "expected '" << what << "' in:\n" << r;
    EXPECT_NE(r.err.find(ref), std::string::npos) << "the message names the file:\n" << r;
    EXPECT_EQ(count_lines(r.err, "error"), 1u) << "one line:\n" << r;
    EXPECT_FALSE(fs::exists(dir + "/out/metrics.csv")) << "nothing rendered before the check";
  };
  // Missing.
  expect_error(attempt(dir + "/missing.exr", "32x32"), dir + "/missing.exr", "no such file");
  // Not an EXR.
  std::string text = dir + "/text.exr";
  std::ofstream(text) << "this is not an image\n";
  expect_error(attempt(text, "32x32"), text, "not an OpenEXR file");
  // Truncated EXR (the magic number, then nothing).
  std::string trunc = dir + "/truncated.exr";
  std::ofstream(trunc, std::ios::binary) << std::string("\x76\x2f\x31\x01", 4);
  expect_error(attempt(trunc, "32x32"), trunc, "not a readable EXR");
  // Mismatched size.
  std::vector<float> px(16 * 8 * 3, 0.5f);
  std::string small = dir + "/small.exr";
  rfpt::write_exr(small, 16, 8, {{"", {"R", "G", "B"}, px.data()}});
  Result r = attempt(small, "32x32");
  expect_error(r, small, "16x8");
  EXPECT_NE(r.err.find("32x32"), std::string::npos) << r;
  // No RGB.
  std::string grey = dir + "/grey.exr";
  rfpt::write_exr(grey, 16, 8, {{"", {"Y"}, px.data()}});
  expect_error(attempt(grey, "16x8"), grey, "no channel R");
}

TEST(Compare, UnavailableMethodIsReportedAndSkipped) {
  std::string out = fresh_dir("compare_unavailable"), cache = fresh_dir("compare_unavailable_cache");
  // A wall-time budget this time.
  Result r = run({"compare", "builtin:cornell", "--methods", "pt,nosuchmethod", "--seconds", "0.05", "--size", "16x16",
                  "--reference-spp", "8", "--out", out, "--cache-dir", cache});
  ASSERT_EQ(r.exit_code, 0) << r;
  EXPECT_NE(r.err.find("method 'nosuchmethod' is unavailable"), std::string::npos) << r;
  std::vector<std::string> lines = split(slurp(out + "/metrics.csv"), '\n');
  ASSERT_EQ(lines.size(), 2u) << "the header and the one pt row";
  std::vector<std::string> head = split(lines[0], ','), row = split(lines[1], ',');
  ASSERT_EQ(row.size(), head.size());
  EXPECT_EQ(row[1], "pt");
  EXPECT_EQ(row[2], "0.05");
  EXPECT_GE(parse_double(row[3]), 1.0) << "spp rendered in the budget";
  EXPECT_GE(parse_double(row[4]), 0.05) << "wall time includes the budget";
  EXPECT_EQ(row[size_t(std::find(head.begin(), head.end(), "budget_kind") - head.begin())], "seconds");
  EXPECT_NE(slurp(out + "/index.html").find("nosuchmethod</b> is unavailable"), std::string::npos);
  // Nothing runs at all: an error.
  Result none = run({"compare", "builtin:cornell", "--methods", "nosuchmethod", "--spp", "1", "--size", "16x16", "--reference-spp", "8",
                     "--out", out + "/none", "--cache-dir", cache});
  EXPECT_EQ(none.exit_code, 2) << none;
  EXPECT_NE(none.err.find("no method could run"), std::string::npos) << none;
}

// --region NAME=X,Y,W,H measures the same metrics on a crop: a region of the whole image gives the
// full image's numbers, a corner's differ from them; a region outside the image is exit 2.
TEST(Compare, RegionsMeasureTheirCrop) {
  std::string out = fresh_dir("compare_region"), cache = fresh_dir("compare_region_cache");
  Result r = run({"compare", "builtin:cornell", "--methods", "pt", "--spp", "1", "--size", "16x16", "--reference-spp", "8",
                  "--region", "all=0,0,16,16", "--region", "corner=0,0,6,5", "--out", out, "--cache-dir", cache});
  ASSERT_EQ(r.exit_code, 0) << r;
  std::vector<std::string> lines = split(slurp(out + "/metrics.csv"), '\n');
  ASSERT_GE(lines.size(), 2u);
  std::vector<std::string> head = split(lines[0], ','), row = split(lines[1], ',');
  ASSERT_EQ(head.size(), row.size()) << lines[0];
  auto value = [&](const std::string& name) {
    size_t i = size_t(std::find(head.begin(), head.end(), name) - head.begin());
    EXPECT_LT(i, head.size()) << "no column " << name << " in " << lines[0];
    return i < row.size() ? std::stod(row[i]) : NAN;
  };
  EXPECT_NEAR(value("all_relmse"), value("relmse"), 1e-5 * value("relmse"));
  EXPECT_NEAR(value("all_flip"), value("flip"), 1e-5);
  EXPECT_NE(value("corner_relmse"), value("relmse"));
  EXPECT_NE(r.out.find("region corner (6x5 at 0,0)"), std::string::npos) << r;
  r = run({"compare", "builtin:cornell", "--methods", "pt", "--spp", "1", "--size", "16x16", "--reference-spp", "8",
           "--region", "off=10,10,8,8", "--out", out + "/bad", "--cache-dir", cache});
  EXPECT_EQ(r.exit_code, 2) << r;
  EXPECT_NE(r.err.find("--region off"), std::string::npos) << r;
}

// A variant LABEL=METHOD ARGS renders METHOD with the extra arguments and reports it as LABEL: the
// rf_direct row's render ran with --rf-direct (its stats JSON says so), the plain rf row without.
TEST(Compare, MethodVariantsPassTheirArguments) {
  std::string out = fresh_dir("compare_variant"), cache = fresh_dir("compare_variant_cache");
  Result r = run({"compare", "builtin:cornell", "--methods", "rf,rf_direct=rf --rf-direct", "--spp", "1", "--size", "16x16",
                  "--reference-spp", "8", "--out", out, "--cache-dir", cache});
  ASSERT_EQ(r.exit_code, 0) << r;
  std::vector<std::string> lines = split(slurp(out + "/metrics.csv"), '\n');
  std::set<std::string> labels;
  for (size_t i = 1; i < lines.size(); ++i)
    if (!lines[i].empty()) labels.insert(split(lines[i], ',')[1]);
  EXPECT_EQ(labels, (std::set<std::string>{"rf", "rf_direct"}));
  EXPECT_NE(slurp(out + "/images/rf_direct_spp1.json").find("\"rf_direct\": true"), std::string::npos);
  EXPECT_NE(slurp(out + "/images/rf_spp1.json").find("\"rf_direct\": false"), std::string::npos);
  // A variant needs a method after '='.
  r = run({"compare", "builtin:cornell", "--methods", "x=", "--spp", "1", "--size", "16x16", "--out", out + "/bad", "--cache-dir", cache});
  EXPECT_EQ(r.exit_code, 2) << r;
  EXPECT_NE(r.err.find("LABEL=METHOD"), std::string::npos) << r;
}

TEST(Compare, UsageAndMissingPython) {
  std::string dir = fresh_dir("compare_usage");
  Result r = run({"compare", "builtin:cornell", "--out", dir});
  EXPECT_EQ(r.exit_code, 2) << r;
  EXPECT_NE(r.err.find("--seconds"), std::string::npos) << r;
  r = run({"compare", "builtin:cornell", "--out", dir, "--spp", "1", "--seconds", "1"});
  EXPECT_EQ(r.exit_code, 2) << r;
  r = run({"compare", "builtin:cornell", "--out", dir, "--spp", "0,1"});
  EXPECT_EQ(r.exit_code, 2) << r;
  EXPECT_NE(r.err.find("must be positive"), std::string::npos) << r;
  r = run({"compare", dir + "/nope.gltf", "--out", dir, "--spp", "1"});
  EXPECT_EQ(r.exit_code, 2) << r;
  EXPECT_NE(r.err.find("no such file"), std::string::npos) << r;
  r = run({"compare", "--help"});
  EXPECT_EQ(r.exit_code, 0) << r;
  EXPECT_NE(r.out.find("--reference-spp"), std::string::npos) << r;
  // No interpreter: one line, exit 2.
  r = run({"compare", "builtin:cornell", "--out", dir, "--spp", "1"}, {{"RFPT_PYTHON", dir + "/no/python3"}});
  EXPECT_EQ(r.exit_code, 2) << r;
  EXPECT_NE(r.err.find("needs Python 3"), std::string::npos) << r;
  // A required module missing (a stub that fails to import shadows pyoidn): named, with the fix.
  fs::create_directories(dir + "/stub");
  std::ofstream(dir + "/stub/pyoidn.py") << "raise ImportError('simulated: no pyoidn')\n";
  r = run({"compare", "builtin:cornell", "--methods", "pt,oidn", "--out", dir, "--spp", "1"}, {{"PYTHONPATH", dir + "/stub"}});
  EXPECT_EQ(r.exit_code, 2) << r;
  EXPECT_NE(r.err.find("Python module 'pyoidn' is missing"), std::string::npos) << r;
  EXPECT_NE(r.err.find("requirements.txt"), std::string::npos) << r;
}

// ---------------------------------------------------------------------------------------------

TEST(Diff, FlipMetric) {
  std::string data = rfpt::test::source_path("tests/data/flip/");
  std::string map = fresh_dir("diff_flip") + "/map.exr";
  Result r = run({"diff", data + "noise_test.exr", data + "noise_ref.exr", "--metric", "flip", "--flip-map", map}, {}, 60.0);
  ASSERT_EQ(r.exit_code, 0) << r;
  std::vector<std::string> lines = split(r.out, '\n');
  ASSERT_GE(lines.size(), 2u) << r;
  EXPECT_NE(lines[0].find(" flip="), std::string::npos) << r;
  ASSERT_EQ(lines[1].rfind("flip=", 0), 0u) << r;
  EXPECT_NEAR(parse_double(lines[1].substr(5)), 0.272011429, 1e-4);  // flip-evaluator's value (tests/data/flip/expected.txt)
  int w = 0, h = 0;
  std::vector<float> m = rfpt::read_exr_channel(map, "Y", &w, &h);
  EXPECT_EQ(w, 32);
  EXPECT_EQ(h, 32);
  for (float v : m) EXPECT_TRUE(v >= 0.0f && v <= 1.0f);
  // Threshold on FLIP.
  EXPECT_EQ(run({"diff", data + "noise_test.exr", data + "noise_ref.exr", "--metric", "flip", "--threshold", "0.2"}).exit_code, 1);
  EXPECT_EQ(run({"diff", data + "noise_test.exr", data + "noise_ref.exr", "--metric", "flip", "--threshold", "0.3"}).exit_code, 0);
  // Bad metric, mismatched size.
  r = run({"diff", data + "noise_test.exr", data + "noise_ref.exr", "--metric", "ssim"});
  EXPECT_EQ(r.exit_code, 2) << r;
  EXPECT_NE(r.err.find("flip"), std::string::npos) << "lists the metrics: " << r;
  r = run({"diff", data + "rect_test.exr", data + "noise_ref.exr", "--metric", "flip"});
  EXPECT_EQ(r.exit_code, 2) << r;
  EXPECT_NE(r.err.find("differs"), std::string::npos) << r;
}

}  // namespace
