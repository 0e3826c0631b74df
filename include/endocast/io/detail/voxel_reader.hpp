#pragma once
// Reads the voxels of a volume from one or more data files (NRRD and MetaImage share this):
// every file is checked before the volume is allocated, so a header that promises more data
// than the files hold is rejected without a large allocation.

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <memory>
#include <type_traits>
#include <string>
#include <vector>

#include "../../error.hpp"
#include "../encoding.hpp"
#include "../../volume.hpp"
#include "../../detail/checked.hpp"
#include "../../detail/config.hpp"
#include "file_io.hpp"
#include "header_text.hpp"
#include "../../detail/text.hpp"
#include "bzip2_codec.hpp"
#include "zlib_codec.hpp"

namespace endocast::detail {

/// Where one file's share of the voxels starts.
struct DataSource {
  std::filesystem::path file;
  std::uint64_t start = 0;      // byte offset where skipping begins (end of an attached header)
  std::uint64_t line_skip = 0;  // lines skipped after `start`
  std::int64_t byte_skip = 0;   // bytes skipped after the lines; -1: data ends the file (raw)
  // a detached data file, checked just before it is read (check_data_file: not the header
  // itself, and unless external data is allowed, inside the header's folder)
  bool detached = false;
  bool allow_external = true;
};

struct DataPlan {
  std::uint64_t offset = 0;     // first data byte
  std::uint64_t available = 0;  // bytes from offset to end of file
};

inline namespace ENDOCAST_IO_ABI {

inline std::uint64_t offset_after_lines(InputFile& in, std::uint64_t start, std::uint64_t lines) {
  in.seek(start);
  std::uint64_t pos = start;
  char buf[4096];
  while (lines > 0) {
    const std::size_t got = in.read_some(buf, sizeof buf);
    if (got == 0) throw Error(in.name(), "line skip runs past the end of the file");
    for (std::size_t i = 0; i < got && lines > 0; ++i) {
      ++pos;
      if (buf[i] == '\n') --lines;
    }
  }
  return pos;
}

inline DataPlan plan_source(InputFile& in, const DataSource& src, std::uint64_t need,
                            std::uint64_t values, Encoding enc) {
  std::uint64_t offset = src.line_skip ? offset_after_lines(in, src.start, src.line_skip) : src.start;
  if (src.byte_skip == -1) {
    if (enc != Encoding::Raw)
      throw Error(in.name(), "byte skip -1 works only with raw encoding");
    if (in.size() < offset + need)
      throw Error(in.name(), "file is truncated: it holds " + std::to_string(in.size() - offset) +
                                 " data bytes, the sizes need " + std::to_string(need));
    offset = in.size() - need;
  } else if (src.byte_skip < 0) {
    throw Error(in.name(), "byte skip " + std::to_string(src.byte_skip) + " is invalid");
  } else {
    offset = checked_add(offset, static_cast<std::uint64_t>(src.byte_skip), in.name(), "byte skip");
  }
  if (offset > in.size())
    throw Error(in.name(), "data starts at byte " + std::to_string(offset) +
                               ", beyond the end of the file (" + std::to_string(in.size()) + ")");
  const std::uint64_t available = in.size() - offset;
  switch (enc) {
    case Encoding::Raw:
      if (available < need)
        throw Error(in.name(), "file is truncated: it holds " + std::to_string(available) +
                                   " data bytes, the sizes need " + std::to_string(need));
      break;
    case Encoding::Gzip:
      if (!zlib_available) no_zlib(in.name());
      if (need > checked_mul(available, max_deflate_ratio, in.name(), "size bound") + 1024)
        throw Error(in.name(), "compressed data of " + std::to_string(available) +
                                   " bytes cannot hold the " + std::to_string(need) +
                                   " bytes the sizes need");
      break;
    case Encoding::Bzip2:
      // bzip2 compresses runs past any useful bound (200 MB of zeros: 178 bytes); the
      // decompression stops at the exact size instead
      if (!bzip2_available) no_bzip2(in.name());
      break;
    case Encoding::Ascii:
      // each value takes a digit and a separator
      if (values > available / 2 + 1)
        throw Error(in.name(), "ascii data of " + std::to_string(available) +
                                   " bytes cannot hold the " + std::to_string(values) +
                                   " values the sizes need");
      break;
  }
  return {offset, available};
}

template <class T>
void decode_ascii(InputFile& in, const DataPlan& plan, T* dst, std::uint64_t count) {
  std::string text(static_cast<std::size_t>(plan.available), '\0');
  in.seek(plan.offset);
  in.read(text.data(), plan.available);
  std::size_t i = 0;
  for (std::uint64_t n = 0; n < count; ++n) {
    while (i < text.size() && (std::isspace(static_cast<unsigned char>(text[i])) || text[i] == ','))
      ++i;
    std::size_t j = i;
    while (j < text.size() && !std::isspace(static_cast<unsigned char>(text[j])) && text[j] != ',')
      ++j;
    if (j == i)
      throw Error(in.name(), "ascii data is truncated: " + std::to_string(n) + " of " +
                                 std::to_string(count) + " values");
    const double v = parse_double(std::string_view(text).substr(i, j - i), in.name(), "data");
    if constexpr (std::is_floating_point_v<T>) {
      dst[n] = static_cast<T>(v);
    } else {
      if (!(v >= double(std::numeric_limits<T>::lowest()) && v <= double(std::numeric_limits<T>::max())) ||
          v != std::floor(v))
        throw Error(in.name(), "ascii value " + std::string(text.substr(i, j - i)) +
                                   " does not fit the voxel type");
      dst[n] = static_cast<T>(v);
    }
    i = j;
  }
}

/// Reads `total` elements of type S from `sources` (each holding an equal share, in order) into
/// `dst`, decoding `enc` and swapping bytes when `endian` differs from the machine's. Every file
/// is planned (sizes checked) before `allocate` is called for the destination.
template <class S, class Allocate>
void read_elements(std::uint64_t total, const std::vector<DataSource>& sources, Encoding enc, Endian endian,
                   const std::string& header, Allocate&& allocate) {
  if (sources.empty()) throw Error(header, "no data file");
  if (total % sources.size() != 0)
    throw Error(header, std::to_string(total) + " voxels do not divide evenly into " +
                            std::to_string(sources.size()) + " data files");
  const std::uint64_t per_file = total / sources.size();
  const std::uint64_t per_file_bytes = checked_mul(per_file, sizeof(S), header, "data size");

  std::vector<DataPlan> plans;
  plans.reserve(sources.size());
  for (const auto& src : sources) {
    if (src.detached) check_data_file(header, src.file, src.allow_external);
    InputFile in(src.file);
    plans.push_back(plan_source(in, src, per_file_bytes, per_file, enc));
  }

  S* const out = allocate();
  std::uint64_t moved = 0;  // what the progress counts: bytes read, and bytes decompressed
  for (const auto& plan : plans)
    moved += enc == Encoding::Raw ? per_file_bytes : plan.available + (enc == Encoding::Ascii ? 0 : per_file_bytes);
  begin_read_progress(moved);
  for (std::size_t f = 0; f < sources.size(); ++f) {
    InputFile in(sources[f].file);
    S* dst = out + f * per_file;
    switch (enc) {
      case Encoding::Raw:
        in.seek(plans[f].offset);
        in.read(dst, per_file_bytes);
        break;
      case Encoding::Gzip:
      case Encoding::Bzip2: {
        std::vector<unsigned char> packed(static_cast<std::size_t>(plans[f].available));
        in.seek(plans[f].offset);
        in.read(packed.data(), packed.size());
        if (enc == Encoding::Gzip)
          inflate_exact(packed.data(), packed.size(), reinterpret_cast<unsigned char*>(dst), per_file_bytes, in.name());
        else
          bunzip2_exact(packed.data(), packed.size(), reinterpret_cast<unsigned char*>(dst), per_file_bytes, in.name());
        break;
      }
      case Encoding::Ascii:
        decode_ascii(in, plans[f], dst, per_file);
        break;
    }
  }
  if (enc != Encoding::Ascii && sizeof(S) > 1 && endian != native_endian()) swap_bytes(out, total, sizeof(S));
  end_read_progress();
}

/// Reads a volume of `geometry` from `sources` (each holding an equal share of the voxels, in
/// order), decoding `enc` and swapping bytes when `endian` differs from the machine's.
template <class T>
Volume<T> read_voxels(const Geometry& geometry, const Rescale& rescale,
                      const std::vector<DataSource>& sources, Encoding enc, Endian endian,
                      const std::string& header) {
  geometry.validate(header, voxel_type_of<T>());
  Volume<T> volume;
  read_elements<T>(geometry.voxel_count(), sources, enc, endian, header, [&] {
    volume = Volume<T>(geometry, rescale);
    return volume.data();
  });
  return volume;
}

/// A volume of memory type T from `total` values of stored type S (native byte order).
template <class S, class T>
Volume<T> converted_volume(const Geometry& geometry, const Rescale& rescale, const S* stored, const std::string& header) {
  Volume<T> volume(geometry, rescale);
  T* dst = volume.data();
  for (std::uint64_t i = 0; i < volume.voxel_count(); ++i) {
    if constexpr (std::is_same_v<S, double>) {
      const double v = stored[i];
      if (std::isfinite(v) && std::abs(v) > double(std::numeric_limits<float>::max()))
        throw Error(header, "voxel " + std::to_string(i) + " holds the value " + format_double(v) +
                                ", beyond the range of float (endocast holds double volumes as float)");
    }
    dst[i] = static_cast<T>(stored[i]);
  }
  return volume;
}

/// The volume held by `bytes` (stored type `type`, byte order `endian`, already in memory:
/// swapped in place when it differs from the machine's).
inline AnyVolume volume_from_bytes(StoredType type, const Geometry& geometry, const Rescale& rescale,
                                   unsigned char* bytes, Endian endian, const std::string& header) {
  geometry.validate(header, memory_type(type));
  const std::uint64_t n = geometry.voxel_count();
  if (stored_bytes(type) > 1 && endian != native_endian()) swap_bytes(bytes, n, stored_bytes(type));
  auto as = [&](auto tag_s, auto tag_t) -> AnyVolume {
    using S = decltype(tag_s);
    using T = decltype(tag_t);
    std::vector<S> values(static_cast<std::size_t>(n));
    std::memcpy(values.data(), bytes, static_cast<std::size_t>(n * sizeof(S)));
    return converted_volume<S, T>(geometry, rescale, values.data(), header);
  };
  switch (type) {
    case StoredType::UInt8: return as(std::uint8_t{}, std::uint8_t{});
    case StoredType::Int16: return as(std::int16_t{}, std::int16_t{});
    case StoredType::UInt16: return as(std::uint16_t{}, std::uint16_t{});
    case StoredType::Float32: return as(float{}, float{});
    case StoredType::Int8: return as(std::int8_t{}, std::int16_t{});
    case StoredType::Int32: return as(std::int32_t{}, float{});
    case StoredType::UInt32: return as(std::uint32_t{}, float{});
    case StoredType::Float64: return as(double{}, float{});
  }
  throw Error(header, "unknown voxel type");
}

/// Reads elements of a converted stored type S (int8, int32, uint32, double) and converts them
/// into the memory type T (see `StoredType`).
template <class S, class T>
Volume<T> read_converted(const Geometry& geometry, const Rescale& rescale, const std::vector<DataSource>& sources,
                         Encoding enc, Endian endian, const std::string& header) {
  geometry.validate(header, voxel_type_of<T>());
  const std::uint64_t total = geometry.voxel_count();
  if (checked_mul(total, sizeof(S), header, "data size") > max_volume_bytes)
    throw Error(header, "volume of " + std::to_string(total * sizeof(S)) + " stored bytes is absurd");
  std::unique_ptr<S[]> stored;
  read_elements<S>(total, sources, enc, endian, header, [&] {
    stored.reset(new S[static_cast<std::size_t>(total)]);
    return stored.get();
  });
  return converted_volume<S, T>(geometry, rescale, stored.get(), header);
}

/// Dispatches `read_voxels` (or `read_converted`) on a runtime stored type.
inline AnyVolume read_any_voxels(StoredType type, const Geometry& geometry, const Rescale& rescale,
                                 const std::vector<DataSource>& sources, Encoding enc,
                                 Endian endian, const std::string& header) {
  switch (type) {
    case StoredType::UInt8: return read_voxels<std::uint8_t>(geometry, rescale, sources, enc, endian, header);
    case StoredType::Int16: return read_voxels<std::int16_t>(geometry, rescale, sources, enc, endian, header);
    case StoredType::UInt16: return read_voxels<std::uint16_t>(geometry, rescale, sources, enc, endian, header);
    case StoredType::Float32: return read_voxels<float>(geometry, rescale, sources, enc, endian, header);
    case StoredType::Int8: return read_converted<std::int8_t, std::int16_t>(geometry, rescale, sources, enc, endian, header);
    case StoredType::Int32: return read_converted<std::int32_t, float>(geometry, rescale, sources, enc, endian, header);
    case StoredType::UInt32: return read_converted<std::uint32_t, float>(geometry, rescale, sources, enc, endian, header);
    case StoredType::Float64: return read_converted<double, float>(geometry, rescale, sources, enc, endian, header);
  }
  throw Error(header, "unknown voxel type");
}
inline AnyVolume read_any_voxels(VoxelType type, const Geometry& geometry, const Rescale& rescale,
                                 const std::vector<DataSource>& sources, Encoding enc, Endian endian,
                                 const std::string& header) {
  return read_any_voxels(stored_type_of(type), geometry, rescale, sources, enc, endian, header);
}

/// Writes voxels (swapped to `endian`, optionally deflated) to an open output file. Swapping
/// goes through a bounded scratch buffer, never a copy of the whole volume.
template <class T>
void write_voxels(AtomicOutputFile& out, const T* data, std::uint64_t count, Endian endian) {
  if (sizeof(T) == 1 || endian == native_endian()) {
    out.write(data, count * sizeof(T));
    return;
  }
  constexpr std::uint64_t block = 1u << 20;
  std::vector<T> scratch(static_cast<std::size_t>(std::min(block, count)));
  for (std::uint64_t i = 0; i < count; i += block) {
    const std::uint64_t n = std::min(block, count - i);
    std::copy(data + i, data + i + n, scratch.begin());
    swap_bytes(scratch.data(), n, sizeof(T));
    out.write(scratch.data(), n * sizeof(T));
  }
}

/// Bytes of a deflated stream of the voxels in `endian` order. Swapping needs one copy here,
/// since zlib consumes the whole stream.
template <class T>
std::vector<unsigned char> deflate_voxels(const T* data, std::uint64_t count, Endian endian,
                                          bool gzip_wrapper, const std::string& file) {
  if (sizeof(T) == 1 || endian == native_endian())
    return deflate_buffer(data, count * sizeof(T), gzip_wrapper, file);
  std::vector<T> swapped(data, data + count);
  swap_bytes(swapped.data(), count, sizeof(T));
  return deflate_buffer(swapped.data(), count * sizeof(T), gzip_wrapper, file);
}

/// The voxels a header (`h.stored`, `h.geometry`, `h.rescale`, `h.data`, `h.encoding`,
/// `h.endian`) names, read; a fault in a data file names the header the user opened as well.
template <class Header>
AnyVolume read_header_voxels(const Header& h, const std::filesystem::path& path) {
  try {
    return read_any_voxels(h.stored, h.geometry, h.rescale, h.data, h.encoding, h.endian, path.string());
  } catch (const Error& e) {
    if (e.file().empty() || e.file() == path.string()) throw;
    throw Error(path.string(), "data file " + e.file() + ": " + e.reason());
  }
}

/// Writes `header` and the voxels (`write_data(out)` writes them into an AtomicOutputFile):
/// attached, into one file; detached (`data_path` not null), the data file first, then the
/// header, each replaced atomically, and a failed header commit removes the new data file.
template <class WriteData>
void write_header_and_data(const std::filesystem::path& path, const std::string& header, const std::filesystem::path* data_path,
                           WriteData&& write_data) {
  AtomicOutputFile head(path);
  head.write(header);
  if (!data_path) {
    write_data(head);
    head.commit();
    return;
  }
  AtomicOutputFile data(*data_path);
  write_data(data);
  head.close();
  data.commit();
  try {
    head.commit();
  } catch (...) {
    std::error_code ec;
    std::filesystem::remove(*data_path, ec);
    throw;
  }
}

}  // namespace ENDOCAST_IO_ABI
}  // namespace endocast::detail
