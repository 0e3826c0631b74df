#include <endocast/io/png.hpp>
#include <endocast/io/detail/zlib_codec.hpp>

#include <gtest/gtest.h>

#include "../test_util.hpp"

using namespace endocast;
using namespace endocast::test;

namespace {
std::uint32_t be32(const std::string& s, std::size_t at) {
  return (std::uint32_t(std::uint8_t(s[at])) << 24) | (std::uint32_t(std::uint8_t(s[at + 1])) << 16) |
         (std::uint32_t(std::uint8_t(s[at + 2])) << 8) | std::uint32_t(std::uint8_t(s[at + 3]));
}
}  // namespace

TEST(Png, ChunksCarryValidCrcsAndThePixelsInflateBack) {
  const auto dir = temp_dir();
  const std::uint32_t w = 5, h = 3;
  std::vector<std::uint8_t> rgb(w * h * 3);
  for (std::size_t i = 0; i < rgb.size(); ++i) rgb[i] = static_cast<std::uint8_t>(i * 37);
  write_png(dir / "p.png", w, h, 3, rgb.data());
  const std::string f = read_file(dir / "p.png");
  ASSERT_EQ(f.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  std::size_t pos = 8;
  std::string idat;
  std::vector<std::string> types;
  while (pos < f.size()) {
    const std::uint32_t n = be32(f, pos);
    const std::string type = f.substr(pos + 4, 4);
    types.push_back(type);
    const auto crc = detail::crc32(reinterpret_cast<const unsigned char*>(f.data() + pos + 4), n + 4);
    EXPECT_EQ(crc, be32(f, pos + 8 + n)) << type;
    if (type == "IHDR") {
      EXPECT_EQ(be32(f, pos + 8), w);
      EXPECT_EQ(be32(f, pos + 12), h);
      EXPECT_EQ(f[pos + 16], 8);  // bit depth
      EXPECT_EQ(f[pos + 17], 2);  // RGB
    }
    if (type == "IDAT") idat += f.substr(pos + 8, n);
    pos += 12 + n;
  }
  EXPECT_EQ(types, (std::vector<std::string>{"IHDR", "IDAT", "IEND"}));
  std::vector<unsigned char> raw((w * 3 + 1) * h);
  detail::inflate_exact(reinterpret_cast<const unsigned char*>(idat.data()), idat.size(), raw.data(),
                        raw.size(), "p.png");
  for (std::uint32_t y = 0; y < h; ++y) {
    EXPECT_EQ(raw[y * (w * 3 + 1)], 0) << "filter byte";
    for (std::uint32_t x = 0; x < w * 3; ++x) EXPECT_EQ(raw[y * (w * 3 + 1) + 1 + x], rgb[y * w * 3 + x]);
  }
}

TEST(Png, StoredBlocksAreAValidZlibStream) {
  std::vector<unsigned char> raw(70000);
  for (std::size_t i = 0; i < raw.size(); ++i) raw[i] = static_cast<unsigned char>(i * 7 + (i >> 9));
  const auto stored = detail::zlib_stored(raw);
  std::vector<unsigned char> back(raw.size());
  detail::inflate_exact(stored.data(), stored.size(), back.data(), back.size(), "stored");
  EXPECT_EQ(back, raw);
}

TEST(Png, BadSizesAreErrors) {
  const auto dir = temp_dir();
  std::uint8_t px = 0;
  EXPECT_THROW(write_png(dir / "a.png", 0, 1, 1, &px), Error);
  EXPECT_THROW(write_png(dir / "b.png", 1, 1, 5, &px), Error);
  EXPECT_TRUE(files_in(dir).empty());
}
