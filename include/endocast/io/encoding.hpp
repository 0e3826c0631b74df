#pragma once
/// @file io/encoding.hpp
/// @brief Byte order and encodings of stored voxel data.

#include <cstdint>
#include <cstring>

namespace endocast {

/// Byte order of stored voxels.
enum class Endian : std::uint8_t { Little, Big };

/// Byte order of this machine.
inline Endian native_endian() noexcept {
  const std::uint16_t probe = 1;
  unsigned char first = 0;
  std::memcpy(&first, &probe, 1);
  return first == 1 ? Endian::Little : Endian::Big;
}

/// How voxel bytes are stored in a file. `Gzip` covers NRRD's gzip and MetaImage's zlib
/// `CompressedData`; it needs the endocast::zlib target. `Ascii` and `Bzip2` (NRRD's bzip2,
/// needs the endocast::bzip2 target) are read (NRRD only), never written.
enum class Encoding : std::uint8_t { Raw, Gzip, Ascii, Bzip2 };

}  // namespace endocast
