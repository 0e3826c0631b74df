#include <chrono>
#include <cstdio>
#include <iostream>
#include <variant>

#include <endocast/analysis/centreline.hpp>
#include <endocast/io/detail/file_io.hpp>

#include "commands.hpp"
#include "input.hpp"

namespace endocast::cli {

namespace {
const char* help = R"(Usage: endocast centreline FILE|--phantom --out PATH.json [options]

Finds the colon lumen (air and the tagged fluid connected to it; the air around the body, lung
bases and components under --min-volume left out) and its centreline per connected segment,
through the fluid pools (centreline.hpp, docs/centreline.md). Writes JSON in the world frame:
{"frame": "LPS", "segments": [{"points_mm": [[x, y, z], ...], "length_mm": L, "volume_ml": V}]},
longest segment first, points at most 1 mm apart.

Options:
  --out PATH.json      where to write the JSON (required)
  --vtp PATH.vtp       also a VTK XML PolyData polyline (ParaView, 3D Slicer)
  --seed X,Y,Z         keep only the lumen component nearest to this world point (mm)
  --air HU             air below this (default -500)
  --fluid HU           tagged fluid above this, when connected to air (default 200)
  --cell MM            working grid (default 1.5)
  --min-volume ML      smaller components are left out (default 20)
  --point-spacing MM   between points (default 0.75, at most 1)
)";
}  // namespace

int run_centreline(const Arguments& args) {
  const std::string out = args.required("out");
  const Input in = load_input(args);
  const auto t0 = std::chrono::steady_clock::now();
  const Centreline c = input_centreline(args, in);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (c.segments.empty()) throw Error(in.name, "no colon lumen found: " + c.note);
  std::printf("centreline %zu segment%s in %.2f s%s%s\n", c.segments.size(), c.segments.size() == 1 ? "" : "s", s,
              c.note.empty() ? "" : "; ", c.note.c_str());
  for (std::size_t k = 0; k < c.segments.size(); ++k)
    std::printf("  segment %zu: %.1f mm, %zu points, lumen %.1f ml\n", k, c.segments[k].length_mm,
                c.segments[k].points_mm.size(), c.segments[k].volume_ml);
  {
    detail::AtomicOutputFile f(out);
    f.write(centreline_json(c));
    f.write("\n");
    if (args.has("vtp")) {
      detail::AtomicOutputFile v(args.required("vtp"));
      v.write(centreline_vtp(c));
      f.close();
      v.commit();
    }
    f.commit();
  }
  std::printf("wrote %s%s%s\n", out.c_str(), args.has("vtp") ? " and " : "", args.has("vtp") ? args.required("vtp").c_str() : "");
  return 0;
}

Command centreline_command() {
  return {"centreline", "the colon lumen's centreline per segment, as JSON (and VTK PolyData)", help, true, names(centreline_option_names(), {"out", "vtp"}), {}, run_centreline};
}

}  // namespace endocast::cli
