#pragma once
// A swapchain on a window surface and the per-frame synchronisation to show one image: acquire,
// record (the caller blits its own image in), submit, present. Swapchain images are used only as
// transfer destinations, which every presentable surface supports; storage usage is not assumed.
#include <functional>
#include <vector>

#include "vk/context.h"
#include "vk/resources.h"

namespace rfpt {

class Swapchain {
 public:
  // ctx must be presentable(); the surface is owned by the caller and must outlive this.
  Swapchain(const vk::Context& ctx, VkSurfaceKHR surface);
  ~Swapchain();
  Swapchain(const Swapchain&) = delete;
  Swapchain& operator=(const Swapchain&) = delete;

  // (Re)creates the swapchain for a framebuffer of this size. Returns false, with no swapchain,
  // while the surface has no area (a minimised window): call again once it has.
  bool resize(uint32_t width, uint32_t height);
  bool valid() const { return bool(swapchain_); }
  // The last acquire or present reported that the swapchain no longer matches the surface.
  bool out_of_date() const { return out_of_date_; }
  VkExtent2D extent() const { return extent_; }
  VkFormat format() const { return format_; }
  bool srgb() const { return srgb_; }  // the format encodes to sRGB itself on writes
  uint32_t recreations() const { return recreations_; }

  // Shows one frame. `record` gets a command buffer and the acquired image, which is in
  // TRANSFER_DST_OPTIMAL and must be left so. Waits until the frame's commands completed, so the
  // caller may then change whatever they read. Returns false when nothing could be shown because
  // the swapchain is out of date (call resize()).
  bool present(const std::function<void(VkCommandBuffer, VkImage, VkExtent2D)>& record);

 private:
  void destroy_swapchain();

  const vk::Context& ctx_;
  VkSurfaceKHR surface_;
  VkSwapchainKHR swapchain_ = VK_NULL_HANDLE;
  std::vector<VkImage> images_;
  // One "rendered" semaphore per image: a present may still wait on the previous frame's while
  // the next frame signals, so they cannot be shared across images.
  std::vector<vk::Unique<VkSemaphore>> rendered_;
  vk::Unique<VkSemaphore> acquired_;
  vk::CommandBuffer cmd_;
  VkExtent2D extent_{0, 0};
  VkFormat format_ = VK_FORMAT_UNDEFINED;
  bool srgb_ = false;
  bool out_of_date_ = false;
  uint32_t recreations_ = 0;
};

}  // namespace rfpt
