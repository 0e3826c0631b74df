#pragma once
/// @file io/volume_file.hpp
/// @brief `read_volume` / `write_volume`: pick NRRD, MetaImage or NIfTI by the file extension.

#include <filesystem>
#include <string>
#include <variant>

#include "../detail/config.hpp"
#include "detail/file_io.hpp"
#include "detail/header_text.hpp"
#include "metaimage.hpp"
#include "nifti.hpp"
#include "nrrd.hpp"
#include "raw.hpp"

namespace endocast {
inline namespace ENDOCAST_IO_ABI {

/// Reads `.nrrd`, `.nhdr`, `.mha`, `.mhd`, `.nii` or `.nii.gz` (by extension); throws `Error`
/// for others.
inline AnyVolume read_volume(const std::filesystem::path& path, const ReadOptions& options = {}) {
  if (detail::has_suffix(path, ".nii") || detail::has_suffix(path, ".nii.gz")) return read_nifti(path, options);
  if (detail::has_extension(path, ".nrrd") || detail::has_extension(path, ".nhdr"))
    return read_nrrd(path, options);
  if (detail::has_extension(path, ".mha") || detail::has_extension(path, ".mhd"))
    return read_metaimage(path, options);
  throw Error(path.string(), "unknown volume format: expected .nrrd, .nhdr, .mha, .mhd, .nii or .nii.gz "
                             "(raw files need an explicit layout, DICOM a folder)");
}

/// Reads a volume like `read_volume` and returns it as voxel type T (`volume_as`): whatever the
/// file holds, converted exactly, or an `Error` naming the file and the first voxel T cannot hold.
template <class T>
Volume<T> read_volume_as(const std::filesystem::path& path, const ReadOptions& options = {}) {
  return volume_as<T>(read_volume(path, options), path.string());
}

/// Writes `.nrrd`, `.nhdr`, `.mha`, `.mhd`, `.nii` or `.nii.gz` (by extension). NIfTI is
/// compressed by its name: `.nii.gz` always, `.nii` never (`compress` with a `.nii` is an `Error`).
template <class T>
void write_volume(const std::filesystem::path& path, VolumeView<const T> volume,
                  const WriteOptions& options = {}) {
  if (detail::has_extension(path, ".nrrd") || detail::has_extension(path, ".nhdr"))
    return write_nrrd(path, volume,
                      {options.compress ? Encoding::Gzip : Encoding::Raw, options.endian, options.force});
  if (detail::has_extension(path, ".mha") || detail::has_extension(path, ".mhd"))
    return write_metaimage(path, volume, options);
  if (detail::has_suffix(path, ".nii") || detail::has_suffix(path, ".nii.gz")) {
    if (options.endian != Endian::Little) throw Error(path.string(), "endocast writes NIfTI little-endian only");
    if (options.compress && detail::has_suffix(path, ".nii"))
      throw Error(path.string(), "a compressed NIfTI file is named .nii.gz: give that name");
    return write_nifti(path, volume, detail::has_suffix(path, ".nii.gz"));
  }
  throw Error(path.string(), "unknown volume format: expected .nrrd, .nhdr, .mha, .mhd, .nii or .nii.gz");
}

/// Writes any volume.
inline void write_volume(const std::filesystem::path& path, const AnyVolume& volume,
                         const WriteOptions& options = {}) {
  std::visit([&](const auto& v) { write_volume(path, v.view(), options); }, volume);
}

/// The same for an owning volume or a mutable view.
ENDOCAST_DETAIL_WRITE_ANY_VIEW(write_volume, WriteOptions, {})

}  // namespace ENDOCAST_IO_ABI
}  // namespace endocast
