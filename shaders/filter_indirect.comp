#version 460
// Radiance filtering (Schwenk & Drevensek 2013): shade each pixel by applying ITS OWN BSDF to the
// radiance samples of neighbouring pixels, weighted by a Gaussian of the world-space distance.
// Only indirect light is filtered (unless --rf-direct: then the primary hit's NEE sample and its
// MIS partner are shared too); emission and caustics stay per pixel. The kernel adapts to
// the variance the user's threshold allows and shrinks as frames accumulate (SPPM-style bound);
// below one pixel footprint it gathers only the pixel's own sample, i.e. plain path tracing.
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_samplerless_texture_functions : require

#include "shared.h"
#include "common/bsdf.glsl"
#include "common/accumulate.glsl"
#include "common/camera.glsl"

layout(local_size_x = RFPT_WORKGROUP_X, local_size_y = RFPT_WORKGROUP_Y) in;
layout(push_constant) uniform Push { FilterConstants pc; };
// The read-only inputs are uniform texel buffers, not storage buffers: on lavapipe a texel fetch
// costs about half of a storage-buffer load of the same 16 bytes (those are gathered word by word,
// bounds-checked).
layout(binding = RFPT_FILTER_BINDING_GBUFFER) uniform textureBuffer gbuffer_geometry;           // GBufferGeometry = 3 texels
layout(binding = RFPT_FILTER_BINDING_GBUFFER_MATERIAL) uniform textureBuffer gbuffer_material;  // GBufferMaterial = 3 texels
layout(binding = RFPT_FILTER_BINDING_SAMPLES) uniform textureBuffer samples;   // RadianceSample = 2 texels
layout(binding = RFPT_FILTER_BINDING_DIRECT) uniform textureBuffer direct;     // vec4
layout(binding = RFPT_FILTER_BINDING_STATS) uniform textureBuffer stats;       // PixelStats, written by the trace pass
layout(std430, binding = RFPT_FILTER_BINDING_ACCUM) buffer AccumBuffer { AccumPixel accum[]; };
layout(std430, binding = RFPT_FILTER_BINDING_COUNTERS) buffer CounterBuffer { Counters counters; };
layout(std430, binding = RFPT_FILTER_BINDING_AOV) writeonly buffer AovBuffer { FilterAov aov[]; };
layout(binding = RFPT_FILTER_BINDING_GATHER) uniform utextureBuffer records;  // GatherRecord = 2 texels
// Under camera motion (RFPT_RF_FLAG_TEMPORAL): the records of earlier frames, one image's worth per
// ring slot, and the cameras they were traced with.
layout(binding = RFPT_FILTER_BINDING_RECORD_HISTORY) uniform utextureBuffer history_records;
layout(std430, binding = RFPT_FILTER_BINDING_TEMPORAL) readonly buffer TemporalBuffer { TemporalConstants tc; };
// --rf-direct (RFPT_RF_FLAG_DIRECT): the NEE records, in the same grid as `records`, and their ring.
layout(binding = RFPT_FILTER_BINDING_DIRECT_GATHER) uniform utextureBuffer direct_records;     // DirectRecord = 1 texel
layout(binding = RFPT_FILTER_BINDING_DIRECT_HISTORY) uniform utextureBuffer direct_history;

layout(constant_id = RFPT_SPEC_FEATURES) const uint RFPT_FILTER_SPEC = 0u;
bool direct_compiled() { return (RFPT_FILTER_SPEC & RFPT_FILTER_SPEC_DIRECT) != 0u; }

const int MIS_MAX_TAPS = 64;  // MIS costs taps^2 pdf evaluations
const float PLANE_EPS = 0.1;  // thin walls: |n . (x_j - x)| must stay below this fraction of the radius
const float NORMAL_COS = 0.9; // ~25 degrees, as ReSTIR GI
const float BIAS_Z = 3.0;     // kernel bias test threshold, in standard errors

// Below this many filtered frames (this one included) a pixel's moments are pooled over its 3x3
// neighbourhood. A sample variance of n frames is itself uncertain by about sqrt(2 / (n - 1)) of
// its value: 0.82 at 4 frames, 0.37 at 16, which the pool of 9 pixels' frames brings to 0.24 and
// 0.12. Pooling has a cost too: across an edge or a shadow boundary the pool mixes another
// surface's light in, and the spread of the pixels' means counts as variance. The tiled-render
// tests render rf at 4 spp (pooled) and 17 (not pooled, and past BIAS_TEST_MIN_FRAMES).
const float MOMENT_POOL_FRAMES = 16.0;
// The bias test runs once the accumulator holds this many frames. Its standard error comes from
// the pixel's own n frames, so z is about Student-t distributed with n - 1 degrees of freedom: an
// unbiased kernel exceeds BIAS_Z with probability 0.058 at 4 frames, 0.009 at 16 (0.0027 in the
// limit), and each false alarm shrinks a kernel that needed no shrinking. Another quantity than
// MOMENT_POOL_FRAMES (accumulated frames, before this one), of the same value.
const float BIAS_TEST_MIN_FRAMES = 16.0;

// A record that weighs less in both kernels is rejected, so that a negligible contribution neither
// counts as gathered nor takes an MIS slot (and its pdf evaluations). Within the pixel reach this
// happens where a neighbouring pixel's point lies far away (a surface seen at a grazing angle).
const float MIN_TAP_WEIGHT = 1e-3;
// The taps reach this many standard deviations of the wider kernel. Cut where its weight has fallen
// to exp(-2) = 0.14, the Gaussian still holds about three quarters of the effective sample count
// (4 pi sigma^2 / A) that sigma_for_samples assumes.
const float SUPPORT_SIGMAS = 2.0;
const float LOG2_E = 1.4426950408889634;  // exp(x) = exp2(x LOG2_E)
const float NORMAL10_SCALE = 511.0;       // normal_unpack10 (gather_record.h) returns n scaled by this
// The surface tests off (RFPT_RF_FLAG_NO_SURFACE_TESTS): bounds no distance or cosine reaches.
const float NO_LIMIT = 1e30;
// Reprojected frame counts are fractional sums: equal to within this fraction, well above their
// float rounding, and below one frame in any count under 10^4.
const float COUNT_MATCH_TOLERANCE = 1e-4;
// Floors against a division by zero. A black pixel's relative error is undefined: its mean counts
// as this dark (with no variance it still needs just one sample). A degenerate hit's footprint has
// no area. A pixel whose every frame was the same has no variance, and inversesqrt(0) is inf.
const float MEAN_FLOOR = 1e-6;
const float AREA_FLOOR = 1e-30;
const float VAR_MEAN_FLOOR = 1e-20;

GBufferTexel gbuffer_texel(uint i) {
  GBufferTexel g;
  int t = 3 * int(i);
  g.position = texelFetch(gbuffer_geometry, t);
  g.normal = texelFetch(gbuffer_geometry, t + 1);
  g.shading = texelFetch(gbuffer_geometry, t + 2);
  g.base_color = texelFetch(gbuffer_material, t);
  g.specular = texelFetch(gbuffer_material, t + 1);
  g.wo = texelFetch(gbuffer_material, t + 2);
  return g;
}
RadianceSample radiance_sample(uint i) {
  RadianceSample r;
  r.direction_pdf = texelFetch(samples, 2 * int(i));
  r.radiance = texelFetch(samples, 2 * int(i) + 1);
  return r;
}
vec4 moments_of(uint i) { return texelFetch(stats, 2 * int(i)); }
vec4 direct_moments_of(uint i) { return texelFetch(stats, 2 * int(i) + 1); }

struct Shading {
  BsdfParams bsdf;
  vec3 t, b, n;  // shading frame
  vec3 wo_l;
};

Shading shading_of(GBufferTexel g) {
  Shading s;
  s.bsdf = make_bsdf_packed(g.base_color.rgb, g.normal.w, g.shading.w, g.specular.rgb, g.base_color.w, g.wo.w);
  s.n = g.shading.xyz;
  make_basis(s.n, s.t, s.b);
  vec3 wo = g.wo.xyz;
  s.wo_l = vec3(dot(wo, s.t), dot(wo, s.b), dot(wo, s.n));
  return s;
}
vec3 to_local(Shading s, vec3 w) { return vec3(dot(w, s.t), dot(w, s.b), dot(w, s.n)); }

// f * cos / p_j * L_j for this pixel's BSDF and a (possibly foreign) radiance sample.
// A passthrough pixel's own sample comes already weighted (pdf -1).
vec3 reuse_copy(Shading s, RadianceSample rs) {
  float pdf = rs.direction_pdf.w;
  if (pdf < 0.0) return rs.radiance.rgb;
  if (!(pdf > 0.0)) return vec3(0.0);
  return bsdf_eval(s.bsdf, s.wo_l, to_local(s, rs.direction_pdf.xyz)) * rs.radiance.rgb / pdf;
}

// What a tap needs of the pixel that gathers.
struct TapContext {
  vec3 x, ng;          // shading point and geometric normal
  float gauss2;        // exp(-d^2 / 2 sigma^2) = exp2(d^2 gauss2)
  float gauss2_direct; // the direct light's kernel (--rf-direct), 0 when it gathers nothing
  bool filter_direct;
  float plane_limit;   // |ng . (x_j - x)| bound (thin walls), huge without the surface tests
  float normal_limit;  // NORMAL10_SCALE cos bound of the normal test, -huge without the surface tests
  float half_row;      // this row's reach in pixels (row_reach)
  bool both_sides;     // a transmissive receiver: light from below its surface reaches it too
};
struct Tap {
  bool ok;   // this record counts
  float w;   // Gaussian weight
  float wd;  // the direct light's Gaussian weight (--rf-direct)
  vec3 wj;   // incident direction w_j, unnormalised (length in [1/sqrt(3), 1])
  float inv_len;  // 1 / |wj|
  vec3 lp;   // L_j / p_j
};

// One neighbour's record at gather index ri, (dx, dy) != (0, 0) pixels away: two 16-byte texel
// fetches.
// The tests are plain bools combined without short circuits: on a SIMD device each && would
// otherwise become a branch on the lanes' mask. Directions below this pixel's geometric
// hemisphere cannot light it; the plane and normal tests keep the kernel on this pixel's surface.
Tap make_tap(TapContext c, uvec4 pn, uvec4 td, int dx) {
  vec3 d = uintBitsToFloat(pn.xyz) - c.x;
  Tap t;
  float d2 = dot(d, d);
  t.w = exp2(d2 * c.gauss2);
  t.wd = 0.0;
  if (direct_compiled() && c.filter_direct) t.wd = c.gauss2_direct < 0.0 ? exp2(d2 * c.gauss2_direct) : 0.0;
  // The octahedral direction unnormalised: the hemisphere test needs only its sign, a Lambertian
  // cosine one product.
  vec3 wj_raw = oct_unpack_unnormalized(td.w);
  t.wj = wj_raw;
  t.inv_len = inversesqrt(dot(wj_raw, wj_raw));
  t.lp = uintBitsToFloat(td.xyz);
  bool in_reach = float(abs(dx)) <= c.half_row;
  bool real = pn.w != RFPT_GATHER_NONE;
  bool above = dot(wj_raw, c.ng) > 0.0 || c.both_sides;
  bool weighty = (direct_compiled() ? max(t.w, t.wd) : t.w) >= MIN_TAP_WEIGHT;
  bool on_plane = abs(dot(c.ng, d)) <= c.plane_limit;
  bool aligned = dot(c.ng, normal_unpack10(pn.w)) >= c.normal_limit;
  t.ok = all(bvec3(in_reach, real, all(bvec4(weighty, above, on_plane, aligned))));
  return t;
}
Tap read_tap(TapContext c, int ri, int dx, int dy) {
  return make_tap(c, texelFetch(records, 2 * ri), texelFetch(records, 2 * ri + 1), dx);
}
// A record of an earlier frame: the same tests, so a record that landed on another surface (the
// camera moved, the view changed) is rejected as a neighbour's would be.
Tap read_history_tap(TapContext c, int ri, int dx) {
  return make_tap(c, texelFetch(history_records, 2 * ri), texelFetch(history_records, 2 * ri + 1), dx);
}

// The taps of row dy within a squared pixel distance r2: |dx| <= row_half_width(r2, dy) for the
// loop bound all pixels share, |dx| <= row_reach(reach2, dy) for this pixel (negative beyond it).
int row_half_width(int r2, int dy) { return int(sqrt(float(r2 - dy * dy)) + RFPT_RF_ROUNDING_GUARD); }
float row_reach(float reach2, int dy) {
  float dy2 = float(dy * dy);
  return reach2 >= dy2 ? sqrt(reach2 - dy2) : -1.0;
}

// Ring slot j's weight (0: nothing to read there) and the gather index, in the history buffer, of
// the record at the pixel where that slot's camera saw x.
float history_slot(int j, vec3 x, out int base) {
  base = 0;
  float w = tc.records[j].forward.w;
  vec2 p;
  if (!(w > 0.0) || !project_point(tc.records[j], x, uvec2(pc.width, pc.height), p)) return 0.0;
  uvec2 hp = uvec2(p);
  base = j * int(tc.record_stride) + int(gather_index(hp.x, hp.y, pc.width));
  return w;
}

uint kind_of(GBufferTexel g) { return uint(g.specular.w + 0.5); }

// A neighbour's NEE record (--rf-direct), for this pixel's BSDF: f cos * L/p. A light direction
// below this pixel's geometric surface lights it not at all, which is a zero, not a rejection:
// the record's tap weight still counts, as the light that NEE finds there is none for this pixel.
struct DirectTap {
  vec3 w;       // direction, unnormalised as Tap::wj
  float inv_len;
  vec3 lp;      // 0 where the direction lies below this pixel's geometric surface
  bool is_shared;  // the neighbour shares its direct light (not RFPT_DIRECT_NONE)
};
DirectTap direct_tap(vec3 ng, uvec4 dr) {
  DirectTap d;
  d.w = oct_unpack_unnormalized(dr.w);
  d.inv_len = inversesqrt(dot(d.w, d.w));
  d.is_shared = dr.x != RFPT_DIRECT_NONE;
  // A select, not a product with 0: a rejected record's L/p may be huge.
  d.lp = d.is_shared && dot(d.w, ng) > 0.0 ? uintBitsToFloat(dr.xyz) : vec3(0.0);
  return d;
}
vec3 shade_direct(Shading s, DirectTap d) { return bsdf_eval(s.bsdf, s.wo_l, to_local(s, d.w * d.inv_len)) * d.lp; }
uvec4 direct_record(int ri) { return texelFetch(direct_records, ri); }
uvec4 direct_history_record(int ri) { return texelFetch(direct_history, ri); }

// Frames this pixel's estimate holds, this one included: after camera motion each pixel's own
// (reprojected) count, so a disoccluded pixel filters as on the first frame.
float frames_held(AccumPixel acc, bool temporal) { return temporal ? acc.sum.w + 1.0 : float(pc.frame + 1u); }

// The pixel's own NEE sample (--rf-direct) for its own BSDF, and whether its direct light takes
// part in the filter at all.
struct OwnDirect {
  vec3 light;        // 0 unless the trace pass shared it (a passthrough pixel kept it per pixel)
  // Its direct moments count whenever --rf-direct is on: a pixel whose roughness varies within it
  // shares in some frames and not in others, and the bias test needs all of its direct light.
  bool moments;
  bool gathers;      // shared this frame: a smooth pixel's direct light stayed per pixel, and it gathers none either
};
OwnDirect own_direct(ivec2 pix, GBufferTexel g, Shading s, uint kind, bool filter_direct) {
  OwnDirect od;
  od.light = vec3(0.0);
  od.moments = filter_direct && kind == RFPT_GBUFFER_FILTER;
  od.gathers = od.moments;
  if (od.gathers) {
    DirectTap d = direct_tap(g.normal.xyz, direct_record(int(gather_index(uint(pix.x), uint(pix.y), pc.width))));
    od.gathers = d.is_shared;
    od.light = shade_direct(s, d);
  }
  return od;
}

PixelStats pixel_stats(uint index, bool direct_moments) {
  PixelStats st;
  st.moments = moments_of(index);
  st.direct_moments = direct_moments ? direct_moments_of(index) : vec4(0.0);
  return st;
}

// Spatially stabilised moments while few frames exist: pool the 3x3 neighbourhood. Only filtered
// hits have moments (the trace pass keeps them so), hence no test of the neighbours' kind.
void pool_moments(ivec2 pix, bool direct_moments, inout vec4 m, inout vec4 md) {
  if (m.w < MOMENT_POOL_FRAMES) {
    m = md = vec4(0.0);
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        ivec2 q = clamp(pix + ivec2(dx, dy), ivec2(0), ivec2(pc.width - 1u, pc.height - 1u));
        m += moments_of(uint(q.y) * pc.width + uint(q.x));
        if (direct_moments) md += direct_moments_of(uint(q.y) * pc.width + uint(q.x));
      }
  }
}

float sample_variance(float sum, float sum_sq, float n) {
  float mean = sum / n;
  return max(sum_sq / n - mean * mean, 0.0) * (n > 1.0 ? n / (n - 1.0) : 1.0);
}
// Samples needed so that the accumulated pixel reaches relative standard error tau:
// Var/(k t) <= tau^2 mu^2  =>  k >= Var / (tau^2 mu^2 t).
float samples_needed(float variance, float mean_total, float t) {
  return max(1.0, variance / (pc.threshold * pc.threshold * mean_total * mean_total * t));
}
// A Gaussian of std sigma over one sample per footprint gathers about 4 pi sigma^2 / A samples.
float sigma_for_samples(float k, float area) { return sqrt(k * area / (4.0 * PI)); }

// The Gaussian kernels of the indirect light and (--rf-direct) of the direct light, world units.
struct Kernel {
  float sigma;
  float sigma_direct;  // 0 when the direct light is not filtered
  float footprint;     // the side of the pixel footprint
};

// The kernels the variance allows, from the (pooled) moments m and md. The direct light gets a
// kernel of its own from its own variance: where NEE is noise-free (a point light's lit or
// shadowed floor) it gathers nothing and its shadows stay as sharp as path tracing's.
Kernel adaptive_kernel(GBufferTexel g, vec4 m, vec4 md, float t, bool filter_direct, out float variance) {
  float n = max(m.w, 1.0);
  variance = sample_variance(m.x, m.y, n);
  // The frames whose direct light was shared (a rough surface): md.w <= m.w where roughness
  // textures vary within the pixel.
  float nd = max(md.w, 1.0);
  float variance_direct = sample_variance(md.x, md.y, nd);
  float mean_total = max(m.x / n + md.x / n + m.z / n, MEAN_FLOOR);
  float k = samples_needed(variance, mean_total, t);
  float k_direct = samples_needed(variance_direct, mean_total, t);
  float area = max(g.position.w, AREA_FLOOR);
  Kernel kr;
  kr.footprint = sqrt(area);
  kr.sigma = sigma_for_samples(k, area);
  kr.sigma_direct = filter_direct ? sigma_for_samples(k_direct, area) : 0.0;
  // SPPM-style monotone bound: sigma_t^2 <= sigma_0^2 t^(alpha - 1) keeps it shrinking. At t = 1
  // its support spans the window.
  float sigma0 = (1.0 / SUPPORT_SIGMAS) * pc.max_window * kr.footprint;
  float sigma_bound = sigma0 * pow(t, 0.5 * (pc.alpha - 1.0));
  kr.sigma = min(kr.sigma, sigma_bound);
  kr.sigma_direct = min(kr.sigma_direct, sigma_bound);
  return kr;
}

// Bias test: where the accumulated filtered indirect light has drifted from the pixel's own
// unfiltered mean by more than BIAS_Z standard errors of that mean, the kernel averages light this
// pixel does not get (contact shadows, occluders closer than the kernel): shrink it in proportion.
// Only pixels whose every frame was a filtered hit have comparable sums (the moments already hold
// this frame, the accumulator does not yet). With --rf-direct the filtered part holds the direct
// light too (its variance added as if independent of the indirect light's), and a drift shrinks
// both kernels.
void shrink_biased_kernel(inout Kernel kr, PixelStats st, AccumPixel acc) {
  float nf = st.moments.w, na = acc.sum.w;
  if ((pc.flags & RFPT_RF_FLAG_NO_BIAS_TEST) == 0u && na >= BIAS_TEST_MIN_FRAMES && abs(na + 1.0 - nf) <= COUNT_MATCH_TOLERANCE * nf) {
    float unfiltered_y = st.moments.x / nf, unfiltered_d = st.direct_moments.x / nf;
    float var_mean = (max(st.moments.y / nf - unfiltered_y * unfiltered_y, 0.0) +
                      max(st.direct_moments.y / nf - unfiltered_d * unfiltered_d, 0.0)) / (nf - 1.0);
    float filtered = luminance((acc.sum.xyz - acc.comp.xyz) / na) - st.moments.z / nf;
    float z = abs(filtered - unfiltered_y - unfiltered_d) * inversesqrt(max(var_mean, VAR_MEAN_FLOOR));
    if (z > BIAS_Z) {
      kr.sigma *= BIAS_Z / z;
      kr.sigma_direct *= BIAS_Z / z;
    }
  }
}

// How far the taps reach: the support of the wider kernel, capped by the window and the tap budget
// (whole rings of pixels, so the disk stays isotropic). A budget smaller than the support only
// truncates the Gaussian (flatter weights): every tap is a distinct pixel, so none is wasted on a
// sparse lattice's larger bias.
struct Support {
  bool direct_gathers;  // the direct light's kernel reaches beyond the pixel's own sample
  float radius;         // world units
  float radius_px;
  float reach2;         // squared pixels, what the taps test
};
Support kernel_support(Kernel kr, bool filter_direct) {
  Support sp;
  // Below a pixel footprint a kernel gathers only the pixel's own sample (plain path tracing).
  sp.direct_gathers = filter_direct && SUPPORT_SIGMAS * kr.sigma_direct >= kr.footprint;
  sp.radius = SUPPORT_SIGMAS * max(kr.sigma, sp.direct_gathers ? kr.sigma_direct : 0.0);
  sp.radius_px = sp.radius / kr.footprint;
  sp.reach2 = min(min(sp.radius_px * sp.radius_px, pc.max_window * pc.max_window), float(pc.tap_radius2)) + RFPT_RF_ROUNDING_GUARD;
  return sp;
}
bool kernel_gathers(Kernel kr, Support sp) { return sp.radius >= kr.footprint && sp.reach2 >= 1.0; }

TapContext tap_context(GBufferTexel g, Shading s, Kernel kr, Support sp) {
  TapContext c;
  float inv2s2 = 1.0 / (2.0 * kr.sigma * kr.sigma);
  bool surface_tests = (pc.flags & RFPT_RF_FLAG_NO_SURFACE_TESTS) == 0u;
  c.x = g.position.xyz;
  c.ng = g.normal.xyz;
  c.gauss2 = -inv2s2 * LOG2_E;  // exp(-d^2 / 2 sigma^2) = exp2(d^2 gauss2)
  c.gauss2_direct = sp.direct_gathers ? -LOG2_E / (2.0 * kr.sigma_direct * kr.sigma_direct) : 0.0;
  c.filter_direct = sp.direct_gathers;
  c.plane_limit = surface_tests ? PLANE_EPS * sp.radius : NO_LIMIT;
  c.normal_limit = surface_tests ? NORMAL_COS * NORMAL10_SCALE : -NO_LIMIT;
  c.both_sides = bsdf_has_transmission(s.bsdf);
  return c;  // half_row: set per row by the loops
}

// Where the taps of this frame lie. The loops run to a bound every pixel shares, from push
// constants alone (the SPPM bound caps every reach at max_window * t^((alpha-1)/2)), and each
// pixel masks the taps beyond its own reach: a SIMD device runs every lane to the longest loop
// anyway, and offsets from loop counters need no per-lane table (lavapipe gathers a constant array
// indexed per lane word by word). No early exits either: the tests fold into one mask and each tap
// is straight-line code.
struct TapGrid {
  int r2_all, r_all;  // the shared bound: squared, and in rows
  float reach2;       // this pixel's own, squared (Support::reach2)
  // The records carry an apron of RFPT_GATHER_APRON empty records around the image: a tap needs
  // no bounds test, the empty record fails the normal test.
  int stride;
  int base;           // this pixel's gather index
};
TapGrid tap_grid(ivec2 pix, Support sp, float t) {
  TapGrid grid;
  float bound = pc.max_window * min(1.0, pow(t, 0.5 * (pc.alpha - 1.0)));
  grid.r2_all = int(min(bound * bound, float(pc.tap_radius2)) + RFPT_RF_ROUNDING_GUARD);
  grid.r_all = int(sqrt(float(grid.r2_all)) + RFPT_RF_ROUNDING_GUARD);
  grid.reach2 = sp.reach2;
  grid.stride = int(pc.width) + 2 * RFPT_GATHER_APRON;
  grid.base = int(gather_index(uint(pix.x), uint(pix.y), pc.width));
  return grid;
}

// Running sums of a copy-mode gather: the weighted samples and weights of the indirect light and,
// over its own kernel (--rf-direct), of the direct light; cnt counts the records that passed.
struct Sums {
  vec3 sum;
  float wsum;
  float cnt;
  vec3 dsum;
  float dwsum;
};

// One tap for a Lambertian receiver, with weights w (indirect) and wd (direct): f cos =
// albedo / pi * (n_s . w_j), and the albedo / pi is applied once after the loops, so this carries
// no BSDF evaluation. history: the direct record lies in the ring of earlier frames.
void add_lambert_tap(inout Sums a, Shading s, TapContext c, Tap tap, float w, float wd, int ri, bool history) {
  a.cnt += tap.ok ? 1.0 : 0.0;
  a.wsum += tap.ok ? w : 0.0;
  float cos_j = max(dot(s.n, tap.wj), 0.0) * tap.inv_len;
  // A select, not a product with 0: a rejected record's L/p may be huge.
  a.sum += tap.ok ? (w * cos_j) * tap.lp : vec3(0.0);
  if (direct_compiled() && c.filter_direct) {
    DirectTap d = direct_tap(c.ng, history ? direct_history_record(ri) : direct_record(ri));
    a.dwsum += tap.ok && d.is_shared ? wd : 0.0;
    a.dsum += tap.ok ? (wd * max(dot(s.n, d.w), 0.0) * d.inv_len) * d.lp : vec3(0.0);
  }
}
// One tap for any other receiver: its BSDF evaluated at the record's direction.
void add_bsdf_tap(inout Sums a, Shading s, TapContext c, Tap tap, float w, float wd, int ri, bool history) {
  a.cnt += tap.ok ? 1.0 : 0.0;
  a.wsum += tap.ok ? w : 0.0;
  vec3 f = bsdf_eval(s.bsdf, s.wo_l, to_local(s, tap.wj * tap.inv_len));
  a.sum += tap.ok ? w * f * tap.lp : vec3(0.0);
  if (direct_compiled() && c.filter_direct) {
    DirectTap d = direct_tap(c.ng, history ? direct_history_record(ri) : direct_record(ri));
    vec3 y = shade_direct(s, d);
    a.dwsum += tap.ok && d.is_shared ? wd : 0.0;
    a.dsum += tap.ok ? wd * y : vec3(0.0);
  }
}
// lambert and history are constants at every call: each loop compiles to one kind of receiver and
// one buffer (a SIMD device skips a branch only when no lane takes it).
void add_tap(inout Sums a, bool lambert, Shading s, TapContext c, Tap tap, float w, float wd, int ri, bool history) {
  if (lambert) add_lambert_tap(a, s, c, tap, w, wd, ri, history);
  else add_bsdf_tap(a, s, c, tap, w, wd, ri, history);
}

// The taps of this frame: every pixel within the reach but the pixel itself (the offset (0, 0)),
// whose own sample the sums start with.
void gather_frame(inout Sums a, bool lambert, Shading s, TapContext c, TapGrid grid) {
  for (int dy = -grid.r_all; dy <= grid.r_all; ++dy) {
    int half_row = row_half_width(grid.r2_all, dy);
    c.half_row = row_reach(grid.reach2, dy);
    for (int dx = -half_row; dx <= half_row; dx += dy == 0 && dx == -1 ? 2 : 1) {
      int ri = grid.base + dy * grid.stride + dx;
      Tap tap = read_tap(c, ri, dx, dy);
      add_tap(a, lambert, s, c, tap, tap.w, tap.wd, ri, false);
    }
  }
}
// History records (copy mode, RFPT_RF_FLAG_TEMPORAL): the pixels within history_r2 of where each
// earlier frame saw this point, weighted by that frame's age.
void gather_history(inout Sums a, bool lambert, Shading s, TapContext c, TapGrid grid) {
  int hr = int(sqrt(float(tc.history_r2)) + RFPT_RF_ROUNDING_GUARD);
  for (int j = 0; j < int(RFPT_TEMPORAL_MAX_RECORDS) - 1; ++j) {
    int hbase;
    float wr = history_slot(j, c.x, hbase);
    if (!(wr > 0.0)) continue;
    for (int dy = -hr; dy <= hr; ++dy) {
      int half_row = row_half_width(int(tc.history_r2), dy);
      c.half_row = row_reach(grid.reach2, dy);
      for (int dx = -half_row; dx <= half_row; ++dx) {
        int ri = hbase + dy * grid.stride + dx;
        Tap tap = read_history_tap(c, ri, dx);
        add_tap(a, lambert, s, c, tap, wr * tap.w, wr * tap.wd, ri, true);
      }
    }
  }
}

// Copy mode: each record's f cos / p L, weighted by the Gaussian. The pixel's own sample enters
// with weight 1 from its float32 RadianceSample (y_self is its f cos / p L); it always passes the
// tests: a traced direction lies above the geometric surface (the trace pass ends paths below it),
// or a transmissive pixel's below it, which its own test accepts.
vec3 gather_copy(Shading s, TapContext c, TapGrid grid, vec3 y_self, vec3 direct_self, bool temporal, out float gathered) {
  bool lambert = bsdf_is_lambertian(s.bsdf) && s.wo_l.z > 0.0;
  Sums a;
  a.wsum = 1.0;
  a.cnt = 1.0;
  a.dwsum = 1.0;
  // One loop per kind of receiver: a SIMD device skips a branch only when no lane takes it, so the
  // Lambertian loop (all of most groups) carries no BSDF evaluation.
  if (lambert) {
    a.sum = vec3(0.0);
    a.dsum = vec3(0.0);
    gather_frame(a, true, s, c, grid);
    if (temporal) gather_history(a, true, s, c, grid);
    vec3 albedo_pi = s.bsdf.base_color * INV_PI;
    a.sum = y_self + a.sum * albedo_pi;
    a.dsum = direct_self + a.dsum * albedo_pi;
  } else {
    a.sum = y_self;
    a.dsum = direct_self;
    gather_frame(a, false, s, c, grid);
    if (temporal) gather_history(a, false, s, c, grid);
  }
  gathered = a.cnt;
  return (a.wsum > 0.0 ? a.sum / a.wsum : y_self) + a.dsum / a.dwsum;
}

// MIS mode: the records of this frame (the pixel's own sample first) combined by the balance
// heuristic over the gathered pdfs, sum_j c_j f L / sum_k c_k p_k(w_j); the normalisation of the
// c cancels. It keeps what it gathered to evaluate every neighbour's pdf at every direction.
vec3 gather_mis(Shading s, TapContext c, TapGrid grid, uint index, out float gathered) {
  uint tap_index[MIS_MAX_TAPS];
  float tap_weight[MIS_MAX_TAPS];
  tap_index[0] = index;
  tap_weight[0] = 1.0;
  int taps = 1;
  float cnt = 1.0;
  for (int dy = -grid.r_all; dy <= grid.r_all; ++dy) {
    int half_row = row_half_width(grid.r2_all, dy);
    c.half_row = row_reach(grid.reach2, dy);
    for (int dx = -half_row; dx <= half_row; dx += dy == 0 && dx == -1 ? 2 : 1) {
      Tap tap = read_tap(c, grid.base + dy * grid.stride + dx, dx, dy);
      cnt += tap.ok ? 1.0 : 0.0;
      if (tap.ok && taps < MIS_MAX_TAPS) {
        tap_index[taps] = index + uint(dy * int(pc.width) + dx);
        tap_weight[taps] = tap.w;
        ++taps;
      }
    }
  }
  gathered = cnt;
  vec3 sum = vec3(0.0);
  for (int j = 0; j < taps; ++j) {
    vec4 dir_pdf = texelFetch(samples, 2 * int(tap_index[j]));
    if (!(dir_pdf.w > 0.0)) continue;
    vec3 wj = dir_pdf.xyz;
    float denom = 0.0;
    for (int k2 = 0; k2 < taps; ++k2) {
      Shading sk = shading_of(gbuffer_texel(tap_index[k2]));
      denom += tap_weight[k2] * bsdf_pdf(sk.bsdf, sk.wo_l, to_local(sk, wj));
    }
    if (denom > 0.0) sum += tap_weight[j] * bsdf_eval(s.bsdf, s.wo_l, to_local(s, wj)) * texelFetch(samples, 2 * int(tap_index[j]) + 1).rgb / denom;
  }
  return sum;
}

// What the filter reports of a pixel (FilterAov::values).
struct Report {
  float radius_px;
  float gathered;
  float variance;
  float radius_world;
};

// The indirect light (with --rf-direct the direct light too) of a pixel that hit a surface: its own
// samples, or for a filtered hit the kernel's estimate from its neighbours' and earlier frames'.
vec3 shade_surface(ivec2 pix, uint index, GBufferTexel g, RadianceSample own, AccumPixel acc, uint kind, bool temporal,
                   bool filter_direct, float t, inout Report rep) {
  Shading s = shading_of(g);
  vec3 y_self = reuse_copy(s, own);
  OwnDirect od = own_direct(pix, g, s, kind, filter_direct);
  if (kind != RFPT_GBUFFER_FILTER) return y_self + od.light;

  PixelStats st = pixel_stats(index, od.moments);
  vec4 m = st.moments, md = st.direct_moments;
  pool_moments(pix, od.moments, m, md);
  Kernel kr = adaptive_kernel(g, m, md, t, od.gathers, rep.variance);
  shrink_biased_kernel(kr, st, acc);
  Support sp = kernel_support(kr, od.gathers);
  rep.radius_world = sp.radius;
  if (!kernel_gathers(kr, sp)) {
    rep.radius_px = min(sp.radius_px, 1.0);
    return y_self + od.light;
  }
  rep.radius_px = sqrt(sp.reach2 - RFPT_RF_ROUNDING_GUARD);
  TapContext c = tap_context(g, s, kr, sp);
  TapGrid grid = tap_grid(pix, sp, t);
  if (pc.mode == RFPT_RF_MODE_MIS) return gather_mis(s, c, grid, index, rep.gathered);
  return gather_copy(s, c, grid, y_self, od.light, temporal, rep.gathered);
}

// A non-finite sample is counted, never accumulated: one NaN would stay in the pixel for good.
void write_pixel(uint index, AccumPixel acc, bool valid, vec3 L, Report rep) {
  if (!valid || !is_finite(L)) {
    atomicAdd(counters.dropped_samples, 1u);
  } else {
    AccumPixel a = acc;
    accumulate_sample(a, L);
    accum[index].sum = a.sum;
    accum[index].comp = a.comp;
    accum[index].sum_sq = a.sum_sq;
  }
  aov[index].values = vec4(rep.radius_px, rep.gathered, rep.variance, rep.radius_world);
}

void main() {
  ivec2 pix = ivec2(gl_GlobalInvocationID.xy);
  if (pix.x >= int(pc.width) || pix.y >= int(pc.height)) return;
  uint index = uint(pix.y) * pc.width + uint(pix.x);
  GBufferTexel g = gbuffer_texel(index);
  RadianceSample own = radiance_sample(index);
  AccumPixel acc = accum[index];
  vec3 dir_light = texelFetch(direct, int(index)).rgb;
  uint kind = kind_of(g);
  bool temporal = (pc.flags & RFPT_RF_FLAG_TEMPORAL) != 0u;
  bool filter_direct = direct_compiled() && (pc.flags & RFPT_RF_FLAG_DIRECT) != 0u;
  bool valid = own.radiance.w > 0.5;

  Report rep = Report(0.0, 1.0, 0.0, 0.0);
  vec3 indirect = vec3(0.0);
  if (kind != RFPT_GBUFFER_BACKGROUND)
    indirect = shade_surface(pix, index, g, own, acc, kind, temporal, filter_direct, frames_held(acc, temporal), rep);
  write_pixel(index, acc, valid, dir_light + indirect, rep);
}
