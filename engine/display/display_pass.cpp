#include "display/display_pass.h"

#include <algorithm>
#include <cstring>

#include "shaders/shared.h"

namespace rfpt {

namespace {
const char* kViewNames[] = {"color", "radius", "variance", "albedo", "normal", "history"};
static_assert(sizeof(kViewNames) / sizeof(kViewNames[0]) == RFPT_VIEW_COUNT);
const VkFormat kFormat = VK_FORMAT_R8G8B8A8_UNORM;  // matches layout(rgba8) in display.comp
}  // namespace

const char* display_view_name(DisplayView v) { return kViewNames[uint32_t(v) % RFPT_VIEW_COUNT]; }

std::string display_view_names() {
  std::string s;
  for (const char* n : kViewNames) s += (s.empty() ? "" : ", ") + std::string(n);
  return s;
}

bool parse_display_view(const std::string& name, DisplayView* out) {
  for (uint32_t i = 0; i < RFPT_VIEW_COUNT; ++i)
    if (name == kViewNames[i]) {
      *out = DisplayView(i);
      return true;
    }
  return false;
}

DisplayView next_display_view(DisplayView v, int step) {
  int n = int(RFPT_VIEW_COUNT);
  return DisplayView(uint32_t(((int(v) + step) % n + n) % n));
}

DisplayPass::DisplayPass(const vk::Context& ctx, const DisplaySources& src)
    : ctx_(ctx), width_(src.width), height_(src.height), sources_(src) {
  if (!src.accum || !src.aux || width_ == 0 || height_ == 0) throw std::runtime_error("internal error: display sources missing");
  VkFormatProperties fp;
  vkGetPhysicalDeviceFormatProperties(ctx.physical(), kFormat, &fp);
  const VkFormatFeatureFlags need = VK_FORMAT_FEATURE_STORAGE_IMAGE_BIT | VK_FORMAT_FEATURE_BLIT_SRC_BIT | VK_FORMAT_FEATURE_TRANSFER_SRC_BIT;
  if ((fp.optimalTilingFeatures & need) != need) throw DeviceError(ctx.device_name() + " cannot store to and blit from R8G8B8A8_UNORM images");

  const VkBufferUsageFlags sb = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;
  dummy_ = vk::Buffer(ctx, 16, sb, false);
  overlay_ = vk::Buffer(ctx, kOverlayMaxWidth * kOverlayMaxHeight, sb, true);
  std::memset(overlay_.mapped(), 0, kOverlayMaxWidth * kOverlayMaxHeight);

  image_ = vk::Image(ctx, width_, height_, kFormat, VK_IMAGE_USAGE_STORAGE_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT);

  const auto SB = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
  pipeline_ = vk::ComputePipeline(ctx, "display",
                                  {{RFPT_DISPLAY_BINDING_ACCUM, SB},
                                   {RFPT_DISPLAY_BINDING_AUX, SB},
                                   {RFPT_DISPLAY_BINDING_AOV, SB},
                                   {RFPT_DISPLAY_BINDING_FILTERED, SB},
                                   {RFPT_DISPLAY_BINDING_HUD, SB},
                                   {RFPT_DISPLAY_BINDING_OUT, VK_DESCRIPTOR_TYPE_STORAGE_IMAGE}},
                                  sizeof(gpu::DisplayConstants));
  set_ = vk::DescriptorSet(ctx, pipeline_);
  set_.buffer(RFPT_DISPLAY_BINDING_ACCUM, *src.accum);
  set_.buffer(RFPT_DISPLAY_BINDING_AUX, *src.aux);
  set_.buffer(RFPT_DISPLAY_BINDING_AOV, src.rf_aov ? *src.rf_aov : dummy_);
  set_.buffer(RFPT_DISPLAY_BINDING_FILTERED, src.filtered ? *src.filtered : dummy_);
  set_.buffer(RFPT_DISPLAY_BINDING_HUD, overlay_);
  set_.storage_image(RFPT_DISPLAY_BINDING_OUT, image_.view());
}

void DisplayPass::set_overlay(const std::vector<uint8_t>& coverage, uint32_t w, uint32_t h, uint32_t x, uint32_t y) {
  // Clipped to the buffer and to the image; rows are repacked at the clipped width.
  uint32_t cw = std::min({w, kOverlayMaxWidth, x < width_ ? width_ - x : 0u});
  uint32_t ch = std::min({h, kOverlayMaxHeight, y < height_ ? height_ - y : 0u});
  if (coverage.size() < size_t(w) * h) cw = ch = 0;
  auto* dst = static_cast<uint8_t*>(overlay_.mapped());
  for (uint32_t r = 0; r < ch; ++r) std::memcpy(dst + size_t(r) * cw, coverage.data() + size_t(r) * w, cw);
  overlay_w_ = cw;
  overlay_h_ = ch;
  overlay_x_ = x;
  overlay_y_ = y;
}

void DisplayPass::record(VkCommandBuffer cmd, const DisplaySettings& s, bool overlay) const {
  VkImageMemoryBarrier b{VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER};
  b.srcAccessMask = VK_ACCESS_TRANSFER_READ_BIT;  // the previous frame's blit or copy
  b.dstAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
  b.oldLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  b.newLayout = VK_IMAGE_LAYOUT_GENERAL;
  b.srcQueueFamilyIndex = b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  b.image = image_.get();
  b.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
  // The renderer's writes to the accumulation were made visible by its own submission's fence
  // wait only to the host, so the device-side dependency is stated here as well.
  VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_HOST_WRITE_BIT;
  mb.dstAccessMask = VK_ACCESS_SHADER_READ_BIT;
  vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT | ctx_.shader_stages() | VK_PIPELINE_STAGE_HOST_BIT,
                       VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 1, &mb, 0, nullptr, 1, &b);

  gpu::DisplayConstants pc{};
  pc.width = width_;
  pc.height = height_;
  pc.view = uint32_t(s.view);
  pc.flags = (sources_.filtered ? RFPT_DISPLAY_FLAG_FILTERED : 0u) | (sources_.has_rf_aov ? RFPT_DISPLAY_FLAG_HAS_AOV : 0u) |
             (overlay && overlay_w_ && overlay_h_ ? RFPT_DISPLAY_FLAG_HUD : 0u) | (s.linear_out ? RFPT_DISPLAY_FLAG_LINEAR_OUT : 0u);
  pc.exposure = s.exposure;
  pc.heat_max = s.heat_max;
  pc.history_max = s.history_max;
  pc.hud_x = overlay_x_;
  pc.hud_y = overlay_y_;
  pc.hud_width = overlay_w_;
  pc.hud_height = overlay_h_;
  vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline_.get());
  VkDescriptorSet ds = set_.get();
  vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline_.layout(), 0, 1, &ds, 0, nullptr);
  vkCmdPushConstants(cmd, pipeline_.layout(), VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(pc), &pc);
  vkCmdDispatch(cmd, (width_ + RFPT_WORKGROUP_X - 1) / RFPT_WORKGROUP_X, (height_ + RFPT_WORKGROUP_Y - 1) / RFPT_WORKGROUP_Y, 1);

  b.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
  b.dstAccessMask = VK_ACCESS_TRANSFER_READ_BIT;
  b.oldLayout = VK_IMAGE_LAYOUT_GENERAL;
  b.newLayout = VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL;
  vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 0, nullptr, 0, nullptr, 1, &b);
}

std::vector<uint8_t> DisplayPass::capture(const DisplaySettings& s) const {
  DisplaySettings plain = s;
  plain.linear_out = false;
  VkDeviceSize bytes = VkDeviceSize(width_) * height_ * 4;
  vk::Buffer staging(ctx_, bytes, VK_BUFFER_USAGE_TRANSFER_DST_BIT, true);
  vk::submit_now(ctx_, [&](VkCommandBuffer cmd) {
    record(cmd, plain, false);
    VkBufferImageCopy region{};
    region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    region.imageExtent = {width_, height_, 1};
    vkCmdCopyImageToBuffer(cmd, image_.get(), VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, staging.get(), 1, &region);
    vk::buffer_barrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_HOST_BIT, VK_ACCESS_HOST_READ_BIT);
  });
  std::vector<uint8_t> rgb(size_t(width_) * height_ * 3);
  const auto* src = static_cast<const uint8_t*>(staging.mapped());
  for (size_t i = 0; i < size_t(width_) * height_; ++i)
    for (int c = 0; c < 3; ++c) rgb[i * 3 + c] = src[i * 4 + c];
  return rgb;
}

}  // namespace rfpt
