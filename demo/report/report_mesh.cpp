// endocast report mesh: the exported colon wall against the phantom's ground truth.

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <endocast/detail/json_writer.hpp>
#include <endocast/detail/parallel.hpp>
#include <endocast/mesh/mesh_export.hpp>
#include <endocast/phantom/phantom.hpp>
#include <endocast/mesh/surface_extraction.hpp>

#include "report.hpp"

namespace endocast::cli {

namespace {
double peak_mib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) / 1024.0;  // kilobytes on Linux
}
std::string f3(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3f", v);
  return b;
}
}  // namespace

int report_mesh(const std::filesystem::path& out_dir, unsigned threads) {
  std::filesystem::create_directories(out_dir / "images");
  ReportPage page("Mesh export: measured on the phantom", "endocast report mesh", threads);
  detail::JsonWriter& j = page.json;
  j.key("phantoms");
  j.array_begin();
  std::string& md = page.markdown;
  md +=
      "The wall is extracted from the phantom's first "
      "pose as the seed; every vertex's distance to the true mucosa is measured. Interface: faces whose three "
      "vertices lie within 0.5 mm of the fluid level and more than 1.5 mm from the mucosa, as a share of the area of "
      "the true air-fluid interface (the level plane inside the lumen, sampled every 0.5 mm). Peak memory: the "
      "process's maximum resident size after the run (the 512 x 512 x 400 row includes the smaller run).\n\n"
      "| phantom | time (s) | peak memory (MiB) | triangles | boundary edges | non-manifold faces | max f(v) - iso (HU) |"
      " distance in air median / 99 % / max (mm) | under fluid | interface area that became mesh |\n"
      "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const glm::u64vec3 size : {glm::u64vec3(256, 256, 256), glm::u64vec3(512, 512, 400)}) {
    PhantomParams params;
    params.size = size;
    const Phantom ph(params);
    const Volume<std::uint16_t> ct = ph.generate(threads);
    ExtractionParams q;
    q.seed = ph.poses().front().position;
    q.gravity = ph.gravity();
    q.threads = threads;
    const auto t0 = std::chrono::steady_clock::now();
    const WallMesh wall = extract_wall(ct, q);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    MeshStatistics st;
    (void)to_openmesh(wall, &st);
    const double memory = peak_mib();
    std::vector<double> dist(wall.positions.size());
    detail::parallel_for(dist.size(), threads, [&](std::uint64_t i) { dist[i] = ph.distance_to_mucosa(glm::dvec3(wall.positions[i])); });
    std::vector<double> air, fluid;
    for (std::size_t i = 0; i < dist.size(); ++i) (wall.wall[i] == std::uint8_t(Wall::Fluid) ? fluid : air).push_back(dist[i]);
    auto stats = [](std::vector<double> v) {
      std::sort(v.begin(), v.end());
      if (v.empty()) return std::array<double, 3>{0, 0, 0};
      return std::array<double, 3>{v[v.size() / 2], v[std::min(v.size() - 1, v.size() * 99 / 100)], v.back()};
    };
    const auto sa = stats(air), sf = stats(fluid);
    // wrong mesh on the interface, against the true interface area
    double wrong = 0;
    for (const auto& t : wall.triangles) {
      bool on = true;
      for (int c = 0; c < 3; ++c)
        on = on && std::abs(ph.height(glm::dvec3(wall.positions[t[c]])) - ph.fluid_level()) < 0.5 && dist[t[c]] > 1.5;
      if (on)
        wrong += 0.5 * glm::length(glm::cross(wall.positions[t.y] - wall.positions[t.x], wall.positions[t.z] - wall.positions[t.x]));
    }
    const glm::dvec3 extent = ph.geometry().extent_mm();
    const glm::dvec3 up = -ph.gravity();
    // the level plane is perpendicular to gravity (the default, supine, +y): sample x and z
    double interface = 0;
    for (double x = 0; x <= extent.x; x += 0.5)
      for (double z = 0; z <= extent.z; z += 0.5) {
        glm::dvec3 p(x, 0, z);
        p += up * (ph.fluid_level() - ph.height(p));
        if (ph.lumen_function(p) < 0) interface += 0.25;
      }
    const std::string tag = std::to_string(size.x) + "x" + std::to_string(size.y) + "x" + std::to_string(size.z);
    char row[600];
    std::snprintf(row, sizeof row, "| %s | %.2f | %.0f | %zu | %zu | %zu | %.2g | %s / %s / %s | %s / %s / %s | %.3f %% (%.1f of %.0f mm^2) |\n",
                  tag.c_str(), seconds, memory, st.faces, st.boundary_edges, st.non_manifold_faces, wall.max_iso_error_hu,
                  f3(sa[0]).c_str(), f3(sa[1]).c_str(), f3(sa[2]).c_str(), f3(sf[0]).c_str(), f3(sf[1]).c_str(), f3(sf[2]).c_str(),
                  interface > 0 ? 100 * wrong / interface : 0.0, wrong, interface);
    md += row;
    std::printf("%s", row);
    j.object_begin();
    j.field("size", tag);
    j.field("seconds", seconds);
    j.field("peak_memory_mib", memory);
    j.field("triangles", double(st.faces));
    j.field("boundary_edges", double(st.boundary_edges));
    j.field("non_manifold_faces", double(st.non_manifold_faces));
    j.field("max_iso_error_hu", wall.max_iso_error_hu);
    j.key("distance_air_mm");
    j.array_begin();
    for (double v : sa) j.number(v);
    j.array_end();
    j.key("distance_fluid_mm");
    j.array_begin();
    for (double v : sf) j.number(v);
    j.array_end();
    j.field("interface_area_share", interface > 0 ? wrong / interface : 0.0);
    j.object_end();
  }
  j.array_end();
  j.object_end();
  md += "\nDistances are given as median / 99th percentile / max over the vertices of each wall.\n";
  write_text(out_dir / "mesh-report.json", j.str() + "\n");
  write_text(out_dir / "mesh-report.md", md);
  std::printf("wrote %s and %s\n", (out_dir / "mesh-report.md").string().c_str(), (out_dir / "mesh-report.json").string().c_str());
  return 0;
}

}  // namespace endocast::cli
