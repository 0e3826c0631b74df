#pragma once
/// @file io/nrrd.hpp
/// @brief NRRD reader and writer (teem's format, as 3D Slicer, ITK and VTK write it).
///
/// Read: versions NRRD0001-0005, attached (`.nrrd`) and detached (`.nhdr`) headers, encodings
/// raw, gzip (needs endocast::zlib) and ascii, both endiannesses, `sizes`, `spacings`,
/// `space`, `space directions`, `space origin`, `byte skip` (including -1), `line skip`, and
/// `data file` as one name, as `LIST` (names on the following lines) or as a pattern
/// `name.%d min max step [subdim]`, encodings raw, gzip, bzip2 (needs endocast::bzip2) and ascii.
/// Voxel types uint8, int16, uint16 and float in 3 dimensions, and int8, int32, uint32 and double
/// converted on read (int8 to int16 exactly, the others to float; see `StoredType`).
/// Frames: `space` RAS, LAS, LPS and scanner-xyz are converted into the world frame (LPS; see
/// patient_frame.hpp); 3D-right-handed, 3D-left-handed or no space keep their coordinates with
/// no patient orientation. The key/value `PatientPosition:=` (supine, prone, ..., or DICOM's
/// HFS, ...) sets `Geometry::patient_position`; the writer states both.
/// Other fields (kinds, units, centers, ...) are accepted and ignored; the key/value pairs
/// `endocast_rescale_slope:=` and `endocast_rescale_intercept:=` set the `Rescale`.
///
/// Write: NRRD0004, raw or gzip, little or big endian, attached or (for `.nhdr`) detached
/// beside the header as `<stem>.raw` or `<stem>.raw.gz`. Files are written under temporary
/// names and renamed when complete.
///
/// Every failure raises `endocast::Error` naming the file and the reason.

#include <map>
#include <string>

#include "volume_header.hpp"

namespace endocast {

/// What a NRRD header says, before any voxel is read.
struct NrrdHeader : VolumeHeader {
  std::map<std::string, std::string> key_values;  ///< `key:=value` lines
};

namespace detail {

inline StoredType nrrd_type(const std::string& value, const std::string& file) {
  const std::string t = lower(trim(value));
  auto is = [&](std::initializer_list<const char*> names) {
    for (const char* n : names)
      if (t == n) return true;
    return false;
  };
  if (is({"uchar", "unsigned char", "uint8", "uint8_t"})) return StoredType::UInt8;
  if (is({"short", "short int", "signed short", "signed short int", "int16", "int16_t"})) return StoredType::Int16;
  if (is({"ushort", "unsigned short", "unsigned short int", "uint16", "uint16_t"})) return StoredType::UInt16;
  if (t == "float") return StoredType::Float32;
  if (is({"signed char", "int8", "int8_t"})) return StoredType::Int8;
  if (is({"int", "signed int", "int32", "int32_t"})) return StoredType::Int32;
  if (is({"uint", "unsigned int", "uint32", "uint32_t"})) return StoredType::UInt32;
  if (t == "double") return StoredType::Float64;
  if (is({"longlong", "long long", "long long int", "signed long long", "signed long long int", "int64", "int64_t",
          "ulonglong", "unsigned long long", "unsigned long long int", "uint64", "uint64_t", "block"}))
    throw Error(file, "voxel type '" + t +
                          "' is not supported (endocast reads uint8, int8, int16, uint16, int32, uint32, float and double)");
  throw Error(file, "unknown voxel type '" + std::string(trim(value)) + "'");
}


inline Encoding nrrd_encoding(const std::string& value, const std::string& file) {
  const std::string e = lower(trim(value));
  if (e == "raw") return Encoding::Raw;
  if (e == "gzip" || e == "gz") return Encoding::Gzip;
  if (e == "ascii" || e == "text" || e == "txt") return Encoding::Ascii;
  if (e == "bzip2" || e == "bz2") return Encoding::Bzip2;
  if (e == "hex" || e == "zrl")
    throw Error(file, "encoding '" + e + "' is not supported (endocast reads raw, gzip, bzip2, ascii)");
  throw Error(file, "unknown encoding '" + std::string(trim(value)) + "'");
}

/// Parses "(a,b,c)" vectors; "none" is rejected since every axis of a CT volume is spatial.
inline std::vector<glm::dvec3> nrrd_vectors(const std::string& value, std::size_t n,
                                            const std::string& file, const char* field) {
  std::vector<glm::dvec3> out;
  std::size_t pos = 0;
  while (true) {
    const auto open = value.find_first_not_of(" \t", pos);
    if (open == std::string::npos) break;
    if (value.compare(open, 4, "none") == 0)
      throw Error(file, std::string("field '") + field + "' has 'none': a non-spatial axis");
    if (value[open] != '(')
      throw Error(file, std::string("field '") + field + "' is malformed: expected '('");
    const auto close = value.find(')', open);
    if (close == std::string::npos)
      throw Error(file, std::string("field '") + field + "' is malformed: missing ')'");
    std::string inner = value.substr(open + 1, close - open - 1);
    for (char& c : inner)
      if (c == ',') c = ' ';
    const auto v = parse_doubles(inner, 3, file, field);
    out.emplace_back(v[0], v[1], v[2]);
    pos = close + 1;
  }
  if (out.size() != n)
    throw Error(file, std::string("field '") + field + "' needs " + std::to_string(n) +
                          " vectors, has " + std::to_string(out.size()));
  return out;
}

/// Puts a geometry whose `space` is a NRRD space name into the world frame (LPS): RAS negates
/// x and y, LAS negates y, LPS and scanner-xyz (DICOM's patient-based frame, which is LPS) stay;
/// `space` then reads "left-posterior-superior". 3D-right-handed, 3D-left-handed and no space
/// have no patient orientation: coordinates are kept and `space` says so.
inline void to_world_frame(Geometry& g, const std::string& file) {
  const std::string s = lower(g.space);
  glm::dvec3 flip(1.0);
  if (s == "right-anterior-superior" || s == "ras") flip = {-1.0, -1.0, 1.0};
  else if (s == "left-anterior-superior" || s == "las") flip = {1.0, -1.0, 1.0};
  else if (!(s == "left-posterior-superior" || s == "lps" || s == "scanner-xyz")) return;
  for (int a = 0; a < 3; ++a) g.direction[a] = g.direction[a] * flip + 0.0;  // + 0.0: no negative zeros
  g.origin = g.origin * flip + 0.0;
  g.space = lps_space;
  (void)file;
}

inline bool is_nrrd_space_name(const std::string& s) {
  static const char* names[] = {"right-anterior-superior", "ras", "left-anterior-superior", "las",
                                "left-posterior-superior", "lps", "scanner-xyz",
                                "3d-right-handed", "3d-left-handed"};
  const std::string l = lower(s);
  for (const char* n : names)
    if (l == n) return true;
  return false;
}

}  // namespace detail

inline namespace ENDOCAST_IO_ABI {

/// Parses the header of a `.nrrd` or `.nhdr` file; reads no voxels.
inline NrrdHeader read_nrrd_header(const std::filesystem::path& path, const ReadOptions& options = {}) {
  const std::string name = path.string();
  using namespace detail;
  const std::string text = read_header_prefix(path);
  std::size_t pos = 0;
  std::string line;
  if (!next_line(text, pos, line) || line.size() != 8 || line.compare(0, 7, "NRRD000") != 0 ||
      line[7] < '1' || line[7] > '5')
    throw Error(name, "not a NRRD file (no NRRD0001-NRRD0005 magic line)");

  NrrdHeader h;
  std::map<std::string, std::string> fields;
  std::vector<std::string> list_files;
  bool blank_line = false;
  bool in_list = false;
  while (next_line(text, pos, line)) {
    if (line.empty()) {
      blank_line = true;
      break;
    }
    if (in_list) {
      list_files.emplace_back(trim(line));
      continue;
    }
    if (line[0] == '#') continue;
    const auto kv = line.find(":=");
    const auto colon = line.find(": ");
    if (kv != std::string::npos && (colon == std::string::npos || kv < colon)) {
      h.key_values[line.substr(0, kv)] = line.substr(kv + 2);
      continue;
    }
    if (colon == std::string::npos)
      throw Error(name, "malformed header line '" + line.substr(0, 80) + "'");
    std::string field = lower(trim(std::string_view(line).substr(0, colon)));
    std::string value(trim(std::string_view(line).substr(colon + 2)));
    if (fields.count(field)) throw Error(name, "field '" + field + "' appears twice");
    if (field == "data file" || field == "datafile") {
      const auto tokens = split_ws(value);
      if (!tokens.empty() && tokens[0] == "LIST") in_list = true;
    }
    fields[field] = value;
  }
  if (pos >= max_header_bytes && !blank_line && text.size() == max_header_bytes)
    throw Error(name, "header is longer than 1 MiB: not a NRRD header");

  auto need = [&](const char* f) -> const std::string& {
    const auto it = fields.find(f);
    if (it == fields.end()) throw Error(name, std::string("required field '") + f + "' is missing");
    return it->second;
  };
  auto has = [&](const char* f) { return fields.count(f) != 0; };

  h.stored = nrrd_type(need("type"), name);
  h.type = memory_type(h.stored);
  const auto dimension = parse_int(need("dimension"), name, "dimension");
  if (dimension != 3)
    throw Error(name, "dimension is " + std::to_string(dimension) + "; endocast reads 3D volumes");
  const auto size_tokens = split_ws(need("sizes"));
  if (size_tokens.size() != 3) throw Error(name, "field 'sizes' needs 3 numbers");
  for (int a = 0; a < 3; ++a) {
    const auto s = parse_int(size_tokens[static_cast<std::size_t>(a)], name, "sizes");
    if (s <= 0)
      throw Error(name, "size " + std::to_string(s) + " of axis " + std::to_string(a) +
                            " is not positive");
    h.geometry.size[a] = static_cast<std::uint64_t>(s);
  }
  h.encoding = nrrd_encoding(need("encoding"), name);
  if (has("endian")) {
    const auto e = lower(fields["endian"]);
    if (e == "little") h.endian = Endian::Little;
    else if (e == "big") h.endian = Endian::Big;
    else throw Error(name, "endian '" + e + "' is neither little nor big");
  } else if (stored_bytes(h.stored) > 1 && h.encoding != Encoding::Ascii) {
    throw Error(name, "required field 'endian' is missing");
  }

  if (has("space")) {
    if (!is_nrrd_space_name(fields["space"]))
      throw Error(name, "unknown space '" + fields["space"] +
                            "' (NRRD's: right-anterior-superior, left-anterior-superior, left-posterior-superior, "
                            "scanner-xyz, 3D-right-handed, 3D-left-handed, or their abbreviations)");
    h.geometry.space = fields["space"];
  }
  if (has("kinds")) {
    // three spatial axes: a colour, vector or list axis would be read as space
    const auto kinds = split_ws(fields["kinds"]);
    for (std::size_t a = 0; a < kinds.size(); ++a) {
      const std::string k = lower(std::string(kinds[a]));
      if (k != "domain" && k != "space" && k != "none" && k != "???")
        throw Error(name, "kinds: axis " + std::to_string(a) + " is '" + std::string(kinds[a]) +
                              "', not a spatial axis (endocast reads scalar volumes of three domain axes)");
    }
  }
  if (has("space directions")) {
    const auto dirs = nrrd_vectors(fields["space directions"], 3, name, "space directions");
    for (int a = 0; a < 3; ++a) {
      const double len = glm::length(dirs[static_cast<std::size_t>(a)]);
      if (!std::isfinite(len) || len <= 0)
        throw Error(name, "space direction of axis " + std::to_string(a) +
                              " is zero or not finite");
      h.geometry.spacing[a] = len;
      h.geometry.direction[a] = dirs[static_cast<std::size_t>(a)] / len;
    }
  } else if (has("spacings")) {
    h.geometry.spacing = parse_spacings(fields["spacings"], name, "spacings");
  }
  if (has("space origin")) {
    const auto o = nrrd_vectors(fields["space origin"], 1, name, "space origin");
    h.geometry.origin = o[0];
  }
  to_world_frame(h.geometry, name);
  if (h.key_values.count("PatientPosition"))
    h.geometry.patient_position = patient_position_or_throw(h.key_values["PatientPosition"], name);
  if (h.key_values.count("endocast_rescale_slope"))
    h.rescale.slope = parse_double(h.key_values["endocast_rescale_slope"], name, "endocast_rescale_slope");
  if (h.key_values.count("endocast_rescale_intercept"))
    h.rescale.intercept =
        parse_double(h.key_values["endocast_rescale_intercept"], name, "endocast_rescale_intercept");
  validate_rescale(h.rescale, h.type, name);
  h.geometry.validate(name, h.type);

  const std::uint64_t line_skip =
      has("line skip") ? static_cast<std::uint64_t>(std::max<std::int64_t>(
                             0, parse_int(fields["line skip"], name, "line skip")))
                       : 0;
  if (has("line skip") && parse_int(fields["line skip"], name, "line skip") < 0)
    throw Error(name, "line skip is negative");
  const std::int64_t byte_skip = has("byte skip") ? parse_int(fields["byte skip"], name, "byte skip") : 0;

  const std::string data_key = has("data file") ? "data file" : (has("datafile") ? "datafile" : "");
  if (data_key.empty()) {
    if (!blank_line)
      throw Error(name, "no 'data file' field and no blank line before attached data");
    h.data.push_back({path, pos, line_skip, byte_skip, false, true});
    return h;
  }
  add_data_files(h, path, fields[data_key], list_files, options, line_skip, byte_skip, {"data file", "'data file: LIST'", true});
  return h;
}

/// Reads a `.nrrd` or `.nhdr` volume.
inline AnyVolume read_nrrd(const std::filesystem::path& path, const ReadOptions& options = {}) {
  const NrrdHeader h = read_nrrd_header(path, options);
  return detail::read_header_voxels(h, path);
}

/// How `write_nrrd` stores the voxels.
struct NrrdWriteOptions {
  Encoding encoding = Encoding::Raw;  ///< Raw or Gzip (Gzip needs endocast::zlib)
  Endian endian = Endian::Little;
  bool force = false;  ///< `.nhdr`: replace an existing data file that the header being replaced does not name
};

/// Writes a volume as NRRD0004: attached for `.nrrd`, detached for `.nhdr` (data beside the
/// header as `<stem>.raw` or `<stem>.raw.gz`). Nothing is left behind if it throws.
template <class T>
void write_nrrd(const std::filesystem::path& path, VolumeView<const T> volume,
                const NrrdWriteOptions& options = {}) {
  using namespace detail;
  const std::string name = path.string();
  if (options.encoding == Encoding::Ascii)
    throw Error(name, "endocast writes NRRD as raw or gzip, not ascii");
  check_writable(volume, name);
  const bool detached = has_extension(path, ".nhdr");
  const bool gz = options.encoding == Encoding::Gzip;
  const auto& g = volume.geometry();

  std::string header = "NRRD0004\n# written by endocast\n";
  header += "type: " + std::string(voxel_type_name(volume.type())) + "\n";  // NRRD's names are endocast's
  header += "dimension: 3\n";
  if (g.has_patient_frame()) header += std::string("space: ") + lps_space + "\n";
  else if (lower(g.space) == "3d-right-handed" || lower(g.space) == "3d-left-handed") header += "space: " + g.space + "\n";
  else if (!g.space.empty()) throw Error(name, "space '" + g.space + "' is not endocast's world frame (LPS); the readers convert to it");
  else header += "space dimension: 3\n";
  header += "sizes: " + std::to_string(g.size.x) + " " + std::to_string(g.size.y) + " " +
            std::to_string(g.size.z) + "\n";
  header += "space directions:";
  for (int a = 0; a < 3; ++a) {
    const glm::dvec3 d = g.direction[a] * g.spacing[a];
    header += " (" + format_double(d.x) + "," + format_double(d.y) + "," + format_double(d.z) + ")";
  }
  header += "\nkinds: domain domain domain\n";
  header += std::string("endian: ") + (options.endian == Endian::Little ? "little" : "big") + "\n";
  header += std::string("encoding: ") + (gz ? "gzip" : "raw") + "\n";
  header += "space origin: (" + format_double(g.origin.x) + "," + format_double(g.origin.y) + "," +
            format_double(g.origin.z) + ")\n";
  const std::filesystem::path data_path =
      detached ? path.parent_path() / (path.stem().string() + (gz ? ".raw.gz" : ".raw")) : path;
  if (detached) header += "data file: " + data_path.filename().string() + "\n";
  const Rescale& r = volume.rescale();
  if (!(r == Rescale{}))
    header += "endocast_rescale_slope:=" + format_double(r.slope) +
              "\nendocast_rescale_intercept:=" + format_double(r.intercept) + "\n";
  if (g.patient_position) header += std::string("PatientPosition:=") + patient_position_name(*g.patient_position) + "\n";
  if (!detached) header += "\n";

  std::vector<unsigned char> packed;
  if (gz) packed = deflate_voxels(volume.data(), volume.voxel_count(), options.endian, true, name);

  if (detached && !options.force)
    check_data_file_is_ours(path, data_path, [&] {
      for (const auto& d : read_nrrd_header(path, ReadOptions{true}).data)
        if (std::error_code ec; std::filesystem::equivalent(d.file, data_path, ec)) return true;
      return false;
    });
  write_header_and_data(path, header, detached ? &data_path : nullptr, [&](AtomicOutputFile& out) {
    if (gz) out.write(packed.data(), packed.size());
    else write_voxels(out, volume.data(), volume.voxel_count(), options.endian);
  });
}

/// Writes a 2D float image (a screen buffer, not a volume) as an attached raw little-endian NRRD
/// in pixel units: `dimension: 2` with kinds `domain domain`, or, with 3 `components` per pixel,
/// `dimension: 3`, `kinds: 3-vector domain domain` (one file, components fastest). No space, no
/// spacing and no origin are stated: the pixels are not millimetres. `content` goes into the
/// header's `content:` field. `data` holds width * height * components floats, x fastest, row 0
/// first. Written under a temporary name and renamed when complete.
inline void write_nrrd_image(const std::filesystem::path& path, std::uint32_t width, std::uint32_t height,
                             unsigned components, const float* data, const std::string& content = "") {
  using namespace detail;
  const std::string name = path.string();
  if (width == 0 || height == 0) throw Error(name, "cannot write an empty image");
  if (components != 1 && components != 3) throw Error(name, "an image has 1 or 3 components per pixel");
  for (char c : content)
    if (c == '\n' || c == '\r') throw Error(name, "the content line holds a line break");
  std::string header = "NRRD0004\n# written by endocast: a screen buffer in pixels\ntype: float\n";
  header += components == 3 ? "dimension: 3\n" : "dimension: 2\n";
  if (!content.empty()) header += "content: " + content + "\n";
  header += std::string("sizes: ") + (components == 3 ? "3 " : "") + std::to_string(width) + " " + std::to_string(height) + "\n";
  header += components == 3 ? "kinds: 3-vector domain domain\n" : "kinds: domain domain\n";
  header += "endian: little\nencoding: raw\n\n";
  AtomicOutputFile out(path);
  out.write(header);
  write_voxels(out, data, std::uint64_t{width} * height * components, Endian::Little);
  out.commit();
}

/// The same for an owning volume or a mutable view.
ENDOCAST_DETAIL_WRITE_ANY_VIEW(write_nrrd, NrrdWriteOptions, {})

}  // namespace ENDOCAST_IO_ABI
}  // namespace endocast
