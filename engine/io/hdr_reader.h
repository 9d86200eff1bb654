#pragma once
// Radiance RGBE (.hdr) images, read strictly: stb_image's reader loops forever on some truncated
// run-length data, so environments are read here, with every read checked against the end.
#include <cstdint>
#include <string>
#include <vector>

namespace rfpt {

// Decodes an .hdr file held in memory into linear RGB floats (rows top first), exactly as
// stb_image does (byte * 2^(e - 136)). Throws InputError("NAME: cause") on anything malformed:
// a missing or unknown header, a FORMAT other than 32-bit_rle_rgbe, an orientation other than
// -Y H +X W, an impossible size, or run-length data that is truncated or overruns its scanline.
std::vector<float> decode_radiance_hdr(const uint8_t* data, size_t size, const std::string& name, uint32_t* width, uint32_t* height);

}  // namespace rfpt
