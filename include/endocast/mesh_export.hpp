#pragma once
/// @file mesh_export.hpp
/// @brief Writes a `WallMesh` through OpenMesh as PLY (ASCII or binary), OBJ, OFF or STL, and
/// counts its boundary edges and non-manifold elements. Needs the endocast::openmesh CMake
/// target (Debian's libopenmesh-dev); the core never includes OpenMesh.
///
/// PLY keeps per-vertex normals and the float properties k1, k2, p, wall (0 in air, 1 under
/// fluid) and reconstructed (0 or 1), which MeshLab, ParaView and Blender read as vertex
/// attributes; OBJ and OFF keep positions and normals; STL positions only. The file is written
/// under a temporary name with the same extension and renamed when complete.

#include <OpenMesh/Core/IO/MeshIO.hh>
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>
#include <OpenMesh/Core/System/omstream.hh>

#include <cstdio>
#include <filesystem>
#include <random>
#include <string>

#include "detail/text.hpp"
#include "error.hpp"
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
  bool binary = false;  ///< PLY and STL
};

/// Writes the mesh; the format comes from the extension (.ply, .obj, .off, .stl).
inline MeshStatistics write_mesh(const std::filesystem::path& path, const WallMesh& w, const MeshWriteOptions& options = {}) {
  const std::string name = path.string();
  const std::string ext = detail::lower(path.extension().string());
  if (ext != ".ply" && ext != ".obj" && ext != ".off" && ext != ".stl")
    throw Error(name, "unknown mesh format: expected .ply, .obj, .off or .stl");
  const auto parent = path.parent_path();
  std::error_code ec;
  if (!parent.empty() && !std::filesystem::is_directory(parent, ec))
    throw Error(name, "cannot write: folder " + parent.string() + " does not exist");
  if (w.triangles.empty()) throw Error(name, "the mesh is empty");
  MeshStatistics stats;
  OpenMeshWall mesh = to_openmesh(w, &stats);
  OpenMesh::IO::Options opt = OpenMesh::IO::Options::Default;
  if (ext != ".stl") opt += OpenMesh::IO::Options::VertexNormal;  // STL has face normals only
  if (ext == ".ply") opt += OpenMesh::IO::Options::Custom;
  if (options.binary && (ext == ".ply" || ext == ".stl")) opt += OpenMesh::IO::Options::Binary;
  std::random_device rd;
  std::filesystem::path temp = path;
  temp.replace_extension(".endocast-tmp-" + std::to_string(rd()) + ext);
  // OpenMesh's writers talk on stdout; keep the tool's own output clean
  std::fflush(stdout);
  omlog().disable();
  const bool ok = OpenMesh::IO::write_mesh(mesh, temp.string(), opt);
  omlog().enable();
  std::filesystem::rename(temp, path, ec);
  if (!ok || ec) {
    std::filesystem::remove(temp, ec);
    throw Error(name, ok ? "cannot rename the finished file into place" : "OpenMesh could not write the file (full disk or no permission?)");
  }
  return stats;
}

}  // namespace endocast
