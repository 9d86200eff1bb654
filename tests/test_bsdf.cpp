// Chi-square goodness-of-fit of the shader's own BSDF sampling against its own pdf (as pbrt-v4
// and Mitsuba 3 test), plus sample/eval/pdf consistency. Directions are binned around the mirror
// direction with bins that shrink toward it, so narrow GGX lobes are resolved.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <random>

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
  float ior = 0.0f;           // 0: the opaque make_bsdf (ior 1.5)
  float transmission = 0.0f;
  uint32_t flags = 0;         // RFPT_BSDF_TEST_*
  bool center_transmitted = false;  // bins around the transmitted direction instead of the mirror direction
};

constexpr int kThetaBins = 64, kPhiBins = 64, kSub = 10;
constexpr uint32_t kSamples = 1000000;
constexpr int kCases = 21;
const double kAlpha = 1.0 - std::pow(1.0 - 0.01, 1.0 / kCases);  // Šidák-corrected 1 % significance

struct Frame {
  glm::dvec3 t, b, r;
};
Frame frame_around(glm::dvec3 r) {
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

glm::dvec3 center_direction(const BsdfCase& c, glm::dvec3 wo) {
  if (!c.center_transmitted) return glm::normalize(glm::dvec3(-wo.x, -wo.y, wo.z));  // reflect(-wo, z)
  if (c.flags & RFPT_BSDF_TEST_THIN) return -wo;
  double eta = (c.flags & RFPT_BSDF_TEST_BACK_FACE) ? 1.0 / c.ior : c.ior;
  double s2 = (1.0 - wo.z * wo.z) / (eta * eta);
  if (s2 >= 1.0) return glm::normalize(glm::dvec3(-wo.x, -wo.y, wo.z));  // beyond the critical angle
  return glm::normalize(glm::dvec3(-wo.x / eta, -wo.y / eta, -std::sqrt(1.0 - s2)));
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
  pc.ior = c.ior;
  pc.transmission = c.transmission;
  pc.flags = c.flags;
  return pc;
}

class BsdfSampling : public GpuTest, public ::testing::WithParamInterface<BsdfCase> {};

TEST_P(BsdfSampling, ChiSquareAndConsistency) {
  const BsdfCase& c = GetParam();
  double th = c.view_theta_deg * M_PI / 180.0;
  glm::vec3 wo(std::sin(th), 0.0f, std::cos(th));
  const bool transmissive = c.transmission > 0.0f;
  // Transmissive cases bin each hemisphere around its own lobe: the upper one around the mirror
  // direction, the lower one around the transmitted direction (a narrow lobe in the coarse cells
  // far from the centre defeats the midpoint integration of the expected counts).
  const bool two_frames = c.center_transmitted;
  Frame frames[2] = {frame_around(glm::normalize(glm::dvec3(-wo.x, -wo.y, wo.z))), frame_around(center_direction(c, glm::dvec3(wo)))};
  if (!two_frames) frames[0] = frames[1];
  auto frame_of = [&](glm::dvec3 w) { return two_frames && w.z < 0.0 ? 1 : 0; };

  // Expected counts: integrate the shader's pdf over every bin on a kSub x kSub midpoint grid.
  std::vector<glm::vec4> dirs;
  std::vector<double> jac;
  std::vector<int> cell_of;
  const int nbins = 2 * kThetaBins * kPhiBins;  // cells of frame 0, then of frame 1
  std::vector<bool> above(nbins + 1, true);
  for (int k = 0; k < (two_frames ? 2 : 1); ++k)
    for (int ti = 0; ti < kThetaBins; ++ti)
      for (int pi = 0; pi < kPhiBins; ++pi) {
        int cell = k * kThetaBins * kPhiBins + ti * kPhiBins + pi;
        above[cell] = transmissive;  // a horizon sliver of a cell may hold samples but no sub-cell
        for (int a = 0; a < kSub; ++a)
          for (int b = 0; b < kSub; ++b) {
            const Frame& f = frames[k];
            double t0 = theta_edge(ti), t1 = theta_edge(ti + 1);
            double theta = t0 + (a + 0.5) / kSub * (t1 - t0);
            double phi = (pi + (b + 0.5) / kSub) * 2 * M_PI / kPhiBins;
            glm::dvec3 w = std::sin(theta) * std::cos(phi) * f.t + std::sin(theta) * std::sin(phi) * f.b + std::cos(theta) * f.r;
            if (frame_of(w) != k) continue;  // this sub-cell belongs to the other hemisphere's cells
            dirs.push_back(glm::vec4(glm::vec3(w), 0));
            cell_of.push_back(cell);
            if (w.z > -0.2 || transmissive) above[cell] = true;
            jac.push_back(std::sin(theta) * (t1 - t0) / kSub * (2 * M_PI / kPhiBins) / kSub);
          }
      }
  for (int cell = (two_frames ? 2 : 1) * kThetaBins * kPhiBins; cell < nbins; ++cell) above[cell] = false;
  auto eval = run_test_shader<gpu::BsdfTestConstants, gpu::BsdfTestRecord, glm::vec4>(
      ctx(), "test_bsdf", constants(c, 1, (uint32_t)dirs.size(), wo), (uint32_t)dirs.size(), dirs);
  std::vector<double> expected(nbins + 1, 0.0);  // last: invalid samples
  double integral = 0.0;
  for (size_t i = 0; i < eval.size(); ++i) {
    double p = eval[i].wi_pdf.w * jac[i];
    expected[cell_of[i]] += p;
    integral += p;
  }
  ASSERT_LE(integral, 1.0 + 2e-3) << "pdf integrates above 1";
  for (int i = 0; i < nbins; ++i) expected[i] *= kSamples;
  expected[nbins] = std::max(0.0, 1.0 - integral) * kSamples;

  auto samples = run_test_shader<gpu::BsdfTestConstants, gpu::BsdfTestRecord, glm::vec4>(
      ctx(), "test_bsdf", constants(c, 0, kSamples, wo), kSamples, std::vector<glm::vec4>{});
  std::vector<double> observed(nbins + 1, 0.0);
  glm::dvec3 albedo(0.0);
  size_t inconsistent = 0, reflected = 0;
  for (auto& s : samples) {
    bool valid = s.f_eval.w > 0.5f;
    if (!valid) {
      observed[nbins] += 1;
      continue;
    }
    glm::dvec3 w(s.wi_pdf);
    int k = frame_of(w);
    observed[k * kThetaBins * kPhiBins + bin_of(frames[k], glm::normalize(w))] += 1;
    // Radiance scaling: a refraction's weight carries 1/eta^2, which no energy bound sees.
    double scale = 1.0;
    if (transmissive && s.wi_pdf.z < 0.0f && !(c.flags & RFPT_BSDF_TEST_THIN))
      scale = (c.flags & RFPT_BSDF_TEST_BACK_FACE) ? 1.0 / (double(c.ior) * c.ior) : double(c.ior) * c.ior;
    albedo += glm::dvec3(s.weight_pdf) * scale;
    if (!(s.wi_pdf.z < 0.0f) && transmissive) ++reflected;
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
      std::printf("  cell frame %d theta %d phi %d: expected %.1f observed %.0f\n", worst[k] / (kThetaBins * kPhiBins), worst[k] / kPhiBins % kThetaBins,
                  worst[k] % kPhiBins, expected[worst[k]], observed[worst[k]]);
  }
  std::printf("[ chi2 ] %s: chi2 = %.1f, dof = %d, p = %.4g, integral = %.6f, albedo = %.4f%s\n", c.name, chi2, dof, p, integral, mean_w,
              transmissive ? (", reflected " + std::to_string(double(reflected) / kSamples)).c_str() : "");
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
    // Transmission: rough glass from outside (ior 1.5) and from inside (eta 1/1.5, below and
    // beyond the critical angle of 41.8 degrees), thin-walled, and a mixture of every lobe.
    {"glass_r03_outside", 0.0f, 0.3f, 1.0f, glm::vec3(1.0f), 30.0f, 1.5f, 1.0f, 0, true},
    {"glass_r03_outside_grazing", 0.0f, 0.3f, 1.0f, glm::vec3(1.0f), 80.0f, 1.5f, 1.0f, 0, true},
    {"glass_r1_outside", 0.0f, 1.0f, 1.0f, glm::vec3(1.0f), 45.0f, 1.5f, 1.0f, 0, true},
    {"glass_r005_outside", 0.0f, 0.05f, 1.0f, glm::vec3(1.0f), 40.0f, 1.5f, 1.0f, 0, true},
    {"glass_r03_inside", 0.0f, 0.3f, 1.0f, glm::vec3(1.0f), 30.0f, 1.5f, 1.0f, RFPT_BSDF_TEST_BACK_FACE, true},
    {"glass_r03_inside_tir", 0.0f, 0.3f, 1.0f, glm::vec3(1.0f), 60.0f, 1.5f, 1.0f, RFPT_BSDF_TEST_BACK_FACE, false},
    {"glass_r1_inside", 0.0f, 1.0f, 1.0f, glm::vec3(1.0f), 45.0f, 1.5f, 1.0f, RFPT_BSDF_TEST_BACK_FACE, true},
    {"thin_r03", 0.0f, 0.3f, 1.0f, glm::vec3(1.0f), 40.0f, 1.5f, 1.0f, RFPT_BSDF_TEST_THIN, true},
    {"mixed_t05_r05", 0.2f, 0.5f, 0.8f, glm::vec3(0.9f, 0.6f, 0.3f), 50.0f, 1.4f, 0.5f, 0, false},
};
static_assert(sizeof(kBsdfCases) / sizeof(kBsdfCases[0]) == kCases);

INSTANTIATE_TEST_SUITE_P(Shader, BsdfSampling, ::testing::ValuesIn(kBsdfCases),
                         [](const auto& info) { return std::string(info.param.name); });


// ---------------------------------------------------------------------------------------------
// An independent implementation of the glTF 2.0 BSDF, written from the specification's Appendix B
// and the KHR_materials_specular, _ior, _transmission and _volume texts, in double precision and
// in the spec's own forms (D with (n.h)^2 (alpha^2 - 1) + 1, the closed-form height-correlated
// V_GGX), against which the shader's bsdf_eval is compared. Where the extensions leave a choice,
// it follows the documented one (shaders/common/bsdf.glsl, notes/environment-and-materials-design.md): Schlick for
// opaque dielectrics; for transmissive ones the exact dielectric Fresnel rescaled by
// specularColor, here evaluated from wi's side of the microfacet (Fresnel reciprocity, so not the
// shader's formula); Walter et al. 2007's refraction BTDF in radiance form for volumes; the
// mirrored specular BRDF for thin walls.
struct RefMaterial {
  glm::dvec3 base_color;
  double metallic, roughness;
  glm::dvec3 specular_color;
  double specular, ior, transmission;
  bool thin, back_face;
};

double ref_D(double n_h, double alpha) {
  if (n_h <= 0.0) return 0.0;
  double a2 = alpha * alpha, t = n_h * n_h * (a2 - 1.0) + 1.0;
  return a2 / (M_PI * t * t);
}
// V = G2 / (4 |n.l| |n.v|), height-correlated Smith (glTF 2.0 Appendix B.3.2).
double ref_V(double n_l, double n_v, double alpha) {
  double a2 = alpha * alpha;
  n_l = std::fabs(n_l);
  n_v = std::fabs(n_v);
  double gv = n_l * std::sqrt(n_v * n_v * (1.0 - a2) + a2), gl = n_v * std::sqrt(n_l * n_l * (1.0 - a2) + a2);
  return 0.5 / (gv + gl);
}
glm::dvec3 ref_schlick(glm::dvec3 f0, double c) { return f0 + (1.0 - f0) * std::pow(1.0 - std::fabs(c), 5.0); }
// Unpolarised Fresnel of light arriving at cosine ci from a medium of index n1 onto n2.
double ref_fresnel_exact(double ci, double n1, double n2) {
  ci = std::fabs(ci);
  double st = n1 / n2 * std::sqrt(std::max(0.0, 1.0 - ci * ci));
  if (st >= 1.0) return 1.0;
  double ct = std::sqrt(1.0 - st * st);
  double rs = (n1 * ci - n2 * ct) / (n1 * ci + n2 * ct), rp = (n2 * ci - n1 * ct) / (n2 * ci + n1 * ct);
  return 0.5 * (rs * rs + rp * rp);
}
double max3d(glm::dvec3 v) { return std::max(v.x, std::max(v.y, v.z)); }
double lum(glm::dvec3 c) { return 0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z; }

// f * |cos theta_i| for wo (toward the viewer, wo.z > 0) and wi (toward the light).
glm::dvec3 ref_eval(const RefMaterial& m, glm::dvec3 v, glm::dvec3 l) {
  if (v.z <= 0.0 || l.z == 0.0) return glm::dvec3(0.0);
  double alpha = m.roughness * m.roughness;
  // Indices of refraction of wo's and wi's side (KHR_materials_volume: thickness > 0 is a
  // closed volume, the back face looks out of it; a thin wall has air on both sides).
  double ior = std::max(m.ior, 1.0);
  double n_v = (!m.thin && m.back_face) ? ior : 1.0;  // wo's side
  double n_l = (!m.thin && m.back_face) ? 1.0 : ior;  // the far side (a thin wall's material itself)
  // KHR_materials_ior / _specular: F0 from the ior, tinted by specularColor, clamped to 1.
  double f0_ior = std::pow((ior - 1.0) / (ior + 1.0), 2.0);
  glm::dvec3 f0 = glm::min(f0_ior * m.specular_color, glm::dvec3(1.0));
  // Reflection: light arriving from wo's side at cos wo.h; refraction: from the far side at cos wi.h.
  auto fresnel = [&](double cos_wo_h, double cos_wi_h, bool refraction) {
    if (m.transmission <= 0.0) return ref_schlick(f0, cos_wo_h);
    double fe = refraction ? ref_fresnel_exact(cos_wi_h, n_l, n_v) : ref_fresnel_exact(cos_wo_h, n_v, n_l);
    if (std::fabs(ior - 1.0) < 1e-3) fe = 0.0;  // index-matched: no interface
    return glm::clamp(f0 + (1.0 - f0) * ((fe - f0_ior) / (1.0 - f0_ior)), 0.0, 1.0);
  };
  glm::dvec3 n(0, 0, 1);
  if (l.z > 0.0) {
    glm::dvec3 h = glm::normalize(v + l);
    double vh = glm::dot(v, h);
    double brdf = ref_V(l.z, v.z, alpha) * ref_D(h.z, alpha);
    glm::dvec3 metal = brdf * ref_schlick(m.base_color, vh);
    glm::dvec3 fr = fresnel(vh, vh, false);
    // base = mix(diffuse_brdf, specular_btdf * baseColor, transmission): the BTDF is 0 here.
    glm::dvec3 base = (1.0 - m.transmission) * m.base_color / M_PI;
    glm::dvec3 dielectric = (1.0 - m.specular * max3d(fr)) * base + m.specular * fr * brdf;
    return glm::mix(dielectric, metal, m.metallic) * l.z;
  }
  if (m.transmission <= 0.0) return glm::dvec3(0.0);
  double btdf;
  glm::dvec3 fr;
  if (m.thin) {
    // KHR_materials_transmission: the light direction mirrored through the surface plane.
    glm::dvec3 lm(l.x, l.y, -l.z);
    glm::dvec3 h = glm::normalize(v + lm);
    btdf = ref_V(lm.z, v.z, alpha) * ref_D(h.z, alpha);
    fr = fresnel(glm::dot(v, h), glm::dot(v, h), false);
  } else {
    // Walter et al. 2007, eq. 16 and 21 with o = wo (index n_v) and i = wi (index n_l):
    // h_t = -(n_i i + n_o o), f_t = |i.h||o.h| / (|i.n||o.n|) n_o^2 (1-F) G D / (n_i (i.h) + n_o (o.h))^2,
    // here with (1 - F) replaced by fresnel_mix's (1 - specular max(F)).
    glm::dvec3 h = -(n_l * l + n_v * v);
    h = glm::normalize(h);
    if (h.z < 0.0) h = -h;
    double vh = glm::dot(v, h), lh = glm::dot(l, h);
    if (vh <= 0.0 || lh >= 0.0) return glm::dvec3(0.0);
    double G = 4.0 * std::fabs(l.z) * v.z * ref_V(l.z, v.z, alpha);
    double denom = n_l * lh + n_v * vh;
    btdf = std::fabs(lh) * vh / (std::fabs(l.z) * v.z) * n_v * n_v * G * ref_D(h.z, alpha) / (denom * denom);
    fr = fresnel(vh, lh, true);
  }
  glm::dvec3 dielectric = (1.0 - m.specular * max3d(fr)) * m.transmission * m.base_color * btdf;
  return (1.0 - m.metallic) * dielectric * std::fabs(l.z);
}

class BsdfReference : public GpuTest {};

// Random materials (metal, dielectric, mixtures; opaque, transmissive, thin and volume, from both
// sides; ior 1.05..2.5; specularColor beyond 1) and random direction pairs over the whole sphere.
// The shader's float result may differ from the double reference by its own rounding, which the
// conditioning of f at that pair amplifies (the GGX peak, grazing angles, a refraction half vector
// near its degenerate case): the tolerance is 1e-4 relative plus 4 times the spread of the
// reference under perturbations of wo and wi by 2^-22 (a few float ulps).
TEST_F(BsdfReference, ShaderEvalMatchesTheGltfSpecification) {
  std::mt19937 rng(20261215);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const int kMaterials = 96, kPairs = 1024;
  size_t compared = 0, nonzero = 0, failures = 0, beyond_1e4 = 0, transmitted = 0;
  double worst_rel = 0.0, worst_excess = 0.0;
  auto unit_sphere = [&]() {
    double z = 2.0 * U(rng) - 1.0, phi = 2.0 * M_PI * U(rng), r = std::sqrt(std::max(0.0, 1.0 - z * z));
    return glm::dvec3(r * std::cos(phi), r * std::sin(phi), z);
  };
  for (int mi = 0; mi < kMaterials; ++mi) {
    RefMaterial m;
    int kind = mi % 4;  // 0 opaque dielectric, 1 metal/mixture, 2 volume transmission, 3 thin transmission
    m.base_color = glm::dvec3(U(rng), U(rng), U(rng));
    m.metallic = kind == 1 ? (mi % 8 == 1 ? 1.0 : U(rng)) : (U(rng) < 0.3 ? U(rng) * 0.5 : 0.0);
    m.roughness = 0.05 + 0.95 * U(rng);
    m.specular_color = glm::dvec3(0.2 + 1.3 * U(rng), 0.2 + 1.3 * U(rng), 0.2 + 1.3 * U(rng));
    if (mi % 5 == 0) m.specular_color = glm::dvec3(1.0);
    m.specular = mi % 3 == 0 ? 1.0 : U(rng);
    m.ior = 1.05 + 1.45 * U(rng);
    if (mi % 7 == 0) m.ior = 1.5;
    m.transmission = kind >= 2 ? (mi % 8 >= 4 ? 1.0 : U(rng)) : 0.0;
    m.thin = kind == 3;
    m.back_face = kind == 2 && (mi / 4) % 2 == 1;
    // Round the inputs to float first: the reference evaluates exactly what the shader gets.
    auto fl = [](glm::dvec3 v) { return glm::dvec3(glm::vec3(v)); };
    m.base_color = fl(m.base_color);
    m.specular_color = fl(m.specular_color);
    m.metallic = float(m.metallic);
    m.roughness = float(m.roughness);
    m.specular = float(m.specular);
    m.ior = float(m.ior);
    m.transmission = float(m.transmission);
    glm::dvec3 wo;
    do wo = unit_sphere(); while (wo.z < 0.02);
    wo = glm::dvec3(glm::normalize(glm::vec3(wo)));
    std::vector<glm::vec4> dirs(kPairs);
    for (auto& d : dirs) {
      glm::dvec3 w = unit_sphere();
      // Half the pairs near the lobes' peaks, where D varies fastest.
      if (U(rng) < 0.5) {
        glm::dvec3 peak = U(rng) < 0.5 || m.transmission == 0.0 ? glm::dvec3(-wo.x, -wo.y, wo.z) : -wo;
        w = glm::normalize(peak + 0.3 * m.roughness * m.roughness * unit_sphere());
      }
      d = glm::vec4(glm::normalize(glm::vec3(w)), 0.0f);
    }
    gpu::BsdfTestConstants pc{};
    pc.wo = glm::vec4(glm::vec3(wo), 0.0f);
    pc.base_color = glm::vec4(glm::vec3(m.base_color), 1.0f);
    pc.specular = glm::vec4(glm::vec3(m.specular_color), float(m.specular));
    pc.metallic = float(m.metallic);
    pc.roughness = float(m.roughness);
    pc.mode = 1;
    pc.count = kPairs;
    pc.ior = float(m.ior);
    pc.transmission = float(m.transmission);
    pc.flags = (m.thin ? RFPT_BSDF_TEST_THIN : 0u) | (m.back_face ? RFPT_BSDF_TEST_BACK_FACE : 0u);
    auto out = run_test_shader<gpu::BsdfTestConstants, gpu::BsdfTestRecord, glm::vec4>(ctx(), "test_bsdf", pc, kPairs, dirs);
    for (int i = 0; i < kPairs; ++i) {
      // The shader normalises wo (pc.wo is already unit in float); wi is used as given.
      glm::dvec3 wi(dirs[i]), wod(glm::normalize(glm::vec3(wo)));
      glm::dvec3 want = ref_eval(m, wod, wi);
      double spread = 0.0;
      for (int k = 0; k < 6; ++k) {
        glm::dvec3 dwo = glm::normalize(wod + std::ldexp(1.0, -22) * unit_sphere());
        glm::dvec3 dwi = glm::normalize(wi + std::ldexp(1.0, -22) * unit_sphere());
        if (dwo.z <= 0.0) continue;
        spread = std::max(spread, max3d(glm::abs(ref_eval(m, dwo, dwi) - want)));
      }
      glm::dvec3 got(out[i].f_eval);
      ++compared;
      if (wi.z < 0.0) ++transmitted;
      if (max3d(want) > 0.0) ++nonzero;
      bool bad = !std::isfinite(got.x) || !std::isfinite(got.y) || !std::isfinite(got.z);
      for (int c = 0; c < 3 && !bad; ++c) {
        double err = std::fabs(got[c] - want[c]);
        double tol = 1e-4 * std::fabs(want[c]) + 4.0 * spread + 1e-12;
        double rel = err / std::max(std::fabs(want[c]), 1e-30);
        if (std::fabs(want[c]) > 1e-6 && spread < 1e-5 * std::fabs(want[c])) {
          worst_rel = std::max(worst_rel, rel);
          if (rel > 1e-4) ++beyond_1e4;
        }
        worst_excess = std::max(worst_excess, err / tol);
        if (err > tol) bad = true;
      }
      if (bad && failures++ < 10)
        std::printf("  mismatch: material %d (metal %.3f rough %.3f spec %.3f ior %.4f trans %.3f thin %d back %d) wo (%.6f %.6f %.6f) "
                    "wi (%.6f %.6f %.6f): shader (%.8g %.8g %.8g) reference (%.8g %.8g %.8g), spread %.3g\n",
                    mi, m.metallic, m.roughness, m.specular, m.ior, m.transmission, m.thin, m.back_face, wod.x, wod.y, wod.z, wi.x, wi.y,
                    wi.z, got.x, got.y, got.z, want.x, want.y, want.z, spread);
    }
  }
  std::printf("[ bsdf reference ] %zu pairs (%zu nonzero, %zu on the transmission side): worst relative error %.3g where well conditioned "
              "(%zu beyond 1e-4), worst error / tolerance %.3f, %zu failures\n",
              compared, nonzero, transmitted, worst_rel, beyond_1e4, worst_excess, failures);
  EXPECT_EQ(failures, 0u);
  EXPECT_GT(nonzero, compared / 2);
}


// Hard cases of the BSDF itself, sampled and evaluated on the device: GGX roughness 1e-4 (a delta
// lobe) and 0.0101 (the narrowest GGX), in reflection and transmission; grazing incidence down to
// cos = 1e-6; ior 1 (index-matched: no reflection, straight transmission) and 2.4; from outside and
// inside. Every weight and pdf must be finite, invalid samples (directions lost below the
// horizon, the GGX's own loss) rare, and a lossless smooth interface must have mean weight 1
// (after undoing the 1/eta^2 radiance scaling).
TEST_F(BsdfReference, HardCasesStayFinite) {
  struct Hard {
    const char* name;
    float metallic, roughness, ior, transmission;
    uint32_t flags;
  };
  const Hard cases[] = {
      {"metal_r1e-4", 1.0f, 1e-4f, 1.5f, 0.0f, 0},          {"metal_r0.0101", 1.0f, 0.0101f, 1.5f, 0.0f, 0},
      {"glass_r1e-4", 0.0f, 1e-4f, 1.5f, 1.0f, 0},          {"glass_r1e-4_inside", 0.0f, 1e-4f, 1.5f, 1.0f, RFPT_BSDF_TEST_BACK_FACE},
      {"glass_r0.0101", 0.0f, 0.0101f, 1.5f, 1.0f, 0},      {"glass_r0.0101_inside", 0.0f, 0.0101f, 1.5f, 1.0f, RFPT_BSDF_TEST_BACK_FACE},
      {"glass_ior1_r0", 0.0f, 0.0f, 1.0f, 1.0f, 0},         {"glass_ior1_r05", 0.0f, 0.5f, 1.0f, 1.0f, RFPT_BSDF_TEST_BACK_FACE},
      {"glass_ior1.0005_r03", 0.0f, 0.3f, 1.0005f, 1.0f, 0}, {"glass_ior1.002_r03", 0.0f, 0.3f, 1.002f, 1.0f, 0},
      {"glass_ior2.4_r0", 0.0f, 0.0f, 2.4f, 1.0f, 0},       {"glass_ior2.4_r0_inside", 0.0f, 0.0f, 2.4f, 1.0f, RFPT_BSDF_TEST_BACK_FACE},
      {"glass_ior2.4_r05", 0.0f, 0.5f, 2.4f, 1.0f, 0},      {"glass_ior2.4_r05_inside", 0.0f, 0.5f, 2.4f, 1.0f, RFPT_BSDF_TEST_BACK_FACE},
      {"thin_r0", 0.0f, 0.0f, 1.5f, 1.0f, RFPT_BSDF_TEST_THIN}, {"thin_r1e-4_ior1", 0.0f, 1e-4f, 1.0f, 1.0f, RFPT_BSDF_TEST_THIN},
  };
  const float cosines[] = {1.0f, 0.5f, 1e-2f, 1e-4f, 1e-6f};
  const uint32_t kN = 1u << 15;
  size_t bad_total = 0;
  for (const Hard& h : cases)
    for (float c : cosines) {
      glm::vec3 wo(std::sqrt(std::max(0.0f, 1.0f - c * c)), 0.0f, c);
      gpu::BsdfTestConstants pc{};
      pc.wo = glm::vec4(wo, 0.0f);
      pc.base_color = glm::vec4(1.0f);
      pc.specular = glm::vec4(1.0f);
      pc.metallic = h.metallic;
      pc.roughness = h.roughness;
      pc.seed = 77;
      pc.mode = 0;
      pc.count = kN;
      pc.ior = h.ior;
      pc.transmission = h.transmission;
      pc.flags = h.flags;
      auto out = run_test_shader<gpu::BsdfTestConstants, gpu::BsdfTestRecord, glm::vec4>(ctx(), "test_bsdf", pc, kN, std::vector<glm::vec4>{});
      // eval/pdf at every sampled direction and its mirror images, which must be finite too.
      std::vector<glm::vec4> dirs;
      for (auto& r : out) dirs.push_back(glm::vec4(glm::normalize(glm::vec3(r.wi_pdf) + glm::vec3(1e-7f)), 0.0f));
      pc.mode = 1;
      auto ev = run_test_shader<gpu::BsdfTestConstants, gpu::BsdfTestRecord, glm::vec4>(ctx(), "test_bsdf", pc, kN, dirs);
      size_t invalid = 0, nonfinite = 0, delta = 0, transmitted = 0;
      double mean = 0.0;
      double eta = (h.flags & RFPT_BSDF_TEST_THIN) ? 1.0 : ((h.flags & RFPT_BSDF_TEST_BACK_FACE) ? 1.0 / h.ior : h.ior);
      if (std::fabs(eta - 1.0) < 1e-3) eta = 1.0;  // index-matched: straight through, no scaling
      for (uint32_t i = 0; i < kN; ++i) {
        const auto& r = out[i];
        bool finite = std::isfinite(r.wi_pdf.x) && std::isfinite(r.wi_pdf.y) && std::isfinite(r.wi_pdf.z) && std::isfinite(r.wi_pdf.w) &&
                      std::isfinite(r.weight_pdf.x) && std::isfinite(r.weight_pdf.y) && std::isfinite(r.weight_pdf.z) &&
                      std::isfinite(r.weight_pdf.w) && std::isfinite(r.f_eval.x) && std::isfinite(ev[i].f_eval.x) &&
                      std::isfinite(ev[i].wi_pdf.w);
        if (!finite) ++nonfinite;
        if (r.f_eval.w < 0.5f) { ++invalid; continue; }
        if (r.f_eval.w > 1.5f) ++delta;
        bool t = r.wi_pdf.z < 0.0f;
        transmitted += t;
        mean += r.weight_pdf.x * (t ? eta * eta : 1.0);
      }
      mean /= kN;
      double invalid_frac = double(invalid) / kN;
      bool smooth = h.roughness < 0.01f;
      std::printf("[ hard ] %-22s cos %-6g: invalid %.4f, delta %.3f, transmitted %.3f, mean weight %.5f, non-finite %zu\n", h.name, c,
                  invalid_frac, double(delta) / kN, double(transmitted) / kN, mean, nonfinite);
      EXPECT_EQ(nonfinite, 0u) << h.name << " cos " << c;
      bad_total += nonfinite;
      if (smooth) {
        EXPECT_EQ(invalid, 0u) << h.name << " cos " << c << ": a delta lobe loses no sample";
        EXPECT_NEAR(mean, 1.0, 1e-4) << h.name << " cos " << c << ": a smooth lossless interface keeps all energy";
      } else if (c >= 1e-2f) {
        EXPECT_LT(invalid_frac, 0.1) << h.name << " cos " << c;
      }
    }
  EXPECT_EQ(bad_total, 0u);
}
}  // namespace
}  // namespace rfpt::test
