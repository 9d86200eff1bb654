// FLIP port (see flip.h). Images are processed as planar float arrays. The arithmetic is float,
// as in the reference implementation, so that the port agrees with it to about 1e-6.
//
// LDR-FLIP per pixel:
//  1. colour pipeline: linear RGB -> YCxCz (opponent space, D65), each channel filtered with a
//     contrast-sensitivity Gaussian (the blue-yellow one a sum of two Gaussians, filtered as two
//     separable passes and added), back to linear RGB clamped to [0, 1], CIELab with the Hunt
//     adjustment (a, b scaled by 0.01 L), HyAB distance ^ 0.7, remapped to [0, 1] so that the
//     distance between green and blue is 1 and 0.4 of it maps to 0.95;
//  2. feature pipeline: the achromatic channel (as luminance in [0, 1]) filtered with the first and
//     second derivatives of a Gaussian (edges and points); the larger of the two differences,
//     times 1/sqrt(2), ^ 0.5;
//  3. FLIP = colour ^ (1 - feature).
#include "io/flip.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace rfpt {

namespace {

constexpr float kPi = 3.14159265358979f;

// Perceptual constants of the FLIP paper.
constexpr float kColourExponent = 0.7f;    // q_c
constexpr float kColourCutoff = 0.4f;      // p_c
constexpr float kColourCutoffMap = 0.95f;  // p_t
constexpr float kFeatureWidth = 0.082f;    // w, degrees
constexpr float kFeatureExponent = 0.5f;   // q_f

// Contrast sensitivity functions: per channel (Y, Cx, Cz) a1 * sqrt(pi / b1) exp(-pi^2 x^2 / b1)
// plus the same with a2, b2 (non-zero only for Cz).
constexpr float kA1[3] = {1.0f, 1.0f, 34.1f};
constexpr float kB1[3] = {0.0047f, 0.0053f, 0.04f};
constexpr float kA2[3] = {0.0f, 0.0f, 13.5f};
constexpr float kB2[3] = {1.0e-5f, 1.0e-5f, 0.025f};

// The D65 white point in XYZ, and its inverse.
constexpr float kWhite[3] = {0.950428545f, 1.0f, 1.088900371f};
constexpr float kInvWhite[3] = {1.052156925f, 1.0f, 0.918357670f};

// ACES filmic fit (Narkowicz) with the 0.6 pre-exposure folded in: (c0 x^2 + c1 x + c2) / (c3 x^2 + c4 x + c5).
constexpr float kAces[6] = {0.6f * 0.6f * 2.51f, 0.6f * 0.03f, 0.0f, 0.6f * 0.6f * 2.43f, 0.6f * 0.59f, 0.14f};

struct V3 {
  float x, y, z;
};

V3 linear_rgb_to_xyz(V3 c) {
  return {(10135552.0f / 24577794.0f) * c.x + (8788810.0f / 24577794.0f) * c.y + (4435075.0f / 24577794.0f) * c.z,
          (2613072.0f / 12288897.0f) * c.x + (8788810.0f / 12288897.0f) * c.y + (887015.0f / 12288897.0f) * c.z,
          (1425312.0f / 73733382.0f) * c.x + (8788810.0f / 73733382.0f) * c.y + (70074185.0f / 73733382.0f) * c.z};
}

V3 xyz_to_linear_rgb(V3 c) {
  return {3.241003275f * c.x - 1.537398934f * c.y - 0.498615861f * c.z,
          -0.969224334f * c.x + 1.875930071f * c.y + 0.041554224f * c.z,
          0.055639423f * c.x - 0.204011202f * c.y + 1.057148933f * c.z};
}

V3 xyz_to_ycxcz(V3 c) {
  float x = c.x * kInvWhite[0], y = c.y * kInvWhite[1], z = c.z * kInvWhite[2];
  return {116.0f * y - 16.0f, 500.0f * (x - y), 200.0f * (y - z)};
}

V3 ycxcz_to_xyz(V3 c) {
  float y = (c.x + 16.0f) / 116.0f;
  float x = y + c.y / 500.0f;
  float z = y - c.z / 200.0f;
  return {x * kWhite[0], y * kWhite[1], z * kWhite[2]};
}

float lab_f(float t) {
  const float d = 6.0f / 29.0f;
  return t > d * d * d ? std::pow(t, 1.0f / 3.0f) : t / (3.0f * d * d) + 4.0f / 29.0f;
}

V3 xyz_to_lab(V3 c) {
  float fx = lab_f(c.x * kInvWhite[0]), fy = lab_f(c.y * kInvWhite[1]), fz = lab_f(c.z * kInvWhite[2]);
  return {116.0f * fy - 16.0f, 500.0f * (fx - fy), 200.0f * (fy - fz)};
}

V3 hunt(V3 lab) { return {lab.x, 0.01f * lab.x * lab.y, 0.01f * lab.x * lab.z}; }

float hyab(V3 a, V3 b) {
  float da = a.y - b.y, db = a.z - b.z;
  return std::fabs(a.x - b.x) + std::sqrt(da * da + db * db);
}

float clamp01(float v) { return std::min(std::max(v, 0.0f), 1.0f); }

// The largest colour distance: HyAB of Hunt-adjusted green and blue, ^ q_c.
float max_colour_distance() {
  V3 g = hunt(xyz_to_lab(linear_rgb_to_xyz({0.0f, 1.0f, 0.0f})));
  V3 b = hunt(xyz_to_lab(linear_rgb_to_xyz({0.0f, 0.0f, 1.0f})));
  return std::pow(hyab(g, b), kColourExponent);
}

float csf(float x2, float a, float b) { return a * std::sqrt(kPi / b) * std::exp(-kPi * kPi * x2 / b); }
// The square root of the amplitude, so that the outer product of two 1D filters is the 2D term.
float csf_sqrt(float x2, float a, float b) { return std::sqrt(a * std::sqrt(kPi / b)) * std::exp(-kPi * kPi * x2 / b); }

int spatial_radius(float ppd) {
  float bmax = 0.0f;
  for (int c = 0; c < 3; ++c) bmax = std::max({bmax, kB1[c], kB2[c]});
  return int(std::ceil(3.0f * std::sqrt(bmax / (2.0f * kPi * kPi)) * ppd));
}

// Separable 1D filter: out[x] = sum_k w[k] in[clamp(x + k - r)], along rows (dx = 1) or columns.
void filter_rows(const std::vector<float>& in, std::vector<float>& out, const std::vector<float>& w, int width, int height) {
  int r = int(w.size()) / 2;
  out.assign(in.size(), 0.0f);
  for (int y = 0; y < height; ++y) {
    const float* row = in.data() + size_t(y) * width;
    float* o = out.data() + size_t(y) * width;
    for (int x = 0; x < width; ++x) {
      float s = 0.0f;
      for (int k = -r; k <= r; ++k) s += w[k + r] * row[std::min(std::max(x + k, 0), width - 1)];
      o[x] = s;
    }
  }
}

void filter_cols(const std::vector<float>& in, std::vector<float>& out, const std::vector<float>& w, int width, int height) {
  int r = int(w.size()) / 2;
  out.assign(in.size(), 0.0f);
  for (int y = 0; y < height; ++y) {
    float* o = out.data() + size_t(y) * width;
    for (int k = -r; k <= r; ++k) {
      const float* row = in.data() + size_t(std::min(std::max(y + k, 0), height - 1)) * width;
      float wk = w[k + r];
      for (int x = 0; x < width; ++x) o[x] += wk * row[x];
    }
  }
}

struct Filters {
  std::vector<float> y, cx, cz1, cz2;  // contrast sensitivity, normalized
  std::vector<float> g, dg, ddg;       // feature detection: Gaussian and its derivatives
};

Filters make_filters(float ppd) {
  Filters f;
  int r = spatial_radius(ppd);
  int n = 2 * r + 1;
  f.y.resize(n);
  f.cx.resize(n);
  f.cz1.resize(n);
  f.cz2.resize(n);
  float sy = 0.0f, scx = 0.0f, scz1 = 0.0f, scz2 = 0.0f;
  for (int i = 0; i < n; ++i) {
    float x = float(i - r) / ppd;  // degrees
    float x2 = x * x;
    f.y[i] = csf(x2, kA1[0], kB1[0]);
    f.cx[i] = csf(x2, kA1[1], kB1[1]);
    f.cz1[i] = csf_sqrt(x2, kA1[2], kB1[2]);
    f.cz2[i] = csf_sqrt(x2, kA2[2], kB2[2]);
    sy += f.y[i];
    scx += f.cx[i];
    scz1 += f.cz1[i];
    scz2 += f.cz2[i];
  }
  // The 2D blue-yellow filter is cz1 x cz1 + cz2 x cz2; both scaled so that it sums to 1.
  float ncz = 1.0f / std::sqrt(scz1 * scz1 + scz2 * scz2);
  for (int i = 0; i < n; ++i) {
    f.y[i] *= 1.0f / sy;
    f.cx[i] *= 1.0f / scx;
    f.cz1[i] *= ncz;
    f.cz2[i] *= ncz;
  }

  float sd = 0.5f * kFeatureWidth * ppd;  // pixels
  int fr = int(std::ceil(3.0f * sd));
  int fn = 2 * fr + 1;
  f.g.resize(fn);
  f.dg.resize(fn);
  f.ddg.resize(fn);
  float gs = 0.0f, dpos = 0.0f, dneg = 0.0f, ddpos = 0.0f, ddneg = 0.0f;
  for (int i = 0; i < fn; ++i) {
    float x = float(i - fr);
    float g = std::exp(-(x * x) / (2.0f * sd * sd));
    float dg = -x * g;
    float ddg = (x * x / (sd * sd) - 1.0f) * g;
    f.g[i] = g;
    f.dg[i] = dg;
    f.ddg[i] = ddg;
    gs += g;
    (dg > 0.0f ? dpos : dneg) += std::fabs(dg);
    (ddg > 0.0f ? ddpos : ddneg) += std::fabs(ddg);
  }
  // Gaussian sums to 1; positive and negative lobes of the derivatives to +1 and -1.
  for (int i = 0; i < fn; ++i) {
    f.g[i] /= gs;
    f.dg[i] /= f.dg[i] > 0.0f ? dpos : dneg;
    f.ddg[i] /= f.ddg[i] > 0.0f ? ddpos : ddneg;
  }
  return f;
}

struct Planar {
  std::vector<float> c[3];
};

// Interleaved linear RGB (clamped to [0, 1]) to planar YCxCz.
Planar to_ycxcz(const float* rgb, size_t n) {
  Planar p;
  for (auto& c : p.c) c.resize(n);
  for (size_t i = 0; i < n; ++i) {
    V3 v = xyz_to_ycxcz(linear_rgb_to_xyz({clamp01(rgb[3 * i]), clamp01(rgb[3 * i + 1]), clamp01(rgb[3 * i + 2])}));
    p.c[0][i] = v.x;
    p.c[1][i] = v.y;
    p.c[2][i] = v.z;
  }
  return p;
}

// Contrast-sensitivity filtering of one image, returned as Hunt-adjusted CIELab per pixel.
std::vector<V3> filtered_lab(const Planar& p, const Filters& f, int width, int height) {
  size_t n = size_t(width) * height;
  std::vector<float> tmp, y, cx, cz1, cz2;
  filter_rows(p.c[0], tmp, f.y, width, height);
  filter_cols(tmp, y, f.y, width, height);
  filter_rows(p.c[1], tmp, f.cx, width, height);
  filter_cols(tmp, cx, f.cx, width, height);
  filter_rows(p.c[2], tmp, f.cz1, width, height);
  filter_cols(tmp, cz1, f.cz1, width, height);
  filter_rows(p.c[2], tmp, f.cz2, width, height);
  filter_cols(tmp, cz2, f.cz2, width, height);
  std::vector<V3> lab(n);
  for (size_t i = 0; i < n; ++i) {
    V3 rgb = xyz_to_linear_rgb(ycxcz_to_xyz({y[i], cx[i], cz1[i] + cz2[i]}));
    rgb = {clamp01(rgb.x), clamp01(rgb.y), clamp01(rgb.z)};
    lab[i] = hunt(xyz_to_lab(linear_rgb_to_xyz(rgb)));
  }
  return lab;
}

// Edge and point responses of the achromatic channel.
void features(const Planar& p, const Filters& f, int width, int height, std::vector<float>* edge, std::vector<float>* point) {
  size_t n = size_t(width) * height;
  std::vector<float> lum(n);
  for (size_t i = 0; i < n; ++i) lum[i] = (p.c[0][i] + 16.0f) / 116.0f;  // back to Y / Y_white in [0, 1]
  std::vector<float> hd, hdd, hg, dx, ddx, dy, ddy;
  filter_rows(lum, hd, f.dg, width, height);
  filter_rows(lum, hdd, f.ddg, width, height);
  filter_rows(lum, hg, f.g, width, height);
  filter_cols(hd, dx, f.g, width, height);
  filter_cols(hdd, ddx, f.g, width, height);
  filter_cols(hg, dy, f.dg, width, height);
  filter_cols(hg, ddy, f.ddg, width, height);
  edge->resize(n);
  point->resize(n);
  for (size_t i = 0; i < n; ++i) {
    (*edge)[i] = std::sqrt(dx[i] * dx[i] + dy[i] * dy[i]);
    (*point)[i] = std::sqrt(ddx[i] * ddx[i] + ddy[i] * ddy[i]);
  }
}

std::vector<float> ldr_flip_map(const float* reference, const float* test, int width, int height, float ppd) {
  size_t n = size_t(width) * height;
  Filters f = make_filters(ppd);
  Planar pr = to_ycxcz(reference, n), pt = to_ycxcz(test, n);

  const float cmax = max_colour_distance();
  const float pccmax = kColourCutoff * cmax;
  std::vector<V3> lr = filtered_lab(pr, f, width, height), lt = filtered_lab(pt, f, width, height);
  std::vector<float> er, pr_, et, pt_;
  features(pr, f, width, height, &er, &pr_);
  features(pt, f, width, height, &et, &pt_);

  std::vector<float> out(n);
  const float inv_sqrt2 = 1.0f / std::sqrt(2.0f);
  for (size_t i = 0; i < n; ++i) {
    float dc = std::pow(hyab(lr[i], lt[i]), kColourExponent);
    dc = dc < pccmax ? dc * (kColourCutoffMap / pccmax)
                     : kColourCutoffMap + ((dc - pccmax) / (cmax - pccmax)) * (1.0f - kColourCutoffMap);
    float df = std::pow(inv_sqrt2 * std::max(std::fabs(er[i] - et[i]), std::fabs(pr_[i] - pt_[i])), kFeatureExponent);
    out[i] = std::pow(dc, 1.0f - df);
  }
  return out;
}

float luminance(const float* rgb) { return 0.2126f * rgb[0] + 0.7152f * rgb[1] + 0.0722f * rgb[2]; }

// Exposure range of HDR-FLIP: from the exposure at which the brightest pixel tone-maps to 0.85 to
// the one at which the median pixel does. Returns false when the image is all black.
bool exposure_range(const float* rgb, size_t n, float* start, float* stop) {
  // Solve tonemap(x) = 0.85 for x: (c0 - t c3) x^2 + (c1 - t c4) x + (c2 - t c5) = 0.
  const float t = 0.85f;
  float a = kAces[0] - t * kAces[3], b = kAces[1] - t * kAces[4], c = kAces[2] - t * kAces[5];
  float x_max;
  if (a == 0.0f) {
    x_max = -c / b;
  } else {
    float d1 = -0.5f * (b / a);
    x_max = d1 + std::sqrt(d1 * d1 - c / a);
  }
  std::vector<float> lum(n);
  float y_max = 0.0f;
  for (size_t i = 0; i < n; ++i) {
    lum[i] = luminance(rgb + 3 * i);
    y_max = std::max(y_max, lum[i]);
  }
  if (!(y_max > 0.0f)) return false;
  size_t mid = n / 2;
  std::nth_element(lum.begin(), lum.begin() + mid, lum.end());
  float y_median = lum[mid];
  if (!(y_median > 0.0f)) {
    // More than half black: the median of the non-black pixels instead.
    std::vector<float> lit;
    for (float v : lum)
      if (v > 0.0f) lit.push_back(v);
    size_t m = lit.size() / 2;
    std::nth_element(lit.begin(), lit.begin() + m, lit.end());
    y_median = lit[m];
  }
  *start = std::log2(x_max / y_max);
  *stop = std::log2(x_max / y_median);
  return true;
}

void exposed_tonemapped(const float* in, size_t n, float exposure, std::vector<float>* out) {
  const float m = std::pow(2.0f, exposure);
  out->resize(3 * n);
  for (size_t i = 0; i < 3 * n; ++i) {
    float x = in[i] * m;
    float v = (x * x * kAces[0] + x * kAces[1] + kAces[2]) / (x * x * kAces[3] + x * kAces[4] + kAces[5]);
    (*out)[i] = clamp01(v);
  }
}

double mean_of(const std::vector<float>& v) {
  double s = 0.0;
  for (float x : v) s += x;
  return v.empty() ? 0.0 : s / double(v.size());
}

}  // namespace

FlipOptions::FlipOptions()
    : start_exposure(std::numeric_limits<float>::quiet_NaN()), stop_exposure(std::numeric_limits<float>::quiet_NaN()) {}

float flip_default_ppd() { return 0.7f * (3840.0f / 0.7f) * (kPi / 180.0f); }

FlipResult ldr_flip(const float* reference, const float* test, int width, int height, float ppd) {
  FlipResult r;
  if (width <= 0 || height <= 0) return r;
  r.error_map = ldr_flip_map(reference, test, width, height, ppd > 0.0f ? ppd : flip_default_ppd());
  r.mean = mean_of(r.error_map);
  return r;
}

FlipResult hdr_flip(const float* reference, const float* test, int width, int height, const FlipOptions& options) {
  FlipResult r;
  if (width <= 0 || height <= 0) return r;
  size_t n = size_t(width) * height;
  float ppd = options.ppd > 0.0f ? options.ppd : flip_default_ppd();
  float start = 0.0f, stop = 0.0f;
  if (std::isnan(options.start_exposure) || std::isnan(options.stop_exposure)) {
    if (!exposure_range(reference, n, &start, &stop) && !exposure_range(test, n, &start, &stop)) {
      r.error_map.assign(n, 0.0f);  // both all black: identical
      return r;
    }
  }
  if (!std::isnan(options.start_exposure)) start = options.start_exposure;
  if (!std::isnan(options.stop_exposure)) stop = options.stop_exposure;
  if (stop < start) std::swap(start, stop);
  int count = options.num_exposures > 0 ? options.num_exposures : int(std::max(2.0f, std::ceil(stop - start)));
  count = std::max(count, 1);
  float step = count > 1 ? (stop - start) / float(count - 1) : 0.0f;

  r.error_map.assign(n, 0.0f);
  std::vector<float> tr, tt;
  for (int i = 0; i < count; ++i) {
    float e = start + float(i) * step;
    exposed_tonemapped(reference, n, e, &tr);
    exposed_tonemapped(test, n, e, &tt);
    std::vector<float> m = ldr_flip_map(tr.data(), tt.data(), width, height, ppd);
    for (size_t k = 0; k < n; ++k) r.error_map[k] = std::max(r.error_map[k], m[k]);
  }
  r.mean = mean_of(r.error_map);
  r.start_exposure = start;
  r.stop_exposure = stop;
  r.num_exposures = count;
  return r;
}

}  // namespace rfpt
