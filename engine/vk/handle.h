#pragma once
// Move-only owner of one Vulkan object. The destroy call is bound at construction, so no code
// keeps hand-written destroy lists.
#include <vulkan/vulkan.h>
#include <functional>
#include <utility>

#include "util/errors.h"

namespace rfpt::vk {

template <typename T>
class Unique {
 public:
  Unique() = default;
  Unique(T handle, std::function<void(T)> destroy) : handle_(handle), destroy_(std::move(destroy)) {}
  Unique(const Unique&) = delete;
  Unique& operator=(const Unique&) = delete;
  Unique(Unique&& o) noexcept : handle_(std::exchange(o.handle_, T(VK_NULL_HANDLE))), destroy_(std::move(o.destroy_)) {}
  Unique& operator=(Unique&& o) noexcept {
    if (this != &o) {
      reset();
      handle_ = std::exchange(o.handle_, T(VK_NULL_HANDLE));
      destroy_ = std::move(o.destroy_);
    }
    return *this;
  }
  ~Unique() { reset(); }
  void reset() {
    if (handle_ != T(VK_NULL_HANDLE) && destroy_) destroy_(handle_);
    handle_ = T(VK_NULL_HANDLE);
  }
  T get() const { return handle_; }
  operator T() const { return handle_; }
  explicit operator bool() const { return handle_ != T(VK_NULL_HANDLE); }

 private:
  T handle_ = T(VK_NULL_HANDLE);
  std::function<void(T)> destroy_;
};

const char* result_name(VkResult r);

inline void check(VkResult r, const char* what) {
  if (r != VK_SUCCESS) throw DeviceError(std::string(what) + " failed: " + result_name(r));
}

}  // namespace rfpt::vk
