#pragma once
// Buffers, images and one-shot command submission.
#include <cstring>
#include <functional>
#include <vector>

#include "vk/context.h"

namespace rfpt::vk {

class Buffer {
 public:
  Buffer() = default;
  // host_visible buffers stay mapped; device-local ones are filled through a staging copy.
  Buffer(const Context& ctx, VkDeviceSize size, VkBufferUsageFlags usage, bool host_visible);
  VkBuffer get() const { return buffer_; }
  VkDeviceSize size() const { return size_; }
  VkDeviceAddress address() const { return address_; }
  void* mapped() const { return mapped_; }
  explicit operator bool() const { return bool(buffer_); }

 private:
  Unique<VkBuffer> buffer_;
  Unique<VkDeviceMemory> memory_;
  VkDeviceSize size_ = 0;
  VkDeviceAddress address_ = 0;
  void* mapped_ = nullptr;
};

// A texel view of a whole buffer, for shaders that read it as a uniform texel buffer.
Unique<VkBufferView> make_buffer_view(const Context& ctx, const Buffer& buffer, VkFormat format);

// One resettable primary command buffer with its own pool and fence: the renderer's per-batch
// buffer, the swapchain's per-frame buffer and submit_now() all take this shape.
class CommandBuffer {
 public:
  CommandBuffer() = default;
  explicit CommandBuffer(const Context& ctx);
  VkCommandBuffer get() const { return cmd_; }
  VkFence fence() const { return fence_.get(); }
  VkCommandBuffer begin();                        // reset, then begin a one-time submit
  void end();
  void submit_and_wait(const Context& ctx);       // no semaphores; resets the fence first

 private:
  Unique<VkCommandPool> pool_;
  VkCommandBuffer cmd_ = VK_NULL_HANDLE;          // freed with the pool
  Unique<VkFence> fence_;
};

// Records into a fresh command buffer, submits, waits.
void submit_now(const Context& ctx, const std::function<void(VkCommandBuffer)>& record);

// Device-local buffer initialised with data (through a staging buffer). size may exceed bytes.size().
Buffer upload_buffer(const Context& ctx, const void* data, VkDeviceSize bytes, VkBufferUsageFlags usage);
template <typename T>
Buffer upload_vector(const Context& ctx, const std::vector<T>& v, VkBufferUsageFlags usage) {
  T dummy{};
  if (v.empty()) return upload_buffer(ctx, &dummy, sizeof(T), usage);
  return upload_buffer(ctx, v.data(), v.size() * sizeof(T), usage);
}

void download_buffer(const Context& ctx, const Buffer& src, void* dst, VkDeviceSize bytes);

// A device-local 2D image (one mip, one layer, optimal tiling) with its memory and a view.
class Image {
 public:
  Image() = default;
  Image(const Context& ctx, uint32_t width, uint32_t height, VkFormat format, VkImageUsageFlags usage);
  VkImage get() const { return image_; }
  VkImageView view() const { return view_; }

 private:
  Unique<VkImage> image_;
  Unique<VkDeviceMemory> memory_;
  Unique<VkImageView> view_;
};

class Texture {
 public:
  Texture() = default;
  // RGBA8 texels; srgb selects an sRGB view so sampling returns linear values.
  Texture(const Context& ctx, uint32_t width, uint32_t height, const uint8_t* rgba8, bool srgb);
  VkImageView view() const { return image_.view(); }

 private:
  Image image_;
};

Unique<VkSampler> make_sampler(const Context& ctx, bool repeat_u, bool repeat_v, bool nearest = false);

void buffer_barrier(VkCommandBuffer cmd, VkPipelineStageFlags src, VkAccessFlags src_access,
                    VkPipelineStageFlags dst, VkAccessFlags dst_access);
// Layout transition of a whole single-mip, single-layer colour image.
void image_barrier(VkCommandBuffer cmd, VkImage image, VkImageLayout from, VkImageLayout to, VkPipelineStageFlags src,
                   VkAccessFlags src_access, VkPipelineStageFlags dst, VkAccessFlags dst_access);

}  // namespace rfpt::vk
