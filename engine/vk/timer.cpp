#include "vk/timer.h"

namespace rfpt::vk {

GpuTimer::GpuTimer(const Context& ctx, uint32_t max_spans) : ctx_(ctx), max_queries_(max_spans * 2) {
  if (!ctx.timestamps_supported()) return;
  VkDevice dev = ctx.device();
  VkQueryPoolCreateInfo ci{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
  ci.queryType = VK_QUERY_TYPE_TIMESTAMP;
  ci.queryCount = max_queries_;
  VkQueryPool p;
  check(vkCreateQueryPool(dev, &ci, nullptr, &p), "vkCreateQueryPool");
  pool_ = Unique<VkQueryPool>(p, [dev](VkQueryPool x) { vkDestroyQueryPool(dev, x, nullptr); });
}

void GpuTimer::reset(VkCommandBuffer cmd) {
  used_ = 0;
  spans_.clear();
  open_.clear();
  if (pool_) vkCmdResetQueryPool(cmd, pool_, 0, max_queries_);
}

void GpuTimer::begin(VkCommandBuffer cmd, const std::string& pass) {
  open_[pass] = -1;
  if (!pool_ || used_ + 2 > max_queries_) return;  // out of queries: this span goes untimed
  open_[pass] = (int)spans_.size();
  spans_.push_back({pass, used_});
  vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, pool_, used_);
  used_ += 2;
}

void GpuTimer::end(VkCommandBuffer cmd, const std::string& pass) {
  auto it = open_.find(pass);
  if (!pool_ || it == open_.end() || it->second < 0) return;
  vkCmdWriteTimestamp(cmd, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, pool_, spans_[it->second].second + 1);
  it->second = -1;
}

std::vector<std::pair<std::string, double>> GpuTimer::spans_ms() {
  std::vector<std::pair<std::string, double>> out;
  if (!pool_ || used_ == 0) return out;
  std::vector<uint64_t> t(used_);
  check(vkGetQueryPoolResults(ctx_.device(), pool_, 0, used_, t.size() * 8, t.data(), 8,
                              VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT),
        "vkGetQueryPoolResults");
  for (auto& [pass, q] : spans_) out.push_back({pass, double(t[q + 1] - t[q]) * ctx_.timestamp_period_ns() * 1e-6});
  return out;
}

void GpuTimer::collect(std::map<std::string, double>& totals_ms) {
  for (auto& [pass, ms] : spans_ms()) totals_ms[pass] += ms;
}

}  // namespace rfpt::vk
