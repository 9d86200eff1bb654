#include "io/hdr_reader.h"

#include <cmath>
#include <cstdio>
#include <cstring>

#include "util/errors.h"

namespace rfpt {

namespace {

struct Reader {
  const uint8_t* p;
  const uint8_t* end;
  const std::string& name;
  [[noreturn]] void fail(const std::string& why) const { throw InputError(name + ": not a readable Radiance .hdr image (" + why + ")"); }
  uint8_t byte() {
    if (p >= end) fail("truncated pixel data");
    return *p++;
  }
  std::string line() {
    std::string s;
    while (true) {
      if (p >= end) fail("truncated header");
      char c = char(*p++);
      if (c == '\n') return s;
      if (s.size() > 4096) fail("header line too long");
      s += c;
    }
  }
};

}  // namespace

std::vector<float> decode_radiance_hdr(const uint8_t* data, size_t size, const std::string& name, uint32_t* width, uint32_t* height) {
  Reader r{data, data + size, name};
  std::string magic = r.line();
  if (magic.rfind("#?", 0) != 0) r.fail("no #?RADIANCE header");
  bool format_ok = false;
  for (std::string l = r.line(); !l.empty(); l = r.line()) {
    if (l.rfind("FORMAT=", 0) == 0) {
      if (l != "FORMAT=32-bit_rle_rgbe") r.fail("unsupported " + l.substr(0, 64) + " (only 32-bit_rle_rgbe)");
      format_ok = true;
    }
  }
  (void)format_ok;  // the format line is optional in practice; RGBE is the default
  std::string res = r.line();
  unsigned h = 0, w = 0;
  char tail = 0;
  if (std::sscanf(res.c_str(), "-Y %u +X %u%c", &h, &w, &tail) != 2)
    r.fail("unsupported resolution line '" + res.substr(0, 64) + "' (only -Y H +X W)");
  if (w < 1 || h < 1 || w > 65536 || h > 65536 || size_t(w) * h > (size_t(1) << 28)) r.fail("impossible size " + std::to_string(w) + "x" + std::to_string(h));
  std::vector<float> out(size_t(w) * h * 3);
  std::vector<uint8_t> scan(size_t(w) * 4);
  for (uint32_t y = 0; y < h; ++y) {
    uint8_t b0 = r.byte(), b1 = r.byte(), b2 = r.byte(), b3 = r.byte();
    if (w >= 8 && w < 32768 && b0 == 2 && b1 == 2 && !(b2 & 0x80)) {
      // Adaptive run-length encoding: each channel of the scanline in turn.
      if ((uint32_t(b2) << 8 | b3) != w) r.fail("scanline " + std::to_string(y) + " has the wrong length");
      for (int k = 0; k < 4; ++k)
        for (uint32_t x = 0; x < w;) {
          uint8_t count = r.byte();
          if (count > 128) {
            count -= 128;
            if (count > w - x) r.fail("a run overruns scanline " + std::to_string(y));
            uint8_t v = r.byte();
            for (uint8_t i = 0; i < count; ++i) scan[size_t(x++) * 4 + k] = v;
          } else {
            if (count == 0 || count > w - x) r.fail("bad literal count in scanline " + std::to_string(y));
            for (uint8_t i = 0; i < count; ++i) scan[size_t(x++) * 4 + k] = r.byte();
          }
        }
    } else {
      // Flat pixels, with the old run-length form (1, 1, 1, n: repeat the previous pixel n << shift times).
      uint32_t x = 0, shift = 0;
      uint8_t px[4] = {b0, b1, b2, b3};
      bool first = true;
      while (x < w) {
        if (!first) px[0] = r.byte(), px[1] = r.byte(), px[2] = r.byte(), px[3] = r.byte();
        first = false;
        if (px[0] == 1 && px[1] == 1 && px[2] == 1) {
          if (x == 0) r.fail("a run with no pixel before it in scanline " + std::to_string(y));
          uint64_t n = uint64_t(px[3]) << shift;
          if (n > w - x) r.fail("a run overruns scanline " + std::to_string(y));
          for (uint64_t i = 0; i < n; ++i, ++x) std::memcpy(&scan[size_t(x) * 4], &scan[size_t(x - 1) * 4], 4);
          shift = std::min<uint32_t>(shift + 8, 24);
        } else {
          std::memcpy(&scan[size_t(x++) * 4], px, 4);
          shift = 0;
        }
      }
    }
    for (uint32_t x = 0; x < w; ++x) {
      const uint8_t* e = &scan[size_t(x) * 4];
      float f = e[3] ? std::ldexp(1.0f, int(e[3]) - (128 + 8)) : 0.0f;
      for (int c = 0; c < 3; ++c) out[(size_t(y) * w + x) * 3 + c] = e[c] * f;
    }
  }
  *width = w;
  *height = h;
  return out;
}

}  // namespace rfpt
