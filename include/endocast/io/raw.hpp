#pragma once
/// @file io/raw.hpp
/// @brief Headerless raw volumes: the caller states sizes, voxel type and byte order.
///
/// A raw file must hold exactly `header_bytes` + the voxel bytes: any other length means the
/// stated layout is wrong, and `read_raw` says so rather than guess.

#include <cstdint>
#include <filesystem>
#include <string>

#include "../detail/config.hpp"
#include "detail/file_io.hpp"
#include "detail/voxel_reader.hpp"
#include "../error.hpp"
#include "../volume.hpp"
#include "encoding.hpp"

namespace endocast {
inline namespace ENDOCAST_IO_ABI {

/// The layout of a raw file, which the file itself cannot tell.
struct RawLayout {
  Geometry geometry;                 ///< sizes (required), spacing, origin, direction
  VoxelType type = VoxelType::UInt16;
  Endian endian = Endian::Little;
  std::uint64_t header_bytes = 0;    ///< bytes skipped before the voxels
  Rescale rescale;
};

/// Reads a raw file with the given layout.
inline AnyVolume read_raw(const std::filesystem::path& path, const RawLayout& layout) {
  const std::string name = path.string();
  layout.geometry.validate(name, layout.type);
  const std::uint64_t need = detail::checked_add(
      layout.header_bytes,
      detail::checked_mul(layout.geometry.voxel_count(), voxel_bytes(layout.type), name, "byte count"),
      name, "byte count");
  const std::uint64_t have = detail::regular_file_size(path);
  if (have != need)
    throw Error(name, "file has " + std::to_string(have) + " bytes, but the stated layout needs " +
                          std::to_string(need));
  return detail::read_any_voxels(layout.type, layout.geometry, layout.rescale,
                                 {{path, 0, 0, static_cast<std::int64_t>(layout.header_bytes), false, true}},
                                 Encoding::Raw, layout.endian, name);
}

/// Writes the voxels alone, in `endian` order.
template <class T>
void write_raw(const std::filesystem::path& path, VolumeView<const T> volume,
               Endian endian = Endian::Little) {
  if (!volume.data()) throw Error(path.string(), "cannot write an empty volume");
  detail::AtomicOutputFile out(path);
  detail::write_voxels(out, volume.data(), volume.voxel_count(), endian);
  out.commit();
}

/// The same for an owning volume or a mutable view.
ENDOCAST_DETAIL_WRITE_ANY_VIEW(write_raw, Endian, Endian::Little)

}  // namespace ENDOCAST_IO_ABI
}  // namespace endocast
