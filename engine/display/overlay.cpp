#include "display/overlay.h"

#include <algorithm>
#include <cmath>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wsign-compare"
#include <stb_easy_font.h>
#pragma GCC diagnostic pop

namespace rfpt {

namespace {
const int kPad = 3;
const int kLineHeight = 12;  // stb_easy_font's own line advance

int text_width(std::string s) { return stb_easy_font_width(s.data()); }

std::string printable(const std::string& s) {
  std::string o = s;
  for (char& c : o)
    if ((unsigned char)c < 32 || (unsigned char)c > 126) c = '?';
  return o;
}
}  // namespace

OverlayMask rasterize_overlay(const std::vector<std::vector<std::string>>& lines, uint32_t max_width, uint32_t max_height) {
  int avail = int(max_width) - 2 * kPad;
  std::vector<std::string> rows;
  for (const auto& phrases : lines) {
    std::string row;
    for (const std::string& p0 : phrases) {
      std::string p = printable(p0);
      std::string joined = row.empty() ? p : row + "  " + p;
      if (!row.empty() && text_width(joined) > avail) {
        rows.push_back(row);
        row = p;
      } else {
        row = joined;
      }
    }
    rows.push_back(row);
  }
  size_t fit = size_t(std::max(0, (int(max_height) - 2 * kPad) / kLineHeight));
  if (rows.size() > fit) rows.resize(fit);
  OverlayMask m;
  if (rows.empty()) return m;
  int w = 0;
  for (auto& r : rows) w = std::max(w, text_width(r));
  m.width = uint32_t(std::min<int>(w + 2 * kPad, int(max_width)));
  m.height = uint32_t(rows.size() * kLineHeight + 2 * kPad - 2);
  m.coverage.assign(size_t(m.width) * m.height, 0);
  std::vector<char> quads(64 * 1024);
  for (size_t i = 0; i < rows.size(); ++i) {
    int n = stb_easy_font_print(float(kPad), float(kPad + int(i) * kLineHeight), rows[i].data(), nullptr, quads.data(), int(quads.size()));
    // Every quad is an axis-aligned rectangle on integer coordinates: fill it.
    for (int q = 0; q < n; ++q) {
      const float* v = reinterpret_cast<const float*>(quads.data() + q * 64);
      int x0 = int(std::lround(v[0])), y0 = int(std::lround(v[1]));
      int x1 = int(std::lround(v[2 * 4 + 0])), y1 = int(std::lround(v[2 * 4 + 1]));
      for (int y = std::max(y0, 0); y < std::min<int>(y1, int(m.height)); ++y)
        for (int x = std::max(x0, 0); x < std::min<int>(x1, int(m.width)); ++x) m.coverage[size_t(y) * m.width + x] = 255;
    }
  }
  return m;
}

}  // namespace rfpt
