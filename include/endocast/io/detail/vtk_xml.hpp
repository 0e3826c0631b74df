#pragma once
// VTK XML PolyData (.vtp), ASCII: points, polylines or triangles, and named point arrays. What
// ParaView, 3D Slicer and vtkXMLPolyDataReader read; shared by the mesh and centreline writers.

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

namespace endocast::detail {

struct VtpArray {
  std::string name;
  std::string type = "Float32";  // VTK's type name: Float32, Float64, UInt8, Int32
  int components = 1;
  std::vector<double> values;  // components per point, points in order
};

// `cells` lists each cell's point ids; `lines` picks <Lines> (polylines) over <Polys>.
inline std::string vtp_document(const std::vector<glm::dvec3>& points, const std::vector<std::vector<std::uint32_t>>& cells,
                                bool lines, const std::vector<VtpArray>& arrays) {
  std::string out = "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\">\n<PolyData>\n";
  out += "<Piece NumberOfPoints=\"" + std::to_string(points.size()) + "\" NumberOfVerts=\"0\" NumberOfLines=\"" +
         std::to_string(lines ? cells.size() : 0) + "\" NumberOfStrips=\"0\" NumberOfPolys=\"" +
         std::to_string(lines ? 0 : cells.size()) + "\">\n";
  char buf[128];
  auto number = [&](double v, bool integer) {
    if (integer) std::snprintf(buf, sizeof buf, "%lld ", static_cast<long long>(v));
    else std::snprintf(buf, sizeof buf, "%.9g ", v);
    out += buf;
  };
  out += "<PointData";
  for (const VtpArray& a : arrays)
    if (a.components == 3 && a.name == "Normals") out += " Normals=\"Normals\"";
  out += ">\n";
  for (const VtpArray& a : arrays) {
    out += "<DataArray type=\"" + a.type + "\" Name=\"" + a.name + "\" NumberOfComponents=\"" + std::to_string(a.components) +
           "\" format=\"ascii\">\n";
    const bool integer = a.type.find("Int") != std::string::npos;
    for (std::size_t i = 0; i < a.values.size(); ++i) {
      number(a.values[i], integer);
      if ((i + 1) % 12 == 0) out += "\n";
    }
    out += "\n</DataArray>\n";
  }
  out += "</PointData>\n<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (const glm::dvec3& p : points) {
    std::snprintf(buf, sizeof buf, "%.9g %.9g %.9g\n", p.x, p.y, p.z);
    out += buf;
  }
  out += "</DataArray>\n</Points>\n";
  out += lines ? "<Lines>\n" : "<Polys>\n";
  out += "<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
  std::uint64_t offset = 0;
  std::string offsets;
  for (const auto& cell : cells) {
    for (std::uint32_t id : cell) out += std::to_string(id) + " ";
    out += "\n";
    offset += cell.size();
    offsets += std::to_string(offset) + " ";
  }
  out += "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n" + offsets + "\n</DataArray>\n";
  out += lines ? "</Lines>\n" : "</Polys>\n";
  out += "</Piece>\n</PolyData>\n</VTKFile>\n";
  return out;
}

}  // namespace endocast::detail
