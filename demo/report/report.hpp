#pragma once
// The report generators of `endocast report ...` (demo/cli/report_command.cpp runs them):
// measurements written into docs/ as tables, plots (SVG) and JSON. A library beside the tool,
// so that the installed tool's core holds the commands only.

#include <filesystem>
#include <string>
#include <vector>

#include <endocast/detail/json_writer.hpp>

namespace endocast::cli {

int report_kernels(const std::filesystem::path& out_dir, unsigned threads);
int report_cleansing(const std::filesystem::path& out_dir, unsigned threads, const std::vector<std::string>& presets,
                     bool quick);
int report_mesh(const std::filesystem::path& out_dir, unsigned threads);
int report_volume_cleansing(const std::filesystem::path& out_dir, unsigned threads, const std::vector<std::string>& presets);
int report_polyps(const std::filesystem::path& out_dir, unsigned threads, const std::vector<std::string>& presets);

/// A report's JSON, its top-level object open and its first key, "command", set to `command`.
detail::JsonWriter report_json(const std::string& command);

/// One report as it is written: its JSON (top-level object open, "command" and "threads" set)
/// and its Markdown page, begun with "# TITLE" and the line saying which command made it, on
/// what and on how many threads (0 = all cores, resolved), ending in a space for the page's own
/// description.
struct ReportPage {
  ReportPage(const std::string& title, const std::string& command, unsigned threads);
  unsigned threads;
  detail::JsonWriter json;
  std::string markdown;
};

/// Writes text through a temporary file and a rename.
void write_text(const std::filesystem::path& path, const std::string& text);

struct PlotPoint {
  double x, y;
  std::string label;
};
struct PlotSeries {
  std::string name;
  std::vector<PlotPoint> points;
};
/// A log-log scatter plot with labelled points, as SVG.
std::string svg_plot(const std::string& title, const std::string& x_label, const std::string& y_label,
                     const std::vector<PlotSeries>& series);

}  // namespace endocast::cli
