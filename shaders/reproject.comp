#version 460
// Accumulator reprojection under camera motion (the temporal half of SVGF, Schied et al. 2017,
// applied to every method's running sums): each pixel of the new view looks up where its primary
// hit lay in the previous frame (moving the pixel's centre with it) and adds the accumulated sums
// found there, bilinearly, where depth, normal, emission and albedo say it is the same surface.
// Rejected taps are disocclusions: the pixel starts from its own sample. The history counts at
// most max_history - 1 frames (an exponential average beyond), so a moving view follows the scene;
// a still one accumulates exactly as without motion.
//
// Runs after the trace pass, which has written this frame's sample into buffers cleared for it:
// the sums are additive, so adding the history afterwards is the same as starting from it.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"
#include "common/camera.glsl"
#include "common/sampling.glsl"

layout(local_size_x = RFPT_WORKGROUP_X, local_size_y = RFPT_WORKGROUP_Y) in;
layout(std430, binding = RFPT_REPROJECT_BINDING_ACCUM) buffer AccumBuffer { AccumPixel accum[]; };
layout(std430, binding = RFPT_REPROJECT_BINDING_AUX) buffer AuxBuffer { AuxPixel aux[]; };
layout(std430, binding = RFPT_REPROJECT_BINDING_STATS) buffer StatsBuffer { PixelStats stats[]; };
layout(std430, binding = RFPT_REPROJECT_BINDING_DIRECT_ACCUM) buffer DirectBuffer { AccumPixel direct_accum[]; };
layout(std430, binding = RFPT_REPROJECT_BINDING_HISTORY_ACCUM) readonly buffer HAccumBuffer { AccumPixel h_accum[]; };
layout(std430, binding = RFPT_REPROJECT_BINDING_HISTORY_AUX) readonly buffer HAuxBuffer { AuxPixel h_aux[]; };
layout(std430, binding = RFPT_REPROJECT_BINDING_HISTORY_STATS) readonly buffer HStatsBuffer { PixelStats h_stats[]; };
layout(std430, binding = RFPT_REPROJECT_BINDING_HISTORY_DIRECT_ACCUM) readonly buffer HDirectBuffer { AccumPixel h_direct[]; };
layout(std430, binding = RFPT_REPROJECT_BINDING_TEMPORAL) readonly buffer TemporalBuffer { TemporalConstants tc; };
layout(std430, binding = RFPT_REPROJECT_BINDING_AUX_HISTORY) buffer AuxHistoryBuffer { AuxPixel aux_history[]; };
layout(std430, binding = RFPT_REPROJECT_BINDING_TEMPORAL_AUX) buffer TemporalAuxBuffer { TemporalAuxPixel taux[]; };
layout(std430, binding = RFPT_REPROJECT_BINDING_HISTORY_TEMPORAL_AUX) readonly buffer HTemporalAuxBuffer { TemporalAuxPixel h_taux[]; };
layout(std430, binding = RFPT_REPROJECT_BINDING_TEMPORAL_AUX_HISTORY) buffer TemporalAuxHistoryBuffer { TemporalAuxPixel taux_history[]; };
layout(push_constant) uniform Push { uint mode; };

// Which history pixels hold this pixel's surface: those whose means match this frame's sample.
// Depth within 1 % of the sample's tangent plane, normal within ~25 degrees, the same emission,
// and an albedo within the range of this frame's 3x3 neighbourhood (a texture varies within a
// pixel). A pixel whose footprint straddles an edge (a silhouette, a corner, a light's border)
// holds a mixture that no single sample matches; it then restarts from its sample, noisy but not
// biased, except where its sample hit a light (main keeps its own history then). Alternatives that
// let such pixels keep a mixed history (neighbourhood ranges, nearest pixel only at edges,
// plausibility within the history's spread, an unjittered pixel-centre test) were measured and
// were worse: each let a light spread into the ceiling beside it, where the relative error is
// largest (notes/temporal/README.md).
const float DEPTH_REL = 0.01;
const float NORMAL_COS = 0.9;
const float ALBEDO_SLACK = 0.1;
const float EMISSION_REL = 0.05;

struct Neighbourhood {
  vec3 a_min, a_max;       // albedos of this frame's hits in the 3x3
  vec3 n, x;               // the centre sample's normal and position (0 on the background)
  float d, e;              // and its camera distance and emitted luminance
};

Neighbourhood neighbourhood(ivec2 pix) {
  Neighbourhood nb;
  nb.a_min = vec3(1e30);
  nb.a_max = vec3(-1e30);
  uint ci = uint(pix.y) * tc.width + uint(pix.x);
  AuxPixel centre = aux[ci];  // this frame's sample alone
  nb.n = centre.normal.w > 0.5 ? normalize(centre.normal.xyz) : vec3(0.0);
  nb.x = centre.position.xyz;
  nb.d = centre.position.w;
  nb.e = luminance(taux[ci].emission.rgb);
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx) {
      ivec2 t = clamp(pix + ivec2(dx, dy), ivec2(0), ivec2(tc.width - 1u, tc.height - 1u));
      AuxPixel a = aux[uint(t.y) * tc.width + uint(t.x)];
      if (a.normal.w > 0.5) {
        nb.a_min = min(nb.a_min, a.albedo.rgb);
        nb.a_max = max(nb.a_max, a.albedo.rgb);
      }
    }
  return nb;
}

bool emission_matches(float a, float b) { return abs(a - b) <= EMISSION_REL * max(a, b) + 1e-3; }

// Whether history pixel t holds this pixel's surface (see above).
// strict: the test above; else only the geometry, with a sample brighter in emission than the
// history (see main).
bool same_surface(ivec2 t, Neighbourhood nb, bool hit, bool strict) {
  if (any(lessThan(t, ivec2(0))) || t.x >= int(tc.width) || t.y >= int(tc.height)) return false;
  uint oi = uint(t.y) * tc.width + uint(t.x);
  AuxPixel o = h_aux[oi];
  float frames = o.albedo.w, hits = o.normal.w;
  if (!(frames > 0.0)) return false;
  if (!hit) return hits < 0.5 * frames;
  if (hits < 0.5 * frames) return false;
  float inv = 1.0 / hits;
  vec3 xo = o.position.xyz * inv, ao = o.albedo.rgb * inv;
  float eo = luminance(h_taux[oi].emission.rgb) * inv;
  bool on_plane = abs(dot(nb.n, xo - nb.x)) <= DEPTH_REL * nb.d;
  bool aligned = dot(nb.n, o.normal.xyz) >= NORMAL_COS * length(o.normal.xyz);
  bool albedo_ok = all(greaterThanEqual(ao, nb.a_min - ALBEDO_SLACK)) && all(lessThanEqual(ao, nb.a_max + ALBEDO_SLACK));
  if (!strict) return on_plane && aligned && nb.e > eo && !emission_matches(eo, nb.e);
  return on_plane && aligned && albedo_ok && emission_matches(eo, nb.e);
}

// Object motion (a scene that moved: GpuScene::update). Each hit's own instance transform says
// where its point lay in the previous frame: the history pixel nearest to where the camera alone
// would put it that saw the same geometry (TemporalAuxPixel::key, the same instance while the TLAS
// keeps its order) gives that instance's previous transform. Found within MOTION_SEARCH pixels of the camera-only guess or not at all (an object
// that moved farther, or came into view): then the camera-only guess stands, and the surface
// tests reject the history if it moved. Where the transform is the same bit for bit (a still
// object) nothing changes.
const int MOTION_SEARCH = 3;

mat4x3 rows_to_matrix(vec4 r[3]) {
  return mat4x3(vec3(r[0].x, r[1].x, r[2].x), vec3(r[0].y, r[1].y, r[2].y), vec3(r[0].z, r[1].z, r[2].z), vec3(r[0].w, r[1].w, r[2].w));
}

struct Motion {
  bool moved;
  vec3 x_prev;    // the point, where it lay in the previous frame
  mat3 n_prev;    // normals now -> then
  mat3 a_now;     // points then -> now: a_now * y + b_now
  vec3 b_now;
  mat3 n_now;     // normals then -> now
};

Motion object_motion(uint index, vec3 x, uvec2 film) {
  Motion m;
  m.moved = false;
  m.x_prev = x;
  TemporalAuxPixel t = taux[index];
  uvec2 key = t.key.xy;
  vec2 g;
  if (key.x == 0u || !project_direction(tc.previous, x - tc.previous.position.xyz, film, g)) return m;
  ivec2 c = ivec2(floor(g));
  int best = 1 << 30;
  uint found = 0xffffffffu;
  // A still object (every surface of a camera move) is found where the camera puts it.
  if (all(greaterThanEqual(c, ivec2(0))) && c.x < int(tc.width) && c.y < int(tc.height)) {
    uint ci = uint(c.y) * tc.width + uint(c.x);
    if (h_taux[ci].key.xy == key) {
      best = 0;
      found = ci;
    }
  }
  for (int dy = -MOTION_SEARCH; dy <= MOTION_SEARCH && best > 0; ++dy)
    for (int dx = -MOTION_SEARCH; dx <= MOTION_SEARCH; ++dx) {
      ivec2 q = c + ivec2(dx, dy);
      if (any(lessThan(q, ivec2(0))) || q.x >= int(tc.width) || q.y >= int(tc.height)) continue;
      uint qi = uint(q.y) * tc.width + uint(q.x);
      int d2 = dx * dx + dy * dy;
      if (d2 < best && h_taux[qi].key.xy == key) {
        best = d2;
        found = qi;
      }
    }
  if (found == 0xffffffffu) return m;
  vec4 rows_then[3] = h_taux[found].object_to_world;
  vec4 rows_now[3] = t.object_to_world;
  if (rows_then[0] == rows_now[0] && rows_then[1] == rows_now[1] && rows_then[2] == rows_now[2]) return m;
  mat4x3 then = rows_to_matrix(rows_then), now = rows_to_matrix(rows_now);
  m.moved = true;
  m.x_prev = then * vec4(t.object.xyz, 1.0);
  mat3 a_prev = mat3(then) * inverse(mat3(now));
  m.n_prev = transpose(inverse(a_prev));
  m.a_now = inverse(a_prev);
  m.b_now = now[3] - m.a_now * then[3];
  m.n_now = transpose(a_prev);
  return m;
}

struct History {
  vec4 sum, sum_sq;      // accum: rgb sums (compensation folded in), w count
  vec4 albedo, normal, position, emission;  // aux and temporal aux sums
  vec4 moments, direct_moments;  // stats
  vec4 d_sum, d_sum_sq;  // direct_accum
};

void add(inout History h, float w, uint q) {
  AccumPixel a = h_accum[q];
  h.sum += w * vec4(a.sum.rgb - a.comp.rgb, a.sum.w);
  h.sum_sq += w * a.sum_sq;
  AuxPixel x = h_aux[q];
  h.albedo += w * x.albedo;
  h.normal += w * x.normal;
  h.position += w * x.position;
  h.emission += w * h_taux[q].emission;
  if ((tc.flags & RFPT_REPROJECT_STATS) != 0u) {
    h.moments += w * h_stats[q].moments;
    h.direct_moments += w * h_stats[q].direct_moments;
  }
  if ((tc.flags & RFPT_REPROJECT_DIRECT_ACCUM) != 0u) {
    AccumPixel d = h_direct[q];
    h.d_sum += w * vec4(d.sum.rgb - d.comp.rgb, d.sum.w);
    h.d_sum_sq += w * d.sum_sq;
  }
}

void main() {
  uvec2 pix = gl_GlobalInvocationID.xy;
  if (pix.x >= tc.width || pix.y >= tc.height) return;
  uint index = pix.y * tc.width + pix.x;
  if (mode == RFPT_REPROJECT_MERGE) {
    AuxPixel a = aux[index], add = aux_history[index];
    aux[index].albedo = a.albedo + add.albedo;
    aux[index].normal = a.normal + add.normal;
    aux[index].position = a.position + add.position;
    taux[index].emission += taux_history[index].emission;
    return;
  }
  aux_history[index].albedo = aux_history[index].normal = aux_history[index].position = taux_history[index].emission = vec4(0.0);
  AuxPixel cur = aux[index];
  bool hit = cur.normal.w > 0.5;
  vec3 x = cur.position.xyz;
  uvec2 film = uvec2(tc.width, tc.height);
  Motion motion = object_motion(index, x, film);
  // Where this frame saw it from the previous camera: the hit point (where its object had it then),
  // or, for the background, the direction through the pixel's centre (at infinity the camera's
  // position does not matter).
  vec3 d = hit ? motion.x_prev - tc.previous.position.xyz : unproject_direction(tc.current, vec2(pix) + 0.5, film);
  vec2 p;
  if (!project_direction(tc.previous, d, film, p)) return;
  // The sample lies somewhere in the pixel (jitter): move the pixel's centre by the sample's motion,
  // so the history is resampled where the pixel's footprint went, not where its sample did.
  vec2 p_now;
  if (hit && project_point(tc.current, x, film, p_now)) p += vec2(pix) + 0.5 - p_now;
  Neighbourhood nb = neighbourhood(ivec2(pix));
  if (motion.moved) {  // the history holds the previous frame's world: compare there
    nb.x = motion.x_prev;
    nb.n = normalize(motion.n_prev * nb.n);
  }
  vec2 q = p - 0.5;
  ivec2 q0 = ivec2(floor(q));
  vec2 f = q - vec2(q0);
  History h;
  h.sum = h.sum_sq = h.albedo = h.normal = h.position = h.emission = h.moments = h.direct_moments = h.d_sum = h.d_sum_sq = vec4(0.0);
  float wsum = 0.0;
  // A pixel on a light's border whose sample hit the light while its own history (the pixel under
  // its moved centre) is of the surface around: that history is what its footprint mostly holds,
  // and the sample joins it. Taking its neighbours' light history instead, as the strict test
  // would, turns the pixel into the light for a frame; the reverse (a history brighter than the
  // sample) stays strict, so no light spreads into what surrounds it.
  ivec2 own = ivec2(floor(p));
  bool kept_own = !same_surface(own, nb, hit, true) && hit && same_surface(own, nb, hit, false);
  if (kept_own) {
    add(h, 1.0, uint(own.y) * tc.width + uint(own.x));
    wsum = 1.0;
  } else {
    // Bilinear where its taps pass; where none does, SVGF's fallback: the passing pixels of the
    // 3x3 around the reprojected point, equally weighted.
    for (int j = 0; j < 4; ++j) {
      ivec2 t = q0 + ivec2(j & 1, j >> 1);
      float w = ((j & 1) != 0 ? f.x : 1.0 - f.x) * ((j >> 1) != 0 ? f.y : 1.0 - f.y);
      if (w > 0.0 && same_surface(t, nb, hit, true)) {
        add(h, w, uint(t.y) * tc.width + uint(t.x));
        wsum += w;
      }
    }
    if (!(wsum > 1e-3)) {
      wsum = 0.0;
      ivec2 around = ivec2(floor(p));
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          ivec2 t = around + ivec2(dx, dy);
          if (same_surface(t, nb, hit, true)) {
            add(h, 1.0, uint(t.y) * tc.width + uint(t.x));
            wsum += 1.0;
          }
        }
    }
  }
  if (!(wsum > 1e-3)) return;
  if (motion.moved) {  // the history's positions and normals move with the object into this frame
    h.position.xyz = motion.a_now * h.position.xyz + h.normal.w * motion.b_now;
    h.normal.xyz = motion.n_now * h.normal.xyz;
  }
  float inv = 1.0 / wsum;
  float count = h.sum.w * inv;
  if (!(count > 0.0)) return;
  // The weights of the taps and of the cap in one factor; the sums stay additive.
  float s = inv * min(1.0, max(tc.max_history - 1.0, 0.0) / count);
  if (!(s > 0.0)) return;
  AccumPixel a = accum[index];
  accum[index].sum = a.sum + s * h.sum;
  accum[index].sum_sq = a.sum_sq + s * h.sum_sq;
  aux_history[index].albedo = s * h.albedo;
  aux_history[index].normal = s * h.normal;
  aux_history[index].position = s * h.position;
  taux_history[index].emission = s * h.emission;
  if ((tc.flags & RFPT_REPROJECT_STATS) != 0u) {
    stats[index].moments += s * h.moments;
    stats[index].direct_moments += s * h.direct_moments;
  }
  if ((tc.flags & RFPT_REPROJECT_DIRECT_ACCUM) != 0u) {
    AccumPixel dd = direct_accum[index];
    direct_accum[index].sum = dd.sum + s * h.d_sum;
    direct_accum[index].sum_sq = dd.sum_sq + s * h.d_sum_sq;
  }
}
