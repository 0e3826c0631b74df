#include "report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>

#include <endocast/detail/file_io.hpp>
#include <endocast/phantom.hpp>

#include "arguments.hpp"
#include "input.hpp"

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

Options:
  --out-dir DIR    where to write (default docs)
  --threads N      threads (default: all cores; the timings run on one)
  --presets LIST   cleansing: comma-separated presets (default: all, docs/phantom.md)
  --quick          cleansing: fisheye only, every 4th pixel, no timing (for iterating)
)";

std::string escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '<') out += "&lt;";
    else if (c == '>') out += "&gt;";
    else if (c == '&') out += "&amp;";
    else out += c;
  }
  return out;
}
}  // namespace

void write_text(const std::filesystem::path& path, const std::string& text) {
  detail::AtomicOutputFile out(path);
  out.write(text);
  out.commit();
}

std::string svg_plot(const std::string& title, const std::string& x_label, const std::string& y_label,
                     const std::vector<PlotSeries>& series) {
  double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (const auto& s : series)
    for (const auto& p : s.points)
      if (p.x > 0 && p.y > 0) {
        x0 = std::min(x0, p.x), x1 = std::max(x1, p.x), y0 = std::min(y0, p.y), y1 = std::max(y1, p.y);
      }
  if (x0 > x1) x0 = 1, x1 = 10, y0 = 1, y1 = 10;
  const double lx0 = std::floor(std::log10(x0)), lx1 = std::ceil(std::log10(x1) + 1e-9);
  const double ly0 = std::floor(std::log10(y0)), ly1 = std::ceil(std::log10(y1) + 1e-9);
  const double W = 900, H = 560, L = 80, R = 300, T = 40, B = 60;
  auto sx = [&](double x) { return L + (std::log10(x) - lx0) / std::max(lx1 - lx0, 1.0) * (W - L - R); };
  auto sy = [&](double y) { return H - B - (std::log10(y) - ly0) / std::max(ly1 - ly0, 1.0) * (H - T - B); };
  char buf[512];
  std::string svg;
  std::snprintf(buf, sizeof buf,
                "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%g\" height=\"%g\" font-family=\"sans-serif\" "
                "font-size=\"11\">\n<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n",
                W, H);
  svg += buf;
  std::snprintf(buf, sizeof buf, "<text x=\"%g\" y=\"22\" font-size=\"15\">%s</text>\n", L, escape(title).c_str());
  svg += buf;
  for (double e = lx0; e <= lx1; ++e) {
    std::snprintf(buf, sizeof buf,
                  "<line x1=\"%.1f\" y1=\"%g\" x2=\"%.1f\" y2=\"%g\" stroke=\"#ddd\"/><text x=\"%.1f\" y=\"%g\" "
                  "text-anchor=\"middle\">1e%d</text>\n",
                  sx(std::pow(10, e)), T, sx(std::pow(10, e)), H - B, sx(std::pow(10, e)), H - B + 16, int(e));
    svg += buf;
  }
  for (double e = ly0; e <= ly1; ++e) {
    std::snprintf(buf, sizeof buf,
                  "<line x1=\"%g\" y1=\"%.1f\" x2=\"%g\" y2=\"%.1f\" stroke=\"#ddd\"/><text x=\"%g\" y=\"%.1f\" "
                  "text-anchor=\"end\">1e%d</text>\n",
                  L, sy(std::pow(10, e)), W - R, sy(std::pow(10, e)), L - 6, sy(std::pow(10, e)) + 4, int(e));
    svg += buf;
  }
  std::snprintf(buf, sizeof buf,
                "<text x=\"%g\" y=\"%g\" text-anchor=\"middle\">%s</text>\n<text x=\"18\" y=\"%g\" "
                "transform=\"rotate(-90 18 %g)\" text-anchor=\"middle\">%s</text>\n",
                L + (W - L - R) / 2, H - 18, escape(x_label).c_str(), T + (H - T - B) / 2, T + (H - T - B) / 2,
                escape(y_label).c_str());
  svg += buf;
  const char* colours[] = {"#c0392b", "#2471a3", "#229954", "#7d3c98"};
  int legend = 0;
  for (std::size_t si = 0; si < series.size(); ++si) {
    const char* c = colours[si % 4];
    std::snprintf(buf, sizeof buf, "<circle cx=\"%g\" cy=\"%d\" r=\"4\" fill=\"%s\"/><text x=\"%g\" y=\"%d\">%s</text>\n",
                  W - R + 20, int(T) + 14 * legend, c, W - R + 30, int(T) + 4 + 14 * legend, escape(series[si].name).c_str());
    svg += buf;
    ++legend;
    for (const auto& p : series[si].points) {
      if (!(p.x > 0 && p.y > 0)) continue;
      std::snprintf(buf, sizeof buf,
                    "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"4\" fill=\"%s\"/><text x=\"%.1f\" y=\"%.1f\" fill=\"%s\" "
                    "font-size=\"9\">%s</text>\n",
                    sx(p.x), sy(p.y), c, sx(p.x) + 6, sy(p.y) - 4, c, escape(p.label).c_str());
      svg += buf;
    }
  }
  svg += "</svg>\n";
  return svg;
}

int report_command(int argc, char** argv) {
  if (wants_help(argc, argv)) {
    std::cout << help;
    return 0;
  }
  const Arguments args(argc, argv, 2, {"out-dir", "threads", "presets"}, {"quick"});
  if (args.positional().size() != 1) throw UsageError("say what to report: kernels or cleansing");
  const std::string what = args.positional()[0];
  const std::filesystem::path out_dir = args.text("out-dir", "docs");
  if (what == "kernels") return report_kernels(out_dir, thread_count(args));
  if (what == "cleansing") {
    std::vector<std::string> presets;
    const std::string list = args.text("presets", "");
    for (std::size_t a = 0; a < list.size();) {
      const std::size_t b = std::min(list.find(',', a), list.size());
      presets.push_back(list.substr(a, b - a));
      a = b + 1;
    }
    if (presets.empty()) presets = phantom_preset_names();
    for (const auto& p : presets) {
      try {
        (void)phantom_preset(p);
      } catch (const Error& e) {
        throw UsageError(e.what());
      }
    }
    return report_cleansing(out_dir, thread_count(args), presets, args.has("quick"));
  }
#if ENDOCAST_CLI_WITH_OPENMESH
  if (what == "mesh") return report_mesh(out_dir, thread_count(args));
#endif
  throw UsageError("unknown report '" + what + "' (kernels, cleansing, mesh)");
}

}  // namespace endocast::cli
