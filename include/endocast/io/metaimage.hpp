#pragma once
/// @file io/metaimage.hpp
/// @brief MetaImage (`.mha` / `.mhd`, ITK's MetaIO format) reader and writer.
///
/// Read: `ObjectType = Image`, `NDims = 3`, `DimSize`, `ElementType` MET_UCHAR, MET_SHORT,
/// MET_USHORT or MET_FLOAT, `ElementSpacing` (or `ElementSize`), `Offset` (or `Position`,
/// `Origin`), `TransformMatrix` (or `Rotation`, `Orientation`: the nine numbers list the world
/// direction of index axis 0, then 1, then 2, as ITK reads them), `AnatomicalOrientation`,
/// `ElementByteOrderMSB` / `BinaryDataByteOrderMSB`, `CompressedData` (zlib, needs
/// endocast::zlib), `HeaderSize` (including -1), `ElementNumberOfChannels = 1` and
/// `ElementType` MET_CHAR, MET_INT, MET_UINT and MET_DOUBLE converted on read (`StoredType`);
/// `ElementDataFile` as `LOCAL`, one file name, `LIST [subdim]` followed by names, or a pattern
/// `name%03d.raw min max step`. The field `ElementDataFile` must come last, as MetaIO demands.
/// Keys `EndocastRescaleSlope` and `EndocastRescaleIntercept` set the `Rescale`.
///
/// Frame: ITK's MetaImage world is LPS, so a file with a `TransformMatrix` or an
/// `AnatomicalOrientation` is read as LPS (`Geometry::space` "left-posterior-superior"); with only
/// `AnatomicalOrientation` (ITK's codes: the side each index axis comes from, "RAI" = identity)
/// the direction is built from it. A file with neither states no patient orientation. The writer
/// states `AnatomicalOrientation` from the direction.
///
/// Write: `.mha` with the data after the header (LOCAL), or `.mhd` with `<stem>.raw`
/// (or `<stem>.zraw` compressed) beside it. Files are written under temporary names and renamed
/// when complete. Every failure raises `endocast::Error` naming the file and the reason.

#include <cstring>
#include <map>
#include <string>

#include "volume_header.hpp"

namespace endocast {

/// What a MetaImage header says, before any voxel is read.
struct MetaImageHeader : VolumeHeader {
  std::map<std::string, std::string> fields;  ///< every `Key = Value` line, keys as written
};

namespace detail {

inline StoredType metaimage_type(const std::string& v, const std::string& file) {
  if (v == "MET_UCHAR") return StoredType::UInt8;
  if (v == "MET_SHORT") return StoredType::Int16;
  if (v == "MET_USHORT") return StoredType::UInt16;
  if (v == "MET_FLOAT") return StoredType::Float32;
  if (v == "MET_CHAR") return StoredType::Int8;
  if (v == "MET_INT") return StoredType::Int32;
  if (v == "MET_UINT") return StoredType::UInt32;
  if (v == "MET_DOUBLE") return StoredType::Float64;
  static const char* known[] = {"MET_LONG", "MET_ULONG", "MET_LONG_LONG", "MET_ULONG_LONG"};
  for (const char* k : known)
    if (v == k)
      throw Error(file, "ElementType " + v +
                            " is not supported (endocast reads MET_UCHAR, MET_CHAR, MET_SHORT, MET_USHORT, MET_INT, "
                            "MET_UINT, MET_FLOAT, MET_DOUBLE)");
  throw Error(file, "unknown ElementType '" + v + "'");
}

inline const char* metaimage_type_name(VoxelType t) {
  switch (t) {
    case VoxelType::UInt8: return "MET_UCHAR";
    case VoxelType::Int16: return "MET_SHORT";
    case VoxelType::UInt16: return "MET_USHORT";
    case VoxelType::Float32: return "MET_FLOAT";
  }
  return "?";
}

inline bool metaimage_bool(const std::string& v, const std::string& file, const char* key) {
  const auto l = lower(v);
  if (l == "true" || l == "1") return true;
  if (l == "false" || l == "0") return false;
  throw Error(file, std::string(key) + " = '" + v + "' is neither True nor False");
}

// ITK's orientation codes name, per index axis, the side it comes from: +x (towards the left)
// is R, +y (posterior) A, +z (superior) I; identity is "RAI".
inline glm::dmat3 metaimage_orientation(const std::string& code, const std::string& file) {
  std::string c;
  for (char ch : code)
    if (ch != ' ' && ch != '\t' && ch != '\r') c += static_cast<char>(ch >= 'a' && ch <= 'z' ? ch - 'a' + 'A' : ch);
  glm::dmat3 d(0.0);
  bool used[3] = {false, false, false};
  if (c.size() != 3) throw Error(file, "AnatomicalOrientation '" + code + "' is not three letters of R, L, A, P, I, S");
  for (int a = 0; a < 3; ++a) {
    const char letter = c[static_cast<std::size_t>(a)];
    const char* letters = "RLAPIS";
    const char* at = std::strchr(letters, letter);
    if (!letter || !at) throw Error(file, "AnatomicalOrientation '" + code + "' is not three letters of R, L, A, P, I, S");
    const auto k = static_cast<int>(at - letters);
    const int axis = k / 2;
    if (used[axis]) throw Error(file, "AnatomicalOrientation '" + code + "' names one anatomical axis twice");
    used[axis] = true;
    d[a][axis] = k % 2 == 0 ? 1.0 : -1.0;
  }
  return d;
}
inline std::string metaimage_orientation_code(const glm::dmat3& direction) {
  std::string code;
  for (int a = 0; a < 3; ++a) {
    int axis = 0;
    for (int b = 1; b < 3; ++b)
      if (std::abs(direction[a][b]) > std::abs(direction[a][axis])) axis = b;
    code += "RLAPIS"[2 * axis + (direction[a][axis] >= 0 ? 0 : 1)];
  }
  return code;
}

}  // namespace detail

inline namespace ENDOCAST_IO_ABI {

/// Parses the header of a `.mha` or `.mhd` file; reads no voxels.
inline MetaImageHeader read_metaimage_header(const std::filesystem::path& path, const ReadOptions& options = {}) {
  using namespace detail;
  const std::string name = path.string();
  const std::string text = read_header_prefix(path);
  MetaImageHeader h;
  std::map<std::string, std::string> f;  // keys in lower case
  std::size_t pos = 0;
  std::string line;
  std::vector<std::string> list_files;
  bool saw_data_file = false, in_list = false;
  while (next_line(text, pos, line)) {
    if (in_list) {
      if (!trim(line).empty()) list_files.emplace_back(trim(line));
      continue;
    }
    if (trim(line).empty()) continue;
    const auto eq = line.find('=');
    if (eq == std::string::npos)
      throw Error(name, "malformed header line '" + line.substr(0, 80) + "' (no '=')");
    const std::string key(trim(std::string_view(line).substr(0, eq)));
    const std::string value(trim(std::string_view(line).substr(eq + 1)));
    h.fields[key] = value;
    f[lower(key)] = value;
    if (lower(key) == "elementdatafile") {
      saw_data_file = true;
      const auto t = split_ws(value);
      if (!t.empty() && t[0] == "LIST") {
        in_list = true;
        continue;
      }
      break;  // the data, or the end of the header
    }
  }
  const std::size_t after_data_file = pos;
  if (!saw_data_file) {
    if (text.size() == max_header_bytes) throw Error(name, "no ElementDataFile in the first 1 MiB");
    throw Error(name, "required field 'ElementDataFile' is missing (not a MetaImage header?)");
  }
  auto need = [&](const char* k) -> const std::string& {
    const auto it = f.find(lower(k));
    if (it != f.end()) return it->second;
    // a field after ElementDataFile is not missing but misplaced: say so
    std::size_t at = after_data_file;
    std::string rest;
    while (!in_list && next_line(text, at, rest)) {
      const auto eq = rest.find('=');
      if (eq != std::string::npos && lower(std::string(trim(std::string_view(rest).substr(0, eq)))) == lower(k))
        throw Error(name, std::string("field '") + k +
                              "' comes after ElementDataFile, which must end the header (MetaIO reads no field after it)");
    }
    throw Error(name, std::string("required field '") + k + "' is missing");
  };
  auto get = [&](std::initializer_list<const char*> keys) -> const std::string* {
    for (const char* k : keys) {
      const auto it = f.find(lower(k));
      if (it != f.end()) return &it->second;
    }
    return nullptr;
  };

  if (const auto* o = get({"ObjectType"}); o && lower(*o) != "image")
    throw Error(name, "ObjectType is '" + *o + "', not Image");
  const auto ndims = parse_int(need("NDims"), name, "NDims");
  if (ndims != 3) throw Error(name, "NDims is " + std::to_string(ndims) + "; endocast reads 3D volumes");
  if (const auto* c = get({"ElementNumberOfChannels"}); c && parse_int(*c, name, "ElementNumberOfChannels") != 1)
    throw Error(name, "ElementNumberOfChannels is " + *c + "; endocast reads scalar volumes");
  if (const auto* b = get({"BinaryData"}); b && !metaimage_bool(*b, name, "BinaryData"))
    throw Error(name, "BinaryData = False (ASCII MetaImage) is not supported");

  const auto dims = split_ws(need("DimSize"));
  if (dims.size() != 3) throw Error(name, "DimSize needs 3 numbers");
  for (int a = 0; a < 3; ++a) {
    const auto s = parse_int(dims[static_cast<std::size_t>(a)], name, "DimSize");
    if (s <= 0)
      throw Error(name, "size " + std::to_string(s) + " of axis " + std::to_string(a) + " is not positive");
    h.geometry.size[a] = static_cast<std::uint64_t>(s);
  }
  h.stored = metaimage_type(need("ElementType"), name);
  h.type = memory_type(h.stored);
  if (const auto* s = get({"ElementSpacing", "ElementSize"})) {
    h.geometry.spacing = parse_spacings(*s, name, "ElementSpacing");
  }
  if (const auto* o = get({"Offset", "Position", "Origin"})) {
    const auto v = parse_doubles(*o, 3, name, "Offset");
    h.geometry.origin = {v[0], v[1], v[2]};
  }
  const auto* matrix = get({"TransformMatrix", "Rotation", "Orientation"});
  if (const auto* ao = get({"AnatomicalOrientation"}); ao && !matrix) h.geometry.direction = metaimage_orientation(*ao, name);
  if (matrix || get({"AnatomicalOrientation"})) h.geometry.space = lps_space;  // ITK's MetaImage world is LPS
  if (const auto* m = matrix) {
    const auto v = parse_doubles(*m, 9, name, "TransformMatrix");
    for (int a = 0; a < 3; ++a) {
      glm::dvec3 axis(v[static_cast<std::size_t>(3 * a)], v[static_cast<std::size_t>(3 * a + 1)],
                      v[static_cast<std::size_t>(3 * a + 2)]);
      const double len = glm::length(axis);
      if (!std::isfinite(len) || len <= 0)
        throw Error(name, "TransformMatrix axis " + std::to_string(a) + " is zero or not finite");
      h.geometry.direction[a] = axis / len;
    }
  }
  if (const auto* msb = get({"ElementByteOrderMSB", "BinaryDataByteOrderMSB"}))
    h.endian = metaimage_bool(*msb, name, "ElementByteOrderMSB") ? Endian::Big : Endian::Little;
  if (const auto* c = get({"CompressedData"}); c && metaimage_bool(*c, name, "CompressedData"))
    h.encoding = Encoding::Gzip;
  if (const auto* s = get({"EndocastRescaleSlope"})) h.rescale.slope = parse_double(*s, name, "EndocastRescaleSlope");
  if (const auto* s = get({"EndocastRescaleIntercept"}))
    h.rescale.intercept = parse_double(*s, name, "EndocastRescaleIntercept");
  validate_rescale(h.rescale, h.type, name);
  h.geometry.validate(name, h.type);

  std::int64_t header_size = 0;
  if (const auto* hs = get({"HeaderSize"})) header_size = parse_int(*hs, name, "HeaderSize");
  if (header_size < -1) throw Error(name, "HeaderSize " + std::to_string(header_size) + " is invalid");

  const std::string& value = need("ElementDataFile");
  if (value == "LOCAL") h.data.push_back({path, pos, 0, 0, false, true});
  else add_data_files(h, path, value, list_files, options, 0, header_size, {"ElementDataFile", "ElementDataFile = LIST", false});
  return h;
}

/// Reads a `.mha` or `.mhd` volume.
inline AnyVolume read_metaimage(const std::filesystem::path& path, const ReadOptions& options = {}) {
  const MetaImageHeader h = read_metaimage_header(path, options);
  return detail::read_header_voxels(h, path);
}

/// How `write_metaimage` stores the voxels: `compress` is zlib CompressedData (needs endocast::zlib).
using MetaImageWriteOptions = WriteOptions;

/// Writes a volume as MetaImage: `.mha` with LOCAL data, `.mhd` with `<stem>.raw` (or `.zraw`).
template <class T>
void write_metaimage(const std::filesystem::path& path, VolumeView<const T> volume,
                     const MetaImageWriteOptions& options = {}) {
  using namespace detail;
  const std::string name = path.string();
  check_writable(volume, name);
  const bool detached = has_extension(path, ".mhd");
  const auto& g = volume.geometry();
  std::vector<unsigned char> packed;
  if (options.compress)
    packed = deflate_voxels(volume.data(), volume.voxel_count(), options.endian, false, name);

  const auto vec = [](const glm::dvec3& v) {
    return format_double(v.x) + " " + format_double(v.y) + " " + format_double(v.z);
  };
  std::string header = "ObjectType = Image\nNDims = 3\nBinaryData = True\n";
  header += std::string("BinaryDataByteOrderMSB = ") + (options.endian == Endian::Big ? "True" : "False") + "\n";
  header += std::string("CompressedData = ") + (options.compress ? "True" : "False") + "\n";
  if (options.compress) header += "CompressedDataSize = " + std::to_string(packed.size()) + "\n";
  header += "TransformMatrix = " + vec(g.direction[0]) + " " + vec(g.direction[1]) + " " +
            vec(g.direction[2]) + "\n";
  header += "Offset = " + vec(g.origin) + "\n";
  if (g.has_patient_frame()) header += "AnatomicalOrientation = " + metaimage_orientation_code(g.direction) + "\n";
  else if (!g.space.empty() && lower(g.space) != "3d-right-handed" && lower(g.space) != "3d-left-handed")
    throw Error(name, "space '" + g.space + "' is not endocast's world frame (LPS); the readers convert to it");
  header += "ElementSpacing = " + vec(g.spacing) + "\n";
  header += "DimSize = " + std::to_string(g.size.x) + " " + std::to_string(g.size.y) + " " +
            std::to_string(g.size.z) + "\n";
  const Rescale& r = volume.rescale();
  if (!(r == Rescale{}))
    header += "EndocastRescaleSlope = " + format_double(r.slope) +
              "\nEndocastRescaleIntercept = " + format_double(r.intercept) + "\n";
  header += std::string("ElementType = ") + metaimage_type_name(volume.type()) + "\n";
  const std::filesystem::path data_path =
      detached ? path.parent_path() / (path.stem().string() + (options.compress ? ".zraw" : ".raw"))
               : path;
  header += "ElementDataFile = " + (detached ? data_path.filename().string() : std::string("LOCAL")) + "\n";

  auto write_data = [&](AtomicOutputFile& out) {
    if (options.compress) out.write(packed.data(), packed.size());
    else write_voxels(out, volume.data(), volume.voxel_count(), options.endian);
  };
  if (detached && !options.force)
    check_data_file_is_ours(path, data_path, [&] {
      for (const auto& d : read_metaimage_header(path, ReadOptions{true}).data)
        if (std::error_code ec; std::filesystem::equivalent(d.file, data_path, ec)) return true;
      return false;
    });
  write_header_and_data(path, header, detached ? &data_path : nullptr, write_data);
}

/// The same for an owning volume or a mutable view.
ENDOCAST_DETAIL_WRITE_ANY_VIEW(write_metaimage, MetaImageWriteOptions, {})

}  // namespace ENDOCAST_IO_ABI
}  // namespace endocast
