// RFPT_BVH_PREP sets the BVH preparation levers of the scenes the command-line tools load
// (apps/scene_options.h, through LoadOptions::bvh); the engine itself reads no environment.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "scene/bvh_prep.h"
#include "scene/gpu_scene.h"
#include "subprocess.h"
#include "test_support.h"

namespace rfpt::test {
namespace {

TEST(BvhPrepEnvironment, LoadOptionsCarryTheLeversIntoTheScene) {
  LoadOptions o;
  o.bvh = parse_bvh_prep("flatten,nocompact");
  Scene s = load_scene("builtin:cornell", o);
  EXPECT_TRUE(s.bvh.flatten);
  EXPECT_FALSE(s.bvh.compact);
  EXPECT_FALSE(load_scene("builtin:cornell").bvh.flatten);
}

TEST(BvhPrepEnvironment, TheCommandLineReadsIt) {
  const std::string out = output_path("bvh_prep_env.exr");
  const std::vector<std::string> args{"render", "builtin:cornell", "--out", out, "--size", "8x8", "--spp", "1", "--quiet"};
  RunResult bad = run_rfpt(args, {{"RFPT_BVH_PREP", "nosuchlever"}}, 60.0);
  EXPECT_EQ(bad.exit_code, 2) << bad;
  EXPECT_NE(bad.err.find("RFPT_BVH_PREP: unknown lever 'nosuchlever'"), std::string::npos) << bad;
  RunResult good = run_rfpt(args, {{"RFPT_BVH_PREP", "flatten,nocompact"}}, 60.0);
  EXPECT_EQ(good.exit_code, 0) << good;
}

class BvhPrepEnvironmentDevice : public GpuTest {};

TEST_F(BvhPrepEnvironmentDevice, TheEngineDoesNotReadIt) {
  Scene scene = load_scene("builtin:cornell");
  const char* was = std::getenv("RFPT_BVH_PREP");
  const std::string saved = was ? was : "";
  setenv("RFPT_BVH_PREP", "flatten,nocompact", 1);
  GpuScene gpu(ctx(), scene);
  if (was) setenv("RFPT_BVH_PREP", saved.c_str(), 1);
  else unsetenv("RFPT_BVH_PREP");
  EXPECT_FALSE(gpu.build_stats().options.flatten);
  EXPECT_TRUE(gpu.build_stats().options.compact);
  EXPECT_EQ(gpu.build_stats().prep.instances_flattened, 0u);
  // The levers, where the scene asks for them, do flatten this scene.
  scene.bvh.flatten = true;
  EXPECT_GT(GpuScene(ctx(), scene).build_stats().prep.instances_flattened, 0u);
}

}  // namespace
}  // namespace rfpt::test
