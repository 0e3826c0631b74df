#pragma once
/// @file io/png.hpp
/// @brief A small PNG writer (8-bit grey, grey+alpha, RGB or RGBA), for slices, renders and
/// buffers. Compressed with zlib when endocast::zlib is linked, else stored uncompressed (still
/// a valid PNG). Written under a temporary name and renamed when complete.

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "../detail/config.hpp"
#include "detail/file_io.hpp"
#include "detail/zlib_codec.hpp"
#include "../error.hpp"

namespace endocast {
namespace detail {

inline std::uint32_t crc32(const unsigned char* p, std::size_t n, std::uint32_t crc = 0) noexcept {
  static const auto table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  crc = ~crc;
  for (std::size_t i = 0; i < n; ++i) crc = table[(crc ^ p[i]) & 0xFF] ^ (crc >> 8);
  return ~crc;
}

/// A zlib stream of stored (uncompressed) deflate blocks.
inline std::vector<unsigned char> zlib_stored(const std::vector<unsigned char>& raw) {
  std::vector<unsigned char> out{0x78, 0x01};
  std::size_t pos = 0;
  do {
    const std::size_t n = std::min<std::size_t>(65535, raw.size() - pos);
    const bool last = pos + n == raw.size();
    out.push_back(last ? 1 : 0);
    out.push_back(static_cast<unsigned char>(n & 0xFF));
    out.push_back(static_cast<unsigned char>(n >> 8));
    out.push_back(static_cast<unsigned char>(~n & 0xFF));
    out.push_back(static_cast<unsigned char>((~n >> 8) & 0xFF));
    out.insert(out.end(), raw.begin() + static_cast<std::ptrdiff_t>(pos),
               raw.begin() + static_cast<std::ptrdiff_t>(pos + n));
    pos += n;
  } while (pos < raw.size());
  std::uint32_t a = 1, b = 0;
  for (unsigned char c : raw) a = (a + c) % 65521, b = (b + a) % 65521;
  const std::uint32_t adler = (b << 16) | a;
  for (int s = 24; s >= 0; s -= 8) out.push_back(static_cast<unsigned char>(adler >> s));
  return out;
}

}  // namespace detail

inline namespace ENDOCAST_IO_ABI {

/// Writes `width` x `height` pixels of `channels` (1 grey, 2 grey+alpha, 3 RGB, 4 RGBA) bytes
/// each, rows top to bottom.
inline void write_png(const std::filesystem::path& path, std::uint32_t width, std::uint32_t height,
                      int channels, const std::uint8_t* pixels) {
  const std::string name = path.string();
  if (width == 0 || height == 0 || width > 65536 || height > 65536)
    throw Error(name, "PNG size " + std::to_string(width) + " x " + std::to_string(height) + " is invalid");
  if (channels < 1 || channels > 4) throw Error(name, "PNG needs 1 to 4 channels");
  const std::size_t row = std::size_t(width) * std::size_t(channels);
  std::vector<unsigned char> raw;
  raw.reserve((row + 1) * height);
  for (std::uint32_t y = 0; y < height; ++y) {
    raw.push_back(0);
    raw.insert(raw.end(), pixels + y * row, pixels + (y + 1) * row);
  }
  const std::vector<unsigned char> idat =
      detail::zlib_available ? detail::deflate_buffer(raw.data(), raw.size(), false, name)
                             : detail::zlib_stored(raw);
  std::vector<unsigned char> file{0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  auto chunk = [&](const char* type, const std::vector<unsigned char>& data) {
    const auto n = static_cast<std::uint32_t>(data.size());
    for (int s = 24; s >= 0; s -= 8) file.push_back(static_cast<unsigned char>(n >> s));
    const std::size_t start = file.size();
    file.insert(file.end(), type, type + 4);
    file.insert(file.end(), data.begin(), data.end());
    const std::uint32_t crc = detail::crc32(file.data() + start, file.size() - start);
    for (int s = 24; s >= 0; s -= 8) file.push_back(static_cast<unsigned char>(crc >> s));
  };
  static const unsigned char colour_type[] = {0, 0, 4, 2, 6};
  std::vector<unsigned char> ihdr;
  for (std::uint32_t v : {width, height})
    for (int s = 24; s >= 0; s -= 8) ihdr.push_back(static_cast<unsigned char>(v >> s));
  ihdr.insert(ihdr.end(), {8, colour_type[channels], 0, 0, 0});
  chunk("IHDR", ihdr);
  chunk("IDAT", idat);
  chunk("IEND", {});
  detail::AtomicOutputFile out(path);
  out.write(file.data(), file.size());
  out.commit();
}

}  // namespace ENDOCAST_IO_ABI
}  // namespace endocast
