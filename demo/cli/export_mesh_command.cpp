#include <chrono>
#include <cstdio>
#include <iostream>
#include <limits>
#include <variant>

#include <endocast/analysis/centreline.hpp>
#include <endocast/mesh/mesh_export.hpp>
#include <endocast/mesh/surface_extraction.hpp>

#include "commands.hpp"
#include "input.hpp"
#include "progress.hpp"
#include "render_options.hpp"

namespace endocast::cli {

namespace {
const char* help = R"(Usage: endocast export-mesh FILE|--phantom OUT.{ply,obj,off,stl,vtp} [options]

Extracts the colon wall as the cleansing sees it (the wall in air and the wall under tagged
fluid, without the air-fluid surface between them), vertices refined onto the tricubic
B-spline iso-surface, and writes it through OpenMesh. PLY keeps per-vertex normals and the
properties k1, k2, p, wall (0 air, 1 fluid) and reconstructed.

Options:
  --seed X,Y,Z     a world point (mm) in the lumen (default: the phantom's first pose; for a
                   file, every point of the lumen's centreline, found as `endocast
                   centreline` finds it, with its options --air, --fluid, --cell,
                   --min-volume, --core, --max-gap)
  --binary         binary PLY or STL
  --ascii          .vtp as text (by default binary: appended, zlib-compressed)
)";
}  // namespace

int run_export_mesh(const Arguments& args) {
  const auto split = args.split_last("output mesh file");
  const std::string& out = split.first;
  const Input in = load_input(split.second);
  ExtractionParams q = ExtractionParams::like(classifier_params(args, in));  // the renderer's classifier
  q.threads = thread_count(args);
  if (args.has("seed")) {
    q.seed = args.vec3("seed", {0, 0, 0});
  } else if (in.phantom) {
    q.seed = in.phantom->poses().front().position;
  } else {  // the lumen found as the centreline finds it: every point of it seeds the flood fill
    const Centreline line = input_centreline(args, in);
    if (line.segments.empty())
      throw Error(in.name, "no colon lumen found to mesh (" + line.note + "); give a point in the lumen with --seed X,Y,Z");
    q.seed = glm::dvec3(std::numeric_limits<double>::quiet_NaN());
    q.extra_seeds = line.points();
    std::printf("lumen: %zu centreline segment%s, %.0f mm, as seeds\n", line.segments.size(), line.segments.size() == 1 ? "" : "s",
                line.segments.front().length_mm);
  }
  const auto t0 = std::chrono::steady_clock::now();
  ProgressLine progress("extracting the wall");
  q.progress = [&](double f) { progress(f); };
  const WallMesh mesh = std::visit([&](const auto& v) { return extract_wall(v, q); }, in.volume);
  progress(1.0);
  progress.finish();
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const MeshStatistics st = write_mesh(out, mesh, {args.has("binary"), args.has("ascii")});
  std::size_t fluid = 0;
  for (auto w : mesh.wall) fluid += w == std::uint8_t(Wall::Fluid);
  std::printf("extracted in %.2f s: %zu vertices (%zu under fluid), %zu faces, %.0f mm^2; %zu boundary edges "
              "(the fluid line, and the ends of the lumen), %zu non-manifold faces left out; max |f(v) - iso| %.2g HU\n",
              s, st.vertices, fluid, st.faces, st.area_mm2, st.boundary_edges, st.non_manifold_faces, mesh.max_iso_error_hu);
  std::printf("wrote %s\n", out.c_str());
  return 0;
}

Command export_mesh_command() {
  return {"export-mesh", "the cleansed colon wall as a mesh (PLY, OBJ, OFF, STL, VTK .vtp) through OpenMesh", std::string(help) + "\n" + classifier_options_help(), true, names(names(classifier_option_names(), centreline_option_names()), {"seed", "point-spacing"}), {"binary", "ascii", "no-half-maximum"}, run_export_mesh};
}

}  // namespace endocast::cli
