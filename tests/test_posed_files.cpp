// Posed files against an independent reference: every entry of tests/reference/posed/manifest.txt
// renders twice, rfpt posing the animated SOURCE itself (--animation all --time T) and the static
// file tools/gltf_pose.py baked from it at T (written from the glTF 2.0 spec, 3.7 skins, 3.8 morph
// targets, 3.11 animations, Appendix C), and the two images must agree within their own noise.
// The baked files are committed (tools/make_posed_references.sh), so no Python runs here.
//
// The agreement test: per pixel and channel, d = (a - b)^2 - (var_a + var_b), with the variances
// of the means from each render. The renders use independent seeds and i.i.d. sampling, so the
// variance layers are unbiased and E[d] = 0 exactly when both images have the same expectation;
// a pose difference only adds (E[a] - E[b])^2. z = mean(d) / its standard error over the pixels
// must stay under kZ (one-sided). A deliberately wrong pose (the source rendered at a shifted
// time) must exceed it: that is checked too, so the test can fail.
//
// Measured on this 2-core Debian VM, lavapipe (2026-12-22), 64x64, 4 spp: the node-TRS entries
// give z in [-2.4, 1.8]; the shifted times give z = 39 (AnimatedTriangle +0.1 s), 21
// (rotation_180 +0.1 s) and 16 (camera_animated +0.2 s). Skinned and morphed entries are posed by
// the device's deform pass (engine/scene/deform_pass.h) and held to the same kZ.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

#include "io/image_io.h"
#include "subprocess.h"
#include "test_support.h"

namespace rfpt::test {
namespace {

constexpr double kZ = 4.0;

struct PosedEntry {
  std::string name, source;
  double time = 0;
  std::string time_text;
};

// Test names and failure messages show the entry's name, not its bytes.
void PrintTo(const PosedEntry& e, std::ostream* os) { *os << e.name; }

std::vector<PosedEntry> manifest() {
  std::vector<PosedEntry> out;
  std::ifstream in(source_path("tests/reference/posed/manifest.txt"));
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    PosedEntry e;
    s >> e.name >> e.source >> e.time_text;
    e.time = std::stod(e.time_text);
    out.push_back(e);
  }
  return out;
}

struct Image {
  std::vector<float> rgb, variance;
};

// A 64x64, 4 spp render with the variance layer; fails the test on a non-zero exit. A render
// asked for again (the references of the shifted-time check) comes from the cache.
Image render(const std::string& file, const std::string& stem, int seed, const std::vector<std::string>& extra) {
  static std::map<std::string, Image> cache;
  std::string key = file + " " + std::to_string(seed);
  for (const std::string& a : extra) key += " " + a;
  if (auto hit = cache.find(key); hit != cache.end()) return hit->second;
  const std::string out = output_path("posed_" + stem + ".exr");
  std::vector<std::string> args{"render", file, "--out", out, "--size", "64x64", "--spp", "4", "--seed", std::to_string(seed),
                                "--sampler", "independent", "--aov", "variance", "--quiet"};
  args.insert(args.end(), extra.begin(), extra.end());
  const RunResult r = run_rfpt(args);
  Image img;
  EXPECT_EQ(r.exit_code, 0) << r;
  if (r.exit_code != 0) return img;
  img.rgb = read_exr(out).rgb;
  int w = 0, h = 0;
  for (const char* c : {"R", "G", "B"}) {
    const std::vector<float> v = read_exr_channel(out, std::string("variance.") + c, &w, &h);
    img.variance.resize(v.size() * 3);
    const int k = c[0] == 'R' ? 0 : c[0] == 'G' ? 1 : 2;
    for (size_t i = 0; i < v.size(); ++i) img.variance[3 * i + k] = v[i];
  }
  cache[key] = img;
  return img;
}

// z of mean((a - b)^2 - (var_a + var_b)) over all values; large when the expectations differ.
double agreement_z(const Image& a, const Image& b) {
  if (a.rgb.empty() || a.rgb.size() != b.rgb.size() || a.variance.size() != a.rgb.size() || b.variance.size() != b.rgb.size())
    return HUGE_VAL;
  const size_t n = a.rgb.size();
  double sum = 0, sum2 = 0;
  for (size_t i = 0; i < n; ++i) {
    const double diff = double(a.rgb[i]) - double(b.rgb[i]);
    const double d = diff * diff - (double(a.variance[i]) + double(b.variance[i]));
    sum += d;
    sum2 += d * d;
  }
  const double mean = sum / double(n);
  const double var = std::max(sum2 / double(n) - mean * mean, 0.0);
  const double se = std::sqrt(var / double(n));
  if (!(se > 0)) return mean == 0 ? 0.0 : HUGE_VAL;  // noiseless and equal, or noiseless and not
  return mean / se;
}

std::vector<std::string> pose_args(const std::string& time) { return {"--animation", "all", "--time", time}; }

class PosedFile : public ::testing::TestWithParam<PosedEntry> {};

TEST_P(PosedFile, RfptPoseMatchesTheSpecReference) {
  const PosedEntry& e = GetParam();
  const std::string baked = source_path("tests/reference/posed/" + e.name + ".gltf");
  ASSERT_TRUE(std::filesystem::exists(baked)) << baked << " is missing: run tools/make_posed_references.sh";
  const Image rfpt_posed = render(source_path(e.source), e.name + "_rfpt", 1, pose_args(e.time_text));
  const Image reference = render(baked, e.name + "_ref", 2, {});
  const double z = agreement_z(rfpt_posed, reference);
  std::printf("[ posed    ] %-28s z = %.2f\n", e.name.c_str(), z);
  EXPECT_LT(z, kZ) << e.source << " posed by rfpt at t=" << e.time_text << " differs from " << baked
                   << " beyond the noise (z of the mean squared difference over its expectation)";
}

INSTANTIATE_TEST_SUITE_P(Manifest, PosedFile, ::testing::ValuesIn(manifest()), [](const ::testing::TestParamInfo<PosedEntry>& i) {
  std::string s = i.param.name;
  for (char& c : s)
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  return s;
});

// The check has power: the source posed 0.1 s (camera: 0.2 s) away from the reference's time
// must fail it. These are node-TRS files, which rfpt poses today.
TEST(PosedFileCheck, AShiftedTimeIsDetected) {
  struct Shifted {
    const char* name;
    double shift;
  };
  for (const Shifted s : {Shifted{"AnimatedTriangle_t0.6", 0.1}, Shifted{"rotation_180_t1.5", 0.1}, Shifted{"camera_animated_t0.7", 0.2}}) {
    const std::vector<PosedEntry> all = manifest();
    auto it = std::find_if(all.begin(), all.end(), [&](const PosedEntry& e) { return e.name == s.name; });
    ASSERT_NE(it, all.end()) << s.name;
    std::ostringstream t;
    t << it->time + s.shift;
    const Image shifted = render(source_path(it->source), std::string(s.name) + "_shifted", 1, pose_args(t.str()));
    const Image reference = render(source_path("tests/reference/posed/" + it->name + ".gltf"), it->name + "_ref", 2, {});
    const double z = agreement_z(shifted, reference);
    std::printf("[ shifted  ] %-28s +%.2f s z = %.2f\n", s.name, s.shift, z);
    EXPECT_GT(z, kZ) << s.name << " rendered at t=" << t.str() << " passed as the pose at t=" << it->time_text;
  }
}

// ---------------------------------------------------------------------------------------------
// Bad input: exit 2, one line naming the file and the animation or skin, no image written.

struct BadFile {
  const char* file;  // under tests/data/animation/bad/
  const char* names;  // what the line must name besides the file
};

void PrintTo(const BadFile& b, std::ostream* os) { *os << b.file; }

class PosedBadInput : public ::testing::TestWithParam<BadFile> {};

void expect_one_line_exit_two(const RunResult& r, const std::string& file, const std::string& names, const std::string& out) {
  EXPECT_EQ(r.exit_code, 2) << r;
  EXPECT_EQ(r.err.rfind("rfpt: error: ", 0), 0u) << r;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "not one line: " << r;
  EXPECT_NE(r.err.find(file), std::string::npos) << "does not name the file: " << r;
  EXPECT_NE(r.err.find(names), std::string::npos) << "does not name '" << names << "': " << r;
  EXPECT_FALSE(std::filesystem::exists(out)) << out << " was written";
}

TEST_P(PosedBadInput, ExitsTwoWithOneLine) {
  const std::string file = source_path(std::string("tests/data/animation/bad/") + GetParam().file);
  const std::string out = output_path(std::string("posed_bad_") + GetParam().file + ".exr");
  std::filesystem::remove(out);
  const RunResult r = run_rfpt({"render", file, "--out", out, "--size", "16x16", "--spp", "1", "--quiet", "--time", "0.5"});
  expect_one_line_exit_two(r, file, GetParam().names, out);
}

const BadFile kBadFiles[] = {
    {"input_not_increasing.gltf", "animation 0 'falling_times'"},
    {"output_count_mismatch.gltf", "animation 0 'too_many_outputs'"},
    {"weights_wrong_count.gltf", "animation 0 'three_weights'"},
    {"joints_out_of_range.gltf", "skin 0"},
};

INSTANTIATE_TEST_SUITE_P(Files, PosedBadInput, ::testing::ValuesIn(kBadFiles), [](const ::testing::TestParamInfo<BadFile>& i) {
  std::string s = i.param.file;
  return s.substr(0, s.find('.'));
});

TEST(PosedBadInput, MissingAnimationNameOrIndexExitsTwo) {
  const std::string file = source_path("tests/data/animation/step.gltf");
  for (const char* which : {"walk", "1", "-1"}) {
    const std::string out = output_path(std::string("posed_bad_animation_") + which + ".exr");
    std::filesystem::remove(out);
    const RunResult r = run_rfpt({"render", file, "--out", out, "--size", "16x16", "--spp", "1", "--quiet", "--animation", which});
    expect_one_line_exit_two(r, file, std::string("no animation '") + which + "'", out);
  }
}

}  // namespace
}  // namespace rfpt::test
