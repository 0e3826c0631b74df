#include <chrono>
#include <cstdio>
#include <limits>
#include <optional>
#include <variant>

#include <endocast/analysis/centreline.hpp>
#include <endocast/io/detail/file_io.hpp>
#include <endocast/mesh/polyp_candidates.hpp>
#include <endocast/mesh/surface_extraction.hpp>

#include "commands.hpp"
#include "input.hpp"
#include "progress.hpp"
#include "render_options.hpp"

namespace endocast::cli {

namespace {
const char* help = R"(Usage: endocast polyps FILE|--phantom --out CANDIDATES.json [options]

Polyp candidates on the cleansed colon wall (mesh/polyp_candidates.hpp): the wall extracted as
`export-mesh` extracts it from the lumen's centreline, caps found by shape index and
curvedness, grown into one region per lesion, measured (centre, largest diameter, height, the HU
inside, under fluid or at the fluid line, the nearest centreline arc length) and scored 0..1.
Writes {"frame": "LPS", "candidates": [...]} sorted by score, at the threshold unless --all.

Options:
  --out PATH.json      where to write the candidates (required)
  --vtp PATH.vtp       also each candidate's largest diameter as a line, VTK PolyData
  --ascii              the .vtp as text (by default binary: appended, zlib-compressed)
  --all                every candidate, whatever its score
  --threshold S        the score a candidate needs (default 0.3)
  --min-diameter MM    smallest lesion looked for (default 3)
  --max-diameter MM    largest (default 30)
)";
}  // namespace

int run_polyps(const Arguments& args) {
  const std::string out = args.required("out");
  PolypCandidateParams pp;
  pp.threshold = args.number("threshold", pp.threshold);
  pp.min_diameter_mm = args.number("min-diameter", pp.min_diameter_mm);
  pp.max_diameter_mm = args.number("max-diameter", pp.max_diameter_mm);
  pp.all = args.has("all");
  if (!(pp.threshold >= 0 && pp.threshold <= 1)) throw UsageError("--threshold must be 0..1");
  if (!(pp.min_diameter_mm > 0 && pp.max_diameter_mm > pp.min_diameter_mm && pp.max_diameter_mm <= 200))
    throw UsageError("--min-diameter and --max-diameter must satisfy 0 < min < max <= 200 mm");
  const Input in = load_input(args);
  ExtractionParams q = ExtractionParams::like(classifier_params(args, in));
  q.threads = thread_count(args);
  pp.threads = q.threads;
  const auto t0 = std::chrono::steady_clock::now();
  const Centreline line = input_centreline(args, in);
  if (line.segments.empty()) throw Error(in.name, "no colon lumen found to look for polyps in (" + line.note + ")");
  q.seed = glm::dvec3(std::numeric_limits<double>::quiet_NaN());
  q.extra_seeds = line.points();
  ProgressLine progress("extracting the wall");
  q.progress = [&](double f) { progress(f); };
  const WallMesh mesh = std::visit([&](const auto& v) { return extract_wall(v, q); }, in.volume);
  progress(1.0);
  progress.finish();
  const std::vector<PolypCandidate> candidates =
      std::visit([&](const auto& v) { return find_polyp_candidates(mesh, v, line, pp); }, in.volume);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("%zu candidate%s%s in %.2f s (centreline, wall of %zu vertices, candidates)\n", candidates.size(),
              candidates.size() == 1 ? "" : "s", pp.all ? "" : (" at score >= " + detail::format_g(pp.threshold)).c_str(), s,
              mesh.positions.size());
  for (std::size_t k = 0; k < candidates.size(); ++k) {
    const PolypCandidate& c = candidates[k];
    std::printf("  %2zu  score %.2f  %4.1f mm x %4.1f mm, %4.1f mm high  at (%.1f, %.1f, %.1f) LPS, arc %.0f mm%s%s%s\n", k + 1,
                c.score, c.diameter_mm, c.width_mm, c.height_mm, c.centre_mm.x, c.centre_mm.y, c.centre_mm.z, c.arc_mm,
                c.under_fluid ? ", under fluid" : c.at_fluid_line ? ", at the fluid line" : "",
                c.near_resolution ? ", a head smaller than the scan resolves (larger than measured)" : "",
                c.ileocaecal_valve ? ", taken for the ileocaecal valve" : "");
  }
  {
    detail::AtomicOutputFile f(out);
    f.write(polyp_candidates_json(candidates, pp.all ? 0.0 : pp.threshold));
    f.write("\n");
    std::optional<detail::AtomicOutputFile> vtp;
    if (args.has("vtp")) {
      vtp.emplace(args.required("vtp"));
      vtp->write(polyp_candidates_vtp(candidates, args.has("ascii") ? detail::VtpEncoding::Ascii : detail::VtpEncoding::Binary));
      vtp->close();
    }
    f.close();
    if (vtp) vtp->commit();
    f.commit();
  }
  std::printf("wrote %s%s\n", out.c_str(), args.has("vtp") ? (" and " + args.required("vtp")).c_str() : "");
  return 0;
}

Command polyps_command() {
  return {"polyps", "polyp candidates on the cleansed wall, measured and scored, as JSON (and VTK PolyData)",
          std::string(help) + "\n" + classifier_options_help(), true,
          names(names(classifier_option_names(), centreline_option_names()), {"out", "vtp", "threshold", "min-diameter", "max-diameter"}),
          {"all", "ascii"}, run_polyps};
}

}  // namespace endocast::cli
