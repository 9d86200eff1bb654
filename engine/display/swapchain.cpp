#include "display/swapchain.h"

#include <algorithm>

namespace rfpt {

Swapchain::Swapchain(const vk::Context& ctx, VkSurfaceKHR surface) : ctx_(ctx), surface_(surface) {
  if (!ctx.presentable()) throw std::runtime_error("internal error: swapchain on a headless context");
  VkBool32 supported = VK_FALSE;
  vk::check(vkGetPhysicalDeviceSurfaceSupportKHR(ctx.physical(), ctx.queue_family(), surface, &supported),
            "vkGetPhysicalDeviceSurfaceSupportKHR");
  if (!supported) throw DeviceError(ctx.device_name() + " cannot present to this window");
  VkDevice dev = ctx.device();
  VkSemaphoreCreateInfo sci{VK_STRUCTURE_TYPE_SEMAPHORE_CREATE_INFO};
  VkSemaphore s;
  vk::check(vkCreateSemaphore(dev, &sci, nullptr, &s), "vkCreateSemaphore");
  acquired_ = vk::Unique<VkSemaphore>(s, [dev](VkSemaphore x) { vkDestroySemaphore(dev, x, nullptr); });
  cmd_ = vk::CommandBuffer(ctx);
}

Swapchain::~Swapchain() { destroy_swapchain(); }

void Swapchain::destroy_swapchain() {
  if (!swapchain_) return;
  vkDeviceWaitIdle(ctx_.device());
  rendered_.clear();
  images_.clear();
  vkDestroySwapchainKHR(ctx_.device(), swapchain_, nullptr);
  swapchain_ = VK_NULL_HANDLE;
}

bool Swapchain::resize(uint32_t width, uint32_t height) {
  VkDevice dev = ctx_.device();
  VkPhysicalDevice pd = ctx_.physical();
  ctx_.wait_idle();
  VkSurfaceCapabilitiesKHR caps;
  vk::check(vkGetPhysicalDeviceSurfaceCapabilitiesKHR(pd, surface_, &caps), "vkGetPhysicalDeviceSurfaceCapabilitiesKHR");
  VkExtent2D ext = caps.currentExtent;
  if (ext.width == 0xffffffffu) {
    ext.width = std::clamp(width, caps.minImageExtent.width, caps.maxImageExtent.width);
    ext.height = std::clamp(height, caps.minImageExtent.height, caps.maxImageExtent.height);
  }
  if (ext.width == 0 || ext.height == 0 || width == 0 || height == 0) {
    destroy_swapchain();  // minimised: nothing to present to until the window has an area again
    extent_ = {0, 0};
    return false;
  }
  if (!(caps.supportedUsageFlags & VK_IMAGE_USAGE_TRANSFER_DST_BIT))
    throw DeviceError(ctx_.device_name() + ": swapchain images of this window cannot be transfer destinations");

  uint32_t n = 0;
  vkGetPhysicalDeviceSurfaceFormatsKHR(pd, surface_, &n, nullptr);
  std::vector<VkSurfaceFormatKHR> formats(n);
  vkGetPhysicalDeviceSurfaceFormatsKHR(pd, surface_, &n, formats.data());
  auto blit_dst = [&](VkFormat f) {
    VkFormatProperties fp;
    vkGetPhysicalDeviceFormatProperties(pd, f, &fp);
    return (fp.optimalTilingFeatures & VK_FORMAT_FEATURE_BLIT_DST_BIT) != 0;
  };
  // A UNORM format takes our display-encoded pixels as they are; an sRGB one would encode twice,
  // so it is the fallback (the display pass then writes linear values).
  const VkSurfaceFormatKHR* pick = nullptr;
  for (VkFormat want : {VK_FORMAT_B8G8R8A8_UNORM, VK_FORMAT_R8G8B8A8_UNORM, VK_FORMAT_A8B8G8R8_UNORM_PACK32,
                        VK_FORMAT_B8G8R8A8_SRGB, VK_FORMAT_R8G8B8A8_SRGB, VK_FORMAT_A8B8G8R8_SRGB_PACK32}) {
    for (auto& f : formats)
      if (!pick && f.format == want && f.colorSpace == VK_COLOR_SPACE_SRGB_NONLINEAR_KHR && blit_dst(want)) pick = &f;
  }
  if (!pick) throw DeviceError(ctx_.device_name() + ": the window offers no 8-bit RGBA swapchain format that can be blitted to");
  format_ = pick->format;
  srgb_ = format_ == VK_FORMAT_B8G8R8A8_SRGB || format_ == VK_FORMAT_R8G8B8A8_SRGB || format_ == VK_FORMAT_A8B8G8R8_SRGB_PACK32;

  vkGetPhysicalDeviceSurfacePresentModesKHR(pd, surface_, &n, nullptr);
  std::vector<VkPresentModeKHR> modes(n);
  vkGetPhysicalDeviceSurfacePresentModesKHR(pd, surface_, &n, modes.data());
  // Each frame adds samples, so frames are not held back for vertical sync when the driver allows.
  VkPresentModeKHR mode = VK_PRESENT_MODE_FIFO_KHR;
  for (VkPresentModeKHR want : {VK_PRESENT_MODE_MAILBOX_KHR, VK_PRESENT_MODE_IMMEDIATE_KHR})
    if (mode == VK_PRESENT_MODE_FIFO_KHR && std::find(modes.begin(), modes.end(), want) != modes.end()) mode = want;

  VkSwapchainCreateInfoKHR ci{VK_STRUCTURE_TYPE_SWAPCHAIN_CREATE_INFO_KHR};
  ci.surface = surface_;
  ci.minImageCount = caps.maxImageCount ? std::min(caps.minImageCount + 1, caps.maxImageCount) : caps.minImageCount + 1;
  ci.imageFormat = pick->format;
  ci.imageColorSpace = pick->colorSpace;
  ci.imageExtent = ext;
  ci.imageArrayLayers = 1;
  ci.imageUsage = VK_IMAGE_USAGE_TRANSFER_DST_BIT;
  ci.imageSharingMode = VK_SHARING_MODE_EXCLUSIVE;
  ci.preTransform = caps.currentTransform;
  ci.compositeAlpha = VK_COMPOSITE_ALPHA_OPAQUE_BIT_KHR;
  for (VkCompositeAlphaFlagBitsKHR a : {VK_COMPOSITE_ALPHA_OPAQUE_BIT_KHR, VK_COMPOSITE_ALPHA_INHERIT_BIT_KHR,
                                        VK_COMPOSITE_ALPHA_PRE_MULTIPLIED_BIT_KHR, VK_COMPOSITE_ALPHA_POST_MULTIPLIED_BIT_KHR})
    if (caps.supportedCompositeAlpha & a) {
      ci.compositeAlpha = a;
      break;
    }
  ci.presentMode = mode;
  ci.clipped = VK_TRUE;
  ci.oldSwapchain = swapchain_;
  VkSwapchainKHR sc;
  vk::check(vkCreateSwapchainKHR(dev, &ci, nullptr, &sc), "vkCreateSwapchainKHR");
  if (swapchain_) ++recreations_;
  destroy_swapchain();
  swapchain_ = sc;
  extent_ = ext;
  out_of_date_ = false;

  vkGetSwapchainImagesKHR(dev, sc, &n, nullptr);
  images_.resize(n);
  vkGetSwapchainImagesKHR(dev, sc, &n, images_.data());
  VkSemaphoreCreateInfo sci{VK_STRUCTURE_TYPE_SEMAPHORE_CREATE_INFO};
  for (uint32_t i = 0; i < n; ++i) {
    VkSemaphore s;
    vk::check(vkCreateSemaphore(dev, &sci, nullptr, &s), "vkCreateSemaphore");
    rendered_.emplace_back(s, [dev](VkSemaphore x) { vkDestroySemaphore(dev, x, nullptr); });
  }
  return true;
}

bool Swapchain::present(const std::function<void(VkCommandBuffer, VkImage, VkExtent2D)>& record) {
  if (!swapchain_) return false;
  VkDevice dev = ctx_.device();
  uint32_t index = 0;
  VkResult r = vkAcquireNextImageKHR(dev, swapchain_, UINT64_MAX, acquired_, VK_NULL_HANDLE, &index);
  if (r == VK_ERROR_OUT_OF_DATE_KHR) {
    out_of_date_ = true;
    return false;
  }
  if (r == VK_SUBOPTIMAL_KHR) out_of_date_ = true;  // the image is acquired and the semaphore will signal: show it anyway
  else vk::check(r, "vkAcquireNextImageKHR");

  VkImage image = images_[index];
  VkCommandBuffer cmd = cmd_.begin();
  // Source stage = the stage the acquire semaphore is waited at, so the transition follows the wait.
  vk::image_barrier(cmd, image, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_PIPELINE_STAGE_TRANSFER_BIT, 0,
                    VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT);
  record(cmd, image, extent_);
  vk::image_barrier(cmd, image, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_IMAGE_LAYOUT_PRESENT_SRC_KHR, VK_PIPELINE_STAGE_TRANSFER_BIT,
                    VK_ACCESS_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, 0);
  cmd_.end();

  VkSemaphore wait = acquired_.get(), signal = rendered_[index].get();
  VkPipelineStageFlags wait_stage = VK_PIPELINE_STAGE_TRANSFER_BIT;
  VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
  si.waitSemaphoreCount = 1;
  si.pWaitSemaphores = &wait;
  si.pWaitDstStageMask = &wait_stage;
  si.commandBufferCount = 1;
  si.pCommandBuffers = &cmd;
  si.signalSemaphoreCount = 1;
  si.pSignalSemaphores = &signal;
  VkFence f = cmd_.fence();
  vk::check(vkQueueSubmit(ctx_.queue(), 1, &si, f), "vkQueueSubmit");

  VkPresentInfoKHR pi{VK_STRUCTURE_TYPE_PRESENT_INFO_KHR};
  pi.waitSemaphoreCount = 1;
  pi.pWaitSemaphores = &signal;
  pi.swapchainCount = 1;
  pi.pSwapchains = &swapchain_;
  pi.pImageIndices = &index;
  r = vkQueuePresentKHR(ctx_.queue(), &pi);
  if (r == VK_ERROR_OUT_OF_DATE_KHR || r == VK_SUBOPTIMAL_KHR) out_of_date_ = true;
  else vk::check(r, "vkQueuePresentKHR");
  // One frame in flight: the renderer submits synchronously anyway, and waiting here lets the
  // caller rewrite the overlay or rebuild the renderer without tracking frames.
  vk::check(vkWaitForFences(dev, 1, &f, VK_TRUE, UINT64_MAX), "vkWaitForFences");
  vk::check(vkResetFences(dev, 1, &f), "vkResetFences");
  return true;
}

}  // namespace rfpt
