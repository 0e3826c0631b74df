#pragma once
/// @file io/volume_header.hpp
/// @brief What a NRRD or MetaImage header says before any voxel is read: the fields the two
/// formats share, and the parts of parsing them that are the same in both.
///
/// Frame: `geometry` is in endocast's world frame (LPS, mm) once a reader has filled it.
/// Every failure raises `endocast::Error` naming the file and the reason.

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "../detail/config.hpp"
#include "detail/header_text.hpp"
#include "read_options.hpp"
#include "../detail/text.hpp"
#include "detail/voxel_reader.hpp"
#include "../error.hpp"
#include "../patient_frame.hpp"
#include "../volume.hpp"
#include "encoding.hpp"

namespace endocast {

/// The fields of a volume file header that NRRD (`NrrdHeader`) and MetaImage
/// (`MetaImageHeader`) share.
struct VolumeHeader {
  VoxelType type = VoxelType::UInt8;     ///< the type the voxels are held in after reading
  StoredType stored = StoredType::UInt8; ///< the file's type (converted on read if it differs; voxel_type.hpp)
  Encoding encoding = Encoding::Raw;
  Endian endian = Endian::Little;
  Geometry geometry;
  Rescale rescale;
  std::vector<detail::DataSource> data;  ///< data files in order, with skips
};

/// How `write_volume` (and `write_metaimage`) store the voxels.
struct WriteOptions {
  bool compress = false;  ///< gzip (NRRD) or zlib (MetaImage); needs endocast::zlib
  Endian endian = Endian::Little;
  bool force = false;     ///< detached: replace a data file that the header being replaced does not name
};

namespace detail {

/// Three spacings (mm) from a header value; a NaN spacing is an error naming its axis.
inline glm::dvec3 parse_spacings(const std::string& value, const std::string& file, const char* key) {
  const auto sp = parse_doubles(value, 3, file, key);
  glm::dvec3 spacing{};
  for (int a = 0; a < 3; ++a) {
    if (std::isnan(sp[static_cast<std::size_t>(a)]))
      throw Error(file, "spacing of axis " + std::to_string(a) + " is NaN");
    spacing[a] = sp[static_cast<std::size_t>(a)];
  }
  return spacing;
}

/// How a format spells its data file field, for reading it and for the messages.
struct DataFileField {
  const char* key;            ///< the field's name in messages ("data file", "ElementDataFile")
  const char* list_phrase;    ///< the LIST form as messages quote it
  bool pattern_needs_step;    ///< the pattern form `name min max step` needs its step
};

/// Fills `h.data` from a data file field's `value`: `LIST` (the names in `list_files`), a
/// printf pattern `name min max [step]`, or one file name, each resolved beside the header at
/// `path` (ReadOptions::allow_external_data decides whether it may leave the header's folder).
/// A list longer than the volume's rows (no file holds less than a row) is refused.
inline void add_data_files(VolumeHeader& h, const std::filesystem::path& path, const std::string& value,
                           const std::vector<std::string>& list_files, const ReadOptions& options,
                           std::uint64_t line_skip, std::int64_t byte_skip, const DataFileField& field) {
  const std::string name = path.string();
  const auto tokens = split_ws(value);
  auto add = [&](const std::string& file) {
    const std::filesystem::path data = resolve_beside(path, file, options.allow_external_data, name);
    h.data.push_back({data, 0, line_skip, byte_skip, true, options.allow_external_data});
  };
  const std::uint64_t rows = h.geometry.size.y * h.geometry.size.z;
  if (!tokens.empty() && tokens[0] == "LIST") {
    if (list_files.empty()) throw Error(name, std::string(field.list_phrase) + " names no files");
    if (list_files.size() > rows)
      throw Error(name, std::string(field.list_phrase) + " names " + std::to_string(list_files.size()) +
                            " files, more than the " + std::to_string(rows) + " rows of voxels could fill");
    for (const auto& file : list_files) add(file);
  } else if (tokens.size() >= (field.pattern_needs_step ? 4u : 3u) && value.find('%') != std::string::npos) {
    const auto lo = parse_int(tokens[1], name, field.key);
    const auto hi = parse_int(tokens[2], name, field.key);
    const auto step = tokens.size() > 3 ? parse_int(tokens[3], name, field.key) : 1;
    for (const std::string& file : pattern_file_names(tokens[0], lo, hi, step, rows, name, field.key)) add(file);
  } else {
    add(value);
  }
}

}  // namespace detail
}  // namespace endocast
