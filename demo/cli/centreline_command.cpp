#include <chrono>
#include <cstdio>
#include <iostream>
#include <optional>
#include <string>
#include <variant>

#include <endocast/analysis/centreline.hpp>
#include <endocast/io/detail/file_io.hpp>

#include "commands.hpp"
#include "input.hpp"

namespace endocast::cli {

namespace {
const char* help = R"(Usage: endocast centreline FILE|--phantom --out PATH.json [options]

Finds the colon lumen (air and the tagged fluid connected to it; the air around the body, lung
bases and components under --min-volume left out) and its centreline through the fluid pools as
one ordered path: from the lowest end (the rectum) through every loop's core, joined through
narrowings and across collapsed segments (each such gap reported), never across loops that
touch (centreline.hpp, docs/centreline.md). Writes JSON in the world frame: {"frame": "LPS",
"start": "rectum", "end": "caecum", "gaps": [{"from_mm": [x, y, z], "to_mm": [x, y, z],
"length_mm": L, "arc_mm": s}], "segments": [{"points_mm": [[x, y, z], ...], "length_mm": L,
"volume_ml": V}]}: the first segment is the path, the others what could not be joined to it,
longest first; points at most 1 mm apart.

Options:
  --out PATH.json      where to write the JSON (required)
  --vtp PATH.vtp       also a VTK XML PolyData polyline (ParaView, 3D Slicer)
  --ascii              the .vtp as text (by default binary: appended, zlib-compressed)
  --markups PATH.mrk.json
                       also a 3D Slicer Markups curve per segment (LPS), control points
                       every --markups-spacing mm (default 5)
  --seed X,Y,Z         keep only the lumen component nearest to this world point (mm)
  --air HU             air below this (default -500)
  --fluid HU           tagged fluid above this, when connected to air (default 200)
  --cell MM            working grid (default 1.5)
  --min-volume ML      smaller components are left out (default 20)
  --point-spacing MM   between points (default 0.75, at most 1)
  --core MM            a loop's core: lumen at least this far from the wall (default 4.5)
  --max-gap MM         ends farther apart across closed lumen are not joined (default 120)
)";
}  // namespace

int run_centreline(const Arguments& args) {
  const std::string out = args.required("out");
  const double spacing = args.number("markups-spacing", 5.0);
  if (!(spacing >= 0.5 && spacing <= 100)) throw UsageError("--markups-spacing must be 0.5..100 mm");
  const Input in = load_input(args);
  const auto t0 = std::chrono::steady_clock::now();
  const Centreline c = input_centreline(args, in);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (c.segments.empty()) throw Error(in.name, "no colon lumen found: " + c.note);
  std::printf("centreline %zu segment%s in %.2f s%s%s\n", c.segments.size(), c.segments.size() == 1 ? "" : "s", s,
              c.note.empty() ? "" : "; ", c.note.c_str());
  for (std::size_t k = 0; k < c.segments.size(); ++k) {
    std::printf("  segment %zu: %.1f mm, %zu points, lumen %.1f ml", k, c.segments[k].length_mm,
                c.segments[k].points_mm.size(), c.segments[k].volume_ml);
    if (k == 0 && !c.start_name.empty()) std::printf(", from the %s to the %s", c.start_name.c_str(), c.end_name.c_str());
    std::printf("\n");
  }
  for (const CentrelineGap& g : c.gaps)
    std::printf("  gap at %.0f mm: %.1f mm across closed lumen, (%.1f, %.1f, %.1f) to (%.1f, %.1f, %.1f)\n", g.arc_mm,
                g.length_mm, g.from.x, g.from.y, g.from.z, g.to.x, g.to.y, g.to.z);
  {
    detail::AtomicOutputFile f(out);
    f.write(centreline_json(c));
    f.write("\n");
    // every file complete before any replaces its old one
    std::optional<detail::AtomicOutputFile> vtp, markups;
    if (args.has("vtp")) {
      vtp.emplace(args.required("vtp"));
      vtp->write(centreline_vtp(c, args.has("ascii") ? detail::VtpEncoding::Ascii : detail::VtpEncoding::Binary));
      vtp->close();
    }
    if (args.has("markups")) {
      markups.emplace(args.required("markups"));
      markups->write(centreline_markups_json(c, spacing));
      markups->write("\n");
      markups->close();
    }
    f.close();
    if (vtp) vtp->commit();
    if (markups) markups->commit();
    f.commit();
  }
  std::string written = out;
  for (const char* extra : {"vtp", "markups"})
    if (args.has(extra)) written += " and " + args.required(extra);
  std::printf("wrote %s\n", written.c_str());
  return 0;
}

Command centreline_command() {
  return {"centreline", "the colon lumen's centreline per segment, as JSON (and VTK PolyData)", help, true, names(centreline_option_names(), {"out", "vtp", "markups", "markups-spacing"}), {"ascii"}, run_centreline};
}

}  // namespace endocast::cli
