// Getting started, step 3: extract the cleansed colon wall of a small phantom as a mesh with
// per-vertex curvature and write it through OpenMesh (PLY keeps k1, k2, p and the masks).
// Usage: first_mesh [OUT.ply] (first_mesh.ply in the current folder by default)
#include <endocast/mesh/mesh_export.hpp>
#include <endocast/phantom/phantom.hpp>
#include <endocast/mesh/surface_extraction.hpp>

#include <cstdio>
#include <filesystem>

int main(int argc, char** argv) {
  if (argc > 2) {
    std::fprintf(stderr, "usage: first_mesh [OUT.ply]\n");
    return 2;
  }
  const std::filesystem::path out = argc == 2 ? argv[1] : "first_mesh.ply";
  endocast::PhantomParams params;
  params.size = {96, 96, 128};
  params.spacing = {1.5, 1.5, 1.5};
  const endocast::Phantom phantom(params);
  const endocast::Volume<std::uint16_t> ct = phantom.generate();

  endocast::ExtractionParams q;
  q.seed = phantom.poses().front().position;  // any point in the lumen
  q.gravity = phantom.gravity();
  const endocast::WallMesh wall = endocast::extract_wall(ct, q);
  std::size_t under_fluid = 0;
  for (auto r : wall.reconstructed) under_fluid += r;
  std::printf("%zu vertices (%zu under tagged fluid), %zu triangles, largest |f - iso| %.2g HU\n", wall.positions.size(),
              under_fluid, wall.triangles.size(), wall.max_iso_error_hu);
  try {
    const endocast::MeshStatistics s = endocast::write_mesh(out, wall);
    std::printf("wrote %s: %zu triangles (%zu non-manifold left out), area %.0f mm^2, %zu boundary edges\n",
                out.filename().c_str(), s.faces, s.non_manifold_faces, s.area_mm2, s.boundary_edges);
  } catch (const endocast::Error& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}
