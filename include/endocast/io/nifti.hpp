#pragma once
/// @file io/nifti.hpp
/// @brief NIfTI-1 and NIfTI-2 reader (`.nii`, and `.nii.gz` gzipped whole), as FSL, SPM, ANTs,
/// nibabel, dcm2niix and ITK write them, and a NIfTI-1 writer (`write_nifti`).
///
/// Read: single-file NIfTI-1 (348-byte header, magic `n+1`) and NIfTI-2 (540-byte header, magic
/// `n+2\0\r\n\032\n`), either byte order (told by `sizeof_hdr`), a file gzipped whole (told by
/// its gzip magic, not its name; needs endocast::zlib), header extensions (skipped: the voxels
/// start at `vox_offset`). Three dimensions, or four to seven whose extra dimensions are all 1.
///
/// Voxel types: uint8, int16, uint16 and float32 are kept as stored; int8 becomes int16
/// (exactly); int32, uint32 and float64 become float (`StoredType`: int32 and uint32 exact up to
/// 2^24, float64 rounded to the nearest float, NaN and infinity kept, and a finite value beyond
/// float's range an `Error`). Other datatypes (binary, complex, RGB, int64,
/// uint64, float128) are refused.
///
/// `.hdr`/`.img` pairs (magic `ni1` / `ni2`) and Analyze 7.5 files are refused.
///
/// Every failure raises `endocast::Error` naming the file and the reason.

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "../detail/checked.hpp"
#include "../detail/config.hpp"
#include "detail/file_io.hpp"
#include "detail/header_text.hpp"
#include "../detail/text.hpp"
#include "detail/voxel_reader.hpp"
#include "detail/zlib_codec.hpp"
#include "../error.hpp"
#include "../patient_frame.hpp"
#include "../volume.hpp"
#include "encoding.hpp"
#include "read_options.hpp"

#if ENDOCAST_WITH_ZLIB
#include <zlib.h>
#endif

namespace endocast {

/// What a NIfTI header says, before any voxel is read.
struct NiftiHeader {
  int version = 1;                    ///< 1 (348-byte header) or 2 (540-byte header)
  bool compressed = false;            ///< the whole file is gzipped (`.nii.gz`)
  int datatype = 0;                   ///< NIfTI datatype code as stored (2 uint8, 4 int16, ...)
  VoxelType type = VoxelType::UInt8;  ///< voxel type of the volume `read_nifti` returns
  Geometry geometry;                  ///< LPS millimetres (see `read_nifti`)
  Rescale rescale;                    ///< from scl_slope and scl_inter
  std::uint64_t vox_offset = 0;       ///< byte offset of the voxels in the (inflated) file
  Endian endian = Endian::Little;     ///< byte order of header and voxels
  int qform_code = 0;
  int sform_code = 0;
  std::string transform;              ///< where the geometry comes from: "sform", "qform" or "pixdim"
  int intent_code = 0;
  std::string intent_name;
  std::string description;            ///< the `descrip` field
};

namespace detail {

/// A NIfTI datatype: bytes per stored value and how endocast holds it (voxel_type.hpp).
struct NiftiDatatype {
  int code = 0;
  std::size_t bytes = 0;
  VoxelType type = VoxelType::UInt8;
  StoredType stored = StoredType::UInt8;
};

inline NiftiDatatype nifti_datatype(int code, const std::string& file) {
  switch (code) {
    case 2: return {code, 1, VoxelType::UInt8, StoredType::UInt8};
    case 4: return {code, 2, VoxelType::Int16, StoredType::Int16};
    case 512: return {code, 2, VoxelType::UInt16, StoredType::UInt16};
    case 16: return {code, 4, VoxelType::Float32, StoredType::Float32};
    case 256: return {code, 1, VoxelType::Int16, StoredType::Int8};
    case 8: return {code, 4, VoxelType::Float32, StoredType::Int32};
    case 768: return {code, 4, VoxelType::Float32, StoredType::UInt32};
    case 64: return {code, 8, VoxelType::Float32, StoredType::Float64};
    default: break;
  }
  const char* name = nullptr;
  switch (code) {
    case 0: name = "unknown"; break;
    case 1: name = "binary"; break;
    case 32: name = "complex64"; break;
    case 128: name = "rgb24"; break;
    case 1024: name = "int64"; break;
    case 1280: name = "uint64"; break;
    case 1536: name = "float128"; break;
    case 1792: name = "complex128"; break;
    case 2048: name = "complex256"; break;
    case 2304: name = "rgba32"; break;
    default: break;
  }
  if (!name) throw Error(file, "datatype " + std::to_string(code) + " is not a NIfTI datatype code");
  throw Error(file, "datatype " + std::to_string(code) + " (" + name +
                        ") is not supported (endocast reads uint8, int16, uint16 and float32, and "
                        "int8, int32, uint32 and float64 converted on read)");
}

/// Header fields in the file's byte order.
struct NiftiBytes {
  const unsigned char* p = nullptr;
  bool swap = false;
  template <class T>
  [[nodiscard]] T get(std::size_t offset) const {
    unsigned char b[sizeof(T)];
    std::memcpy(b, p + offset, sizeof(T));
    if (swap) std::reverse(b, b + sizeof(T));
    T v;
    std::memcpy(&v, b, sizeof(T));
    return v;
  }
  /// A character field up to its first NUL.
  [[nodiscard]] std::string text(std::size_t offset, std::size_t n) const {
    const auto* c = reinterpret_cast<const char*>(p + offset);
    return std::string(c, static_cast<std::size_t>(std::find(c, c + n, '\0') - c));
  }
};

inline bool is_gzip(const unsigned char* p, std::size_t n) { return n >= 2 && p[0] == 0x1f && p[1] == 0x8b; }

/// Parses a NIfTI-1 or NIfTI-2 header from the first `n` bytes of the (inflated) file.
inline NiftiHeader parse_nifti_header(const unsigned char* p, std::size_t n, const std::string& name,
                                      bool compressed) {
  const std::string holds = compressed ? "inflates to only " : "holds only ";
  if (n < 4)
    throw Error(name, "not a NIfTI file: it " + holds + std::to_string(n) + " bytes");
  const std::uint32_t le = std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 |
                           std::uint32_t(p[3]) << 24;
  const std::uint32_t be = std::uint32_t(p[3]) | std::uint32_t(p[2]) << 8 | std::uint32_t(p[1]) << 16 |
                           std::uint32_t(p[0]) << 24;
  NiftiHeader h;
  std::uint32_t sizeof_hdr = 0;
  if (le == 348 || le == 540) {
    h.endian = Endian::Little;
    sizeof_hdr = le;
  } else if (be == 348 || be == 540) {
    h.endian = Endian::Big;
    sizeof_hdr = be;
  } else {
    throw Error(name, "not a NIfTI file: sizeof_hdr is " + std::to_string(le) +
                          " (NIfTI-1 has 348, NIfTI-2 540, in either byte order)");
  }
  h.version = sizeof_hdr == 348 ? 1 : 2;
  const bool v1 = h.version == 1;
  if (n < sizeof_hdr)
    throw Error(name, "file is truncated: it " + holds + std::to_string(n) + " bytes, the NIfTI-" +
                          std::to_string(h.version) + " header needs " + std::to_string(sizeof_hdr));
  const NiftiBytes b{p, h.endian != native_endian()};

  // magic: "n+1\0" at 344, or "n+2\0\r\n\032\n" at 4
  const char* magic = reinterpret_cast<const char*>(p + (v1 ? 344 : 4));
  const std::size_t magic_len = v1 ? 4 : 8;
  const char* single = v1 ? "n+1\0" : "n+2\0\r\n\032\n";
  const char* pair = v1 ? "ni1\0" : "ni2\0\r\n\032\n";
  if (std::memcmp(magic, pair, magic_len) == 0)
    throw Error(name, "NIfTI .hdr/.img pairs are not supported; convert to .nii");
  if (std::memcmp(magic, single, magic_len) != 0) {
    if (!v1 && std::memcmp(magic, single, 4) == 0)
      throw Error(name, "NIfTI-2 magic is damaged (its \\r\\n\\032\\n bytes changed: a text-mode transfer?)");
    throw Error(name, std::string("not a NIfTI-") + (v1 ? "1" : "2") + " file: bad magic" +
                          (v1 ? " (an Analyze 7.5 header?)" : ""));
  }

  // field offsets and widths of the two versions
  auto real = [&](std::size_t off1, std::size_t off2, std::size_t k = 0) -> double {
    return v1 ? double(b.get<float>(off1 + 4 * k)) : b.get<double>(off2 + 8 * k);
  };
  auto dim = [&](std::size_t k) -> std::int64_t {
    return v1 ? std::int64_t(b.get<std::int16_t>(40 + 2 * k)) : b.get<std::int64_t>(16 + 8 * k);
  };
  auto code = [&](std::size_t off1, std::size_t off2) -> int {
    return v1 ? int(b.get<std::int16_t>(off1)) : int(b.get<std::int32_t>(off2));
  };

  // dimensions
  const std::int64_t ndim = dim(0);
  if (ndim < 1 || ndim > 7)
    throw Error(name, "dim[0] is " + std::to_string(ndim) + ", not 1 to 7: a corrupt header");
  if (ndim < 3)
    throw Error(name, "dim[0] is " + std::to_string(ndim) + ": a " + std::to_string(ndim) +
                          "D image; endocast reads 3D volumes");
  for (std::size_t k = 4; k <= static_cast<std::size_t>(ndim); ++k)
    if (dim(k) != 1)
      throw Error(name, "dim[" + std::to_string(k) + "] is " + std::to_string(dim(k)) + " (dim[0] is " +
                            std::to_string(ndim) + "): a series of volumes; endocast reads one 3D volume");
  for (int a = 0; a < 3; ++a) {
    const std::int64_t s = dim(static_cast<std::size_t>(a) + 1);
    if (s <= 0)
      throw Error(name, "dim[" + std::to_string(a + 1) + "] is " + std::to_string(s) + ": size of axis " +
                            std::to_string(a) + " is not positive");
    h.geometry.size[a] = static_cast<std::uint64_t>(s);
  }

  h.datatype = b.get<std::int16_t>(v1 ? 70 : 12);  // int16 in both versions
  const NiftiDatatype dt = nifti_datatype(h.datatype, name);
  h.type = dt.type;

  // vox_offset: a float in NIfTI-1, an int64 in NIfTI-2
  if (v1) {
    const double off = double(b.get<float>(108));
    if (!std::isfinite(off) || off < 0 || off != std::floor(off) || off > 1e15)
      throw Error(name, "vox_offset " + format_double(off) + " is not a byte offset");
    h.vox_offset = static_cast<std::uint64_t>(off);
  } else {
    const std::int64_t off = b.get<std::int64_t>(168);
    if (off < 0) throw Error(name, "vox_offset " + std::to_string(off) + " is negative");
    h.vox_offset = static_cast<std::uint64_t>(off);
  }
  if (h.vox_offset < sizeof_hdr)
    throw Error(name, "vox_offset " + std::to_string(h.vox_offset) + " lies inside the " +
                          std::to_string(sizeof_hdr) + "-byte header");

  // rescale: slope 0 (or NaN) means none
  const double slope = real(112, 176), inter = real(116, 184);
  if (slope != 0 && !std::isnan(slope)) h.rescale = {slope, std::isnan(inter) ? 0.0 : inter};
  validate_rescale(h.rescale, h.type, name);

  // spatial units
  const int units = (v1 ? int(p[123]) : int(b.get<std::int32_t>(500))) & 0x07;
  double unit_mm = 1.0;
  switch (units) {
    case 0: unit_mm = 1.0; break;    // unknown: millimetres, as ITK assumes
    case 1: unit_mm = 1000.0; break;  // metre
    case 2: unit_mm = 1.0; break;     // millimetre
    case 3: unit_mm = 0.001; break;   // micron
    default: throw Error(name, "xyzt_units has the unknown spatial unit code " + std::to_string(units));
  }

  double pixdim[4];
  for (std::size_t k = 0; k < 4; ++k) pixdim[k] = real(76, 104, k);
  for (int a = 1; a <= 3; ++a)
    if (!std::isfinite(pixdim[a]))
      throw Error(name, "pixdim[" + std::to_string(a) + "] is " + format_double(pixdim[a]) + ", not finite");

  h.qform_code = code(252, 344);
  h.sform_code = code(254, 348);
  h.intent_code = code(68, 504);
  h.intent_name = b.text(v1 ? 328 : 508, 16);
  h.description = b.text(v1 ? 148 : 240, 80);

  // the transform: sform, else qform, else pixdim alone (as ITK and nibabel choose)
  Geometry& g = h.geometry;
  if (h.sform_code > 0) {
    h.transform = "sform";
    glm::dmat3 m(1.0);  // m[column][row]
    glm::dvec3 offset(0.0);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) {
        const double v = real(280, 400, static_cast<std::size_t>(4 * r + c));
        if (!std::isfinite(v))
          throw Error(name, std::string("sform srow_") + "xyz"[r] + "[" + std::to_string(c) + "] is " +
                                format_double(v) + ", not finite");
        if (c < 3) m[c][r] = v;
        else offset[r] = v;
      }
    for (int a = 0; a < 3; ++a) {
      const glm::dvec3 col = ras_to_lps(m[a] * unit_mm);
      const double len = glm::length(col);
      if (!(len > 0) || !std::isfinite(len))
        throw Error(name, "sform column " + std::to_string(a) + " is zero: the matrix is singular");
      g.spacing[a] = len;
      g.direction[a] = col / len;
    }
    g.origin = ras_to_lps(offset * unit_mm);
  } else if (h.qform_code > 0) {
    h.transform = "qform";
    double q[6];
    for (std::size_t k = 0; k < 6; ++k) {
      q[k] = real(256, 352, k);
      if (!std::isfinite(q[k]))
        throw Error(name, std::string(k < 3 ? "quatern_" : "qoffset_") + "bcdxyz"[k] + " is " +
                              format_double(q[k]) + ", not finite");
    }
    if (!std::isfinite(pixdim[0])) throw Error(name, "pixdim[0] (qfac) is not finite");
    double qb = q[0], qc = q[1], qd = q[2];
    double qa = 1.0 - (qb * qb + qc * qc + qd * qd);
    if (qa < 1e-7) {  // (b,c,d) of length 1 or more: a 180-degree rotation (nifti1_io's rule)
      const double s = 1.0 / std::sqrt(qb * qb + qc * qc + qd * qd);
      qb *= s, qc *= s, qd *= s;
      qa = 0.0;
    } else {
      qa = std::sqrt(qa);
    }
    const double qfac = pixdim[0] < 0 ? -1.0 : 1.0;
    // columns of the rotation (RAS), nifti_quatern_to_mat44
    glm::dmat3 r;
    r[0] = {qa * qa + qb * qb - qc * qc - qd * qd, 2 * qb * qc + 2 * qa * qd, 2 * qb * qd - 2 * qa * qc};
    r[1] = {2 * qb * qc - 2 * qa * qd, qa * qa + qc * qc - qb * qb - qd * qd, 2 * qc * qd + 2 * qa * qb};
    r[2] = {2 * qb * qd + 2 * qa * qc, 2 * qc * qd - 2 * qa * qb, qa * qa + qd * qd - qc * qc - qb * qb};
    r[2] *= qfac;
    for (int a = 0; a < 3; ++a) {
      const glm::dvec3 col = ras_to_lps(r[a]);
      g.direction[a] = col / glm::length(col);
      g.spacing[a] = pixdim[a + 1] * unit_mm;
    }
    g.origin = ras_to_lps(glm::dvec3(q[3], q[4], q[5]) * unit_mm);
  } else {
    h.transform = "pixdim";
    for (int a = 0; a < 3; ++a) g.spacing[a] = pixdim[a + 1] * unit_mm;
  }
  if (h.transform != "pixdim") {
    if (std::abs(glm::determinant(g.direction)) < 1e-6)
      throw Error(name, h.transform + " matrix is singular");
    g.space = lps_space;
  }
  g.validate(name, h.type);
  return h;
}

inline namespace ENDOCAST_IO_ABI {

/// Inflates the gzip stream at `src` into `dst`, up to `want` bytes; returns how many it
/// produced (fewer when the stream ends first). With `whole`, the rest of the stream is inflated
/// too (and dropped), so that a corrupt or truncated stream is an `Error` even past the bytes
/// wanted, and progress is reported; bytes past `want` are allowed, as they are in a `.nii`.
inline std::uint64_t inflate_up_to(const unsigned char* src, std::uint64_t src_size, unsigned char* dst,
                                   std::uint64_t want, const std::string& file, bool whole) {
#if ENDOCAST_WITH_ZLIB
  z_stream zs{};
  if (inflateInit2(&zs, 15 + 32) != Z_OK) throw Error(file, "zlib cannot start inflating");
  constexpr std::uint64_t chunk = std::numeric_limits<uInt>::max() / 2;
  constexpr std::uint64_t report_every = 1u << 23;  // output bytes between progress reports
  unsigned char probe[4096];
  std::uint64_t in_left = src_size, out_left = want;
  zs.next_in = const_cast<Bytef*>(src);
  bool ended = false;
  while (out_left > 0 || whole) {
    if (zs.avail_in == 0 && in_left > 0) {
      zs.avail_in = static_cast<uInt>(std::min(in_left, chunk));
      in_left -= zs.avail_in;
    }
    const bool filling = out_left > 0;
    zs.next_out = filling ? dst + (want - out_left) : probe;
    zs.avail_out = static_cast<uInt>(filling ? std::min(out_left, report_every) : sizeof probe);
    const uInt before = zs.avail_out;
    const int rc = inflate(&zs, Z_NO_FLUSH);
    if (filling) {
      out_left -= before - zs.avail_out;
      if (whole) advance_read_progress(before - zs.avail_out);
    }
    if (rc == Z_STREAM_END) {
      if (zs.avail_in == 0 && in_left == 0) {
        ended = true;
        break;
      }
      if (inflateReset(&zs) != Z_OK) break;  // next gzip member
      continue;
    }
    if (rc == Z_BUF_ERROR && zs.avail_in == 0 && in_left == 0) break;  // the input ends inside the stream
    if (rc != Z_OK) {
      const std::string msg = zs.msg ? zs.msg : "corrupt stream";
      inflateEnd(&zs);
      throw Error(file, "compressed data is corrupt (" + msg + ")");
    }
  }
  inflateEnd(&zs);
  if (whole && !ended) throw Error(file, "compressed data is truncated: the gzip stream ends early");
  return want - out_left;
#else
  (void)src, (void)src_size, (void)dst, (void)want, (void)whole;
  no_zlib(file);
#endif
}

/// Reads the header bytes of a `.nii` or `.nii.gz` file and parses them.
inline NiftiHeader read_nifti_header_bytes(const std::filesystem::path& path, std::uint64_t& file_size) {
  const std::string name = path.string();
  InputFile in(path);
  file_size = in.size();
  constexpr std::uint64_t first = std::uint64_t{1} << 20;  // enough compressed bytes for any header
  std::vector<unsigned char> raw(static_cast<std::size_t>(std::min(file_size, first)));
  in.read(raw.data(), raw.size());
  if (!is_gzip(raw.data(), raw.size())) return parse_nifti_header(raw.data(), raw.size(), name, false);
  if (!zlib_available) no_zlib(name);
  unsigned char head[540];
  std::uint64_t got = inflate_up_to(raw.data(), raw.size(), head, sizeof head, name, false);
  if (got < sizeof head && raw.size() < file_size) {  // a header spread over more than 1 MiB
    raw.resize(static_cast<std::size_t>(file_size));
    in.read(raw.data() + first, file_size - first);
    got = inflate_up_to(raw.data(), raw.size(), head, sizeof head, name, false);
  }
  NiftiHeader h = parse_nifti_header(head, static_cast<std::size_t>(got), name, true);
  h.compressed = true;
  return h;
}

}  // namespace ENDOCAST_IO_ABI

}  // namespace detail

inline namespace ENDOCAST_IO_ABI {

/// Parses the header of a `.nii` or `.nii.gz` file (NIfTI-1 or NIfTI-2); reads no voxels.
///
/// The geometry is that `read_nifti` gives (see there). For an uncompressed file it also checks
/// that the file holds every voxel the header promises; for a gzipped one, that the compressed
/// size could hold them (the inflated size is checked when the voxels are read).
/// Throws `Error` naming the file for every malformed or unsupported header.
inline NiftiHeader read_nifti_header(const std::filesystem::path& path) {
  using namespace detail;
  const std::string name = path.string();
  std::string ext = lower(path.extension().string());
  if (ext == ".gz") ext = lower(path.stem().extension().string());
  if (ext == ".hdr" || ext == ".img")
    throw Error(name, "NIfTI .hdr/.img pairs are not supported; convert to .nii");
  std::uint64_t file_size = 0;
  NiftiHeader h = read_nifti_header_bytes(path, file_size);
  const NiftiDatatype dt = nifti_datatype(h.datatype, name);
  const std::uint64_t data_bytes = checked_mul(h.geometry.voxel_count(), dt.bytes, name, "data byte count");
  const std::uint64_t end = checked_add(h.vox_offset, data_bytes, name, "vox_offset + data byte count");
  if (!h.compressed) {
    if (h.vox_offset > file_size)
      throw Error(name, "vox_offset " + std::to_string(h.vox_offset) + " lies beyond the end of the file (" +
                            std::to_string(file_size) + " bytes)");
    if (file_size < end)
      throw Error(name, "file is truncated: it holds " + std::to_string(file_size - h.vox_offset) +
                            " data bytes after vox_offset, the header needs " + std::to_string(data_bytes));
  } else if (end > checked_mul(file_size, max_deflate_ratio, name, "size bound") + 1024) {
    throw Error(name, "compressed file of " + std::to_string(file_size) + " bytes cannot hold the " +
                          std::to_string(end) + " bytes the header needs");
  }
  return h;
}

/// Reads a NIfTI-1 or NIfTI-2 volume: `.nii`, or `.nii.gz` (the whole file gzipped; needs
/// endocast::zlib).
///
/// Voxels: uint8, int16, uint16 and float32 come back as stored; int8 as int16 (exact), int32,
/// uint32 and float64 as float (see `StoredType`; a finite float64 beyond float's range is an
/// `Error`, NaN and infinity stay). `scl_slope` and
/// `scl_inter` become the `Rescale` (a slope of 0 or NaN means none: 1 and 0).
///
/// Frame: endocast's world is LPS millimetres (DICOM, ITK, Slicer), NIfTI's is RAS+. The
/// geometry comes from the sform when `sform_code` > 0, else the qform when `qform_code` > 0
/// (quaternion, qfac = sign of pixdim[0], voxel sizes pixdim[1..3]), as ITK and nibabel choose;
/// x and y are negated into LPS and `Geometry::space` is "left-posterior-superior". Spacing is
/// the length of each sform column (or pixdim), direction the unit columns, origin the offset.
/// With neither transform the spacing is pixdim[1..3], the direction identity, the origin 0 and
/// `space` empty (orientation unknown). Lengths in metres or microns (`xyzt_units`) are
/// converted to millimetres; an unknown unit is taken as millimetres. A sheared sform keeps its
/// shear (the direction columns are then not orthogonal). `bitpix` is not checked: the datatype
/// decides.
///
/// Throws `Error` naming the file for every malformed header (short file, bad magic or
/// sizeof_hdr, sizes not positive, more than one volume, vox_offset outside the file, truncated
/// or corrupt data, non-finite pixdim, sform or quaternion, singular matrix) and for
/// unsupported datatypes and `.hdr`/`.img` pairs; it never returns part of a volume.
/// `options` is accepted for symmetry with the other readers (a `.nii` names no other file).
inline AnyVolume read_nifti(const std::filesystem::path& path, const ReadOptions& options = {}) {
  using namespace detail;
  (void)options;
  const std::string name = path.string();
  const NiftiHeader h = read_nifti_header(path);
  const NiftiDatatype dt = nifti_datatype(h.datatype, name);
  const std::uint64_t data_bytes = h.geometry.voxel_count() * dt.bytes;  // checked by read_nifti_header
  if (!h.compressed)
    return read_any_voxels(dt.stored, h.geometry, h.rescale, {{path, h.vox_offset, 0, 0, false, true}}, Encoding::Raw, h.endian, name);

  if (!zlib_available) no_zlib(name);
  InputFile in(path);
  const std::uint64_t end = h.vox_offset + data_bytes;
  begin_read_progress(in.size() + end);
  std::vector<unsigned char> packed(static_cast<std::size_t>(in.size()));
  in.read(packed.data(), packed.size());
  std::vector<unsigned char> file(static_cast<std::size_t>(end));
  const std::uint64_t got = inflate_up_to(packed.data(), packed.size(), file.data(), end, name, true);
  if (got < end)
    throw Error(name, "compressed data is truncated: it inflates to " + std::to_string(got) +
                          " bytes, the header needs " + std::to_string(end));
  std::vector<unsigned char>().swap(packed);
  NiftiHeader again = parse_nifti_header(file.data(), file.size(), name, true);  // the bytes read now
  if (again.datatype != h.datatype || again.geometry.size != h.geometry.size || again.vox_offset != h.vox_offset)
    throw Error(name, "file changed while read");
  AnyVolume out = volume_from_bytes(dt.stored, h.geometry, h.rescale, file.data() + h.vox_offset, h.endian, name);
  end_read_progress();
  return out;
}

}  // namespace ENDOCAST_IO_ABI

namespace detail {

/// A unit quaternion (b, c, d; a >= 0 implied) and qfac of a 3x3 matrix with unit columns, as
/// nifti1_io's `nifti_mat44_to_quatern` defines them: qfac -1 when the matrix is a reflection
/// (its third column is negated first). Assumes orthonormal columns; the writer checks.
inline void nifti_quaternion(glm::dmat3 r, double& b, double& c, double& d, double& qfac) {
  qfac = glm::determinant(r) < 0 ? -1.0 : 1.0;
  r[2] *= qfac;
  const double r11 = r[0][0], r12 = r[1][0], r13 = r[2][0];  // r[column][row]
  const double r21 = r[0][1], r22 = r[1][1], r23 = r[2][1];
  const double r31 = r[0][2], r32 = r[1][2], r33 = r[2][2];
  const double trace = r11 + r22 + r33 + 1.0;
  double a = 0;
  if (trace > 0.5) {  // the usual case: a not small
    a = 0.5 * std::sqrt(trace);
    b = 0.25 * (r32 - r23) / a;
    c = 0.25 * (r13 - r31) / a;
    d = 0.25 * (r21 - r12) / a;
  } else {  // near a 180-degree turn: the largest of b, c, d first
    const double xd = 1.0 + r11 - (r22 + r33), yd = 1.0 + r22 - (r11 + r33), zd = 1.0 + r33 - (r11 + r22);
    if (xd > 1.0) {
      b = 0.5 * std::sqrt(xd);
      c = 0.25 * (r12 + r21) / b;
      d = 0.25 * (r13 + r31) / b;
      a = 0.25 * (r32 - r23) / b;
    } else if (yd > 1.0) {
      c = 0.5 * std::sqrt(yd);
      b = 0.25 * (r12 + r21) / c;
      d = 0.25 * (r23 + r32) / c;
      a = 0.25 * (r13 - r31) / c;
    } else {
      d = 0.5 * std::sqrt(zd);
      b = 0.25 * (r13 + r31) / d;
      c = 0.25 * (r23 + r32) / d;
      a = 0.25 * (r21 - r12) / d;
    }
  }
  if (a < 0) b = -b, c = -c, d = -d;
}

inline std::int16_t nifti_datatype_code(VoxelType type) noexcept {
  switch (type) {
    case VoxelType::UInt8: return 2;
    case VoxelType::Int16: return 4;
    case VoxelType::UInt16: return 512;
    case VoxelType::Float32: return 16;
  }
  return 0;
}

/// The 352 bytes that precede the voxels of a `.nii` that `write_nifti` writes (see there).
template <class T>
std::vector<unsigned char> nifti1_header(VolumeView<const T> volume) {
  std::vector<unsigned char> h(352, 0);
  auto put = [&h](std::size_t at, auto value) {
    static_assert(std::is_arithmetic_v<decltype(value)>);
    std::memcpy(h.data() + at, &value, sizeof value);
    if (native_endian() != Endian::Little) swap_bytes(h.data() + at, 1, sizeof value);
  };
  const Geometry& g = volume.geometry();
  put(0, std::int32_t{348});
  const std::int16_t dims[8] = {3, std::int16_t(g.size.x), std::int16_t(g.size.y), std::int16_t(g.size.z), 1, 1, 1, 1};
  for (std::size_t k = 0; k < 8; ++k) put(40 + 2 * k, dims[k]);
  put(70, nifti_datatype_code(volume.type()));
  put(72, std::int16_t(8 * sizeof(T)));
  put(108, float(352));  // vox_offset: the header and the 4 bytes saying "no extension"
  const Rescale& r = volume.rescale();
  if (!(r == Rescale{})) put(112, float(r.slope)), put(116, float(r.intercept));
  h[123] = 2;  // xyzt_units: millimetres
  const char description[] = "endocast";
  std::memcpy(h.data() + 148, description, sizeof description);
  // the frame: LPS to RAS (x and y negated), the sform exact to float, the qform where the
  // direction is a rotation or a reflection (no shear)
  glm::dmat3 ras_direction;
  for (int a = 0; a < 3; ++a) ras_direction[a] = ras_to_lps(g.direction[a]);  // its own inverse
  const glm::dvec3 ras_origin = ras_to_lps(g.origin);
  const bool oriented = g.has_patient_frame() || g.origin != glm::dvec3(0.0) || g.direction != glm::dmat3(1.0);
  double pixdim0 = 1.0;
  if (oriented) {
    const glm::dmat3 gram = glm::transpose(ras_direction) * ras_direction;
    bool orthonormal = true;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) orthonormal = orthonormal && std::abs(gram[i][j] - (i == j ? 1.0 : 0.0)) < 1e-6;
    if (orthonormal) {
      double b = 0, c = 0, d = 0;
      nifti_quaternion(ras_direction, b, c, d, pixdim0);
      put(252, std::int16_t{1});  // qform_code: scanner anatomical
      put(256, float(b)), put(260, float(c)), put(264, float(d));
      put(268, float(ras_origin.x)), put(272, float(ras_origin.y)), put(276, float(ras_origin.z));
    }
    put(254, std::int16_t{1});  // sform_code: scanner anatomical
    for (int row = 0; row < 3; ++row) {
      for (int a = 0; a < 3; ++a) put(280 + 16 * std::size_t(row) + 4 * std::size_t(a), float(ras_direction[a][row] * g.spacing[a]));
      put(280 + 16 * std::size_t(row) + 12, float(ras_origin[row]));
    }
  }
  const float pixdim[8] = {float(pixdim0), float(g.spacing.x), float(g.spacing.y), float(g.spacing.z), 0, 0, 0, 0};
  for (std::size_t k = 0; k < 8; ++k) put(76 + 4 * k, pixdim[k]);
  const char magic[4] = {'n', '+', '1', '\0'};
  std::memcpy(h.data() + 344, magic, 4);
  return h;
}

}  // namespace detail

inline namespace ENDOCAST_IO_ABI {

/// Writes a single-file NIfTI-1 volume: `.nii`, or `.nii.gz` gzipped whole (by the name; needs
/// endocast::zlib), as 3D Slicer, ITK, nibabel and FSL read them.
///
/// Header: 348 bytes, no extension, voxels at byte 352, little-endian; datatype uint8 (2),
/// int16 (4), uint16 (512) or float32 (16), as the volume holds them; `scl_slope` and
/// `scl_inter` the `Rescale` (0 and 0, "none", for the identity); units millimetres.
///
/// Frame: NIfTI's world is RAS+, endocast's LPS, so x and y are negated. The sform
/// (`sform_code` 1, scanner anatomical) holds direction x spacing and the origin; the qform
/// (`qform_code` 1) the same as a quaternion, qfac = pixdim[0] and the spacing in pixdim[1..3],
/// unless the direction has a shear (then the qform code stays 0). Both are float32: a coordinate
/// reads back within 6e-8 of its magnitude (1.5e-5 mm at 250 mm). A volume whose geometry is
/// the default (origin 0, identity direction, no patient frame) is written with both codes 0 and
/// the spacing alone, and reads back the same; any other volume without a patient frame is
/// written as endocast uses it, as LPS (its frame then reads back as stated LPS).
///
/// Sizes beyond NIfTI-1's 32767 per axis are an `Error` (NIfTI-2 would hold them). Written under
/// a temporary name and renamed when complete; a failed write leaves no file. A `.nii.gz` is
/// deflated from one buffer of the header and the voxels (a copy of the volume in memory).
template <class T>
void write_nifti(const std::filesystem::path& path, VolumeView<const T> volume, bool compress = false) {
  using namespace detail;
  const std::string name = path.string();
  check_writable(volume, name);
  for (int a = 0; a < 3; ++a)
    if (volume.geometry().size[a] > 32767)
      throw Error(name, "size " + std::to_string(volume.geometry().size[a]) + " of axis " + std::to_string(a) +
                            " is beyond NIfTI-1's 32767");
  const bool gz = compress || has_suffix(path, ".nii.gz");
  if (gz && !zlib_available) no_zlib(name);
  const std::vector<unsigned char> header = nifti1_header(volume);
  AtomicOutputFile out(path);
  if (gz) {
    std::vector<unsigned char> whole(header.size() + volume.voxel_count() * sizeof(T));
    std::memcpy(whole.data(), header.data(), header.size());
    std::memcpy(whole.data() + header.size(), volume.data(), volume.voxel_count() * sizeof(T));
    if (native_endian() != Endian::Little) swap_bytes(whole.data() + header.size(), volume.voxel_count(), sizeof(T));
    const std::vector<unsigned char> packed = deflate_buffer(whole.data(), whole.size(), true, name);
    out.write(packed.data(), packed.size());
  } else {
    out.write(header.data(), header.size());
    write_voxels(out, volume.data(), volume.voxel_count(), Endian::Little);
  }
  out.commit();
}

/// Convenience overload: an owning volume.
template <class T>
void write_nifti(const std::filesystem::path& path, const Volume<T>& volume, bool compress = false) {
  write_nifti(path, volume.view(), compress);
}

}  // namespace ENDOCAST_IO_ABI
}  // namespace endocast
