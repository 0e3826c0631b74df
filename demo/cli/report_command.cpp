// `endocast report WHAT`: runs the report generators (demo/report/, the library endocast_reports).

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include <endocast/error.hpp>
#include <endocast/phantom/phantom.hpp>

#include "commands.hpp"
#include "input.hpp"
#include "report.hpp"

namespace endocast::cli {

namespace {
const char* help = R"(Usage: endocast report WHAT [options]

Measures error against run time and writes a table (.md), a plot (.svg) and the figures (.json).

WHAT:
  kernels    every filter kind in float and double, the GPU formulation with exact and 8-bit
             weights, and hit refinement by bisection and Illinois at several step counts
  cleansing  the cleansing ray program (default and the paper's classifier) against the plain
             iso-surface on every evaluation pose of every phantom preset, both lenses: false
             surfaces, residual level, wall inside fluid, false cleansing, surface and normal
             errors, polyps, time, and error against run time over the knobs
  mesh       the exported wall against the ground truth: distances, interface area that became
             mesh, triangles, boundary edges, time and peak memory
  cleanse    the cleansed volume (`endocast cleanse`) against the ground truth on every preset,
             the whole colon included: its -500 HU surface under the fluid, tagged voxels
             left, how far the changes reach, time
  polyps     the polyp candidates (`endocast polyps`) against the phantom's polyps on every
             preset, the whole colon included: FROC (sensitivity per size class against false
             positives per scan as the threshold moves), what the false positives lie on, the
             size error, time

Options:
  --out-dir DIR    where to write (default docs)
  --threads N      threads (default: all cores; the timings run on one)
  --presets LIST   cleansing, cleanse, polyps: comma-separated presets (default: all,
                   docs/phantom.md; cleanse and polyps: the whole-colon ones too)
  --quick          cleansing: fisheye only, every 4th pixel, no timing (for iterating)
)";

int run_report(const Arguments& args) {
  if (args.positional().size() != 1) throw UsageError("say what to report: kernels, cleansing, cleanse, polyps or mesh");
  const std::string what = args.positional()[0];
  const std::filesystem::path out_dir = args.text("out-dir", "docs");
  if (what == "kernels") return report_kernels(out_dir, thread_count(args));
  if (what == "cleansing" || what == "cleanse" || what == "polyps") {
    std::vector<std::string> presets;
    const std::string list = args.text("presets", "");
    for (std::size_t a = 0; a < list.size();) {
      const std::size_t b = std::min(list.find(',', a), list.size());
      presets.push_back(list.substr(a, b - a));
      a = b + 1;
    }
    if (presets.empty()) {
      presets = phantom_preset_names();
      if (what != "cleansing") presets.insert(presets.end(), whole_colon_preset_names().begin(), whole_colon_preset_names().end());
    }
    for (const auto& p : presets) {
      try {
        (void)phantom_preset(p);
      } catch (const Error& e) {
        throw UsageError(e.what());
      }
    }
    if (what == "cleanse") return report_volume_cleansing(out_dir, thread_count(args), presets);
    if (what == "polyps") return report_polyps(out_dir, thread_count(args), presets);
    return report_cleansing(out_dir, thread_count(args), presets, args.has("quick"));
  }
#if ENDOCAST_CLI_WITH_OPENMESH
  if (what == "mesh") return report_mesh(out_dir, thread_count(args));
#endif
  throw UsageError("unknown report '" + what + "' (kernels, cleansing, cleanse, polyps, mesh)");
}

}  // namespace

Command report_command() {
  return {"report", "measure error against run time and write tables and plots into docs/", help, false,
          {"out-dir", "threads", "presets"}, {"quick"}, run_report};
}

}  // namespace endocast::cli
