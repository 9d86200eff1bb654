// The display pass's GPU interface, shared by C++ (engine/display/display_pass.cpp) and GLSL
// (shaders/display.comp), in the style of shaders/shared.h. It lives beside the viewer because
// only the viewer uses it; std430, vec4-aligned, sizes static_asserted.
#ifndef RFPT_DISPLAY_SHARED_H
#define RFPT_DISPLAY_SHARED_H

#ifdef __cplusplus
#include <cstdint>
namespace rfpt::gpu {
using uint = uint32_t;
#endif

#define RFPT_DISPLAY_BINDING_ACCUM 0     // AccumPixel[]: the accumulation (PT, RF)
#define RFPT_DISPLAY_BINDING_AUX 1       // AuxPixel[]: albedo / normal sums
#define RFPT_DISPLAY_BINDING_AOV 2       // FilterAov[]: RF kernel radius (1 element without RF)
#define RFPT_DISPLAY_BINDING_FILTERED 3  // vec4[]: the method's filtered image (an image filter's output), 1 element otherwise
#define RFPT_DISPLAY_BINDING_HUD 4       // uint[]: overlay coverage, one byte per pixel, 4 per uint
#define RFPT_DISPLAY_BINDING_OUT 5       // rgba8 storage image: what is shown and screenshotted

// DisplayConstants::view
#define RFPT_VIEW_COLOR 0u      // tone-mapped image, exactly as `rfpt render --png`
#define RFPT_VIEW_RADIUS 1u     // RF kernel radius, heat map over [0, heat_max] pixels
#define RFPT_VIEW_VARIANCE 2u   // log10 of the variance of the mean (RGB average), heat map over [-6, 0]
#define RFPT_VIEW_ALBEDO 3u     // mean first-hit base colour
#define RFPT_VIEW_NORMAL 4u     // mean first-hit shading normal, 0.5 n + 0.5
#define RFPT_VIEW_HISTORY 5u    // frames the pixel's estimate holds (with temporal reuse: how old its samples are), heat map over [0, history_max]
#define RFPT_VIEW_COUNT 6u

// DisplayConstants::flags
#define RFPT_DISPLAY_FLAG_FILTERED 1u    // colour comes from the FILTERED buffer, not the accumulation
#define RFPT_DISPLAY_FLAG_HAS_AOV 2u     // the AOV buffer holds one FilterAov per pixel
#define RFPT_DISPLAY_FLAG_HUD 4u         // composite the overlay
#define RFPT_DISPLAY_FLAG_LINEAR_OUT 8u  // store linear values: the blit target is an sRGB swapchain

struct DisplayConstants {
  uint width;       // render size (the buffers and the output image)
  uint height;
  uint view;        // RFPT_VIEW_*
  uint flags;       // RFPT_DISPLAY_FLAG_*
  float exposure;
  float heat_max;   // radius view: pixels at the top of the heat map
  uint hud_x;       // overlay rectangle in output pixels
  uint hud_y;
  uint hud_width;
  uint hud_height;
  float history_max;  // history view: frames at the top of the heat map
  uint pad1;
};

#ifdef __cplusplus
static_assert(sizeof(DisplayConstants) == 48);
static_assert(sizeof(DisplayConstants) <= 128, "push constant limit");
}  // namespace rfpt::gpu
#endif
#endif
