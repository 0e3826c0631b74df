#pragma once
/// @file mesh_export.hpp
/// @brief Writes a `WallMesh` through OpenMesh as PLY (ASCII or binary), OBJ, OFF or STL, or as
/// VTK XML PolyData (.vtp), and counts its boundary edges and the non-manifold faces it leaves out. Needs the endocast::openmesh CMake
/// target (Debian's libopenmesh-dev); the core never includes OpenMesh.
///
/// PLY keeps per-vertex normals and the float properties k1, k2, p, wall (0 in air, 1 under
/// fluid) and reconstructed (0 or 1), which MeshLab, ParaView and Blender read as vertex
/// attributes; vtkPLYReader (ParaView, 3D Slicer) reads only the normals of a PLY, so `.vtp`
/// carries the same as point arrays (Normals, k1, k2, p, wall, reconstructed) that VTK reads;
/// OBJ and OFF keep positions and normals; STL positions only. The file is written
/// under a temporary name with the same extension and renamed when complete.

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Core/System/omstream.hh>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include "../io/detail/file_io.hpp"
#include "../detail/text.hpp"
#include "../error.hpp"
#include "../io/detail/vtk_xml.hpp"
#include "surface_extraction.hpp"

namespace endocast {

/// The OpenMesh mesh type the exporter builds.
struct EndocastMeshTraits : public OpenMesh::DefaultTraits {
  VertexAttributes(OpenMesh::Attributes::Normal);
};
using OpenMeshWall = OpenMesh::TriMesh_ArrayKernelT<EndocastMeshTraits>;

/// Counts of what the mesh is made of.
struct MeshStatistics {
  std::size_t vertices = 0, faces = 0, boundary_edges = 0;
  std::size_t non_manifold_faces = 0;  ///< faces OpenMesh refused (they would make a complex edge or vertex)
  double area_mm2 = 0;
};

/// Builds the OpenMesh mesh (with the analysis as named vertex properties) and its statistics.
inline OpenMeshWall to_openmesh(const WallMesh& w, MeshStatistics* stats = nullptr) {
  OpenMeshWall mesh;
  std::vector<OpenMeshWall::VertexHandle> handles;
  handles.reserve(w.positions.size());
  for (std::size_t i = 0; i < w.positions.size(); ++i) {
    const auto h = mesh.add_vertex(OpenMeshWall::Point(w.positions[i].x, w.positions[i].y, w.positions[i].z));
    mesh.set_normal(h, OpenMeshWall::Normal(w.normals[i].x, w.normals[i].y, w.normals[i].z));
    handles.push_back(h);
  }
  MeshStatistics s;
  omerr().disable();  // each refused face would print a line; they are counted instead
  for (const auto& t : w.triangles) {
    const auto f = mesh.add_face(handles[t.x], handles[t.y], handles[t.z]);
    if (!f.is_valid()) ++s.non_manifold_faces;
  }
  omerr().enable();
  const char* names[] = {"k1", "k2", "p", "wall", "reconstructed"};
  for (int k = 0; k < 5; ++k) {
    OpenMesh::VPropHandleT<float> prop;
    mesh.add_property(prop, names[k]);
    mesh.property(prop).set_persistent(true);
    for (std::size_t i = 0; i < w.positions.size(); ++i) {
      const float v = k == 0 ? w.k1[i] : k == 1 ? w.k2[i] : k == 2 ? w.p[i] : k == 3 ? float(w.wall[i]) : float(w.reconstructed[i]);
      mesh.property(prop, handles[i]) = v;
    }
  }
  s.vertices = mesh.n_vertices();
  s.faces = mesh.n_faces();
  for (const auto& e : mesh.edges()) s.boundary_edges += e.is_boundary();
  for (const auto& f : mesh.faces()) {
    auto it = f.vertices().begin();
    const auto a = mesh.point(*it++), b = mesh.point(*it++), c = mesh.point(*it);
    s.area_mm2 += 0.5 * double(((b - a) % (c - a)).norm());
  }
  if (stats) *stats = s;
  return mesh;
}

/// How to write.
struct MeshWriteOptions {
  bool binary = false;     ///< PLY and STL
  bool ascii_vtp = false;  ///< .vtp as text; by default binary (appended, zlib-compressed when built with zlib)
};

/// The mesh as VTK XML PolyData: the faces OpenMesh keeps (the same as the other formats), with
/// point arrays Normals (3), k1, k2 (1/mm), p, wall and reconstructed (Int8 masks, so that a
/// mapper colours them through its lookup table), as ParaView and 3D Slicer read them.
inline std::string wall_mesh_vtp(const WallMesh& w, const OpenMeshWall& kept,
                                 detail::VtpEncoding encoding = detail::VtpEncoding::Binary) {
  std::vector<glm::dvec3> points(w.positions.begin(), w.positions.end());
  std::vector<std::vector<std::uint32_t>> polys;
  polys.reserve(kept.n_faces());
  for (const auto& f : kept.faces()) {
    std::vector<std::uint32_t> ids;
    for (const auto& v : f.vertices()) ids.push_back(std::uint32_t(v.idx()));
    polys.push_back(std::move(ids));
  }
  detail::VtpArray normals{"Normals", "Float32", 3, {}}, k1{"k1", "Float32", 1, {}}, k2{"k2", "Float32", 1, {}},
      p{"p", "Float32", 1, {}}, wall{"wall", "Int8", 1, {}}, reconstructed{"reconstructed", "Int8", 1, {}};
  for (std::size_t i = 0; i < w.positions.size(); ++i) {
    for (int a = 0; a < 3; ++a) normals.values.push_back(double(w.normals[i][a]));
    k1.values.push_back(double(w.k1[i])), k2.values.push_back(double(w.k2[i])), p.values.push_back(double(w.p[i]));
    wall.values.push_back(double(w.wall[i])), reconstructed.values.push_back(double(w.reconstructed[i]));
  }
  return detail::vtp_document(points, polys, false, {normals, k1, k2, p, wall, reconstructed}, encoding);
}

/// Writes the mesh; the format comes from the extension (.ply, .obj, .off, .stl, .vtp). Returns
/// what was written and what was left out (`MeshStatistics::non_manifold_faces`, faces that
/// would make a complex edge or vertex; `boundary_edges` of the rest).
inline MeshStatistics write_mesh(const std::filesystem::path& path, const WallMesh& w, const MeshWriteOptions& options = {}) {
  const std::string name = path.string();
  const std::string ext = detail::lower(path.extension().string());
  if (ext != ".ply" && ext != ".obj" && ext != ".off" && ext != ".stl" && ext != ".vtp")
    throw Error(name, "unknown mesh format: expected .ply, .obj, .off, .stl or .vtp");
  detail::check_replaceable(path);
  if (w.triangles.empty()) throw Error(name, "the mesh is empty");
  MeshStatistics stats;
  OpenMeshWall mesh = to_openmesh(w, &stats);
  if (ext == ".vtp") {
    detail::AtomicOutputFile out(path);
    out.write(wall_mesh_vtp(w, mesh, options.ascii_vtp ? detail::VtpEncoding::Ascii : detail::VtpEncoding::Binary));
    out.commit();
    return stats;
  }
  OpenMesh::IO::Options opt = OpenMesh::IO::Options::Default;
  if (ext != ".stl") opt += OpenMesh::IO::Options::VertexNormal;  // STL has face normals only
  if (ext == ".ply") opt += OpenMesh::IO::Options::Custom;
  if (options.binary && (ext == ".ply" || ext == ".stl")) opt += OpenMesh::IO::Options::Binary;
  const std::filesystem::path temp = detail::temp_beside(path);
  const int slot = detail::register_temp(temp);
  auto fail = [&](const std::string& why) {
    std::error_code ec;
    std::filesystem::remove(temp, ec);
    detail::unregister_temp(slot);
    throw Error(name, why);
  };
  bool ok = false;
  {
    // through a stream of ours, so that every byte's fate is known before the rename: OpenMesh's
    // own answer does not see a full disk
    std::ofstream out(temp, std::ios::binary);
    if (!out) fail("cannot open for writing: " + std::string(std::strerror(errno)));
    // OpenMesh's writers talk on stdout; keep the tool's own output clean
    std::fflush(stdout);
    omlog().disable();
    ok = OpenMesh::IO::write_mesh(mesh, out, ext.substr(1), opt);
    omlog().enable();
    out.flush();
    ok = ok && out.good();
    out.close();
    ok = ok && !out.fail();
  }
  if (!ok) fail("writing the mesh failed (full disk, file size limit or no permission?); the old file, if any, is kept");
  try {
    detail::commit_temp(temp, path);
  } catch (const Error& e) {
    fail(e.reason());
  }
  detail::unregister_temp(slot);
  return stats;
}

}  // namespace endocast
