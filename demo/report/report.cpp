#include "report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>

#include <endocast/io/detail/file_io.hpp>
#include <endocast/phantom/phantom.hpp>

#include "arguments.hpp"
#include "input.hpp"

namespace endocast::cli {

namespace {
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

detail::JsonWriter report_json(const std::string& command) {
  detail::JsonWriter j;
  j.object_begin();
  j.field("command", command);
  return j;
}

void write_text(const std::filesystem::path& path, const std::string& text) { detail::write_text_file(path, text); }

ReportPage::ReportPage(const std::string& title, const std::string& command, unsigned threads_asked)
    : threads(detail::resolve_threads(threads_asked)), json(report_json(command)),
      markdown("# " + title + "\n\nMade by `" + command + "` (Release build, the project's 2-core Debian 12 machine, " +
               std::to_string(threads) + " threads). ") {
  json.field("threads", double(threads));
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
  const double W = 900, H = 560, L = 80, R = 30, T = 40, B = 60;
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
  // labels go where they overlap no other label, point or the legend: the first free place of
  // rings around the point (with a leader line when away from it); none free leaves it unlabelled
  struct Box {
    double x0, y0, x1, y1;
  };
  std::vector<Box> taken;
  auto overlaps = [&](const Box& b) {
    if (b.x0 < L || b.x1 > W - R || b.y0 < T || b.y1 > H - B) return true;
    for (const Box& t : taken)
      if (b.x0 < t.x1 && t.x0 < b.x1 && b.y0 < t.y1 && t.y0 < b.y1) return true;
    return false;
  };
  // the legend, inside the plot's upper right corner
  double legend_width = 0;
  for (const auto& s : series) legend_width = std::max(legend_width, 6.2 * double(s.name.size()));
  const double lx = W - R - legend_width - 30, ly = T + 8;
  taken.push_back({lx - 6, ly - 6, W - R, ly + 14.0 * double(series.size()) + 2});
  svg += "<rect x=\"" + std::to_string(lx - 6) + "\" y=\"" + std::to_string(ly - 6) + "\" width=\"" +
         std::to_string(legend_width + 34) + "\" height=\"" + std::to_string(14.0 * double(series.size()) + 8) +
         "\" fill=\"white\" stroke=\"#bbb\"/>\n";
  for (std::size_t si = 0; si < series.size(); ++si) {
    std::snprintf(buf, sizeof buf, "<circle cx=\"%g\" cy=\"%g\" r=\"4\" fill=\"%s\"/><text x=\"%g\" y=\"%g\">%s</text>\n",
                  lx + 4, ly + 14.0 * double(si) + 2, colours[si % 4], lx + 14, ly + 14.0 * double(si) + 6,
                  escape(series[si].name).c_str());
    svg += buf;
  }
  for (const auto& s : series)
    for (const auto& p : s.points)
      if (p.x > 0 && p.y > 0) taken.push_back({sx(p.x) - 4, sy(p.y) - 4, sx(p.x) + 4, sy(p.y) + 4});
  std::size_t unlabelled = 0;
  for (std::size_t si = 0; si < series.size(); ++si) {
    const char* c = colours[si % 4];
    for (const auto& p : series[si].points) {
      if (!(p.x > 0 && p.y > 0)) continue;
      const double px = sx(p.x), py = sy(p.y);
      std::snprintf(buf, sizeof buf, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"4\" fill=\"%s\"/>\n", px, py, c);
      svg += buf;
      if (p.label.empty()) continue;
      const double w = 5.0 * double(p.label.size()), h = 10;
      bool placed = false;
      for (double r = 6; r <= 90 && !placed; r += 12)
        for (int k = 0; k < 16 && !placed; ++k) {
          const double a = 6.283185307179586 * k / 16 - 0.4;
          // the box's corner nearest the point sits on the ring
          const double ax = px + r * std::cos(a), ay = py - r * std::sin(a);
          const double bx = std::cos(a) >= 0 ? ax : ax - w, by = std::sin(a) >= 0 ? ay - h : ay;
          const Box box{bx, by, bx + w, by + h};
          if (overlaps(box)) continue;
          taken.push_back(box);
          if (r > 8) {
            std::snprintf(buf, sizeof buf, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"%s\" stroke-width=\"0.5\"/>\n",
                          px, py, std::clamp(px, box.x0, box.x1), std::clamp(py, box.y0, box.y1), c);
            svg += buf;
          }
          std::snprintf(buf, sizeof buf, "<text x=\"%.1f\" y=\"%.1f\" fill=\"%s\" font-size=\"9\">%s</text>\n", box.x0,
                        box.y1 - 2, c, escape(p.label).c_str());
          svg += buf;
          placed = true;
        }
      unlabelled += !placed;
    }
  }
  if (unlabelled) {
    std::snprintf(buf, sizeof buf, "<text x=\"%g\" y=\"%g\" font-size=\"9\" fill=\"#666\">%zu crowded points left "
                  "unlabelled (the table lists every point)</text>\n", L, H - 4.0, unlabelled);
    svg += buf;
  }
  svg += "</svg>\n";
  return svg;
}

}  // namespace endocast::cli
