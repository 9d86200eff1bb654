#include "test_support.h"

#include <filesystem>

namespace rfpt::test {

void GpuTest::SetUp() {
  vk::ContextOptions o;
  o.validation = true;
  o.quiet = true;
  ctx_ = std::make_unique<vk::Context>(o);
}

void GpuTest::TearDown() {
  ASSERT_TRUE(ctx_);
  ctx_->wait_idle();
  EXPECT_EQ(ctx_->validation_message_count(), 0u) << "Vulkan validation reported messages (see stderr)";
  ctx_.reset();
}

std::string source_path(const std::string& relative) { return std::string(RFPT_SOURCE_DIR) + "/" + relative; }

std::string output_path(const std::string& name) {
  std::filesystem::create_directories(RFPT_TEST_OUTPUT_DIR);
  return std::string(RFPT_TEST_OUTPUT_DIR) + "/" + name;
}

}  // namespace rfpt::test
