#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <variant>

#include <endocast/analysis/centreline.hpp>
#include <endocast/io/detail/file_io.hpp>
#include <endocast/mesh/surface_extraction.hpp>
#include <endocast/mesh/wall_coverage.hpp>
#include <endocast/render/cleansing_renderer.hpp>

#include "commands.hpp"
#include "input.hpp"
#include "progress.hpp"
#include "render_options.hpp"

namespace endocast::cli {

namespace {
const char* help = R"(Usage: endocast coverage FILE|--phantom --out PATH.json [options]

What an automatic examination sees of the colon wall (wall_coverage.hpp, docs/coverage.md):
the cleansed wall as a mesh (export-mesh's, grown from the whole centreline), then flights
along the centreline antegrade and retrograde, a cleansed frame every --step mm, each marking
the wall its pixels showed within --max-distance and --max-incidence; then a visit of every
unseen patch of at least --visit-area (from along its normal and from the centreline, looking
at it). Writes JSON in the world frame: {"frame": "LPS", "seen_share": {"retrograde": r,
"antegrade": a, "both": b, "after_visits": v}, "unseen_patches": [{"centroid_mm": [x, y, z],
"area_mm2": A, "arc_mm": s, "under_fluid": bool, ...}], "unseen_after_visits": [...], ...}.

Options:
  --out PATH.json        where to write the JSON (required)
  --vtp PATH.vtp         also the wall as VTK XML PolyData with a point array `seen` (0 unseen;
                         bits 1 antegrade, 2 retrograde, 4 on a visit)
  --ascii                the .vtp as text (by default binary: appended, zlib-compressed)
  --step MM              between frames along the centreline (default 2.5)
  --size-px WxH          frame size (default 96x96)
  --pinhole              pinhole instead of the fisheye (equidistant) lens
  --fov DEG              field of view (default 120)
  --max-distance MM      farthest wall a pixel counts as seen (default 50)
  --max-incidence DEG    most oblique view that counts (default 75)
  --tolerance MM         a pixel marks the wall this much beyond its footprint (the rendered
                         surface against the mesh; default 1)
  --visit-area MM2       unseen patches at least this large are visited (default 100)
  --no-visits            the two flights only
  --list-area MM2        patches listed in the JSON, at least this large (default 10; smaller
                         ones are counted)
)";

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int run_coverage(const Arguments& args) {
  const std::string out = args.required("out");
  CoverageParams q;
  q.step_mm = args.number("step", q.step_mm);
  std::tie(q.width, q.height) = size_px_option(args, q.width, q.height);
  q.lens.model = args.has("pinhole") ? Camera::Model::Pinhole : Camera::Model::Fisheye;
  q.lens.fov_degrees = args.number("fov", 120.0);
  q.rule.max_distance_mm = args.number("max-distance", q.rule.max_distance_mm);
  q.rule.max_incidence_degrees = args.number("max-incidence", q.rule.max_incidence_degrees);
  q.rule.tolerance_mm = args.number("tolerance", q.rule.tolerance_mm);
  q.visit_area_mm2 = args.number("visit-area", q.visit_area_mm2);
  if (args.has("no-visits")) q.visit_rounds = 0;
  const double list_area = args.number("list-area", 10.0);
  if (!(list_area >= 0)) throw UsageError("--list-area must be at least 0 mm^2");

  validate_options(q);  // before the input is read: a bad rule costs nothing
  const Input in = load_input(args);
  RenderParams params;
  params.gravity = input_gravity(args, in);
  apply_classifier_options(args, params);
  q.gravity = params.gravity;
  validate_options(params);
  const auto t0 = std::chrono::steady_clock::now();
  const Centreline line = input_centreline(args, in);
  if (line.segments.empty()) throw Error(in.name, "no colon lumen found to examine: " + line.note);
  const CentrelineSegment& path = line.segments.front();
  const double t_line = seconds_since(t0);

  const auto t1 = std::chrono::steady_clock::now();
  ExtractionParams x = ExtractionParams::like(params);
  x.threads = thread_count(args);
  x.seed = glm::dvec3(std::numeric_limits<double>::quiet_NaN());
  x.extra_seeds = line.points();
  WallMesh mesh;
  {
    ProgressLine progress("extracting the wall");
    x.progress = [&](double f) { progress(f); };
    mesh = std::visit([&](const auto& v) { return extract_wall(v, x); }, in.volume);
    progress(1.0);
    progress.finish();
  }
  WallCoverage coverage(mesh);
  const double t_mesh = seconds_since(t1);

  const auto t2 = std::chrono::steady_clock::now();
  CoverageResult r;
  std::visit(
      [&](const auto& volume) {
        using T = typename std::decay_t<decltype(volume)>::value_type;
        const CleansingRenderer<T> renderer(volume, thread_count(args));
        const RenderPlan plan = plan_from_histogram(volume, params.classifier, true);
        ProgressLine progress("flying");
        q.progress = [&](double f) { progress(f); };
        r = examine(coverage, path, q, [&](const Camera& c, std::uint32_t w, std::uint32_t h) {
          return renderer.render(c, w, h, params, plan, false, thread_count(args));
        });
        progress(1.0);
        progress.finish();
      },
      in.volume);
  const double t_fly = seconds_since(t2);

  std::printf("centreline %.1f mm in %.1f s; wall %.0f mm^2, %zu vertices in %.1f s\n", path.length_mm, t_line,
              coverage.area_mm2(), mesh.positions.size(), t_mesh);
  std::printf("flights: %zu frames of %u x %u (%s %.0f degrees) every %.3g mm, %zu visit frames for %zu patches, in %.1f s\n",
              r.frames, q.width, q.height, q.lens.model == Camera::Model::Pinhole ? "pinhole" : "fisheye", q.lens.fov_degrees,
              q.step_mm, r.visits, r.patches_visited, t_fly);
  std::printf("seen: antegrade %.2f %%, retrograde %.2f %%, both %.2f %%, after visits %.2f %%\n", 100 * r.antegrade,
              100 * r.retrograde, 100 * r.both, 100 * r.after_visits);
  auto summary = [&](const char* when, const std::vector<WallPatch>& patches) {
    std::size_t big = 0;
    double area = 0, largest = patches.empty() ? 0.0 : patches.front().area_mm2;
    for (const WallPatch& p : patches) {
      area += p.area_mm2;
      big += p.area_mm2 >= q.visit_area_mm2;
    }
    std::printf("unseen %s: %zu patches, %.0f mm^2 (%zu of at least %.0f mm^2, the largest %.0f mm^2)\n", when, patches.size(),
                area, big, q.visit_area_mm2, largest);
  };
  summary("after both flights", r.unseen_after_flights);
  summary("after the visits", r.unseen_after_visits);
  std::printf("total %.1f s\n", seconds_since(t0));
  {
    detail::AtomicOutputFile f(out);
    f.write(coverage_json(r, q, list_area));
    f.write("\n");
    if (args.has("vtp")) {
      detail::AtomicOutputFile v(args.required("vtp"));
      v.write(coverage_vtp(coverage, args.has("ascii") ? detail::VtpEncoding::Ascii : detail::VtpEncoding::Binary));
      f.close();
      v.commit();
    }
    f.commit();
  }
  std::printf("wrote %s%s%s\n", out.c_str(), args.has("vtp") ? " and " : "", args.has("vtp") ? args.required("vtp").c_str() : "");
  return 0;
}

Command coverage_command() {
  return {"coverage", "what an automatic examination sees of the colon wall, both ways and after visits (JSON, VTK PolyData)",
          std::string(help) + "\n" + gravity_options_help() + "\n" + classifier_options_help(), true,
          names(names(names(centreline_option_names(), classifier_option_names()), gravity_option_names()),
                {"out", "vtp", "step", "size-px", "fov", "max-distance", "max-incidence", "tolerance", "visit-area", "list-area"}),
          {"pinhole", "no-visits", "no-half-maximum", "ascii"}, run_coverage};
}

}  // namespace endocast::cli
