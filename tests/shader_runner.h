#pragma once
// Runs a test-only compute shader (shaders/test_*.comp) with one output and one input storage
// buffer and a push-constant block, and reads the output back.
#include <algorithm>
#include <cstring>
#include <vector>

#include "shaders/shared.h"
#include "vk/pipeline.h"

namespace rfpt::test {

template <typename Push, typename Out, typename In>
std::vector<Out> run_test_shader(const vk::Context& ctx, const char* shader, const Push& push, uint32_t count,
                                 const std::vector<In>& input, size_t input_elements = 0) {
  const auto SB = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
  vk::ComputePipeline pipe(ctx, shader, {{RFPT_TEST_BINDING_OUT, SB}, {RFPT_TEST_BINDING_IN, SB}}, sizeof(Push));
  vk::DescriptorSet set(ctx, pipe);
  vk::Buffer out(ctx, sizeof(Out) * count, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true);
  size_t in_count = std::max<size_t>({input.size(), input_elements, 1});
  vk::Buffer in(ctx, sizeof(In) * in_count, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, true);
  if (!input.empty()) std::memcpy(in.mapped(), input.data(), sizeof(In) * input.size());
  set.buffer(RFPT_TEST_BINDING_OUT, out);
  set.buffer(RFPT_TEST_BINDING_IN, in);
  vk::submit_now(ctx, [&](VkCommandBuffer cmd) {
    pipe.dispatch(cmd, set.get(), &push, sizeof(Push), count, 1, RFPT_TEST_WORKGROUP, 1);
    vk::buffer_barrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_ACCESS_SHADER_WRITE_BIT, VK_PIPELINE_STAGE_HOST_BIT,
                       VK_ACCESS_HOST_READ_BIT);
  });
  std::vector<Out> result(count);
  std::memcpy(result.data(), out.mapped(), sizeof(Out) * count);
  return result;
}

}  // namespace rfpt::test
