// Chi-square goodness-of-fit of the shader's own BSDF sampling against its own pdf (as pbrt-v4
// and Mitsuba 3 test), plus sample/eval/pdf consistency. Directions are binned around the mirror
// direction with bins that shrink toward it, so narrow GGX lobes are resolved.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>

#include "shader_runner.h"
#include "stats.h"
#include "test_support.h"

namespace rfpt::test {
namespace {

struct BsdfCase {
  const char* name;
  float metallic, roughness, specular;
  glm::vec3 base_color;
  float view_theta_deg;
};

constexpr int kThetaBins = 64, kPhiBins = 64, kSub = 10;
constexpr uint32_t kSamples = 1000000;
constexpr int kCases = 12;
const double kAlpha = 1.0 - std::pow(1.0 - 0.01, 1.0 / kCases);  // Šidák-corrected 1 % significance

struct Frame {
  glm::dvec3 t, b, r;
};
Frame mirror_frame(glm::dvec3 wo) {
  glm::dvec3 r = glm::normalize(glm::dvec3(-wo.x, -wo.y, wo.z));  // reflect(-wo, z)
  glm::dvec3 t = std::fabs(r.z) < 0.999 ? glm::normalize(glm::cross(glm::dvec3(0, 0, 1), r)) : glm::dvec3(1, 0, 0);
  glm::dvec3 b = glm::cross(r, t);
  return {t, b, r};
}
double theta_edge(int k) { return M_PI * std::pow(double(k) / kThetaBins, 3.0); }
int bin_of(const Frame& f, glm::dvec3 w) {
  // atan2 of |cross| and dot keeps small angles accurate, where acos(dot) does not.
  double theta = std::atan2(glm::length(glm::cross(w, f.r)), glm::dot(w, f.r));
  double phi = std::atan2(glm::dot(w, f.b), glm::dot(w, f.t));
  if (phi < 0) phi += 2 * M_PI;
  int ti = std::min(kThetaBins - 1, int(kThetaBins * std::cbrt(theta / M_PI)));
  int pi = std::min(kPhiBins - 1, int(phi / (2 * M_PI) * kPhiBins));
  return ti * kPhiBins + pi;
}

gpu::BsdfTestConstants constants(const BsdfCase& c, uint32_t mode, uint32_t count, glm::vec3 wo) {
  gpu::BsdfTestConstants pc{};
  pc.wo = glm::vec4(wo, 0);
  pc.base_color = glm::vec4(c.base_color, 1);
  pc.specular = glm::vec4(1, 1, 1, c.specular);
  pc.metallic = c.metallic;
  pc.roughness = c.roughness;
  pc.seed = 1234;
  pc.mode = mode;
  pc.count = count;
  return pc;
}

class BsdfSampling : public GpuTest, public ::testing::WithParamInterface<BsdfCase> {};

TEST_P(BsdfSampling, ChiSquareAndConsistency) {
  const BsdfCase& c = GetParam();
  double th = c.view_theta_deg * M_PI / 180.0;
  glm::vec3 wo(std::sin(th), 0.0f, std::cos(th));
  Frame f = mirror_frame(glm::dvec3(wo));

  // Expected counts: integrate the shader's pdf over every bin on a kSub x kSub midpoint grid.
  std::vector<glm::vec4> dirs;
  std::vector<double> jac;
  const int nbins = kThetaBins * kPhiBins;
  std::vector<bool> above(nbins + 1, true);
  for (int ti = 0; ti < kThetaBins; ++ti)
    for (int pi = 0; pi < kPhiBins; ++pi)
      for (int a = 0; a < kSub; ++a)
        for (int b = 0; b < kSub; ++b) {
          double t0 = theta_edge(ti), t1 = theta_edge(ti + 1);
          double theta = t0 + (a + 0.5) / kSub * (t1 - t0);
          double phi = (pi + (b + 0.5) / kSub) * 2 * M_PI / kPhiBins;
          glm::dvec3 w = std::sin(theta) * std::cos(phi) * f.t + std::sin(theta) * std::sin(phi) * f.b + std::cos(theta) * f.r;
          dirs.push_back(glm::vec4(glm::vec3(w), 0));
          if (a == 0 && b == 0) above[ti * kPhiBins + pi] = false;
          if (w.z > -0.2) above[ti * kPhiBins + pi] = true;
          jac.push_back(std::sin(theta) * (t1 - t0) / kSub * (2 * M_PI / kPhiBins) / kSub);
        }
  auto eval = run_test_shader<gpu::BsdfTestConstants, gpu::BsdfTestRecord, glm::vec4>(
      ctx(), "test_bsdf", constants(c, 1, (uint32_t)dirs.size(), wo), (uint32_t)dirs.size(), dirs);
  std::vector<double> expected(nbins + 1, 0.0);  // last: invalid samples
  double integral = 0.0;
  for (size_t i = 0; i < eval.size(); ++i) {
    double p = eval[i].wi_pdf.w * jac[i];
    expected[i / (kSub * kSub)] += p;
    integral += p;
  }
  ASSERT_LE(integral, 1.0 + 2e-3) << "pdf integrates above 1";
  for (int i = 0; i < nbins; ++i) expected[i] *= kSamples;
  expected[nbins] = std::max(0.0, 1.0 - integral) * kSamples;

  auto samples = run_test_shader<gpu::BsdfTestConstants, gpu::BsdfTestRecord, glm::vec4>(
      ctx(), "test_bsdf", constants(c, 0, kSamples, wo), kSamples, std::vector<glm::vec4>{});
  std::vector<double> observed(nbins + 1, 0.0);
  glm::dvec3 albedo(0.0);
  size_t inconsistent = 0;
  for (auto& s : samples) {
    bool valid = s.f_eval.w > 0.5f;
    if (!valid) {
      observed[nbins] += 1;
      continue;
    }
    glm::dvec3 w(s.wi_pdf);
    observed[bin_of(f, glm::normalize(w))] += 1;
    albedo += glm::dvec3(s.weight_pdf);
    // sample() must report the pdf() and eval()/pdf() of the direction it returned.
    double pdf_sample = s.wi_pdf.w, pdf_eval = s.weight_pdf.w;
    bool pdf_ok = std::fabs(pdf_sample - pdf_eval) <= 1e-4 * std::max(pdf_eval, 1e-6);
    bool w_ok = true;
    for (int k = 0; k < 3; ++k) {
      double want = s.f_eval[k] / pdf_eval;
      w_ok = w_ok && std::fabs(s.weight_pdf[k] - want) <= 1e-4 * std::max(want, 1e-6);
    }
    if (!pdf_ok || !w_ok) ++inconsistent;
  }
  EXPECT_EQ(inconsistent, 0u) << "sample() disagrees with eval()/pdf()";
  // Energy: a white BSDF reflects at most what arrives (mean of f cos / pdf <= 1, within noise).
  double mean_w = albedo.x / kSamples;
  EXPECT_LE(mean_w, 1.0 + 5.0 / std::sqrt(double(kSamples))) << "BSDF creates energy";

  // Pool cells with small expected counts (pbrt-v4's rule: until each pooled cell expects >= 5).
  std::vector<int> order(nbins + 1);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return expected[a] < expected[b]; });
  double chi2 = 0.0, pool_e = 0.0, pool_o = 0.0;
  int dof = -1;
  for (int i : order) {
    // Cells far below the horizon can never be hit; cells straddling it are pooled like any
    // other cell of small expected count (their midpoint integral may miss a sliver).
    if (!above[i]) {
      ASSERT_EQ(observed[i], 0.0) << "samples below the horizon (cell " << i << ")";
      continue;
    }
    if (expected[i] < 5.0) {
      pool_e += expected[i];
      pool_o += observed[i];
      if (pool_e >= 5.0) {
        chi2 += (pool_o - pool_e) * (pool_o - pool_e) / pool_e;
        ++dof;
        pool_e = pool_o = 0.0;
      }
      continue;
    }
    chi2 += (observed[i] - expected[i]) * (observed[i] - expected[i]) / expected[i];
    ++dof;
  }
  if (pool_e > 0.0) {
    chi2 += (pool_o - pool_e) * (pool_o - pool_e) / pool_e;
    ++dof;
  }
  double p = chi2_survival(chi2, dof);
  if (p <= kAlpha) {
    std::vector<int> worst(nbins);
    std::iota(worst.begin(), worst.end(), 0);
    auto dev = [&](int i) { return expected[i] >= 5.0 ? (observed[i] - expected[i]) * (observed[i] - expected[i]) / expected[i] : 0.0; };
    std::partial_sort(worst.begin(), worst.begin() + 8, worst.end(), [&](int a, int b) { return dev(a) > dev(b); });
    for (int k = 0; k < 8; ++k)
      std::printf("  cell theta %d phi %d: expected %.1f observed %.0f\n", worst[k] / kPhiBins, worst[k] % kPhiBins, expected[worst[k]], observed[worst[k]]);
  }
  std::printf("[ chi2 ] %s: chi2 = %.1f, dof = %d, p = %.4g, integral = %.6f, albedo = %.4f\n", c.name, chi2, dof, p, integral, mean_w);
  EXPECT_GT(p, kAlpha) << "sampled directions do not follow pdf() (chi2 = " << chi2 << ", dof = " << dof << ")";
}

const BsdfCase kBsdfCases[] = {
    {"lambert_normal", 0.0f, 1.0f, 0.0f, glm::vec3(0.8f), 0.0f},
    {"lambert_grazing", 0.0f, 1.0f, 0.0f, glm::vec3(0.8f), 85.0f},
    {"ggx_r005_normal", 1.0f, 0.05f, 1.0f, glm::vec3(1.0f), 0.0f},
    {"ggx_r005_grazing", 1.0f, 0.05f, 1.0f, glm::vec3(1.0f), 85.0f},
    {"ggx_r03_normal", 1.0f, 0.3f, 1.0f, glm::vec3(1.0f), 0.0f},
    {"ggx_r03_grazing", 1.0f, 0.3f, 1.0f, glm::vec3(1.0f), 85.0f},
    {"ggx_r1_normal", 1.0f, 1.0f, 1.0f, glm::vec3(1.0f), 0.0f},
    {"ggx_r1_grazing", 1.0f, 1.0f, 1.0f, glm::vec3(1.0f), 85.0f},
    {"dielectric_r03_normal", 0.0f, 0.3f, 1.0f, glm::vec3(0.5f), 30.0f},
    {"dielectric_r03_grazing", 0.0f, 0.3f, 1.0f, glm::vec3(0.5f), 80.0f},
    {"dielectric_r005_oblique", 0.0f, 0.05f, 1.0f, glm::vec3(0.5f), 60.0f},
    {"half_metal_r05", 0.5f, 0.5f, 1.0f, glm::vec3(0.9f, 0.5f, 0.2f), 45.0f},
};
static_assert(sizeof(kBsdfCases) / sizeof(kBsdfCases[0]) == kCases);

INSTANTIATE_TEST_SUITE_P(Shader, BsdfSampling, ::testing::ValuesIn(kBsdfCases),
                         [](const auto& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace rfpt::test
