#pragma once
// VTK XML PolyData (.vtp): points, polylines or triangles, and named point arrays, as ParaView,
// 3D Slicer and vtkXMLPolyDataReader read them; shared by the mesh, coverage and centreline
// writers. Binary by default: the arrays appended raw after the XML, each block compressed as
// vtkZLibDataCompressor does when endocast is built with zlib (header_type UInt64); ASCII on
// request. Mask arrays are stored as Int8, not UInt8: a VTK mapper takes unsigned char scalars
// as colours (0 and 1 are black), any other type through its lookup table.

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "../encoding.hpp"
#include "zlib_codec.hpp"

namespace endocast::detail {

struct VtpArray {
  std::string name;
  std::string type = "Float32";  // VTK's type name: Float32, Float64, Int8, Int32, Int64
  int components = 1;
  std::vector<double> values;  // components per point, points in order
};

enum class VtpEncoding : std::uint8_t {
  Binary,  ///< appended raw, zlib-compressed blocks when built with zlib
  Ascii,   ///< every number as text (10 times larger; diff-able)
};

namespace vtp {

inline void append_value(std::vector<unsigned char>& out, const std::string& type, double v) {
  auto put = [&out](auto x) {
    unsigned char b[sizeof x];
    std::memcpy(b, &x, sizeof x);
    if (native_endian() == Endian::Big) std::reverse(b, b + sizeof x);
    out.insert(out.end(), b, b + sizeof x);
  };
  if (type == "Float32") put(float(v));
  else if (type == "Float64") put(v);
  else if (type == "Int8") put(std::int8_t(v));
  else if (type == "UInt8") put(std::uint8_t(v));
  else if (type == "Int32") put(std::int32_t(v));
  else put(std::int64_t(v));
}

// One appended array: its UInt64 header (the byte count, or the compression header
// [blocks, block size, partial last block size, compressed size of each block]) and data.
inline std::vector<unsigned char> appended_block(const std::vector<unsigned char>& raw, bool compress) {
  std::vector<unsigned char> out;
  auto put64 = [&out](std::uint64_t x) { append_value(out, "Int64", double(x)); };
  if (!compress) {
    put64(raw.size());
    out.insert(out.end(), raw.begin(), raw.end());
    return out;
  }
  constexpr std::uint64_t block = 1u << 15;  // VTK's default
  const std::uint64_t blocks = (raw.size() + block - 1) / block;
  std::vector<std::vector<unsigned char>> packed;
  for (std::uint64_t b = 0; b < blocks; ++b) {
    const std::uint64_t begin = b * block, size = std::min<std::uint64_t>(block, raw.size() - begin);
    packed.push_back(deflate_buffer(raw.data() + begin, size, false, "vtp"));
  }
  put64(blocks);
  put64(block);
  put64(raw.size() % block);
  for (const auto& p : packed) put64(p.size());
  for (const auto& p : packed) out.insert(out.end(), p.begin(), p.end());
  return out;
}

inline bool is_integer_type(const std::string& type) { return type.find("Int") != std::string::npos; }

}  // namespace vtp

// `cells` lists each cell's point ids; `lines` picks <Lines> (polylines) over <Polys>.
inline std::string vtp_document(const std::vector<glm::dvec3>& points, const std::vector<std::vector<std::uint32_t>>& cells,
                                bool lines, const std::vector<VtpArray>& arrays, VtpEncoding encoding = VtpEncoding::Binary) {
  const bool binary = encoding == VtpEncoding::Binary, compress = binary && zlib_available;
  std::string out = "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\"";
  if (binary) out += " header_type=\"UInt64\"";
  if (compress) out += " compressor=\"vtkZLibDataCompressor\"";
  out += ">\n<PolyData>\n";
  out += "<Piece NumberOfPoints=\"" + std::to_string(points.size()) + "\" NumberOfVerts=\"0\" NumberOfLines=\"" +
         std::to_string(lines ? cells.size() : 0) + "\" NumberOfStrips=\"0\" NumberOfPolys=\"" +
         std::to_string(lines ? 0 : cells.size()) + "\">\n";
  std::vector<unsigned char> appended;
  char buf[128];
  // one DataArray: its XML element, and its values as text or appended
  auto data_array = [&](const std::string& attributes, const std::string& type, auto&& for_each_value) {
    out += "<DataArray type=\"" + type + "\"" + attributes;
    if (binary) {
      std::vector<unsigned char> raw;
      for_each_value([&](double v) { vtp::append_value(raw, type, v); });
      out += " format=\"appended\" offset=\"" + std::to_string(appended.size()) + "\"/>\n";
      const std::vector<unsigned char> block = vtp::appended_block(raw, compress);
      appended.insert(appended.end(), block.begin(), block.end());
      return;
    }
    out += " format=\"ascii\">\n";
    std::size_t n = 0;
    const bool integer = vtp::is_integer_type(type);
    for_each_value([&](double v) {
      if (integer) std::snprintf(buf, sizeof buf, "%lld ", static_cast<long long>(v));
      else std::snprintf(buf, sizeof buf, "%.9g ", v);
      out += buf;
      if (++n % 12 == 0) out += "\n";
    });
    out += "\n</DataArray>\n";
  };
  out += "<PointData";
  for (const VtpArray& a : arrays)
    if (a.components == 3 && a.name == "Normals") out += " Normals=\"Normals\"";
  out += ">\n";
  for (const VtpArray& a : arrays)
    data_array(" Name=\"" + a.name + "\" NumberOfComponents=\"" + std::to_string(a.components) + "\"", a.type,
               [&](auto&& emit) { for (double v : a.values) emit(v); });
  out += "</PointData>\n<Points>\n";
  data_array(" NumberOfComponents=\"3\"", "Float64", [&](auto&& emit) {
    for (const glm::dvec3& p : points) emit(p.x), emit(p.y), emit(p.z);
  });
  out += "</Points>\n";
  out += lines ? "<Lines>\n" : "<Polys>\n";
  data_array(" Name=\"connectivity\"", "Int64", [&](auto&& emit) {
    for (const auto& cell : cells)
      for (std::uint32_t id : cell) emit(double(id));
  });
  data_array(" Name=\"offsets\"", "Int64", [&](auto&& emit) {
    std::uint64_t offset = 0;
    for (const auto& cell : cells) emit(double(offset += cell.size()));
  });
  out += lines ? "</Lines>\n" : "</Polys>\n";
  out += "</Piece>\n</PolyData>\n";
  if (binary) {
    out += "<AppendedData encoding=\"raw\">\n_";
    out.append(reinterpret_cast<const char*>(appended.data()), appended.size());
    out += "\n</AppendedData>\n";
  }
  out += "</VTKFile>\n";
  return out;
}

}  // namespace endocast::detail
