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
  float normal_limit;  // 511 cos bound of the normal test, -huge without the surface tests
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
  bool weighty = (direct_compiled() ? max(t.w, t.wd) : t.w) >= 1e-3;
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
int row_half_width(int r2, int dy) { return int(sqrt(float(r2 - dy * dy)) + 1e-3); }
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
  // Frames this pixel's estimate holds, this one included: after camera motion each pixel's own
  // (reprojected) count, so a disoccluded pixel filters as on the first frame.
  float t = temporal ? acc.sum.w + 1.0 : float(pc.frame + 1u);

  vec3 indirect = vec3(0.0);
  float radius_px = 0.0, gathered = 1.0, variance = 0.0, radius_world = 0.0;
  bool valid = own.radiance.w > 0.5;

  if (kind != RFPT_GBUFFER_BACKGROUND) {
    Shading s = shading_of(g);
    vec3 y_self = reuse_copy(s, own);
    // The pixel's own NEE sample (--rf-direct): its direct light, unless the trace pass kept that
    // per pixel (passthrough pixels).
    vec3 direct_self = vec3(0.0);
    // Its direct moments count whenever --rf-direct is on: a pixel whose roughness varies within it
    // shares in some frames and not in others, and the bias test needs all of its direct light.
    bool direct_moments = filter_direct && kind == RFPT_GBUFFER_FILTER;
    filter_direct = direct_moments;
    if (filter_direct) {
      DirectTap d = direct_tap(g.normal.xyz, direct_record(int(gather_index(uint(pix.x), uint(pix.y), pc.width))));
      filter_direct = d.is_shared;  // a smooth pixel's direct light stayed per pixel: it gathers none either
      direct_self = shade_direct(s, d);
    }
    PixelStats st;
    st.moments = moments_of(index);
    st.direct_moments = direct_moments ? direct_moments_of(index) : vec4(0.0);
    indirect = y_self + direct_self;

    if (kind == RFPT_GBUFFER_FILTER) {
      // Spatially stabilised moments while few frames exist: pool the 3x3 neighbourhood.
      vec4 m = st.moments, md = st.direct_moments;
      // Only filtered hits have moments (the trace pass keeps them so), hence no test of kind.
      if (m.w < 16.0) {
        m = md = vec4(0.0);
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            ivec2 q = clamp(pix + ivec2(dx, dy), ivec2(0), ivec2(pc.width - 1u, pc.height - 1u));
            m += moments_of(uint(q.y) * pc.width + uint(q.x));
            if (direct_moments) md += direct_moments_of(uint(q.y) * pc.width + uint(q.x));
          }
      }
      float n = max(m.w, 1.0);
      float mean_y = m.x / n;
      variance = max(m.y / n - mean_y * mean_y, 0.0) * (n > 1.0 ? n / (n - 1.0) : 1.0);
      // The frames whose direct light was shared (a rough surface): md.w <= m.w where roughness
      // textures vary within the pixel.
      float nd = max(md.w, 1.0);
      float mean_direct = md.x / nd;
      float variance_direct = max(md.y / nd - mean_direct * mean_direct, 0.0) * (nd > 1.0 ? nd / (nd - 1.0) : 1.0);
      float mean_total = max(mean_y + md.x / n + m.z / n, 1e-6);
      // Samples needed so that the accumulated pixel reaches relative standard error tau:
      // Var/(k t) <= tau^2 mu^2  =>  k >= Var / (tau^2 mu^2 t). The direct light (--rf-direct)
      // gets a kernel of its own from its own variance: where NEE is noise-free (a point light's
      // lit or shadowed floor) it gathers nothing and its shadows stay as sharp as path tracing's.
      float k = max(1.0, variance / (pc.threshold * pc.threshold * mean_total * mean_total * t));
      float k_direct = max(1.0, variance_direct / (pc.threshold * pc.threshold * mean_total * mean_total * t));
      float area = max(g.position.w, 1e-30);
      float footprint = sqrt(area);
      // A Gaussian of std sigma over one sample per footprint gathers about 4 pi sigma^2 / A samples.
      float sigma = sqrt(k * area / (4.0 * PI));
      float sigma_direct = filter_direct ? sqrt(k_direct * area / (4.0 * PI)) : 0.0;
      // SPPM-style monotone bound: sigma_t^2 <= sigma_0^2 t^(alpha - 1) keeps it shrinking.
      float sigma0 = 0.5 * pc.max_window * footprint;
      float sigma_bound = sigma0 * pow(t, 0.5 * (pc.alpha - 1.0));
      sigma = min(sigma, sigma_bound);
      sigma_direct = min(sigma_direct, sigma_bound);
      // Bias test: where the accumulated filtered indirect light has drifted from the pixel's own
      // unfiltered mean by more than BIAS_Z standard errors of that mean, the kernel averages
      // light this pixel does not get (contact shadows, occluders closer than the kernel): shrink
      // it in proportion. Only pixels whose every frame was a filtered hit have comparable sums
      // (the moments already hold this frame, the accumulator does not yet).
      float nf = st.moments.w, na = acc.sum.w;
      // (Reprojected counts are fractional: equal to within float rounding.)
      // With --rf-direct the filtered part holds the direct light too (its variance added as if
      // independent of the indirect light's), and a drift shrinks both kernels.
      if ((pc.flags & RFPT_RF_FLAG_NO_BIAS_TEST) == 0u && na >= 16.0 && abs(na + 1.0 - nf) <= 1e-4 * nf) {
        float unfiltered_y = st.moments.x / nf, unfiltered_d = st.direct_moments.x / nf;
        float var_mean = (max(st.moments.y / nf - unfiltered_y * unfiltered_y, 0.0) +
                          max(st.direct_moments.y / nf - unfiltered_d * unfiltered_d, 0.0)) / (nf - 1.0);
        float filtered = luminance((acc.sum.xyz - acc.comp.xyz) / na) - st.moments.z / nf;
        float z = abs(filtered - unfiltered_y - unfiltered_d) * inversesqrt(max(var_mean, 1e-20));
        if (z > BIAS_Z) {
          sigma *= BIAS_Z / z;
          sigma_direct *= BIAS_Z / z;
        }
      }
      // Below a pixel footprint a kernel gathers only the pixel's own sample (plain path tracing).
      bool direct_gathers = filter_direct && 2.0 * sigma_direct >= footprint;
      // The support of the kernels: the taps reach as far as the wider one.
      float radius = 2.0 * max(sigma, direct_gathers ? sigma_direct : 0.0);
      radius_world = radius;
      radius_px = radius / footprint;
      // Taps: every pixel within the kernel's support, the window cap and the tap budget (whole
      // rings of pixels, so the disk stays isotropic). A budget smaller than the support only
      // truncates the Gaussian (flatter weights): every tap is a distinct pixel, so none is wasted
      // on a sparse lattice's larger bias.
      float reach2 = min(min(radius_px * radius_px, pc.max_window * pc.max_window), float(pc.tap_radius2)) + 1e-3;
      if (radius >= footprint && reach2 >= 1.0) {
        radius_px = sqrt(reach2 - 1e-3);
        float inv2s2 = 1.0 / (2.0 * sigma * sigma);
        float gauss2 = -inv2s2 * 1.4426950408889634;  // exp(-d^2 / 2 sigma^2) = exp2(d^2 gauss2)
        float gauss2_direct = direct_gathers ? -1.4426950408889634 / (2.0 * sigma_direct * sigma_direct) : 0.0;
        bool lambert = bsdf_is_lambertian(s.bsdf) && s.wo_l.z > 0.0;
        vec3 albedo_pi = s.bsdf.base_color * INV_PI;
        // The pixel's own sample enters with weight 1 from its float32 RadianceSample (y_self is
        // its f cos / p L); the loops skip the offset (0, 0). It always passes the tests: a traced
        // direction lies above the geometric surface (the trace pass ends paths below it), or a
        // transmissive pixel's below it, which its own test accepts.
        vec3 sum = y_self;
        float wsum = 1.0;
        float cnt = 1.0;
        // The direct light's sums (--rf-direct), over its own kernel; the pixel's own sample again
        // with weight 1.
        vec3 dsum = direct_self;
        float dwsum = 1.0;
        // MIS mode keeps what it gathered to evaluate every neighbour's pdf at every direction.
        uint tap_index[MIS_MAX_TAPS];
        float tap_weight[MIS_MAX_TAPS];
        int taps = 0;
        bool mis = pc.mode == RFPT_RF_MODE_MIS;
        bool surface_tests = (pc.flags & RFPT_RF_FLAG_NO_SURFACE_TESTS) == 0u;
        // The loops run to a bound every pixel shares, from push constants alone (the SPPM bound
        // caps every reach at max_window * t^((alpha-1)/2)), and each pixel masks the taps beyond
        // its own reach: a SIMD device runs every lane to the longest loop anyway, and offsets
        // from loop counters need no per-lane table (lavapipe gathers a constant array indexed
        // per lane word by word). No early exits either: the tests fold into one mask and each tap
        // is straight-line code.
        float bound = pc.max_window * min(1.0, pow(t, 0.5 * (pc.alpha - 1.0)));
        int r2_all = int(min(bound * bound, float(pc.tap_radius2)) + 1e-3);
        int r_all = int(sqrt(float(r2_all)) + 1e-3);
        // The records carry an apron of RFPT_GATHER_APRON empty records around the image: a tap
        // needs no bounds test, the empty record fails the normal test.
        int stride = int(pc.width) + 2 * RFPT_GATHER_APRON;
        int base = int(gather_index(uint(pix.x), uint(pix.y), pc.width));
        TapContext c;
        c.x = g.position.xyz;
        c.ng = g.normal.xyz;
        c.both_sides = bsdf_has_transmission(s.bsdf);
        c.gauss2 = gauss2;
        c.gauss2_direct = gauss2_direct;
        c.filter_direct = direct_gathers;
        c.plane_limit = surface_tests ? PLANE_EPS * radius : 1e30;
        c.normal_limit = surface_tests ? NORMAL_COS * 511.0 : -1e30;
        // History records (copy mode): the pixels within history_r2 of where each earlier frame saw
        // this point, weighted by that frame's age.
        int hr = temporal ? int(sqrt(float(tc.history_r2)) + 1e-3) : 0;
        // One loop per kind of receiver: a SIMD device skips a branch only when no lane takes it,
        // so the Lambertian loop (all of most groups) carries no BSDF evaluation.
        if (mis) {
          sum = vec3(0.0);  // the balance heuristic below takes the pixel's own sample as tap 0
          tap_index[0] = index;
          tap_weight[0] = 1.0;
          taps = 1;
          for (int dy = -r_all; dy <= r_all; ++dy) {
            int half_row = row_half_width(r2_all, dy);
            c.half_row = row_reach(reach2, dy);
            for (int dx = -half_row; dx <= half_row; dx += dy == 0 && dx == -1 ? 2 : 1) {
              Tap tap = read_tap(c, base + dy * stride + dx, dx, dy);
              cnt += tap.ok ? 1.0 : 0.0;
              if (tap.ok && taps < MIS_MAX_TAPS) {
                tap_index[taps] = index + uint(dy * int(pc.width) + dx);
                tap_weight[taps] = tap.w;
                ++taps;
              }
            }
          }
        } else if (lambert) {
          vec3 lambert_sum = vec3(0.0), lambert_dsum = vec3(0.0);
          for (int dy = -r_all; dy <= r_all; ++dy) {
            int half_row = row_half_width(r2_all, dy);
            c.half_row = row_reach(reach2, dy);
            for (int dx = -half_row; dx <= half_row; dx += dy == 0 && dx == -1 ? 2 : 1) {
              int ri = base + dy * stride + dx;
              Tap tap = read_tap(c, ri, dx, dy);
              cnt += tap.ok ? 1.0 : 0.0;
              wsum += tap.ok ? tap.w : 0.0;
              // f cos = albedo / pi * (n_s . w_j); the albedo / pi is applied after the loop.
              float cos_j = max(dot(s.n, tap.wj), 0.0) * tap.inv_len;
              // A select, not a product with 0: a rejected record's L/p may be huge.
              lambert_sum += tap.ok ? (tap.w * cos_j) * tap.lp : vec3(0.0);
              if (direct_compiled() && direct_gathers) {
                DirectTap d = direct_tap(c.ng, direct_record(ri));
                dwsum += tap.ok && d.is_shared ? tap.wd : 0.0;
                lambert_dsum += tap.ok ? (tap.wd * max(dot(s.n, d.w), 0.0) * d.inv_len) * d.lp : vec3(0.0);
              }
            }
          }
          for (int j = 0; temporal && j < int(RFPT_TEMPORAL_MAX_RECORDS) - 1; ++j) {
            int hbase;
            float wr = history_slot(j, c.x, hbase);
            if (!(wr > 0.0)) continue;
            for (int dy = -hr; dy <= hr; ++dy) {
              int half_row = row_half_width(int(tc.history_r2), dy);
              c.half_row = row_reach(reach2, dy);
              for (int dx = -half_row; dx <= half_row; ++dx) {
                int ri = hbase + dy * stride + dx;
                Tap tap = read_history_tap(c, ri, dx);
                float w = wr * tap.w;
                cnt += tap.ok ? 1.0 : 0.0;
                wsum += tap.ok ? w : 0.0;
                float cos_j = max(dot(s.n, tap.wj), 0.0) * tap.inv_len;
                lambert_sum += tap.ok ? (w * cos_j) * tap.lp : vec3(0.0);
                if (direct_compiled() && direct_gathers) {
                  DirectTap d = direct_tap(c.ng, direct_history_record(ri));
                  float wd = wr * tap.wd;
                  dwsum += tap.ok && d.is_shared ? wd : 0.0;
                  lambert_dsum += tap.ok ? (wd * max(dot(s.n, d.w), 0.0) * d.inv_len) * d.lp : vec3(0.0);
                }
              }
            }
          }
          sum = y_self + lambert_sum * albedo_pi;
          dsum = direct_self + lambert_dsum * albedo_pi;
        } else {
          for (int dy = -r_all; dy <= r_all; ++dy) {
            int half_row = row_half_width(r2_all, dy);
            c.half_row = row_reach(reach2, dy);
            for (int dx = -half_row; dx <= half_row; dx += dy == 0 && dx == -1 ? 2 : 1) {
              int ri = base + dy * stride + dx;
              Tap tap = read_tap(c, ri, dx, dy);
              cnt += tap.ok ? 1.0 : 0.0;
              wsum += tap.ok ? tap.w : 0.0;
              vec3 f = bsdf_eval(s.bsdf, s.wo_l, to_local(s, tap.wj * tap.inv_len));
              sum += tap.ok ? tap.w * f * tap.lp : vec3(0.0);
              if (direct_compiled() && direct_gathers) {
                DirectTap d = direct_tap(c.ng, direct_record(ri));
                vec3 y = shade_direct(s, d);
                dwsum += tap.ok && d.is_shared ? tap.wd : 0.0;
                dsum += tap.ok ? tap.wd * y : vec3(0.0);
              }
            }
          }
          for (int j = 0; temporal && j < int(RFPT_TEMPORAL_MAX_RECORDS) - 1; ++j) {
            int hbase;
            float wr = history_slot(j, c.x, hbase);
            if (!(wr > 0.0)) continue;
            for (int dy = -hr; dy <= hr; ++dy) {
              int half_row = row_half_width(int(tc.history_r2), dy);
              c.half_row = row_reach(reach2, dy);
              for (int dx = -half_row; dx <= half_row; ++dx) {
                int ri = hbase + dy * stride + dx;
                Tap tap = read_history_tap(c, ri, dx);
                float w = wr * tap.w;
                cnt += tap.ok ? 1.0 : 0.0;
                wsum += tap.ok ? w : 0.0;
                vec3 f = bsdf_eval(s.bsdf, s.wo_l, to_local(s, tap.wj * tap.inv_len));
                sum += tap.ok ? w * f * tap.lp : vec3(0.0);
                if (direct_compiled() && direct_gathers) {
                  DirectTap d = direct_tap(c.ng, direct_history_record(ri));
                  vec3 y = shade_direct(s, d);
                  float wd = wr * tap.wd;
                  dwsum += tap.ok && d.is_shared ? wd : 0.0;
                  dsum += tap.ok ? wd * y : vec3(0.0);
                }
              }
            }
          }
        }
        if (mis) {
          // Balance heuristic over the gathered pdfs: sum_j c_j f L / sum_k c_k p_k(w_j); the
          // normalisation of the c cancels.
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
          indirect = sum;
        } else {
          indirect = (wsum > 0.0 ? sum / wsum : y_self) + dsum / dwsum;
        }
        gathered = cnt;
      } else {
        radius_px = min(radius_px, 1.0);
      }
    }
  }

  vec3 L = dir_light + indirect;
  if (!valid || !is_finite(L)) {
    atomicAdd(counters.dropped_samples, 1u);
  } else {
    AccumPixel a = acc;
    accumulate_sample(a, L);
    accum[index].sum = a.sum;
    accum[index].comp = a.comp;
    accum[index].sum_sq = a.sum_sq;
  }
  aov[index].values = vec4(radius_px, gathered, variance, radius_world);
}
