#pragma once
// The heads-up display's text, rasterised on the CPU into a coverage mask that display.comp
// composites: a few hundred bytes a frame, and no graphics pipeline or font texture to manage.
#include <cstdint>
#include <string>
#include <vector>

namespace rfpt {

struct OverlayMask {
  uint32_t width = 0, height = 0;
  std::vector<uint8_t> coverage;  // width*height, 255 where text is
};

// Each line is a list of phrases; a line too wide for max_width breaks between phrases (a phrase
// wider than that is clipped). Lines past max_height are dropped. Non-ASCII prints as '?'.
OverlayMask rasterize_overlay(const std::vector<std::vector<std::string>>& lines, uint32_t max_width, uint32_t max_height);

}  // namespace rfpt
