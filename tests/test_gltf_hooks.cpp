// The loader's per-node hook (engine/scene/gltf_internal.h), which files reading node-attached
// data (lights) build on: every visited node, parents first, with its world matrix.
#include <gtest/gtest.h>

#include <vector>

#include <glm/glm.hpp>

#include "gltf_test_writer.h"
#include "scene/gltf_internal.h"

namespace rfpt::test {
namespace {

TEST(GltfHooks, EveryNodeWithItsWorldMatrix) {
  GltfWriter w;
  int pos = w.vec3s({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
  int mesh = w.mesh(primitive({{"POSITION", pos}}));
  w.node("{\"name\":\"parent\",\"translation\":[1,2,3],\"children\":[1,2]}");
  w.node("{\"name\":\"child\",\"mesh\":" + std::to_string(mesh) + ",\"scale\":[2,2,2]}");
  w.node("{\"name\":\"empty\",\"translation\":[0,0,-5]}");
  w.root(0);
  std::string path = w.write_gltf("hooks");
  tinygltf::TinyGLTF parser;
  tinygltf::Model model;
  std::string err, warn;
  ASSERT_TRUE(parser.LoadASCIIFromFile(&model, &err, &warn, path)) << err;
  LoadOptions options;
  options.scale = 0.5f;
  gltf::Loader loader(model, path, options);
  std::vector<std::pair<int, glm::mat4>> seen;
  loader.node_hooks.push_back([&](int index, const tinygltf::Node& node, const glm::mat4& world) {
    EXPECT_EQ(&node, &model.nodes[index]);
    seen.emplace_back(index, world);
  });
  loader.run();
  ASSERT_EQ(seen.size(), 3u);
  EXPECT_EQ(seen[0].first, 0);
  EXPECT_EQ(seen[1].first, 1);
  EXPECT_EQ(seen[2].first, 2);
  auto near = [](glm::vec3 a, glm::vec3 b) { return glm::length(a - b) < 1e-6f; };
  EXPECT_TRUE(near(glm::vec3(seen[0].second[3]), glm::vec3(0.5f, 1.0f, 1.5f)));   // scene scale 0.5 applies
  EXPECT_TRUE(near(glm::vec3(seen[1].second[0]), glm::vec3(1.0f, 0.0f, 0.0f)));   // 0.5 * 2
  EXPECT_TRUE(near(glm::vec3(seen[2].second[3]), glm::vec3(0.5f, 1.0f, -1.0f)));  // parent + (0, 0, -5) * 0.5
  EXPECT_EQ(loader.scene.instances.size(), 1u);
}

}  // namespace
}  // namespace rfpt::test
