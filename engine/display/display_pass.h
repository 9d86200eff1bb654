#pragma once
// The viewer's display pass (shaders/display.comp): the current method's image tone-mapped
// exactly as `rfpt render --png`, or an AOV, with the heads-up overlay composited, written into an
// rgba8 image of our own. The viewer blits that image to the swapchain, so swapchain images need
// only transfer-destination usage, and reads it back for PNG screenshots.
#include <string>
#include <vector>

#include "display/display_shared.h"
#include "vk/pipeline.h"

namespace rfpt {

enum class DisplayView : uint32_t {
  Color = RFPT_VIEW_COLOR,
  Radius = RFPT_VIEW_RADIUS,
  Variance = RFPT_VIEW_VARIANCE,
  Albedo = RFPT_VIEW_ALBEDO,
  Normal = RFPT_VIEW_NORMAL,
  History = RFPT_VIEW_HISTORY,
};
const char* display_view_name(DisplayView v);       // "color", "radius", ...
std::string display_view_names();                    // "color, radius, variance, albedo, normal"
bool parse_display_view(const std::string& name, DisplayView* out);
DisplayView next_display_view(DisplayView v, int step);

// What the pass reads: the renderer's buffers (Renderer::accum_buffer(), method_image_buffer(), ...).
struct DisplaySources {
  uint32_t width = 0, height = 0;
  const vk::Buffer* accum = nullptr;     // gpu::AccumPixel per pixel
  const vk::Buffer* aux = nullptr;       // gpu::AuxPixel per pixel
  const vk::Buffer* rf_aov = nullptr;    // gpu::FilterAov per pixel when has_rf_aov, or null
  bool has_rf_aov = false;
  const vk::Buffer* filtered = nullptr;  // vec4 per pixel (an image filter's output), or null: the accumulation is shown
};

struct DisplaySettings {
  DisplayView view = DisplayView::Color;
  float exposure = 1.0f;
  float heat_max = 8.0f;    // radius view: top of the heat map in pixels (the RF window cap)
  float history_max = 8.0f; // history view: top of the heat map in frames (the temporal history cap)
  bool linear_out = false;  // the blit target is an sRGB swapchain, which encodes on its own
};

class DisplayPass {
 public:
  static constexpr uint32_t kOverlayMaxWidth = 640, kOverlayMaxHeight = 160;

  DisplayPass(const vk::Context& ctx, const DisplaySources& sources);
  uint32_t width() const { return width_; }
  uint32_t height() const { return height_; }
  VkImage image() const { return image_.get(); }

  // Coverage bytes (row-major, w*h, at most kOverlayMax*) drawn at (x, y), clipped to the image.
  // The buffer is host-visible: call only while no recorded display pass is pending.
  void set_overlay(const std::vector<uint8_t>& coverage, uint32_t w, uint32_t h, uint32_t x, uint32_t y);

  // Records the pass. image() ends in TRANSFER_SRC_OPTIMAL, ready for a blit or a copy; its old
  // contents are discarded, so no layout needs tracking between frames.
  void record(VkCommandBuffer cmd, const DisplaySettings& s, bool overlay) const;

  // Renders without overlay and in display encoding, and returns RGB8 rows top to bottom
  // (the PNG screenshot). Submits and waits.
  std::vector<uint8_t> capture(const DisplaySettings& s) const;

 private:
  const vk::Context& ctx_;
  uint32_t width_, height_;
  DisplaySources sources_;
  vk::Buffer dummy_, overlay_;
  uint32_t overlay_w_ = 0, overlay_h_ = 0, overlay_x_ = 0, overlay_y_ = 0;
  vk::Image image_;
  vk::ComputePipeline pipeline_;
  vk::DescriptorSet set_;
};

}  // namespace rfpt
