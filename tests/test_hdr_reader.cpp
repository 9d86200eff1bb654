// The Radiance .hdr reader of environments: it decodes what stb_image decodes, and every
// malformed or truncated file is a one-line InputError naming the file (stb_image's own reader
// loops forever on some truncated run-length data, which is why rfpt has its own).
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>

#define STB_IMAGE_IMPLEMENTATION
#define STB_IMAGE_STATIC
#define STBI_ONLY_HDR
#include <stb_image.h>

#include "io/hdr_reader.h"
#include "test_support.h"
#include "util/errors.h"

namespace rfpt::test {
namespace {

std::vector<uint8_t> file_bytes(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::vector<uint8_t>((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
}

bool throws_input_error(const std::vector<uint8_t>& bytes, size_t n) {
  uint32_t w, h;
  try {
    decode_radiance_hdr(bytes.data(), n, "x.hdr", &w, &h);
  } catch (const InputError& e) {
    std::string m = e.what();
    EXPECT_EQ(m.rfind("x.hdr: ", 0), 0u) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    return true;
  }
  return false;
}

TEST(HdrReader, DecodesWhatStbImageDecodes) {
  std::vector<uint8_t> bytes = file_bytes(source_path("assets/env_sun.hdr"));  // run-length encoded scanlines
  ASSERT_GT(bytes.size(), 100u);
  uint32_t w = 0, h = 0;
  std::vector<float> ours = decode_radiance_hdr(bytes.data(), bytes.size(), "env_sun.hdr", &w, &h);
  int sw = 0, sh = 0, comp = 0;
  float* theirs = stbi_loadf_from_memory(bytes.data(), (int)bytes.size(), &sw, &sh, &comp, 3);
  ASSERT_NE(theirs, nullptr);
  ASSERT_EQ(int(w), sw);
  ASSERT_EQ(int(h), sh);
  for (size_t i = 0; i < ours.size(); ++i) ASSERT_EQ(ours[i], theirs[i]) << "value " << i;
  stbi_image_free(theirs);
}

TEST(HdrReader, FlatPixelsAndTheOldRunLengthForm) {
  std::string head = "#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 1 +X 4\n";
  std::vector<uint8_t> bytes(head.begin(), head.end());
  // (128, 64, 32, e=129): 2^(129-136) = 1/128 per unit; then a run of 2 of it; then black.
  for (uint8_t b : {128, 64, 32, 129, 1, 1, 1, 2, 0, 0, 0, 0}) bytes.push_back(b);
  uint32_t w, h;
  std::vector<float> v = decode_radiance_hdr(bytes.data(), bytes.size(), "flat.hdr", &w, &h);
  ASSERT_EQ(w, 4u);
  ASSERT_EQ(h, 1u);
  for (int x = 0; x < 3; ++x) {
    EXPECT_EQ(v[x * 3 + 0], 1.0f);
    EXPECT_EQ(v[x * 3 + 1], 0.5f);
    EXPECT_EQ(v[x * 3 + 2], 0.25f);
  }
  EXPECT_EQ(v[9], 0.0f);
}

TEST(HdrReader, TruncatedOrMalformedFilesAreOneLineErrors) {
  std::vector<uint8_t> bytes = file_bytes(source_path("assets/env_sun.hdr"));
  // Every prefix near the header and the end, and a sample in between.
  for (size_t n = 0; n < bytes.size(); n += (n < 200 || n + 200 > bytes.size()) ? 1 : 61)
    EXPECT_TRUE(throws_input_error(bytes, n)) << "prefix of " << n << " bytes";
  std::string head = "#?RADIANCE\n\n-Y 1 +X 8\n";
  std::vector<uint8_t> zero_count(head.begin(), head.end());
  for (uint8_t b : {2, 2, 0, 8, 0, 0, 0, 0}) zero_count.push_back(b);  // a literal of length 0
  EXPECT_TRUE(throws_input_error(zero_count, zero_count.size()));
  std::vector<uint8_t> overrun(head.begin(), head.end());
  for (uint8_t b : {2, 2, 0, 8, 128 + 9, 1}) overrun.push_back(b);  // a run past the scanline
  EXPECT_TRUE(throws_input_error(overrun, overrun.size()));
  std::string flipped = "#?RADIANCE\n\n+Y 1 +X 8\n";
  EXPECT_TRUE(throws_input_error(std::vector<uint8_t>(flipped.begin(), flipped.end()), flipped.size()));
  std::string xyze = "#?RADIANCE\nFORMAT=32-bit_rle_xyze\n\n-Y 1 +X 1\n";
  EXPECT_TRUE(throws_input_error(std::vector<uint8_t>(xyze.begin(), xyze.end()), xyze.size()));
}

}  // namespace
}  // namespace rfpt::test
