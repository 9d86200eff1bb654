#include "vk/context.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <string>

namespace rfpt::vk {

const char* result_name(VkResult r) {
  switch (r) {
#define C(x) case x: return #x;
    C(VK_SUCCESS) C(VK_NOT_READY) C(VK_TIMEOUT) C(VK_INCOMPLETE) C(VK_ERROR_OUT_OF_HOST_MEMORY)
    C(VK_ERROR_OUT_OF_DEVICE_MEMORY) C(VK_ERROR_INITIALIZATION_FAILED) C(VK_ERROR_DEVICE_LOST)
    C(VK_ERROR_MEMORY_MAP_FAILED) C(VK_ERROR_LAYER_NOT_PRESENT) C(VK_ERROR_EXTENSION_NOT_PRESENT)
    C(VK_ERROR_FEATURE_NOT_PRESENT) C(VK_ERROR_INCOMPATIBLE_DRIVER) C(VK_ERROR_TOO_MANY_OBJECTS)
    C(VK_ERROR_FORMAT_NOT_SUPPORTED) C(VK_ERROR_OUT_OF_DATE_KHR) C(VK_SUBOPTIMAL_KHR)
#undef C
    default: return "VkResult error";
  }
}

VKAPI_ATTR VkBool32 VKAPI_CALL Context::on_message(VkDebugUtilsMessageSeverityFlagBitsEXT severity,
                                                   VkDebugUtilsMessageTypeFlagsEXT,
                                                   const VkDebugUtilsMessengerCallbackDataEXT* data,
                                                   void* user) {
  auto* self = static_cast<Context*>(user);
  if (severity >= VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT) {
    self->validation_messages_++;
    if (self->message_counter_) (*self->message_counter_)++;
    std::fprintf(stderr, "rfpt: validation: %s\n", data->pMessage);
  }
  return VK_FALSE;
}

static bool has_layer(const char* name) {
  uint32_t n = 0;
  vkEnumerateInstanceLayerProperties(&n, nullptr);
  std::vector<VkLayerProperties> layers(n);
  vkEnumerateInstanceLayerProperties(&n, layers.data());
  for (auto& l : layers)
    if (std::strcmp(l.layerName, name) == 0) return true;
  return false;
}

Context::Context(const ContextOptions& o) : validation_(o.validation), quiet_(o.quiet), message_counter_(o.message_counter) {
  try {
    create_instance(o);
    pick_device(o);
    create_device();
  } catch (...) {
    destroy();
    throw;
  }
}

Context::~Context() { destroy(); }

void Context::destroy() {
  if (device_) {
    vkDeviceWaitIdle(device_);
    vkDestroyDevice(device_, nullptr);
    device_ = VK_NULL_HANDLE;
  }
  if (messenger_) {
    auto destroy = (PFN_vkDestroyDebugUtilsMessengerEXT)vkGetInstanceProcAddr(instance_, "vkDestroyDebugUtilsMessengerEXT");
    if (destroy) destroy(instance_, messenger_, nullptr);
    messenger_ = VK_NULL_HANDLE;
  }
  if (instance_) {
    vkDestroyInstance(instance_, nullptr);
    instance_ = VK_NULL_HANDLE;
  }
}

void Context::create_instance(const ContextOptions& o) {
  VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
  app.pApplicationName = "rfpt";
  app.apiVersion = VK_API_VERSION_1_2;
  std::vector<const char*> layers, exts;
  if (validation_) {
    if (!has_layer("VK_LAYER_KHRONOS_validation"))
      throw DeviceError("validation requested but VK_LAYER_KHRONOS_validation is not installed (apt-get install vulkan-validationlayers)");
    layers.push_back("VK_LAYER_KHRONOS_validation");
    exts.push_back(VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
  }
  for (const std::string& e : o.instance_extensions)
    if (std::none_of(exts.begin(), exts.end(), [&](const char* x) { return e == x; })) exts.push_back(e.c_str());
  VkDebugUtilsMessengerCreateInfoEXT dbg{VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT};
  dbg.messageSeverity = VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT;
  dbg.messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                    VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT;
  dbg.pfnUserCallback = &Context::on_message;
  dbg.pUserData = this;

  VkInstanceCreateInfo ci{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
  ci.pApplicationInfo = &app;
  ci.enabledLayerCount = (uint32_t)layers.size();
  ci.ppEnabledLayerNames = layers.data();
  ci.enabledExtensionCount = (uint32_t)exts.size();
  ci.ppEnabledExtensionNames = exts.data();
  if (validation_) ci.pNext = &dbg;
  VkResult r = vkCreateInstance(&ci, nullptr, &instance_);
  if (r == VK_ERROR_INCOMPATIBLE_DRIVER)
    throw DeviceError("no Vulkan driver found (install mesa-vulkan-drivers from bookworm-backports: scripts/install-deps.sh)");
  check(r, "vkCreateInstance");
  if (validation_) {
    auto create = (PFN_vkCreateDebugUtilsMessengerEXT)vkGetInstanceProcAddr(instance_, "vkCreateDebugUtilsMessengerEXT");
    check(create(instance_, &dbg, nullptr, &messenger_), "vkCreateDebugUtilsMessengerEXT");
  }
}

static bool has_device_extension(VkPhysicalDevice pd, const char* name) {
  uint32_t n = 0;
  vkEnumerateDeviceExtensionProperties(pd, nullptr, &n, nullptr);
  std::vector<VkExtensionProperties> exts(n);
  vkEnumerateDeviceExtensionProperties(pd, nullptr, &n, exts.data());
  return std::any_of(exts.begin(), exts.end(), [&](auto& e) { return std::strcmp(e.extensionName, name) == 0; });
}

// The first queue family that computes (and presents, when asked), or -1.
static int pick_queue_family(VkInstance instance, VkPhysicalDevice pd, const ContextOptions& o) {
  uint32_t qn = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(pd, &qn, nullptr);
  std::vector<VkQueueFamilyProperties> qf(qn);
  vkGetPhysicalDeviceQueueFamilyProperties(pd, &qn, qf.data());
  for (uint32_t i = 0; i < qn; ++i)
    if ((qf[i].queueFlags & VK_QUEUE_COMPUTE_BIT) && (!o.present_support || o.present_support(instance, pd, i))) return int(i);
  return -1;
}

const char* backend_name(TraceBackend b) {
  switch (b) {
    case TraceBackend::Query: return "query";
    case TraceBackend::Pipeline: return "pipeline";
    default: return "auto";
  }
}

static const char* kRequiredExtensions[] = {
    VK_KHR_ACCELERATION_STRUCTURE_EXTENSION_NAME,
    VK_KHR_DEFERRED_HOST_OPERATIONS_EXTENSION_NAME,
};

// What a device can trace with: each needs its extension and its feature.
struct Tracing {
  bool query = false, pipeline = false;
  std::string query_missing, pipeline_missing;  // why not, where not
};

static Tracing tracing_support(VkPhysicalDevice pd) {
  Tracing t;
  bool query_ext = has_device_extension(pd, VK_KHR_RAY_QUERY_EXTENSION_NAME);
  bool pipeline_ext = has_device_extension(pd, VK_KHR_RAY_TRACING_PIPELINE_EXTENSION_NAME);
  // Only the feature structures of extensions the device has go into the query.
  VkPhysicalDeviceRayQueryFeaturesKHR rq{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_RAY_QUERY_FEATURES_KHR};
  VkPhysicalDeviceRayTracingPipelineFeaturesKHR rtp{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_RAY_TRACING_PIPELINE_FEATURES_KHR};
  VkPhysicalDeviceFeatures2 f2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2};
  if (query_ext) {
    rq.pNext = f2.pNext;
    f2.pNext = &rq;
  }
  if (pipeline_ext) {
    rtp.pNext = f2.pNext;
    f2.pNext = &rtp;
  }
  vkGetPhysicalDeviceFeatures2(pd, &f2);
  t.query = query_ext && rq.rayQuery;
  t.pipeline = pipeline_ext && rtp.rayTracingPipeline;
  t.query_missing = !query_ext ? VK_KHR_RAY_QUERY_EXTENSION_NAME : t.query ? "" : "rayQuery feature";
  t.pipeline_missing = !pipeline_ext ? VK_KHR_RAY_TRACING_PIPELINE_EXTENSION_NAME : t.pipeline ? "" : "rayTracingPipeline feature";
  return t;
}

// Returns "" when usable for `backend`, otherwise what is missing.
static std::string missing_capabilities(VkPhysicalDevice pd, TraceBackend backend) {
  std::string missing;
  auto add = [&](const std::string& s) { missing += (missing.empty() ? "" : ", ") + s; };
  for (const char* want : kRequiredExtensions)
    if (!has_device_extension(pd, want)) add(want);
  VkPhysicalDeviceProperties props;
  vkGetPhysicalDeviceProperties(pd, &props);
  if (props.apiVersion < VK_API_VERSION_1_2) add("Vulkan 1.2");
  Tracing t = tracing_support(pd);
  if (backend == TraceBackend::Query && !t.query) add(t.query_missing + ", which --backend query needs");
  if (backend == TraceBackend::Pipeline && !t.pipeline) add(t.pipeline_missing + ", which --backend pipeline needs");
  if (backend == TraceBackend::Auto && !t.query && !t.pipeline)
    add("both " + t.query_missing + " and " + t.pipeline_missing + " (it needs one to trace rays)");
  if (!missing.empty()) return missing;

  VkPhysicalDeviceAccelerationStructureFeaturesKHR as{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_ACCELERATION_STRUCTURE_FEATURES_KHR};
  VkPhysicalDeviceVulkan12Features v12{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES, &as};
  VkPhysicalDeviceFeatures2 f2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2, &v12};
  vkGetPhysicalDeviceFeatures2(pd, &f2);
  if (!as.accelerationStructure) add("accelerationStructure feature");
  if (!v12.bufferDeviceAddress) add("bufferDeviceAddress feature");
  if (!v12.runtimeDescriptorArray) add("runtimeDescriptorArray feature");
  if (!v12.shaderSampledImageArrayNonUniformIndexing) add("shaderSampledImageArrayNonUniformIndexing feature");
  return missing;
}

std::vector<DeviceReport> describe_devices() {
  VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
  app.pApplicationName = "rfpt";
  app.apiVersion = VK_API_VERSION_1_2;
  VkInstanceCreateInfo ci{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
  ci.pApplicationInfo = &app;
  VkInstance instance = VK_NULL_HANDLE;
  VkResult r = vkCreateInstance(&ci, nullptr, &instance);
  if (r == VK_ERROR_INCOMPATIBLE_DRIVER)
    throw DeviceError("no Vulkan driver found (install mesa-vulkan-drivers from bookworm-backports: scripts/install-deps.sh)");
  check(r, "vkCreateInstance");
  std::vector<DeviceReport> out;
  uint32_t n = 0;
  vkEnumeratePhysicalDevices(instance, &n, nullptr);
  std::vector<VkPhysicalDevice> devices(n);
  vkEnumeratePhysicalDevices(instance, &n, devices.data());
  for (VkPhysicalDevice pd : devices) {
    VkPhysicalDeviceDriverProperties drv{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DRIVER_PROPERTIES};
    VkPhysicalDeviceProperties2 p2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2, &drv};
    vkGetPhysicalDeviceProperties2(pd, &p2);
    const VkPhysicalDeviceProperties& p = p2.properties;
    DeviceReport d;
    d.name = p.deviceName;
    switch (p.deviceType) {
      case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: d.type = "discrete GPU"; break;
      case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: d.type = "integrated GPU"; break;
      case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: d.type = "virtual GPU"; break;
      case VK_PHYSICAL_DEVICE_TYPE_CPU: d.type = "CPU"; break;
      default: d.type = "other"; break;
    }
    d.driver = std::string(drv.driverName) + " " + drv.driverInfo;
    d.api_version = std::to_string(VK_API_VERSION_MAJOR(p.apiVersion)) + "." + std::to_string(VK_API_VERSION_MINOR(p.apiVersion)) + "." +
                    std::to_string(VK_API_VERSION_PATCH(p.apiVersion));
    Tracing t = tracing_support(pd);
    d.ray_query = t.query;
    d.ray_tracing_pipeline = t.pipeline;
    d.missing = missing_capabilities(pd, TraceBackend::Auto);
    out.push_back(d);
  }
  vkDestroyInstance(instance, nullptr);
  return out;
}

void Context::pick_device(const ContextOptions& o) {
  uint32_t n = 0;
  vkEnumeratePhysicalDevices(instance_, &n, nullptr);
  std::vector<VkPhysicalDevice> devices(n);
  vkEnumeratePhysicalDevices(instance_, &n, devices.data());
  if (devices.empty()) throw DeviceError("no Vulkan device found (install mesa-vulkan-drivers from bookworm-backports)");

  auto name_of = [](VkPhysicalDevice pd) {
    VkPhysicalDeviceProperties p;
    vkGetPhysicalDeviceProperties(pd, &p);
    return std::string(p.deviceName);
  };

  std::vector<VkPhysicalDevice> candidates;
  if (!o.device.empty()) {
    bool numeric = std::all_of(o.device.begin(), o.device.end(), ::isdigit);
    if (numeric) {
      size_t idx = std::stoul(o.device);
      if (idx >= devices.size())
        throw InputError("--device " + o.device + ": only " + std::to_string(devices.size()) + " Vulkan device(s) present");
      candidates.push_back(devices[idx]);
    } else {
      for (auto d : devices)
        if (name_of(d).find(o.device) != std::string::npos) candidates.push_back(d);
      if (candidates.empty()) throw InputError("--device " + o.device + ": no Vulkan device has that name");
    }
  } else {
    candidates = devices;
  }

  // Prefer discrete, then integrated, then virtual, then CPU; the device must be able to trace rays
  // (with the backend asked for, if any).
  auto rank = [](VkPhysicalDeviceType t) {
    switch (t) {
      case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return 0;
      case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return 1;
      case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return 2;
      case VK_PHYSICAL_DEVICE_TYPE_CPU: return 3;
      default: return 4;
    }
  };
  std::stable_sort(candidates.begin(), candidates.end(), [&](auto a, auto b) {
    VkPhysicalDeviceProperties pa, pb;
    vkGetPhysicalDeviceProperties(a, &pa);
    vkGetPhysicalDeviceProperties(b, &pb);
    return rank(pa.deviceType) < rank(pb.deviceType);
  });
  std::string reasons;
  for (auto d : candidates) {
    std::string missing = missing_capabilities(d, o.backend);
    // One queue both computes and presents, so the viewer needs no queue-ownership transfers.
    if (missing.empty() && o.present_support) {
      if (!has_device_extension(d, VK_KHR_SWAPCHAIN_EXTENSION_NAME)) missing = VK_KHR_SWAPCHAIN_EXTENSION_NAME;
      else if (pick_queue_family(instance_, d, o) < 0) missing = "a compute queue that can present to this display";
    }
    if (missing.empty()) {
      physical_ = d;
      break;
    }
    reasons += (reasons.empty() ? "" : "; ") + name_of(d) + " lacks " + missing;
  }
  if (!physical_) throw DeviceError("no usable Vulkan device: " + reasons);

  vkGetPhysicalDeviceProperties(physical_, &props_);
  vkGetPhysicalDeviceMemoryProperties(physical_, &mem_props_);
  VkPhysicalDeviceDriverProperties drv{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DRIVER_PROPERTIES};
  VkPhysicalDeviceAccelerationStructurePropertiesKHR asp{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_ACCELERATION_STRUCTURE_PROPERTIES_KHR, &drv};
  VkPhysicalDeviceProperties2 p2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2, &asp};
  vkGetPhysicalDeviceProperties2(physical_, &p2);
  driver_name_ = std::string(drv.driverName) + " " + drv.driverInfo;
  Tracing tracing = tracing_support(physical_);
  ray_query_ = tracing.query;
  rt_pipeline_ = tracing.pipeline;
  if (rt_pipeline_) {
    VkPhysicalDeviceProperties2 rp{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2, &rt_props_};
    vkGetPhysicalDeviceProperties2(physical_, &rp);
    rt_props_.pNext = nullptr;
  }
  as_scratch_alignment_ = std::max<uint32_t>(asp.minAccelerationStructureScratchOffsetAlignment, 1);

  uint32_t qn = 0;
  vkGetPhysicalDeviceQueueFamilyProperties(physical_, &qn, nullptr);
  std::vector<VkQueueFamilyProperties> qf(qn);
  vkGetPhysicalDeviceQueueFamilyProperties(physical_, &qn, qf.data());
  int family = pick_queue_family(instance_, physical_, o);
  if (family < 0) throw DeviceError(device_name() + " has no compute queue");
  queue_family_ = uint32_t(family);
  timestamps_ = qf[queue_family_].timestampValidBits > 0 && props_.limits.timestampComputeAndGraphics;
  presentable_ = bool(o.present_support);
}

void Context::create_device() {
  float prio = 1.0f;
  VkDeviceQueueCreateInfo q{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
  q.queueFamilyIndex = queue_family_;
  q.queueCount = 1;
  q.pQueuePriorities = &prio;

  // Whichever of the two ways to trace the device has, both where it has both (--backend picks).
  VkPhysicalDeviceRayQueryFeaturesKHR rq{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_RAY_QUERY_FEATURES_KHR};
  rq.rayQuery = VK_TRUE;
  VkPhysicalDeviceRayTracingPipelineFeaturesKHR rtp{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_RAY_TRACING_PIPELINE_FEATURES_KHR};
  rtp.rayTracingPipeline = VK_TRUE;
  void* tracing_chain = nullptr;
  if (ray_query_) {
    rq.pNext = tracing_chain;
    tracing_chain = &rq;
  }
  if (rt_pipeline_) {
    rtp.pNext = tracing_chain;
    tracing_chain = &rtp;
  }
  VkPhysicalDeviceAccelerationStructureFeaturesKHR as{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_ACCELERATION_STRUCTURE_FEATURES_KHR, tracing_chain};
  as.accelerationStructure = VK_TRUE;
  VkPhysicalDeviceVulkan12Features v12{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES, &as};
  v12.bufferDeviceAddress = VK_TRUE;
  v12.runtimeDescriptorArray = VK_TRUE;
  v12.shaderSampledImageArrayNonUniformIndexing = VK_TRUE;
  v12.descriptorBindingPartiallyBound = VK_FALSE;
  v12.hostQueryReset = VK_TRUE;
  VkPhysicalDeviceFeatures2 f2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2, &v12};
  VkPhysicalDeviceFeatures2 supported{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2};
  VkPhysicalDeviceVulkan12Features sv12{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES};
  supported.pNext = &sv12;
  vkGetPhysicalDeviceFeatures2(physical_, &supported);
  v12.hostQueryReset = sv12.hostQueryReset;
  f2.features.shaderInt64 = supported.features.shaderInt64;

  VkDeviceCreateInfo ci{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO, &f2};
  ci.queueCreateInfoCount = 1;
  ci.pQueueCreateInfos = &q;
  std::vector<const char*> device_exts(std::begin(kRequiredExtensions), std::end(kRequiredExtensions));
  if (ray_query_) device_exts.push_back(VK_KHR_RAY_QUERY_EXTENSION_NAME);
  if (rt_pipeline_) device_exts.push_back(VK_KHR_RAY_TRACING_PIPELINE_EXTENSION_NAME);
  if (presentable_) device_exts.push_back(VK_KHR_SWAPCHAIN_EXTENSION_NAME);
  ci.enabledExtensionCount = (uint32_t)device_exts.size();
  ci.ppEnabledExtensionNames = device_exts.data();
  check(vkCreateDevice(physical_, &ci, nullptr, &device_), "vkCreateDevice");
  vkGetDeviceQueue(device_, queue_family_, 0, &queue_);

#define LOAD(field, name) ext_.field = (decltype(ext_.field))vkGetDeviceProcAddr(device_, name); \
  if (!ext_.field) throw DeviceError(std::string("driver lacks ") + name);
  LOAD(createAS, "vkCreateAccelerationStructureKHR");
  LOAD(destroyAS, "vkDestroyAccelerationStructureKHR");
  LOAD(getASBuildSizes, "vkGetAccelerationStructureBuildSizesKHR");
  LOAD(cmdBuildAS, "vkCmdBuildAccelerationStructuresKHR");
  LOAD(getASAddress, "vkGetAccelerationStructureDeviceAddressKHR");
  if (rt_pipeline_) {
    LOAD(createRTPipelines, "vkCreateRayTracingPipelinesKHR");
    LOAD(getRTGroupHandles, "vkGetRayTracingShaderGroupHandlesKHR");
    LOAD(cmdTraceRays, "vkCmdTraceRaysKHR");
  }
#undef LOAD
}

uint32_t Context::find_memory_type(uint32_t type_bits, VkMemoryPropertyFlags wanted) const {
  for (uint32_t i = 0; i < mem_props_.memoryTypeCount; ++i)
    if ((type_bits & (1u << i)) && (mem_props_.memoryTypes[i].propertyFlags & wanted) == wanted) return i;
  throw DeviceError("no Vulkan memory type with the required properties");
}

TraceBackend resolve_backend(const Context& ctx, TraceBackend requested) {
  if (requested == TraceBackend::Auto) return ctx.has_ray_query() ? TraceBackend::Query : TraceBackend::Pipeline;
  if (requested == TraceBackend::Query && !ctx.has_ray_query())
    throw DeviceError(ctx.device_name() + " lacks " VK_KHR_RAY_QUERY_EXTENSION_NAME ", which --backend query needs");
  if (requested == TraceBackend::Pipeline && !ctx.has_ray_tracing_pipeline())
    throw DeviceError(ctx.device_name() + " lacks " VK_KHR_RAY_TRACING_PIPELINE_EXTENSION_NAME ", which --backend pipeline needs");
  return requested;
}

VkPipelineStageFlags Context::shader_stages() const {
  return VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | (rt_pipeline_ ? VK_PIPELINE_STAGE_RAY_TRACING_SHADER_BIT_KHR : 0);
}

void Context::wait_idle() const { check(vkDeviceWaitIdle(device_), "vkDeviceWaitIdle"); }

}  // namespace rfpt::vk
