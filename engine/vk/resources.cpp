#include "vk/resources.h"

#include <string>

namespace rfpt::vk {

Buffer::Buffer(const Context& ctx, VkDeviceSize size, VkBufferUsageFlags usage, bool host_visible) : size_(size) {
  VkDevice dev = ctx.device();
  VkBufferCreateInfo ci{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
  ci.size = size;
  ci.usage = usage;
  ci.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
  VkBuffer b;
  check(vkCreateBuffer(dev, &ci, nullptr, &b), "vkCreateBuffer");
  buffer_ = Unique<VkBuffer>(b, [dev](VkBuffer x) { vkDestroyBuffer(dev, x, nullptr); });

  VkMemoryRequirements req;
  vkGetBufferMemoryRequirements(dev, b, &req);
  VkMemoryAllocateFlagsInfo flags{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_FLAGS_INFO};
  bool want_address = usage & VK_BUFFER_USAGE_SHADER_DEVICE_ADDRESS_BIT;
  flags.flags = VK_MEMORY_ALLOCATE_DEVICE_ADDRESS_BIT;
  VkMemoryAllocateInfo ai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO, want_address ? &flags : nullptr};
  ai.allocationSize = req.size;
  VkMemoryPropertyFlags props = host_visible ? (VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT)
                                             : VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT;
  ai.memoryTypeIndex = ctx.find_memory_type(req.memoryTypeBits, props);
  VkDeviceMemory m;
  check(vkAllocateMemory(dev, &ai, nullptr, &m), "vkAllocateMemory");
  memory_ = Unique<VkDeviceMemory>(m, [dev](VkDeviceMemory x) { vkFreeMemory(dev, x, nullptr); });
  check(vkBindBufferMemory(dev, b, m, 0), "vkBindBufferMemory");
  if (host_visible) check(vkMapMemory(dev, m, 0, VK_WHOLE_SIZE, 0, &mapped_), "vkMapMemory");
  if (want_address) {
    VkBufferDeviceAddressInfo info{VK_STRUCTURE_TYPE_BUFFER_DEVICE_ADDRESS_INFO};
    info.buffer = b;
    address_ = vkGetBufferDeviceAddress(dev, &info);
  }
}

CommandBuffer::CommandBuffer(const Context& ctx) {
  VkDevice dev = ctx.device();
  VkCommandPoolCreateInfo pci{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
  pci.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
  pci.queueFamilyIndex = ctx.queue_family();
  VkCommandPool pool;
  check(vkCreateCommandPool(dev, &pci, nullptr, &pool), "vkCreateCommandPool");
  pool_ = Unique<VkCommandPool>(pool, [dev](VkCommandPool p) { vkDestroyCommandPool(dev, p, nullptr); });
  VkCommandBufferAllocateInfo ai{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
  ai.commandPool = pool;
  ai.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
  ai.commandBufferCount = 1;
  check(vkAllocateCommandBuffers(dev, &ai, &cmd_), "vkAllocateCommandBuffers");
  VkFenceCreateInfo fci{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
  VkFence fence;
  check(vkCreateFence(dev, &fci, nullptr, &fence), "vkCreateFence");
  fence_ = Unique<VkFence>(fence, [dev](VkFence f) { vkDestroyFence(dev, f, nullptr); });
}

VkCommandBuffer CommandBuffer::begin() {
  check(vkResetCommandBuffer(cmd_, 0), "vkResetCommandBuffer");
  VkCommandBufferBeginInfo bi{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
  bi.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
  check(vkBeginCommandBuffer(cmd_, &bi), "vkBeginCommandBuffer");
  return cmd_;
}

void CommandBuffer::end() { check(vkEndCommandBuffer(cmd_), "vkEndCommandBuffer"); }

void CommandBuffer::submit_and_wait(const Context& ctx) {
  VkFence f = fence_.get();
  check(vkResetFences(ctx.device(), 1, &f), "vkResetFences");
  VkSubmitInfo si{VK_STRUCTURE_TYPE_SUBMIT_INFO};
  si.commandBufferCount = 1;
  si.pCommandBuffers = &cmd_;
  check(vkQueueSubmit(ctx.queue(), 1, &si, f), "vkQueueSubmit");
  check(vkWaitForFences(ctx.device(), 1, &f, VK_TRUE, UINT64_MAX), "vkWaitForFences");
}

void submit_now(const Context& ctx, const std::function<void(VkCommandBuffer)>& record) {
  CommandBuffer cmd(ctx);
  record(cmd.begin());
  cmd.end();
  cmd.submit_and_wait(ctx);
}

void buffer_barrier(VkCommandBuffer cmd, VkPipelineStageFlags src, VkAccessFlags src_access,
                    VkPipelineStageFlags dst, VkAccessFlags dst_access) {
  VkMemoryBarrier b{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
  b.srcAccessMask = src_access;
  b.dstAccessMask = dst_access;
  vkCmdPipelineBarrier(cmd, src, dst, 0, 1, &b, 0, nullptr, 0, nullptr);
}

void image_barrier(VkCommandBuffer cmd, VkImage image, VkImageLayout from, VkImageLayout to, VkPipelineStageFlags src,
                   VkAccessFlags src_access, VkPipelineStageFlags dst, VkAccessFlags dst_access) {
  VkImageMemoryBarrier b{VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER};
  b.srcAccessMask = src_access;
  b.dstAccessMask = dst_access;
  b.oldLayout = from;
  b.newLayout = to;
  b.srcQueueFamilyIndex = b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
  b.image = image;
  b.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
  vkCmdPipelineBarrier(cmd, src, dst, 0, 0, nullptr, 0, nullptr, 1, &b);
}

Buffer upload_buffer(const Context& ctx, const void* data, VkDeviceSize bytes, VkBufferUsageFlags usage) {
  Buffer dst(ctx, bytes, usage | VK_BUFFER_USAGE_TRANSFER_DST_BIT, false);
  Buffer staging(ctx, bytes, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, true);
  std::memcpy(staging.mapped(), data, bytes);
  submit_now(ctx, [&](VkCommandBuffer cmd) {
    VkBufferCopy region{0, 0, bytes};
    vkCmdCopyBuffer(cmd, staging.get(), dst.get(), 1, &region);
    buffer_barrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT,
                   VK_PIPELINE_STAGE_ALL_COMMANDS_BIT, VK_ACCESS_MEMORY_READ_BIT);
  });
  return dst;
}

void download_buffer(const Context& ctx, const Buffer& src, void* dst, VkDeviceSize bytes) {
  Buffer staging(ctx, bytes, VK_BUFFER_USAGE_TRANSFER_DST_BIT, true);
  submit_now(ctx, [&](VkCommandBuffer cmd) {
    buffer_barrier(cmd, VK_PIPELINE_STAGE_ALL_COMMANDS_BIT, VK_ACCESS_MEMORY_WRITE_BIT,
                   VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_READ_BIT);
    VkBufferCopy region{0, 0, bytes};
    vkCmdCopyBuffer(cmd, src.get(), staging.get(), 1, &region);
    buffer_barrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT,
                   VK_PIPELINE_STAGE_HOST_BIT, VK_ACCESS_HOST_READ_BIT);
  });
  std::memcpy(dst, staging.mapped(), bytes);
}

Image::Image(const Context& ctx, uint32_t width, uint32_t height, VkFormat format, VkImageUsageFlags usage) {
  VkDevice dev = ctx.device();
  VkImageCreateInfo ci{VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO};
  ci.imageType = VK_IMAGE_TYPE_2D;
  ci.format = format;
  ci.extent = {width, height, 1};
  ci.mipLevels = 1;
  ci.arrayLayers = 1;
  ci.samples = VK_SAMPLE_COUNT_1_BIT;
  ci.tiling = VK_IMAGE_TILING_OPTIMAL;
  ci.usage = usage;
  ci.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
  VkImage img;
  check(vkCreateImage(dev, &ci, nullptr, &img), "vkCreateImage");
  image_ = Unique<VkImage>(img, [dev](VkImage x) { vkDestroyImage(dev, x, nullptr); });
  VkMemoryRequirements req;
  vkGetImageMemoryRequirements(dev, img, &req);
  VkMemoryAllocateInfo ai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
  ai.allocationSize = req.size;
  ai.memoryTypeIndex = ctx.find_memory_type(req.memoryTypeBits, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
  VkDeviceMemory m;
  check(vkAllocateMemory(dev, &ai, nullptr, &m), "vkAllocateMemory");
  memory_ = Unique<VkDeviceMemory>(m, [dev](VkDeviceMemory x) { vkFreeMemory(dev, x, nullptr); });
  check(vkBindImageMemory(dev, img, m, 0), "vkBindImageMemory");
  VkImageViewCreateInfo vi{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
  vi.image = img;
  vi.viewType = VK_IMAGE_VIEW_TYPE_2D;
  vi.format = format;
  vi.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
  VkImageView v;
  check(vkCreateImageView(dev, &vi, nullptr, &v), "vkCreateImageView");
  view_ = Unique<VkImageView>(v, [dev](VkImageView x) { vkDestroyImageView(dev, x, nullptr); });
}

Texture::Texture(const Context& ctx, uint32_t width, uint32_t height, const uint8_t* rgba8, bool srgb)
    : image_(ctx, width, height, srgb ? VK_FORMAT_R8G8B8A8_SRGB : VK_FORMAT_R8G8B8A8_UNORM,
             VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT) {
  VkImage img = image_.get();
  VkDeviceSize bytes = VkDeviceSize(width) * height * 4;
  Buffer staging(ctx, bytes, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, true);
  std::memcpy(staging.mapped(), rgba8, bytes);
  submit_now(ctx, [&](VkCommandBuffer cmd) {
    image_barrier(cmd, img, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, 0,
                  VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT);
    VkBufferImageCopy region{};
    region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
    region.imageExtent = {width, height, 1};
    vkCmdCopyBufferToImage(cmd, staging.get(), img, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &region);
    image_barrier(cmd, img, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_PIPELINE_STAGE_TRANSFER_BIT,
                  VK_ACCESS_TRANSFER_WRITE_BIT, ctx.shader_stages(), VK_ACCESS_SHADER_READ_BIT);
  });
}

Unique<VkSampler> make_sampler(const Context& ctx, bool repeat_u, bool repeat_v, bool nearest) {
  VkDevice dev = ctx.device();
  VkSamplerCreateInfo ci{VK_STRUCTURE_TYPE_SAMPLER_CREATE_INFO};
  ci.magFilter = nearest ? VK_FILTER_NEAREST : VK_FILTER_LINEAR;
  ci.minFilter = nearest ? VK_FILTER_NEAREST : VK_FILTER_LINEAR;
  ci.mipmapMode = VK_SAMPLER_MIPMAP_MODE_NEAREST;
  ci.addressModeU = repeat_u ? VK_SAMPLER_ADDRESS_MODE_REPEAT : VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
  ci.addressModeV = repeat_v ? VK_SAMPLER_ADDRESS_MODE_REPEAT : VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
  ci.addressModeW = VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
  ci.maxLod = 0.0f;
  VkSampler s;
  check(vkCreateSampler(dev, &ci, nullptr, &s), "vkCreateSampler");
  return Unique<VkSampler>(s, [dev](VkSampler x) { vkDestroySampler(dev, x, nullptr); });
}

Unique<VkBufferView> make_buffer_view(const Context& ctx, const Buffer& buffer, VkFormat format) {
  // The renderer's formats are all 16-byte texels.
  uint64_t texels = buffer.size() / 16, limit = ctx.properties().limits.maxTexelBufferElements;
  if (texels > limit)
    throw InputError("a texel buffer of " + std::to_string(texels) + " texels exceeds this device's maxTexelBufferElements (" +
                     std::to_string(limit) + ")");
  VkBufferViewCreateInfo ci{VK_STRUCTURE_TYPE_BUFFER_VIEW_CREATE_INFO};
  ci.buffer = buffer.get();
  ci.format = format;
  ci.range = VK_WHOLE_SIZE;
  VkDevice dev = ctx.device();
  VkBufferView view;
  check(vkCreateBufferView(dev, &ci, nullptr, &view), "vkCreateBufferView");
  return Unique<VkBufferView>(view, [dev](VkBufferView x) { vkDestroyBufferView(dev, x, nullptr); });
}

}  // namespace rfpt::vk
