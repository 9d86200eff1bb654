#pragma once
// GPU timestamp queries around named passes of one command buffer.
#include <map>
#include <string>
#include <vector>

#include "vk/context.h"

namespace rfpt::vk {

class GpuTimer {
 public:
  GpuTimer(const Context& ctx, uint32_t max_spans = 1024);
  void reset(VkCommandBuffer cmd);
  void begin(VkCommandBuffer cmd, const std::string& pass);
  void end(VkCommandBuffer cmd, const std::string& pass);
  // After the command buffer completed: adds each pass's milliseconds into totals.
  void collect(std::map<std::string, double>& totals_ms);
  // After the command buffer completed: every span's milliseconds, in recording order.
  std::vector<std::pair<std::string, double>> spans_ms();

 private:
  const Context& ctx_;
  Unique<VkQueryPool> pool_;
  uint32_t max_queries_;
  uint32_t used_ = 0;
  std::vector<std::pair<std::string, uint32_t>> spans_;  // pass, first query
  std::map<std::string, int> open_;                       // pass -> span index awaiting end(), or -1
};

}  // namespace rfpt::vk
