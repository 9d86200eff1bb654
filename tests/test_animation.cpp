// glTF node animation (spec 3.11, Appendix C): the loader keeps the file's animations, and
// apply_animations() poses the node locals at a time. The expected values come from a sampler
// written here from the spec's text, in double precision, apart from the engine's.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/quaternion.hpp>

#include "gltf_test_writer.h"
#include "io/image_io.h"
#include "scene/animation.h"
#include "scene/scene.h"
#include "subprocess.h"
#include "test_support.h"
#include "util/errors.h"

namespace rfpt::test {
namespace {

// ---------------------------------------------------------------------------------------------
// The reference: Appendix C of the glTF 2.0 specification, transcribed.

using Value = std::vector<double>;

struct RefSampler {
  std::string interpolation;  // STEP, LINEAR, CUBICSPLINE
  std::vector<double> times;
  std::vector<Value> outputs;  // CUBICSPLINE: a_k, v_k, b_k per key
  bool rotation = false;
};

Value scaled(const Value& v, double s) {
  Value r(v);
  for (double& x : r) x *= s;
  return r;
}
Value added(const Value& a, const Value& b) {
  Value r(a);
  for (size_t i = 0; i < r.size(); ++i) r[i] += b[i];
  return r;
}
double dot(const Value& a, const Value& b) {
  double d = 0;
  for (size_t i = 0; i < a.size(); ++i) d += a[i] * b[i];
  return d;
}
Value unit(const Value& v) { return scaled(v, 1.0 / std::sqrt(dot(v, v))); }

Value reference(const RefSampler& s, double t) {
  const bool cubic = s.interpolation == "CUBICSPLINE";
  auto vk = [&](size_t k) { return cubic ? s.outputs[3 * k + 1] : s.outputs[k]; };
  const size_t n = s.times.size();
  Value out;
  if (t <= s.times[0]) {
    out = vk(0);
  } else if (t >= s.times[n - 1]) {
    out = vk(n - 1);
  } else {
    size_t k = 0;
    while (!(s.times[k] <= t && t < s.times[k + 1])) ++k;
    const double td = s.times[k + 1] - s.times[k];
    const double u = (t - s.times[k]) / td;
    if (s.interpolation == "STEP") {
      out = vk(k);
    } else if (s.interpolation == "LINEAR" && !s.rotation) {
      out = added(scaled(vk(k), 1 - u), scaled(vk(k + 1), u));
    } else if (s.interpolation == "LINEAR") {
      // slerp(v_k, v_k+1, t) = (sin(a (1 - t)) / sin(a)) v_k + s (sin(a t) / sin(a)) v_k+1,
      // a = arccos|v_k . v_k+1|, s = sign(v_k . v_k+1)
      const Value &q0 = vk(k), &q1 = vk(k + 1);
      const double d = dot(q0, q1);
      const double a = std::acos(std::min(1.0, std::fabs(d)));
      const double sign = d < 0 ? -1.0 : 1.0;
      if (a < 1e-6) out = added(scaled(q0, 1 - u), scaled(q1, sign * u));
      else out = added(scaled(q0, std::sin(a * (1 - u)) / std::sin(a)), scaled(q1, sign * std::sin(a * u) / std::sin(a)));
    } else {
      // v(t) = (2t^3 - 3t^2 + 1) v_k + td (t^3 - 2t^2 + t) b_k + (-2t^3 + 3t^2) v_k+1 + td (t^3 - t^2) a_k+1
      const Value &v0 = s.outputs[3 * k + 1], &b0 = s.outputs[3 * k + 2], &v1 = s.outputs[3 * k + 4], &a1 = s.outputs[3 * k + 3];
      const double u2 = u * u, u3 = u2 * u;
      out = added(added(scaled(v0, 2 * u3 - 3 * u2 + 1), scaled(b0, td * (u3 - 2 * u2 + u))),
                  added(scaled(v1, -2 * u3 + 3 * u2), scaled(a1, td * (u3 - u2))));
    }
  }
  return s.rotation ? unit(out) : out;
}

// ---------------------------------------------------------------------------------------------
// Files

// A quad on node 0 (and a camera node, so that the image does not follow the bounds), plus
// whatever the test animates.
struct AnimatedFile {
  GltfWriter w;
  int mesh = -1;
  AnimatedFile() {
    w.material("{\"pbrMetallicRoughness\":{\"baseColorFactor\":[0,0,0,1]},\"emissiveFactor\":[1,1,1]}");
    mesh = quad_mesh(w, {0, 0, 0}, {0.3f, 0, 0}, {0, 0.3f, 0}, 0);
  }
  int times(const std::vector<float>& t) {
    return w.accessor(w.view(t), kFloat, t.size(), "SCALAR");
  }
  int values(const std::vector<Value>& v) {
    std::vector<float> f;
    for (const Value& x : v)
      for (double c : x) f.push_back(float(c));
    return w.accessor(w.view(f), kFloat, v.size(), v[0].size() == 4 ? "VEC4" : "VEC3");
  }
  std::string sampler(int input, int output, const std::string& interpolation) {
    return "{\"input\":" + std::to_string(input) + ",\"output\":" + std::to_string(output) + ",\"interpolation\":\"" + interpolation + "\"}";
  }
  static std::string channel(int sampler, int node, const std::string& path) {
    return "{\"sampler\":" + std::to_string(sampler) + ",\"target\":{\"node\":" + std::to_string(node) + ",\"path\":\"" + path + "\"}}";
  }
  void animation(const std::string& name, const std::vector<std::string>& samplers, const std::vector<std::string>& channels) {
    std::string s = "{" + (name.empty() ? std::string() : "\"name\":\"" + name + "\",") + "\"samplers\":[";
    for (size_t i = 0; i < samplers.size(); ++i) s += (i ? "," : "") + samplers[i];
    s += "],\"channels\":[";
    for (size_t i = 0; i < channels.size(); ++i) s += (i ? "," : "") + channels[i];
    w.animations.push_back(s + "]}");
  }
  void add_camera() {
    w.camera("{\"type\":\"perspective\",\"perspective\":{\"yfov\":0.9,\"znear\":0.01}}");
    w.root(w.node("{\"camera\":0,\"translation\":[0,0,2.5]}"));
  }
  Scene load(const std::string& name) { return load_scene(w.write_gltf(name)); }
};

double kTimes[] = {0.0, 0.25, 0.5, 0.7, 1.0, 1.2, 1.8, 2.5, 3.0, 10.0};
const std::vector<float> kKeys = {0.5f, 1.0f, 2.5f};

// Values for the keys (x3 for CUBICSPLINE: in-tangent, value, out-tangent), VEC3 or VEC4.
std::vector<Value> key_values(const std::string& interpolation, bool rotation) {
  std::vector<Value> v;
  if (rotation) {
    // The third key is on the far side of the second's hemisphere: the shorter arc negates it.
    v = {unit({0.0, 0.0, 0.0, 1.0}), unit({0.0, 0.6, 0.0, 0.8}), unit({-0.1, -0.7, 0.2, -0.3})};
  } else {
    v = {{1.0, 2.0, 0.5}, {-0.5, 0.25, 1.5}, {2.0, -1.0, 0.75}};
  }
  if (interpolation != "CUBICSPLINE") return v;
  std::vector<Value> c;
  for (size_t k = 0; k < v.size(); ++k) {
    Value a(v[k].size()), b(v[k].size());
    for (size_t i = 0; i < a.size(); ++i) a[i] = 0.3 * double(i + 1) - 0.2 * double(k), b[i] = -0.4 * double(k) + 0.1 * double(i);
    c.insert(c.end(), {a, v[k], b});
  }
  return c;
}

glm::vec4 as_xyzw(const glm::quat& q) { return glm::vec4(q.x, q.y, q.z, q.w); }

void expect_near(const glm::vec4& got, const Value& want, int n, double tolerance, const std::string& what) {
  for (int i = 0; i < n; ++i) EXPECT_NEAR(got[i], want[i], tolerance) << what << " component " << i;
}

// One node's path animated by one sampler, at every test time, against the reference.
void check_path(const std::string& path, const std::string& interpolation) {
  const bool rotation = path == "rotation";
  AnimatedFile f;
  f.w.root(f.w.node("{\"mesh\":0,\"translation\":[0.1,0.2,0.3]}"));
  std::vector<Value> values = key_values(interpolation, rotation);
  f.animation("a", {f.sampler(f.times(kKeys), f.values(values), interpolation)}, {AnimatedFile::channel(0, 0, path)});
  Scene scene = f.load("anim_" + path + "_" + interpolation);
  ASSERT_EQ(scene.animations.size(), 1u);
  RefSampler ref{interpolation, {}, values, rotation};
  for (float k : kKeys) ref.times.push_back(k);
  for (double t : kTimes) {
    apply_animations(scene, AnimationSelection{}, t);
    const NodeTransform& local = scene.nodes[0].local;
    const Value want = reference(ref, t);
    const std::string what = path + " " + interpolation + " at t=" + std::to_string(t);
    if (rotation) {
      glm::vec4 q = as_xyzw(local.rotation);
      // q and -q are one rotation; the spec does not fix the sign of an interpolated one.
      if (glm::dot(q, glm::vec4(float(want[0]), float(want[1]), float(want[2]), float(want[3]))) < 0) q = -q;
      expect_near(q, want, 4, 2e-5, what);
    } else {
      const glm::vec3 v = path == "translation" ? local.translation : local.scale;
      expect_near(glm::vec4(v, 0), want, 3, 2e-5, what);
    }
    // The untouched parts keep the file's values.
    if (path != "translation") EXPECT_EQ(local.translation, glm::vec3(0.1f, 0.2f, 0.3f)) << what;
    if (!rotation) EXPECT_EQ(as_xyzw(local.rotation), glm::vec4(0, 0, 0, 1)) << what;
  }
}

TEST(Animation, TranslationStep) { check_path("translation", "STEP"); }
TEST(Animation, TranslationLinear) { check_path("translation", "LINEAR"); }
TEST(Animation, TranslationCubicSpline) { check_path("translation", "CUBICSPLINE"); }
TEST(Animation, RotationStep) { check_path("rotation", "STEP"); }
TEST(Animation, RotationLinearTakesTheShorterArc) { check_path("rotation", "LINEAR"); }
TEST(Animation, RotationCubicSpline) { check_path("rotation", "CUBICSPLINE"); }
TEST(Animation, ScaleStep) { check_path("scale", "STEP"); }
TEST(Animation, ScaleLinear) { check_path("scale", "LINEAR"); }
TEST(Animation, ScaleCubicSpline) { check_path("scale", "CUBICSPLINE"); }

TEST(Animation, ShorterArcMidpointIsBetweenTheKeys) {
  // 170 degrees about Y one way is 190 the other: halfway must be 85 degrees, not 275.
  AnimatedFile f;
  f.w.root(f.w.node("{\"mesh\":0}"));
  const double h = 0.5 * 170.0 * M_PI / 180.0;
  f.animation("turn", {f.sampler(f.times({0.0f, 1.0f}), f.values({{0, 0, 0, 1}, {0, -std::sin(h), 0, -std::cos(h)}}), "LINEAR")},
              {AnimatedFile::channel(0, 0, "rotation")});
  Scene scene = f.load("anim_shorter_arc");
  apply_animations(scene, AnimationSelection{}, 0.5);
  glm::quat q = scene.nodes[0].local.rotation;
  if (q.w < 0) q = -q;
  EXPECT_NEAR(2.0 * std::acos(double(q.w)) * 180.0 / M_PI, 85.0, 1e-3);
  EXPECT_GT(q.y, 0.0f);
}

TEST(Animation, NormalisedShortRotationOutput) {
  AnimatedFile f;
  f.w.root(f.w.node("{\"mesh\":0}"));
  // The third key lies across the second's hemisphere (their dot is negative).
  const std::vector<int16_t> raw = {0, 0, 0, 32767, 0, 23170, 0, 23170, -16384, 0, 0, -28377};
  const int out = f.w.accessor(f.w.view(raw), kShort, 3, "VEC4", true);
  f.animation("", {f.sampler(f.times(kKeys), out, "LINEAR")}, {AnimatedFile::channel(0, 0, "rotation")});
  Scene scene = f.load("anim_short_rotation");
  RefSampler ref{"LINEAR", {}, {}, true};
  for (float k : kKeys) ref.times.push_back(k);
  for (size_t k = 0; k < 3; ++k) {
    Value q;
    for (int c = 0; c < 4; ++c) q.push_back(std::max(raw[k * 4 + c] / 32767.0, -1.0));  // the spec's SHORT decoding
    ref.outputs.push_back(q);
  }
  for (double t : kTimes) {
    apply_animations(scene, AnimationSelection{}, t);
    glm::vec4 q = as_xyzw(scene.nodes[0].local.rotation);
    const Value want = reference(ref, t);
    if (glm::dot(q, glm::vec4(float(want[0]), float(want[1]), float(want[2]), float(want[3]))) < 0) q = -q;
    expect_near(q, want, 4, 2e-5, "short rotation at t=" + std::to_string(t));
  }
}

TEST(Animation, ChildWorldIsParentTimesChildAtTime) {
  AnimatedFile f;
  const int parent = f.w.node("{\"children\":[1],\"translation\":[0,1,0]}");
  f.w.node("{\"mesh\":0,\"translation\":[1,0,0]}");
  f.w.root(parent);
  const std::vector<Value> parent_t = {{0, 1, 0}, {2, 1, 0}}, parent_r = {{0, 0, 0, 1}, unit({0, 0, 1, 1})}, child_t = {{1, 0, 0}, {1, 0, -3}};
  const int keys = f.times({0.0f, 2.0f});
  f.animation("move", {f.sampler(keys, f.values(parent_t), "LINEAR"), f.sampler(keys, f.values(parent_r), "LINEAR"),
                       f.sampler(keys, f.values(child_t), "LINEAR")},
              {AnimatedFile::channel(0, 0, "translation"), AnimatedFile::channel(1, 0, "rotation"), AnimatedFile::channel(2, 1, "translation")});
  Scene scene = f.load("anim_hierarchy");
  for (double t : {0.0, 0.5, 1.3, 2.0}) {
    apply_animations(scene, AnimationSelection{}, t);
    RefSampler rt{"LINEAR", {0, 2}, parent_t}, rr{"LINEAR", {0, 2}, parent_r, true}, rc{"LINEAR", {0, 2}, child_t};
    const Value pt = reference(rt, t), pr = reference(rr, t), ct = reference(rc, t);
    const glm::mat4 p = glm::translate(glm::mat4(1.0f), glm::vec3(pt[0], pt[1], pt[2])) *
                        glm::mat4_cast(glm::quat(float(pr[3]), float(pr[0]), float(pr[1]), float(pr[2])));
    const glm::mat4 c = glm::translate(glm::mat4(1.0f), glm::vec3(ct[0], ct[1], ct[2]));
    const glm::mat4 want = p * c;
    ASSERT_EQ(scene.instances.size(), 1u);
    for (int col = 0; col < 4; ++col)
      for (int row = 0; row < 4; ++row) {
        EXPECT_NEAR(scene.nodes[0].world[col][row], p[col][row], 1e-5) << "t=" << t;
        EXPECT_NEAR(scene.nodes[1].world[col][row], want[col][row], 1e-5) << "t=" << t;
        EXPECT_NEAR(scene.instances[0].transform[col][row], want[col][row], 1e-5) << "t=" << t;
      }
  }
}

// Two animations on two nodes: "slide" moves node 0, "lift" node 1.
Scene two_animations(AnimatedFile& f) {
  f.w.root(f.w.node("{\"mesh\":0}"));
  f.w.root(f.w.node("{\"mesh\":0,\"translation\":[0,0,-1]}"));
  const int keys = f.times({0.0f, 1.0f});
  f.animation("slide", {f.sampler(keys, f.values({{0, 0, 0}, {4, 0, 0}}), "LINEAR")}, {AnimatedFile::channel(0, 0, "translation")});
  f.animation("lift", {f.sampler(keys, f.values({{0, 0, -1}, {0, 4, -1}}), "LINEAR")}, {AnimatedFile::channel(0, 1, "translation")});
  return f.load("anim_two");
}

TEST(Animation, SelectionByNameIndexAllAndNone) {
  AnimatedFile f;
  Scene scene = two_animations(f);
  ASSERT_EQ(scene.animations.size(), 2u);
  EXPECT_EQ(scene.animations[0].name, "slide");
  EXPECT_DOUBLE_EQ(scene.animations[1].duration(), 1.0);
  apply_animations(scene, select_animation(scene, "slide"), 0.5);
  EXPECT_EQ(scene.nodes[0].local.translation, glm::vec3(2, 0, 0));
  EXPECT_EQ(scene.nodes[1].local.translation, glm::vec3(0, 0, -1));
  apply_animations(scene, select_animation(scene, "1"), 0.5);
  EXPECT_EQ(scene.nodes[0].local.translation, glm::vec3(0, 0, 0));  // back to the rest pose
  EXPECT_EQ(scene.nodes[1].local.translation, glm::vec3(0, 2, -1));
  apply_animations(scene, select_animation(scene, "all"), 1.0);
  EXPECT_EQ(scene.nodes[0].local.translation, glm::vec3(4, 0, 0));
  EXPECT_EQ(scene.nodes[1].local.translation, glm::vec3(0, 4, -1));
  EXPECT_NEAR(scene.instances[0].transform[3][0], 4.0f, 1e-6);
  apply_animations(scene, select_animation(scene, "none"), 1.0);
  EXPECT_EQ(scene.nodes[0].local.translation, glm::vec3(0, 0, 0));
  EXPECT_EQ(scene.nodes[1].local.translation, glm::vec3(0, 0, -1));
  EXPECT_EQ(scene.instances[0].transform, glm::mat4(1.0f));
  for (const char* bad : {"walk", "2", "-1", ""}) {
    try {
      select_animation(scene, bad);
      ADD_FAILURE() << "no error for '" << bad << "'";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("no animation '" + std::string(bad) + "'"), std::string::npos) << e.what();
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Morph targets and skins (spec 3.7.2.2, 3.7.3), posed on the host (the bounds) as the spec says.

// A quad of four vertices at x = +-0.5, y = +-0.5 with two morph targets (target 0 moves every
// vertex by +1 in x, target 1 vertex 2 by +2 in y) and, where `joints` is given, skinned to two
// joints: vertices 0 and 1 on the first, 2 and 3 on the second.
struct DeformFile : AnimatedFile {
  int morph_mesh = -1;
  int skinned_mesh = -1;
  DeformFile() {
    const int pos = w.vec3s({{-0.5f, -0.5f, 0}, {0.5f, -0.5f, 0}, {0.5f, 0.5f, 0}, {-0.5f, 0.5f, 0}});
    const int nrm = w.vec3s({{0, 0, 1}, {0, 0, 1}, {0, 0, 1}, {0, 0, 1}});
    const int idx = w.indices({0, 1, 2, 0, 2, 3});
    const int t0 = w.vec3s({{1, 0, 0}, {1, 0, 0}, {1, 0, 0}, {1, 0, 0}});
    const int t1 = w.vec3s({{0, 0, 0}, {0, 0, 0}, {0, 2, 0}, {0, 0, 0}});
    std::string prim = primitive({{"POSITION", pos}, {"NORMAL", nrm}}, idx, 0);
    prim.pop_back();
    morph_mesh = w.mesh(prim + ",\"targets\":[{\"POSITION\":" + std::to_string(t0) + "},{\"POSITION\":" + std::to_string(t1) + "}]}", "morph");
    const std::vector<uint8_t> joints = {0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0};
    const int j = w.accessor(w.view(joints), kUByte, 4, "VEC4");
    const int wt = w.vec4s({{1, 0, 0, 0}, {1, 0, 0, 0}, {1, 0, 0, 0}, {1, 0, 0, 0}});
    skinned_mesh = w.mesh(primitive({{"POSITION", pos}, {"NORMAL", nrm}, {"JOINTS_0", j}, {"WEIGHTS_0", wt}}, idx, 0), "skinned");
  }
  // Two joint nodes under the root, the second at `joint1` with inverse bind matrices that undo
  // their rest translations; returns the first joint's node index.
  int add_skin(glm::vec3 joint0, glm::vec3 joint1) {
    const int a = w.node("{\"translation\":" + json_floats({joint0.x, joint0.y, joint0.z}) + "}");
    const int b = w.node("{\"translation\":" + json_floats({joint1.x, joint1.y, joint1.z}) + "}");
    w.root(a);
    w.root(b);
    std::vector<float> ibm;
    for (glm::vec3 t : {joint0, joint1}) {
      glm::mat4 m = glm::translate(glm::mat4(1.0f), -t);
      for (int k = 0; k < 16; ++k) ibm.push_back(m[k / 4][k % 4]);
    }
    const int bind = w.accessor(w.view(ibm), kFloat, 2, "MAT4");
    w.skins.push_back("{\"name\":\"rig\",\"joints\":[" + std::to_string(a) + "," + std::to_string(b) + "],\"inverseBindMatrices\":" + std::to_string(bind) + "}");
    return a;
  }
};

void expect_positions(const std::vector<glm::vec3>& got, const std::vector<glm::vec3>& want, const std::string& what) {
  ASSERT_EQ(got.size(), want.size()) << what;
  for (size_t i = 0; i < got.size(); ++i)
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[i][c], want[i][c], 1e-5) << what << " vertex " << i << " component " << c;
}

std::vector<glm::vec3> quad_with_weights(double w0, double w1) {
  std::vector<glm::vec3> q = {{-0.5f, -0.5f, 0}, {0.5f, -0.5f, 0}, {0.5f, 0.5f, 0}, {-0.5f, 0.5f, 0}};
  for (glm::vec3& v : q) v.x += float(w0);
  q[2].y += float(2.0 * w1);
  return q;
}

class MorphWeights : public ::testing::TestWithParam<const char*> {};

TEST_P(MorphWeights, FollowTheSamplerAndMoveTheVertices) {
  const std::string interpolation = GetParam();
  DeformFile f;
  f.w.root(f.w.node("{\"mesh\":" + std::to_string(f.morph_mesh) + ",\"translation\":[0,0,-1]}"));
  std::vector<Value> values = {{0.0, 1.0}, {1.0, 0.5}, {0.25, -0.5}};
  if (interpolation == "CUBICSPLINE") values = {{0.1, 0.0}, {0.0, 1.0}, {-0.3, 0.2}, {0.4, 0.1}, {1.0, 0.5}, {0.2, 0.3}, {0.0, 0.5}, {0.25, -0.5}, {-1.0, 0.0}};
  std::vector<float> flat;
  for (const Value& v : values) flat.insert(flat.end(), {float(v[0]), float(v[1])});
  const int out = f.w.accessor(f.w.view(flat), kFloat, flat.size(), "SCALAR");
  f.animation("morph", {f.sampler(f.times(kKeys), out, interpolation)}, {AnimatedFile::channel(0, 0, "weights")});
  Scene scene = f.load("anim_weights_" + interpolation);
  ASSERT_EQ(scene.deformations.size(), 1u);
  EXPECT_EQ(scene.deformations[0].target_count, 2u);
  // The quad's material emits: light sampling keeps the rest shape, and the loader says so once.
  ASSERT_EQ(scene.warnings.size(), 1u);
  EXPECT_NE(scene.warnings[0].find("emits light and deforms"), std::string::npos) << scene.warnings[0];
  RefSampler ref{interpolation, {}, values, false};
  for (float k : kKeys) ref.times.push_back(k);
  for (double t : kTimes) {
    apply_animations(scene, AnimationSelection{}, t);
    const Value want = reference(ref, t);
    const std::string what = interpolation + " at t=" + std::to_string(t);
    ASSERT_EQ(scene.nodes[0].weights.size(), 2u);
    EXPECT_NEAR(scene.nodes[0].weights[0], want[0], 2e-5) << what;
    EXPECT_NEAR(scene.nodes[0].weights[1], want[1], 2e-5) << what;
    expect_positions(scene.deformed_positions(scene.deformations[0]), quad_with_weights(want[0], want[1]), what);
    // Without a skin the node's transform still places the morphed mesh.
    EXPECT_EQ(scene.instances[0].transform[3], glm::vec4(0, 0, -1, 1)) << what;
  }
  apply_animations(scene, AnimationSelection::none(), 0.7);
  EXPECT_EQ(scene.nodes[0].weights, std::vector<float>({0.0f, 0.0f})) << "no animation: the rest weights (zeros)";
}

INSTANTIATE_TEST_SUITE_P(Interpolations, MorphWeights, ::testing::Values("STEP", "LINEAR", "CUBICSPLINE"));

TEST(Morph, RestWeightsComeFromTheNodeElseTheMesh) {
  for (int from_node = 0; from_node < 2; ++from_node) {
    DeformFile f;
    f.w.meshes[f.morph_mesh].insert(1, "\"weights\":[0.5,0.25],");
    f.w.root(f.w.node("{\"mesh\":" + std::to_string(f.morph_mesh) + (from_node ? ",\"weights\":[1,0]" : "") + "}"));
    Scene scene = f.load(from_node ? "morph_node_weights" : "morph_mesh_weights");
    const std::vector<float> want = from_node ? std::vector<float>{1.0f, 0.0f} : std::vector<float>{0.5f, 0.25f};
    EXPECT_EQ(scene.nodes[0].weights, want);
    expect_positions(scene.deformed_positions(scene.deformations[0]), quad_with_weights(want[0], want[1]), from_node ? "node" : "mesh");
  }
}

TEST(Skin, JointsMoveTheirVerticesAndTheMeshNodeTransformIsIgnored) {
  DeformFile f;
  const int joint0 = f.add_skin({0, 0, 0}, {0, 1, 0});
  f.w.root(f.w.node("{\"mesh\":" + std::to_string(f.skinned_mesh) + ",\"skin\":0,\"translation\":[5,5,5],\"scale\":[3,3,3]}"));
  // The second joint turns 90 degrees about z over a second, about its own origin (0, 1, 0).
  const float h = std::sqrt(0.5f);
  f.animation("bend", {f.sampler(f.times({0.0f, 1.0f}), f.values({{0, 0, 0, 1}, {0, 0, h, h}}), "LINEAR")},
              {AnimatedFile::channel(0, joint0 + 1, "rotation")});
  Scene scene = f.load("skin_bend");
  ASSERT_EQ(scene.deformations.size(), 1u);
  ASSERT_EQ(scene.skins.size(), 1u);
  EXPECT_EQ(scene.skins[0].label, "skin 0 'rig'");
  const Deformation& d = scene.deformations[0];
  const std::vector<glm::vec3> rest = {{-0.5f, -0.5f, 0}, {0.5f, -0.5f, 0}, {0.5f, 0.5f, 0}, {-0.5f, 0.5f, 0}};
  apply_animations(scene, AnimationSelection{}, 0.0);
  expect_positions(scene.deformed_positions(d), rest, "rest");
  EXPECT_EQ(scene.instances[d.instance].transform, glm::mat4(1.0f));
  apply_animations(scene, AnimationSelection{}, 1.0);
  // Vertices 2 and 3 turn about (0, 1, 0): (x, y) -> (-(y - 1), x) + (0, 1).
  expect_positions(scene.deformed_positions(d), {rest[0], rest[1], {0.5f, 1.5f, 0}, {0.5f, 0.5f, 0}}, "bent");
  EXPECT_NEAR(scene.bounds_max.y, 1.5f, 1e-5) << "the bounds follow the posed vertices";
}

// glTF makes inverseBindMatrices optional (identity matrices): such a skin moves its vertices by
// the joints' world matrices alone.
TEST(Skin, WithoutInverseBindMatricesTheJointsWorldMatricesApply) {
  DeformFile f;
  const int joint = f.w.node("{\"translation\":[0,2,0]}");
  f.w.root(joint);
  f.w.skins.push_back("{\"joints\":[" + std::to_string(joint) + "," + std::to_string(joint) + "]}");
  f.w.root(f.w.node("{\"mesh\":" + std::to_string(f.skinned_mesh) + ",\"skin\":0}"));
  Scene scene = f.load("skin_no_ibm");
  ASSERT_EQ(scene.deformations.size(), 1u);
  std::vector<glm::vec3> want = {{-0.5f, 1.5f, 0}, {0.5f, 1.5f, 0}, {0.5f, 2.5f, 0}, {-0.5f, 2.5f, 0}};
  expect_positions(scene.deformed_positions(scene.deformations[0]), want, "joints at (0, 2, 0), identity inverse binds");
}

struct DeformBadCase {
  const char* name;
  const char* expect;  // in the message
  void (*build)(DeformFile&);
};

const DeformBadCase kDeformBadCases[] = {
    {"joint_out_of_range", "names joint 1 of skin 0 'rig', which has 1", [](DeformFile& f) {
       const std::vector<float> identity = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
       f.w.skins.push_back("{\"name\":\"rig\",\"joints\":[0],\"inverseBindMatrices\":" + std::to_string(f.w.accessor(f.w.view(identity), kFloat, 1, "MAT4")) + "}");
       f.w.root(f.w.node("{\"mesh\":" + std::to_string(f.skinned_mesh) + ",\"skin\":0}"));
     }},
    {"weights_of_wrong_count", "animation 0 'bad' sampler 0: 3 output weights", [](DeformFile& f) {
       f.w.root(f.w.node("{\"mesh\":" + std::to_string(f.morph_mesh) + "}"));
       f.animation("bad", {f.sampler(f.times({0, 1}), f.times({0, 1, 1}), "LINEAR")}, {AnimatedFile::channel(0, 0, "weights")});
     }},
    {"weights_without_targets", "animation 0 'bad' channel 0: animates the weights of node 0", [](DeformFile& f) {
       f.w.root(f.w.node("{\"mesh\":0}"));
       f.animation("bad", {f.sampler(f.times({0, 1}), f.times({0, 1}), "LINEAR")}, {AnimatedFile::channel(0, 0, "weights")});
     }},
    {"node_weights_count", "node 0 has 3 weights for mesh 'morph' of 2 morph targets", [](DeformFile& f) {
       f.w.root(f.w.node("{\"mesh\":" + std::to_string(f.morph_mesh) + ",\"weights\":[1,0,0]}"));
     }},
    {"skin_joint_missing", "skin 0: joint node 9 does not exist", [](DeformFile& f) {
       const std::vector<float> identity = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
       f.w.skins.push_back("{\"joints\":[9],\"inverseBindMatrices\":" + std::to_string(f.w.accessor(f.w.view(identity), kFloat, 1, "MAT4")) + "}");
       f.w.root(f.w.node("{\"mesh\":" + std::to_string(f.skinned_mesh) + ",\"skin\":0}"));
     }},
};

class DeformBadInput : public ::testing::TestWithParam<DeformBadCase> {};

TEST_P(DeformBadInput, IsOneInputErrorNamingTheFile) {
  DeformFile f;
  GetParam().build(f);
  const std::string file = f.w.write_gltf(std::string("deform_bad_") + GetParam().name);
  try {
    load_scene(file);
    ADD_FAILURE() << "loaded without an error";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind(file + ": ", 0), 0u) << m;
    EXPECT_NE(m.find(GetParam().expect), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  }
}

INSTANTIATE_TEST_SUITE_P(Cases, DeformBadInput, ::testing::ValuesIn(kDeformBadCases),
                         [](const ::testing::TestParamInfo<DeformBadCase>& i) { return std::string(i.param.name); });

// ---------------------------------------------------------------------------------------------
// Bad input: one InputError line naming the file and the animation.

struct BadCase {
  const char* name;
  void (*build)(AnimatedFile&);
};

const BadCase kBadCases[] = {
    {"not_increasing", [](AnimatedFile& f) { f.animation("bad", {f.sampler(f.times({0, 1, 1}), f.values({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}), "LINEAR")}, {AnimatedFile::channel(0, 0, "translation")}); }},
    {"decreasing", [](AnimatedFile& f) { f.animation("bad", {f.sampler(f.times({0, 2, 1}), f.values({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}), "STEP")}, {AnimatedFile::channel(0, 0, "translation")}); }},
    {"count_mismatch", [](AnimatedFile& f) { f.animation("bad", {f.sampler(f.times({0, 1}), f.values({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}), "LINEAR")}, {AnimatedFile::channel(0, 0, "translation")}); }},
    {"cubic_not_3x", [](AnimatedFile& f) { f.animation("bad", {f.sampler(f.times({0, 1}), f.values({{0, 0, 0}, {1, 0, 0}}), "CUBICSPLINE")}, {AnimatedFile::channel(0, 0, "scale")}); }},
    {"missing_node", [](AnimatedFile& f) { f.animation("bad", {f.sampler(f.times({0, 1}), f.values({{0, 0, 0}, {1, 0, 0}}), "LINEAR")}, {AnimatedFile::channel(0, 7, "translation")}); }},
    {"sampler_out_of_range", [](AnimatedFile& f) { f.animation("bad", {f.sampler(f.times({0, 1}), f.values({{0, 0, 0}, {1, 0, 0}}), "LINEAR")}, {AnimatedFile::channel(1, 0, "translation")}); }},
    {"unknown_path", [](AnimatedFile& f) { f.animation("bad", {f.sampler(f.times({0, 1}), f.values({{0, 0, 0}, {1, 0, 0}}), "LINEAR")}, {AnimatedFile::channel(0, 0, "position")}); }},
    {"unknown_interpolation", [](AnimatedFile& f) { f.animation("bad", {f.sampler(f.times({0, 1}), f.values({{0, 0, 0}, {1, 0, 0}}), "SMOOTH")}, {AnimatedFile::channel(0, 0, "translation")}); }},
    {"nan_time", [](AnimatedFile& f) { f.animation("bad", {f.sampler(f.times({0, std::numeric_limits<float>::quiet_NaN()}), f.values({{0, 0, 0}, {1, 0, 0}}), "LINEAR")}, {AnimatedFile::channel(0, 0, "translation")}); }},
    {"inf_value", [](AnimatedFile& f) { f.animation("bad", {f.sampler(f.times({0, 1}), f.values({{0, 0, 0}, {HUGE_VAL, 0, 0}}), "LINEAR")}, {AnimatedFile::channel(0, 0, "translation")}); }},
    {"rotation_vec3", [](AnimatedFile& f) { f.animation("bad", {f.sampler(f.times({0, 1}), f.values({{0, 0, 0}, {1, 0, 0}}), "LINEAR")}, {AnimatedFile::channel(0, 0, "rotation")}); }},
    {"matrix_target", [](AnimatedFile& f) {
       const int node = f.w.node("{\"matrix\":[1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]}");
       f.animation("bad", {f.sampler(f.times({0, 1}), f.values({{0, 0, 0}, {1, 0, 0}}), "LINEAR")}, {AnimatedFile::channel(0, node, "translation")});
     }},
    {"unnamed", [](AnimatedFile& f) { f.animation("", {f.sampler(f.times({1, 0}), f.values({{0, 0, 0}, {1, 0, 0}}), "LINEAR")}, {AnimatedFile::channel(0, 0, "translation")}); }},
};

class AnimationBadInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(AnimationBadInput, IsOneInputErrorNamingTheAnimation) {
  AnimatedFile f;
  f.w.root(f.w.node("{\"mesh\":0}"));
  GetParam().build(f);
  const std::string file = f.w.write_gltf(std::string("anim_bad_") + GetParam().name);
  try {
    load_scene(file);
    ADD_FAILURE() << "loaded without an error";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m.rfind(file + ": ", 0), 0u) << m;
    EXPECT_NE(m.find(std::string(GetParam().name) == "unnamed" ? "animation 0" : "animation 0 'bad'"), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  }
}

INSTANTIATE_TEST_SUITE_P(Cases, AnimationBadInput, ::testing::ValuesIn(kBadCases),
                         [](const ::testing::TestParamInfo<BadCase>& i) { return std::string(i.param.name); });

// ---------------------------------------------------------------------------------------------
// rfpt render --animation / --time

TEST(AnimationCli, TimeMovesTheImageAndBadAnimationExitsTwo) {
  AnimatedFile f;
  f.add_camera();
  f.w.root(f.w.node("{\"mesh\":0}"));
  f.animation("slide", {f.sampler(f.times({0.0f, 1.0f}), f.values({{-0.6, 0, 0}, {0.6, 0, 0}}), "LINEAR")},
              {AnimatedFile::channel(0, 1, "translation")});
  const std::string file = f.w.write_gltf("anim_cli");
  auto render = [&](const std::string& stem, std::vector<std::string> extra) {
    std::vector<std::string> a{"render", file, "--out", output_path(stem + ".exr"), "--size", "24x16", "--spp", "1", "--env", "none", "--quiet"};
    a.insert(a.end(), extra.begin(), extra.end());
    return run_rfpt(a);
  };
  RunResult r0 = render("anim_cli_t0", {"--time", "0"}), r1 = render("anim_cli_t1", {"--time", "1", "--animation", "slide"});
  ASSERT_EQ(r0.exit_code, 0) << r0;
  ASSERT_EQ(r1.exit_code, 0) << r1;
  RgbImage a = read_exr(output_path("anim_cli_t0.exr")), b = read_exr(output_path("anim_cli_t1.exr"));
  ASSERT_EQ(a.rgb.size(), b.rgb.size());
  // The quad's pixels: left half at t = 0, right half at t = 1.
  auto half = [](const RgbImage& img, bool right) {
    double sum = 0;
    for (int y = 0; y < img.height; ++y)
      for (int x = right ? img.width / 2 : 0; x < (right ? img.width : img.width / 2); ++x) sum += img.rgb[(size_t(y) * img.width + x) * 3];
    return sum;
  };
  EXPECT_GT(half(a, false), half(a, true)) << "t=0 should light the left half";
  EXPECT_GT(half(b, true), half(b, false)) << "t=1 should light the right half";

  // Without --time and --animation the file plays all its animations at t = 0, as a player
  // shows it; --animation none renders its nodes' own transforms, the rest pose (the quad centred).
  RunResult dflt = render("anim_cli_default", {}), none = render("anim_cli_none", {"--animation", "none"});
  ASSERT_EQ(dflt.exit_code, 0) << dflt;
  ASSERT_EQ(none.exit_code, 0) << none;
  RgbImage c = read_exr(output_path("anim_cli_default.exr")), d = read_exr(output_path("anim_cli_none.exr"));
  EXPECT_EQ(c.rgb, a.rgb) << "the default is not all animations at t = 0";
  EXPECT_NE(d.rgb, a.rgb) << "the rest pose is not the pose at t = 0";
  EXPECT_NEAR(half(d, false), half(d, true), 0.25 * (half(d, false) + half(d, true)));

  RunResult bad = render("anim_cli_bad", {"--animation", "walk"});
  EXPECT_EQ(bad.exit_code, 2) << bad;
  EXPECT_EQ(bad.err.rfind("rfpt: error: ", 0), 0u) << bad;
  EXPECT_EQ(bad.err.find('\n'), bad.err.size() - 1) << bad;
  EXPECT_NE(bad.err.find("no animation 'walk'"), std::string::npos) << bad;
  RunResult bad_time = render("anim_cli_bad_time", {"--time", "nan"});
  EXPECT_EQ(bad_time.exit_code, 2) << bad_time;
  RunResult bad_file = run_rfpt({"render", f.w.write_gltf("anim_cli_unused"), "--out", output_path("x.exr"), "--animation", "3", "--quiet"});
  EXPECT_EQ(bad_file.exit_code, 2) << bad_file;

  RunResult help = run_rfpt({"render", "--help"});
  EXPECT_NE(help.out.find("--animation"), std::string::npos);
  EXPECT_NE(help.out.find("--time T"), std::string::npos);
}

}  // namespace
}  // namespace rfpt::test
