// Image metrics (engine/io/metrics.cpp, engine/io/flip.cpp) against hand-computed values on tiny
// images, including zeros and NaN/Inf, and the FLIP port against NVIDIA's flip-evaluator 1.7
// (tests/data/flip/, written by tools/make_flip_testdata.py).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "io/flip.h"
#include "io/image_io.h"
#include "io/metrics.h"
#include "test_support.h"
#include "util/errors.h"

namespace rfpt {
namespace {

const float kNaN = std::numeric_limits<float>::quiet_NaN();
const float kInf = std::numeric_limits<float>::infinity();

// ---------------------------------------------------------------------------------------------
// Per-value metrics

TEST(Metrics, HandComputedValues) {
  // x (test) against y (reference): differences 0, 1, 2, -0.5.
  std::vector<float> x{1.0f, 2.0f, 3.0f, 0.5f}, y{1.0f, 1.0f, 1.0f, 1.0f};
  ImageMetrics m = compare_images(x, y);
  EXPECT_EQ(m.count, 4u);
  EXPECT_EQ(m.nonfinite, 0u);
  EXPECT_NEAR(m.mse, (0.0 + 1.0 + 4.0 + 0.25) / 4.0, 1e-12);
  EXPECT_NEAR(m.relmse, (0.0 + 1.0 / 1.01 + 4.0 / 1.01 + 0.25 / 1.01) / 4.0, 1e-9);
  EXPECT_NEAR(m.smape, (0.0 + 1.0 / 3.0 + 2.0 / 4.0 + 0.5 / 1.5) / 4.0, 1e-9);
  EXPECT_DOUBLE_EQ(metric_value(m, "mse"), m.mse);
  EXPECT_DOUBLE_EQ(metric_value(m, "relmse"), m.relmse);
  EXPECT_DOUBLE_EQ(metric_value(m, "smape"), m.smape);
  // The epsilon of relMSE is a parameter.
  EXPECT_NEAR(compare_images(x, y, 1.0).relmse, (0.0 + 0.5 + 2.0 + 0.125) / 4.0, 1e-12);
}

TEST(Metrics, Zeros) {
  // Both zero: no error anywhere (SMAPE's 0/0 is defined as 0).
  std::vector<float> z(6, 0.0f);
  ImageMetrics m = compare_images(z, z);
  EXPECT_EQ(m.count, 6u);
  EXPECT_EQ(m.mse, 0.0);
  EXPECT_EQ(m.relmse, 0.0);
  EXPECT_EQ(m.smape, 0.0);
  // Zero reference: relMSE divides by eps = 0.01 only; SMAPE is 1 for any non-zero test value.
  std::vector<float> x{1.0f, 0.0f, -2.0f}, y{0.0f, 0.0f, 0.0f};
  m = compare_images(x, y);
  EXPECT_NEAR(m.mse, (1.0 + 0.0 + 4.0) / 3.0, 1e-12);
  EXPECT_NEAR(m.relmse, (100.0 + 0.0 + 400.0) / 3.0, 1e-9);
  EXPECT_NEAR(m.smape, (1.0 + 0.0 + 1.0) / 3.0, 1e-12);
  // Zero test image against a non-zero reference.
  m = compare_images(y, std::vector<float>{0.1f, 1.0f, 10.0f});
  EXPECT_NEAR(m.relmse, (0.01 / 0.02 + 1.0 / 1.01 + 100.0 / 100.01) / 3.0, 1e-6);
  EXPECT_NEAR(m.smape, 1.0, 1e-12);
}

TEST(Metrics, NonFiniteValuesAreSkippedAndCounted) {
  std::vector<float> x{kNaN, 2.0f, kInf, 1.0f, 3.0f}, y{1.0f, 1.0f, 1.0f, -kInf, 1.0f};
  ImageMetrics m = compare_images(x, y);
  EXPECT_EQ(m.nonfinite, 3u);  // NaN and Inf in the test, -Inf in the reference
  EXPECT_EQ(m.count, 2u);      // only (2, 1) and (3, 1) are compared
  EXPECT_NEAR(m.mse, (1.0 + 4.0) / 2.0, 1e-12);
  EXPECT_NEAR(m.relmse, (1.0 + 4.0) / 1.01 / 2.0, 1e-9);
  EXPECT_NEAR(m.smape, (1.0 / 3.0 + 2.0 / 4.0) / 2.0, 1e-9);
  EXPECT_TRUE(std::isfinite(m.mse) && std::isfinite(m.relmse) && std::isfinite(m.smape));
  // Nothing finite: nothing compared, and the metrics stay 0 rather than NaN.
  m = compare_images(std::vector<float>{kNaN, kInf}, std::vector<float>{1.0f, 1.0f});
  EXPECT_EQ(m.count, 0u);
  EXPECT_EQ(m.nonfinite, 2u);
  EXPECT_EQ(m.mse, 0.0);
  EXPECT_EQ(m.relmse, 0.0);
  EXPECT_EQ(m.smape, 0.0);
}

TEST(Metrics, Names) {
  ImageMetrics m;
  EXPECT_THROW(metric_value(m, "psnr"), InputError);
  EXPECT_THROW(metric_value(m, "flip"), InputError);  // not computed by the per-value overload
  EXPECT_TRUE(known_metric("flip") && known_metric("relmse") && known_metric("mse") && known_metric("smape"));
  EXPECT_FALSE(known_metric("ssim"));
  EXPECT_THROW(compare_images(std::vector<float>(3), std::vector<float>(6)), InputError);
  EXPECT_THROW(compare_images(std::vector<float>(12), std::vector<float>(12), 3, 1), InputError);  // not 3x1 RGB
}

// ---------------------------------------------------------------------------------------------
// FLIP by hand: on uniform images the filters leave every pixel as it is (they are normalized,
// with clamp-to-edge borders) and there are no edges or points, so FLIP is the colour term alone:
// the HyAB distance of the Hunt-adjusted CIELab colours of the tone-mapped pixels, ^0.7, remapped.
// HDR-FLIP's exposure range collapses to one exposure, at which the reference's luminance maps
// to x_max, the value the ACES curve takes to 0.85. Computed here in double precision.

struct Lab {
  double L, a, b;
};

Lab hunt_lab(double r, double g, double b) {
  double X = (10135552.0 * r + 8788810.0 * g + 4435075.0 * b) / 24577794.0;
  double Y = (2613072.0 * r + 8788810.0 * g + 887015.0 * b) / 12288897.0;
  double Z = (1425312.0 * r + 8788810.0 * g + 70074185.0 * b) / 73733382.0;
  auto f = [](double t) {
    double d = 6.0 / 29.0;
    return t > d * d * d ? std::cbrt(t) : t / (3.0 * d * d) + 4.0 / 29.0;
  };
  double fx = f(X / 0.950428545), fy = f(Y), fz = f(Z / 1.088900371);
  double L = 116.0 * fy - 16.0, A = 500.0 * (fx - fy), B = 200.0 * (fy - fz);
  return {L, 0.01 * L * A, 0.01 * L * B};
}

double hyab(Lab p, Lab q) { return std::fabs(p.L - q.L) + std::hypot(p.a - q.a, p.b - q.b); }

double colour_flip(const double ref[3], const double test[3]) {
  double cmax = std::pow(hyab(hunt_lab(0, 1, 0), hunt_lab(0, 0, 1)), 0.7), pccmax = 0.4 * cmax;
  double d = std::pow(hyab(hunt_lab(ref[0], ref[1], ref[2]), hunt_lab(test[0], test[1], test[2])), 0.7);
  return d < pccmax ? d * 0.95 / pccmax : 0.95 + (d - pccmax) / (cmax - pccmax) * 0.05;
}

const double kAces[6] = {0.36 * 2.51, 0.6 * 0.03, 0.0, 0.36 * 2.43, 0.6 * 0.59, 0.14};
double aces(double x) {
  return std::clamp((kAces[0] * x * x + kAces[1] * x) / (kAces[3] * x * x + kAces[4] * x + kAces[5]), 0.0, 1.0);
}
double aces_x_max() {  // aces(x) = 0.85
  double a = kAces[0] - 0.85 * kAces[3], b = kAces[1] - 0.85 * kAces[4], c = -0.85 * kAces[5];
  return (-b + std::sqrt(b * b - 4.0 * a * c)) / (2.0 * a);
}

double uniform_hdr_flip(const double ref[3], const double test[3]) {
  double lum = 0.2126 * ref[0] + 0.7152 * ref[1] + 0.0722 * ref[2];
  double k = aces_x_max() / lum;
  double r[3], t[3];
  for (int c = 0; c < 3; ++c) {
    r[c] = aces(ref[c] * k);
    t[c] = aces(test[c] * k);
  }
  return colour_flip(r, t);
}

std::vector<float> uniform(int w, int h, float r, float g, float b) {
  std::vector<float> v(size_t(w) * h * 3);
  for (size_t i = 0; i < v.size(); i += 3) {
    v[i] = r;
    v[i + 1] = g;
    v[i + 2] = b;
  }
  return v;
}

TEST(Flip, IdenticalImagesGiveZero) {
  std::vector<float> a = uniform(9, 7, 0.2f, 0.5f, 3.0f);
  for (size_t i = 0; i < a.size(); ++i) a[i] *= 1.0f + 0.3f * std::sin(float(i));
  ImageMetrics m = compare_images(a, a, 9, 7);
  EXPECT_EQ(m.flip, 0.0);
  EXPECT_EQ(m.flip_pixels, 63u);
  EXPECT_EQ(metric_value(m, "flip"), 0.0);
}

TEST(Flip, UniformGreysByHand) {
  // Worked by hand: x_max = 2.11887, aces(x_max) = 0.85 -> L = 116 * 0.85^(1/3) - 16 = 93.883;
  // aces(2 x_max) = 0.93966 -> L = 97.617; colour distance 3.734^0.7 = 2.515; the green-blue
  // distance is 203.33^0.7 = 41.28, so 0.4 of it is 16.51 and FLIP = 2.515 * 0.95 / 16.51 = 0.1447.
  double ref[3] = {0.18, 0.18, 0.18}, test[3] = {0.36, 0.36, 0.36};
  EXPECT_NEAR(uniform_hdr_flip(ref, test), 0.1447, 5e-4);
  FlipResult f = hdr_flip(uniform(16, 16, 0.18f, 0.18f, 0.18f).data(), uniform(16, 16, 0.36f, 0.36f, 0.36f).data(), 16, 16);
  EXPECT_NEAR(f.mean, 0.1447, 1e-3);
  EXPECT_NEAR(f.mean, uniform_hdr_flip(ref, test), 1e-4);
  EXPECT_EQ(f.num_exposures, 2);
  EXPECT_NEAR(f.start_exposure, std::log2(aces_x_max() / 0.18), 1e-5);
  EXPECT_FLOAT_EQ(f.start_exposure, f.stop_exposure);
  // Every pixel the same, borders included.
  for (float v : f.error_map) EXPECT_NEAR(v, f.mean, 1e-5);
}

TEST(Flip, UniformColoursByHand) {
  const double cases[][6] = {
      {0.18, 0.18, 0.18, 0.3, 0.1, 0.05},   // grey against orange (also in tests/data/flip)
      {1.0, 0.2, 0.1, 0.1, 0.2, 1.0},       // red against blue: beyond the cutoff, > 0.95
      {0.5, 0.5, 0.5, 0.0, 0.0, 0.0},       // grey against black
      {2.0, 2.0, 2.0, 20.0, 20.0, 20.0},    // HDR: the test saturates the tone mapper
  };
  for (auto& c : cases) {
    SCOPED_TRACE(::testing::Message() << c[0] << "," << c[1] << "," << c[2] << " vs " << c[3] << "," << c[4] << "," << c[5]);
    double expected = uniform_hdr_flip(c, c + 3);
    ImageMetrics m = compare_images(uniform(12, 10, float(c[3]), float(c[4]), float(c[5])),
                                    uniform(12, 10, float(c[0]), float(c[1]), float(c[2])), 12, 10);
    EXPECT_NEAR(m.flip, expected, 1e-4);
  }
  // LDR-FLIP: black against white is HyAB 100 (lightness only), 100^0.7 = 25.12 > 0.4 cmax.
  double black[3] = {0, 0, 0}, white[3] = {1, 1, 1};
  FlipResult f = ldr_flip(uniform(8, 8, 0, 0, 0).data(), uniform(8, 8, 1, 1, 1).data(), 8, 8);
  EXPECT_NEAR(f.mean, colour_flip(black, white), 1e-4);
  EXPECT_GT(f.mean, 0.95);
}

TEST(Flip, NonFinitePixelsAreLeftOut) {
  const int w = 8, h = 8;
  std::vector<float> ref = uniform(w, h, 0.3f, 0.2f, 0.1f), test = ref;
  for (size_t i = 0; i < ref.size(); ++i) ref[i] = test[i] = ref[i] * (1.0f + 0.5f * std::cos(0.7f * float(i)));
  test[3 * 10 + 1] = kNaN;
  test[3 * 20] = kInf;
  ref[3 * 30 + 2] = -kInf;
  ImageMetrics m = compare_images(test, ref, w, h);
  EXPECT_EQ(m.nonfinite, 3u);
  EXPECT_EQ(m.flip_pixels, size_t(w * h - 3));
  EXPECT_EQ(m.flip, 0.0);  // otherwise identical: the bad pixels are black in both and not counted
  EXPECT_EQ(m.mse, 0.0);
  // A real difference elsewhere is still measured, and stays finite.
  test[3 * 40] += 1.0f;
  m = compare_images(test, ref, w, h);
  EXPECT_GT(m.flip, 0.0);
  EXPECT_TRUE(std::isfinite(m.flip));
  // Everything non-finite: no pixel compared, FLIP 0.
  std::vector<float> nan(size_t(w) * h * 3, kNaN);
  m = compare_images(nan, ref, w, h);
  EXPECT_EQ(m.flip_pixels, 0u);
  EXPECT_EQ(m.flip, 0.0);
}

TEST(Flip, BlackImages) {
  const int w = 6, h = 6;
  std::vector<float> black(w * h * 3, 0.0f), grey = uniform(w, h, 0.5f, 0.5f, 0.5f);
  // Both black: identical.
  EXPECT_EQ(compare_images(black, black, w, h).flip, 0.0);
  // Black reference (the package's exposure range is infinite here; the port takes the test's).
  double g[3] = {0.5, 0.5, 0.5}, k[3] = {0, 0, 0};
  EXPECT_NEAR(compare_images(grey, black, w, h).flip, uniform_hdr_flip(g, k), 1e-4);
  // More than half black: finite, and 0 for identical images.
  std::vector<float> sparse = black;
  for (int i = 0; i < 10; ++i) sparse[3 * (i * 3)] = sparse[3 * (i * 3) + 1] = 1.0f;
  EXPECT_EQ(compare_images(sparse, sparse, w, h).flip, 0.0);
  double v = compare_images(black, sparse, w, h).flip;
  EXPECT_TRUE(std::isfinite(v));
  EXPECT_GT(v, 0.0);
  // Negative values are clamped to 0 before FLIP.
  std::vector<float> neg(w * h * 3, -1.0f);
  EXPECT_EQ(compare_images(neg, black, w, h).flip, 0.0);
}

// ---------------------------------------------------------------------------------------------
// The port against flip-evaluator 1.7. The package computes in float, as the port does; they
// agree to about 1e-6 on these images (the largest gap is 3e-6, on the uniform pair, where both
// feature terms are float round-off of a zero). The tolerances leave room for libm differences:
// 1e-4 on the means and exposures, 1e-3 on each pixel of the error maps.

struct Expected {
  std::string name;
  int width, height;
  double mean, start, stop;
  int count;
};

std::vector<Expected> read_expected() {
  std::ifstream f(test::source_path("tests/data/flip/expected.txt"));
  std::vector<Expected> out;
  std::string line;
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    Expected e;
    ss >> e.name >> e.width >> e.height >> e.mean >> e.start >> e.stop >> e.count;
    if (ss) out.push_back(e);
  }
  return out;
}

TEST(Flip, MatchesFlipEvaluator) {
  std::vector<Expected> cases = read_expected();
  ASSERT_EQ(cases.size(), 5u) << "tests/data/flip/expected.txt missing or incomplete (tools/make_flip_testdata.py writes it)";
  for (const Expected& e : cases) {
    SCOPED_TRACE(e.name);
    std::string dir = test::source_path("tests/data/flip/");
    RgbImage ref = read_exr(dir + e.name + "_ref.exr"), test = read_exr(dir + e.name + "_test.exr");
    ASSERT_EQ(ref.width, e.width);
    ASSERT_EQ(ref.height, e.height);
    int w = 0, h = 0;
    std::vector<float> map = read_exr_channel(dir + e.name + "_flip.exr", "Y", &w, &h);
    ASSERT_EQ(w, e.width);
    ASSERT_EQ(h, e.height);

    FlipResult f = hdr_flip(ref.rgb.data(), test.rgb.data(), ref.width, ref.height);
    EXPECT_NEAR(f.mean, e.mean, 1e-4);
    EXPECT_NEAR(f.start_exposure, e.start, 1e-4);
    EXPECT_NEAR(f.stop_exposure, e.stop, 1e-4);
    EXPECT_EQ(f.num_exposures, e.count);
    double worst = 0.0;
    size_t at = 0;
    for (size_t i = 0; i < map.size(); ++i)
      if (std::fabs(f.error_map[i] - map[i]) > worst) {
        worst = std::fabs(f.error_map[i] - map[i]);
        at = i;
      }
    EXPECT_LT(worst, 1e-3) << "pixel (" << at % w << ", " << at / w << "): port " << f.error_map[at] << ", package " << map[at];
    // The metrics entry point (what rfpt diff --metric flip prints) gives the same mean.
    EXPECT_NEAR(compare_images(test.rgb, ref.rgb, ref.width, ref.height).flip, e.mean, 1e-4);
  }
}

}  // namespace
}  // namespace rfpt
