#pragma once
// Instance, optional validation, device selection (ray queries and/or a ray-tracing pipeline)
// and the one compute queue.
#include <atomic>
#include <functional>
#include <string>
#include <vector>

#include "vk/handle.h"

namespace rfpt::vk {

// How the trace pass traces rays: ray queries in a compute shader (Query), or a ray-tracing
// pipeline (Pipeline: VK_KHR_ray_tracing_pipeline, for drivers without ray queries, such as
// NVIDIA's on H100). Auto: queries where the device has them, else the pipeline.
enum class TraceBackend { Auto, Query, Pipeline };
const char* backend_name(TraceBackend b);  // "auto", "query", "pipeline"
class Context;
// The backend `requested` means on this device: Auto becomes Query where the device has ray
// queries, else Pipeline. A backend the device lacks is a DeviceError naming both.
TraceBackend resolve_backend(const Context& ctx, TraceBackend requested);

// One Vulkan device as rfpt sees it (`rfpt devices`): what it offers for tracing, and why rfpt
// cannot use it, if it cannot ("" when it can).
struct DeviceReport {
  std::string name, type, driver, api_version;
  bool ray_query = false, ray_tracing_pipeline = false;
  std::string missing;
};
// Every device the loader shows, in enumeration order (the index --device takes), from an
// instance of its own. Throws DeviceError when there is no Vulkan driver at all.
std::vector<DeviceReport> describe_devices();

struct ContextOptions {
  bool validation = false;
  std::string device;  // "" = best; a number = index in enumeration order; otherwise a name substring
  // What the device must trace with: Auto accepts a device with ray queries or a ray-tracing
  // pipeline (or both); Query or Pipeline only one that has that.
  TraceBackend backend = TraceBackend::Auto;
  bool quiet = false;
  // Windowed use only (rfpt view); the defaults keep the context headless. Instance extensions the
  // window system needs (glfwGetRequiredInstanceExtensions), and a test of whether a queue family
  // of a device can present (glfwGetPhysicalDevicePresentationSupport): when set, the device must
  // also have VK_KHR_swapchain and a compute queue family that presents, which becomes the queue.
  std::vector<std::string> instance_extensions;
  std::function<bool(VkInstance, VkPhysicalDevice, uint32_t family)> present_support;
  // Validation messages are also counted here. It may outlive the context, so the leaked objects
  // the layers report while the device is destroyed still count (the viewer's exit code).
  std::atomic<uint32_t>* message_counter = nullptr;
};

// Extension entry points the loader does not export.
struct Dispatch {
  PFN_vkCreateAccelerationStructureKHR createAS = nullptr;
  PFN_vkDestroyAccelerationStructureKHR destroyAS = nullptr;
  PFN_vkGetAccelerationStructureBuildSizesKHR getASBuildSizes = nullptr;
  PFN_vkCmdBuildAccelerationStructuresKHR cmdBuildAS = nullptr;
  PFN_vkGetAccelerationStructureDeviceAddressKHR getASAddress = nullptr;
  // Only where the device has VK_KHR_ray_tracing_pipeline (Context::has_ray_tracing_pipeline()).
  PFN_vkCreateRayTracingPipelinesKHR createRTPipelines = nullptr;
  PFN_vkGetRayTracingShaderGroupHandlesKHR getRTGroupHandles = nullptr;
  PFN_vkCmdTraceRaysKHR cmdTraceRays = nullptr;
};

class Context {
 public:
  explicit Context(const ContextOptions& options);
  ~Context();
  Context(const Context&) = delete;
  Context& operator=(const Context&) = delete;

  VkInstance instance() const { return instance_; }
  VkPhysicalDevice physical() const { return physical_; }
  VkDevice device() const { return device_; }
  VkQueue queue() const { return queue_; }
  uint32_t queue_family() const { return queue_family_; }
  const Dispatch& ext() const { return ext_; }
  const VkPhysicalDeviceProperties& properties() const { return props_; }
  std::string device_name() const { return props_.deviceName; }
  std::string driver_name() const { return driver_name_; }
  float timestamp_period_ns() const { return props_.limits.timestampPeriod; }
  bool timestamps_supported() const { return timestamps_; }
  uint32_t min_as_scratch_alignment() const { return as_scratch_alignment_; }
  uint32_t find_memory_type(uint32_t type_bits, VkMemoryPropertyFlags wanted) const;
  // The tracing capabilities enabled on the device (at least one is).
  bool has_ray_query() const { return ray_query_; }
  bool has_ray_tracing_pipeline() const { return rt_pipeline_; }
  // Valid where has_ray_tracing_pipeline(): shader group handle size and alignments.
  const VkPhysicalDeviceRayTracingPipelinePropertiesKHR& rt_pipeline_properties() const { return rt_props_; }
  // The pipeline stages trace-pass shaders run in: compute, and ray tracing where enabled (for
  // barriers around work that either backend's trace pass reads or writes).
  VkPipelineStageFlags shader_stages() const;

  // Validation messages (warnings and errors) seen so far; tests require zero.
  uint32_t validation_message_count() const { return validation_messages_.load(); }
  bool validation_enabled() const { return validation_; }
  // VK_KHR_swapchain is enabled and queue() presents (only when ContextOptions::present_support was set).
  bool presentable() const { return presentable_; }

  void wait_idle() const;

 private:
  void create_instance(const ContextOptions& o);
  void pick_device(const ContextOptions& o);
  void create_device();
  void destroy();

  bool validation_ = false;
  bool quiet_ = false;
  bool presentable_ = false;
  std::atomic<uint32_t>* message_counter_ = nullptr;
  VkInstance instance_ = VK_NULL_HANDLE;
  VkDebugUtilsMessengerEXT messenger_ = VK_NULL_HANDLE;
  VkPhysicalDevice physical_ = VK_NULL_HANDLE;
  VkDevice device_ = VK_NULL_HANDLE;
  VkQueue queue_ = VK_NULL_HANDLE;
  uint32_t queue_family_ = 0;
  VkPhysicalDeviceProperties props_{};
  VkPhysicalDeviceMemoryProperties mem_props_{};
  std::string driver_name_;
  bool timestamps_ = false;
  uint32_t as_scratch_alignment_ = 256;
  bool ray_query_ = false, rt_pipeline_ = false;
  VkPhysicalDeviceRayTracingPipelinePropertiesKHR rt_props_{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_RAY_TRACING_PIPELINE_PROPERTIES_KHR};
  Dispatch ext_;
  std::atomic<uint32_t> validation_messages_{0};

  static VKAPI_ATTR VkBool32 VKAPI_CALL on_message(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                   VkDebugUtilsMessageTypeFlagsEXT type,
                                                   const VkDebugUtilsMessengerCallbackDataEXT* data,
                                                   void* user);
};

}  // namespace rfpt::vk
