// A Vulkan layer for tests only: it hides VK_KHR_ray_query (the extension and the rayQuery
// feature) from every physical device, so a test can show what a user with a driver that lacks
// ray queries (NVIDIA's on H100, which has only a ray-tracing pipeline) sees, on a machine whose
// driver has them. With RFPT_HIDE_RAY_TRACING_PIPELINE=1 in the environment it also hides
// VK_KHR_ray_tracing_pipeline (the extension and its features): a driver that cannot trace rays at
// all (Debian 12's own Mesa 22.3, say). Enabled by VK_ADD_LAYER_PATH=<build>/test_layers
// VK_INSTANCE_LAYERS=VK_LAYER_RFPT_hide_ray_query; everything else passes through to the next
// layer or the driver.
#include <vulkan/vk_layer.h>
#include <vulkan/vulkan.h>

#include <cstdlib>
#include <cstring>
#include <mutex>
#include <unordered_map>
#include <vector>

namespace {

std::mutex g_mutex;
// Per instance and per physical device (its dispatch key is its instance's), the next layer's
// entry points; a test creates a handful of instances at most.
struct InstanceChain {
  PFN_vkGetInstanceProcAddr gipa = nullptr;
  PFN_vkDestroyInstance destroy = nullptr;
  PFN_vkEnumerateDeviceExtensionProperties enumerate_extensions = nullptr;
  PFN_vkGetPhysicalDeviceFeatures2 features2 = nullptr;
};
std::unordered_map<void*, InstanceChain> g_instances;       // by dispatch key
std::unordered_map<void*, PFN_vkGetDeviceProcAddr> g_devices;  // by dispatch key

void* key(const void* dispatchable) { return *(void**)dispatchable; }

bool hide_pipeline() {
  const char* v = std::getenv("RFPT_HIDE_RAY_TRACING_PIPELINE");
  return v && std::strcmp(v, "1") == 0;
}

bool hidden(const char* extension) {
  return std::strcmp(extension, VK_KHR_RAY_QUERY_EXTENSION_NAME) == 0 ||
         (hide_pipeline() && std::strcmp(extension, VK_KHR_RAY_TRACING_PIPELINE_EXTENSION_NAME) == 0);
}

InstanceChain chain_of(const void* dispatchable) {
  std::lock_guard<std::mutex> lock(g_mutex);
  return g_instances[key(dispatchable)];
}

VKAPI_ATTR VkResult VKAPI_CALL CreateInstance(const VkInstanceCreateInfo* ci, const VkAllocationCallbacks* alloc, VkInstance* out) {
  auto* link = (VkLayerInstanceCreateInfo*)ci->pNext;
  while (link && !(link->sType == VK_STRUCTURE_TYPE_LOADER_INSTANCE_CREATE_INFO && link->function == VK_LAYER_LINK_INFO))
    link = (VkLayerInstanceCreateInfo*)link->pNext;
  if (!link) return VK_ERROR_INITIALIZATION_FAILED;
  PFN_vkGetInstanceProcAddr next = link->u.pLayerInfo->pfnNextGetInstanceProcAddr;
  link->u.pLayerInfo = link->u.pLayerInfo->pNext;
  auto create = (PFN_vkCreateInstance)next(VK_NULL_HANDLE, "vkCreateInstance");
  VkResult r = create(ci, alloc, out);
  if (r != VK_SUCCESS) return r;
  InstanceChain c;
  c.gipa = next;
  c.destroy = (PFN_vkDestroyInstance)next(*out, "vkDestroyInstance");
  c.enumerate_extensions = (PFN_vkEnumerateDeviceExtensionProperties)next(*out, "vkEnumerateDeviceExtensionProperties");
  c.features2 = (PFN_vkGetPhysicalDeviceFeatures2)next(*out, "vkGetPhysicalDeviceFeatures2");
  std::lock_guard<std::mutex> lock(g_mutex);
  g_instances[key(*out)] = c;
  return VK_SUCCESS;
}

VKAPI_ATTR void VKAPI_CALL DestroyInstance(VkInstance instance, const VkAllocationCallbacks* alloc) {
  InstanceChain c = chain_of(instance);
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    g_instances.erase(key(instance));
  }
  if (c.destroy) c.destroy(instance, alloc);
}

VKAPI_ATTR VkResult VKAPI_CALL EnumerateDeviceExtensionProperties(VkPhysicalDevice pd, const char* layer, uint32_t* count,
                                                                  VkExtensionProperties* props) {
  if (layer && std::strcmp(layer, "VK_LAYER_RFPT_hide_ray_query") == 0) {
    *count = 0;
    return VK_SUCCESS;
  }
  InstanceChain c = chain_of(pd);
  uint32_t n = 0;
  VkResult r = c.enumerate_extensions(pd, layer, &n, nullptr);
  if (r != VK_SUCCESS) return r;
  std::vector<VkExtensionProperties> all(n);
  r = c.enumerate_extensions(pd, layer, &n, all.data());
  if (r != VK_SUCCESS && r != VK_INCOMPLETE) return r;
  all.resize(n);
  std::vector<VkExtensionProperties> kept;
  for (const VkExtensionProperties& e : all)
    if (!hidden(e.extensionName)) kept.push_back(e);
  if (!props) {
    *count = uint32_t(kept.size());
    return VK_SUCCESS;
  }
  uint32_t copied = std::min<uint32_t>(*count, uint32_t(kept.size()));
  std::memcpy(props, kept.data(), copied * sizeof(VkExtensionProperties));
  *count = copied;
  return copied < kept.size() ? VK_INCOMPLETE : VK_SUCCESS;
}

VKAPI_ATTR void VKAPI_CALL GetPhysicalDeviceFeatures2(VkPhysicalDevice pd, VkPhysicalDeviceFeatures2* f) {
  chain_of(pd).features2(pd, f);
  for (auto* s = (VkBaseOutStructure*)f->pNext; s; s = s->pNext) {
    if (s->sType == VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_RAY_QUERY_FEATURES_KHR) ((VkPhysicalDeviceRayQueryFeaturesKHR*)s)->rayQuery = VK_FALSE;
    if (hide_pipeline() && s->sType == VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_RAY_TRACING_PIPELINE_FEATURES_KHR) {
      auto* rt = (VkPhysicalDeviceRayTracingPipelineFeaturesKHR*)s;
      rt->rayTracingPipeline = rt->rayTracingPipelineShaderGroupHandleCaptureReplay = VK_FALSE;
      rt->rayTracingPipelineShaderGroupHandleCaptureReplayMixed = rt->rayTracingPipelineTraceRaysIndirect = VK_FALSE;
      rt->rayTraversalPrimitiveCulling = VK_FALSE;
    }
  }
}

VKAPI_ATTR VkResult VKAPI_CALL CreateDevice(VkPhysicalDevice pd, const VkDeviceCreateInfo* ci, const VkAllocationCallbacks* alloc,
                                            VkDevice* out) {
  auto* link = (VkLayerDeviceCreateInfo*)ci->pNext;
  while (link && !(link->sType == VK_STRUCTURE_TYPE_LOADER_DEVICE_CREATE_INFO && link->function == VK_LAYER_LINK_INFO))
    link = (VkLayerDeviceCreateInfo*)link->pNext;
  if (!link) return VK_ERROR_INITIALIZATION_FAILED;
  PFN_vkGetInstanceProcAddr next_gipa = link->u.pLayerInfo->pfnNextGetInstanceProcAddr;
  PFN_vkGetDeviceProcAddr next_gdpa = link->u.pLayerInfo->pfnNextGetDeviceProcAddr;
  link->u.pLayerInfo = link->u.pLayerInfo->pNext;
  auto create = (PFN_vkCreateDevice)next_gipa(VK_NULL_HANDLE, "vkCreateDevice");
  VkResult r = create(pd, ci, alloc, out);
  if (r != VK_SUCCESS) return r;
  std::lock_guard<std::mutex> lock(g_mutex);
  g_devices[key(*out)] = next_gdpa;
  return VK_SUCCESS;
}

VKAPI_ATTR PFN_vkVoidFunction VKAPI_CALL GetDeviceProcAddr(VkDevice device, const char* name) {
  std::lock_guard<std::mutex> lock(g_mutex);
  auto it = g_devices.find(key(device));
  return it == g_devices.end() ? nullptr : it->second(device, name);
}

VKAPI_ATTR PFN_vkVoidFunction VKAPI_CALL GetInstanceProcAddr(VkInstance instance, const char* name);

PFN_vkVoidFunction intercepted(const char* name) {
  struct Entry {
    const char* name;
    PFN_vkVoidFunction fn;
  };
  static const Entry entries[] = {
      {"vkGetInstanceProcAddr", (PFN_vkVoidFunction)GetInstanceProcAddr},
      {"vkCreateInstance", (PFN_vkVoidFunction)CreateInstance},
      {"vkDestroyInstance", (PFN_vkVoidFunction)DestroyInstance},
      {"vkEnumerateDeviceExtensionProperties", (PFN_vkVoidFunction)EnumerateDeviceExtensionProperties},
      {"vkGetPhysicalDeviceFeatures2", (PFN_vkVoidFunction)GetPhysicalDeviceFeatures2},
      {"vkGetPhysicalDeviceFeatures2KHR", (PFN_vkVoidFunction)GetPhysicalDeviceFeatures2},
      {"vkCreateDevice", (PFN_vkVoidFunction)CreateDevice},
      {"vkGetDeviceProcAddr", (PFN_vkVoidFunction)GetDeviceProcAddr},
  };
  for (const Entry& e : entries)
    if (std::strcmp(e.name, name) == 0) return e.fn;
  return nullptr;
}

VKAPI_ATTR PFN_vkVoidFunction VKAPI_CALL GetInstanceProcAddr(VkInstance instance, const char* name) {
  if (PFN_vkVoidFunction f = intercepted(name)) return f;
  if (!instance) return nullptr;
  return chain_of(instance).gipa(instance, name);
}

}  // namespace

extern "C" VKAPI_ATTR VkResult VKAPI_CALL vkNegotiateLoaderLayerInterfaceVersion(VkNegotiateLayerInterface* v) {
  if (v->loaderLayerInterfaceVersion < 2) return VK_ERROR_INITIALIZATION_FAILED;
  v->loaderLayerInterfaceVersion = 2;
  v->pfnGetInstanceProcAddr = GetInstanceProcAddr;
  v->pfnGetDeviceProcAddr = GetDeviceProcAddr;
  v->pfnGetPhysicalDeviceProcAddr = nullptr;
  return VK_SUCCESS;
}
