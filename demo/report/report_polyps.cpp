// endocast report polyps: the polyp candidates (mesh/polyp_candidates.hpp) against the
// phantom's polyps on every preset: sensitivity per size class against false positives per
// scan as the score threshold moves (FROC), the size error, what the false positives lie on,
// and the time.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include <endocast/analysis/centreline.hpp>
#include <endocast/detail/json_writer.hpp>
#include <endocast/detail/parallel.hpp>
#include <endocast/mesh/polyp_candidates.hpp>
#include <endocast/mesh/surface_extraction.hpp>
#include <endocast/phantom/phantom.hpp>
#include <endocast/render/cleansing_renderer.hpp>

#include "report.hpp"

namespace endocast::cli {

namespace {

// the size classes of the goals (issue 25)
struct SizeClass {
  const char* name;
  double lo, hi;
};
constexpr SizeClass size_classes[] = {{">= 10 mm", 10.0, 1e9}, {"6-9 mm", 6.0, 10.0}, {"3-5 mm", 0.0, 6.0}};
int size_class(double d) {
  for (int k = 0; k < 3; ++k)
    if (d >= size_classes[k].lo && d < size_classes[k].hi) return k;
  return 2;
}

// A candidate marks a polyp when its centre lies within half the polyp's diameter and 2 mm of
// the polyp's centre.
bool marks(const PolypCandidate& c, const Polyp& p) { return glm::length(c.centre_mm - p.centre) <= 0.5 * p.diameter + 2.0; }

double distance_to_segment(const glm::dvec3& p, const glm::dvec3& a, const glm::dvec3& b) {
  const glm::dvec3 ab = b - a;
  const double t = glm::dot(ab, ab) > 0 ? std::clamp(glm::dot(p - a, ab) / glm::dot(ab, ab), 0.0, 1.0) : 0.0;
  return glm::length(p - (a + t * ab));
}

// what a false positive lies on: "stool", "catheter", "valve" (where the phantom has them) or "wall"
std::string lies_on(const Phantom& ph, const PolypCandidate& c) {
  for (const Stool& s : ph.stools())
    if (glm::length(c.centre_mm - s.centre) <= s.radius + 3.0) return "stool";
  if (ph.whole_colon()) {
    const auto& cat = ph.anatomy().catheter;
    if (glm::length(c.centre_mm - cat.balloon_centre) <= cat.balloon_radius + 5.0 ||
        distance_to_segment(c.centre_mm, cat.shaft_begin, cat.shaft_end) <= cat.shaft_radius + 5.0)
      return "catheter";
    const auto& valve = ph.anatomy().valve;
    for (const Polyp& lip : valve.lips)
      if (glm::length(c.centre_mm - lip.centre) <= 0.5 * lip.diameter + 5.0) return "valve";
  }
  return "wall";
}

struct Scan {
  std::string preset;
  std::vector<Polyp> polyps;
  std::vector<PolypCandidate> candidates;  // every one (`all`), sorted by score
  std::vector<std::string> on;             // per candidate: "" when it marks a polyp, else what it lies on
  double seconds = 0;
  glm::u64vec3 size{0};
  double surface_px = 0, marked_px = 0;  // over the evaluation poses: wall pixels, and those under a false positive's mark
  std::vector<double> wall_from_top_mm;  // per polyp: distance from its top to the wall mesh's nearest vertex
};

glm::dvec3 top_of(const Polyp& p) { return p.centre + p.normal * p.axes.z; }
double nearest_vertex_mm(const WallMesh& mesh, const glm::dvec3& at) {
  double best = std::numeric_limits<double>::infinity();
  for (const glm::vec3& v : mesh.positions) best = std::min(best, glm::length(glm::dvec3(v) - at));
  return best;
}

// Why a polyp is not found at `threshold`: the best candidate that marks it below the
// threshold, with the factor that kept it there, or what the mesh has at its top.
std::string why_missed(const Scan& s, std::size_t polyp) {
  const Polyp& p = s.polyps[polyp];
  for (const PolypCandidate& c : s.candidates)  // sorted by score: the first that marks it is the best
    if (marks(c, p)) {
      char why[300];
      std::snprintf(why, sizeof why, "candidate scored %.2f, limited by %s (%.2f); seen %.1f mm across, %.2f mm high, shape index %.2f, %.0f HU inside%s",
                    c.score, c.terms.limiting(), c.terms.least(),
                    c.diameter_mm, c.height_mm, c.shape_index, c.interior_hu, c.ileocaecal_valve ? "; taken for the ileocaecal valve" : "");
      return why;
    }
  char why[200];
  std::snprintf(why, sizeof why, "no candidate: the wall mesh's nearest vertex lies %.1f mm from its top (it stands %.1f mm above the wall)",
                s.wall_from_top_mm[polyp], glm::dot(top_of(p) - p.base, p.normal));
  return why;
}

// The viewer's marks of the false positives at `threshold` over the evaluation poses (fisheye,
// 160 x 160, the cleansing frames): a mark covers the disc of the candidate's largest diameter
// where the candidate is in view (its top no farther than the surface the pixel shows, and 2 mm);
// the share of the wall's pixels under them.
void measure_marks(const Phantom& ph, const Volume<std::uint16_t>& ct, Scan& scan, double threshold, unsigned threads) {
  const CleansingRenderer<std::uint16_t> renderer(ct, threads);
  const RenderPlan plan = plan_from_histogram(ct);
  RenderParams q;
  q.gravity = ph.gravity();
  constexpr std::uint32_t size = 160;
  for (const CameraPose& pose : ph.poses()) {
    Camera cam;
    cam.eye = pose.position, cam.direction = pose.direction, cam.up = pose.up;
    cam.model = Camera::Model::Fisheye, cam.fov_degrees = 120;
    const RenderBuffers b = renderer.render(cam, size, size, q, plan, false, threads);
    std::vector<std::uint8_t> marked(b.depth.size(), 0);
    const Camera::Basis frame = cam.basis();
    for (std::size_t c = 0; c < scan.candidates.size(); ++c) {
      const PolypCandidate& k = scan.candidates[c];
      if (k.score < threshold || scan.on[c].empty()) continue;
      const glm::dvec3 top = k.centre_mm + k.normal * (0.5 * k.height_mm);
      const auto at = cam.project(top, size, size, frame);
      if (!at) continue;
      const auto px = std::size_t(std::clamp(at->x, 0.0, size - 1.0)) + size * std::size_t(std::clamp(at->y, 0.0, size - 1.0));
      if (!(double(b.depth[px]) + 2.0 >= glm::length(top - cam.eye))) continue;  // behind the wall the pixel shows
      const auto side = cam.project(top + frame.r * (0.5 * k.diameter_mm), size, size, frame);
      const double r = std::max(6.0 * size / 512.0, side ? glm::length(*side - *at) : 0.0);
      for (std::uint32_t y = 0; y < size; ++y)
        for (std::uint32_t x = 0; x < size; ++x)
          if (std::hypot(x + 0.5 - at->x, y + 0.5 - at->y) <= r) marked[x + size * y] = 1;
    }
    for (std::size_t i = 0; i < b.depth.size(); ++i)
      if (std::isfinite(b.depth[i]) && b.depth[i] > 0) scan.surface_px += 1, scan.marked_px += marked[i];
  }
}

// the FROC: per threshold, sensitivity per class (a polyp counts when a candidate at or above
// the threshold marks it) and false positives per scan
struct FrocPoint {
  double threshold, fp_per_scan;
  double sensitivity[3];
  int found[3], total[3];
};
FrocPoint froc_at(const std::vector<Scan>& scans, double threshold) {
  FrocPoint f{threshold, 0, {0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
  int fp = 0;
  for (const Scan& s : scans) {
    for (const Polyp& p : s.polyps) {
      const int k = size_class(p.diameter);
      ++f.total[k];
      for (const PolypCandidate& c : s.candidates)
        if (c.score >= threshold && marks(c, p)) {
          ++f.found[k];
          break;
        }
    }
    for (std::size_t c = 0; c < s.candidates.size(); ++c) fp += s.candidates[c].score >= threshold && !s.on[c].empty();
  }
  for (int k = 0; k < 3; ++k) f.sensitivity[k] = f.total[k] ? double(f.found[k]) / f.total[k] : std::nan("");
  f.fp_per_scan = scans.empty() ? 0.0 : double(fp) / double(scans.size());
  return f;
}

// sensitivity (0..1) against false positives per scan, one polyline per size class, the default
// threshold marked
std::string froc_svg(const std::vector<FrocPoint>& curve, double default_threshold) {
  const double W = 760, H = 480, L = 70, R = 30, T = 40, B = 56;
  double xmax = 1;
  for (const FrocPoint& p : curve) xmax = std::max(xmax, p.fp_per_scan);
  xmax = std::ceil(xmax);
  auto sx = [&](double x) { return L + x / xmax * (W - L - R); };
  auto sy = [&](double y) { return H - B - y * (H - T - B); };
  char buf[600];
  std::string svg;
  std::snprintf(buf, sizeof buf,
                "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%g\" height=\"%g\" font-family=\"sans-serif\" font-size=\"11\">\n"
                "<rect width=\"100%%\" height=\"100%%\" fill=\"white\"/>\n<text x=\"%g\" y=\"22\" font-size=\"15\">Polyp candidates "
                "on the phantom presets: FROC as the score threshold moves</text>\n",
                W, H, L);
  svg += buf;
  const int xticks = int(xmax) <= 10 ? int(xmax) : 10;
  for (int i = 0; i <= xticks; ++i) {
    const double x = xmax * i / xticks;
    std::snprintf(buf, sizeof buf,
                  "<line x1=\"%.1f\" y1=\"%g\" x2=\"%.1f\" y2=\"%g\" stroke=\"#ddd\"/><text x=\"%.1f\" y=\"%g\" text-anchor=\"middle\">%g</text>\n",
                  sx(x), T, sx(x), H - B, sx(x), H - B + 16, x);
    svg += buf;
  }
  for (int i = 0; i <= 10; ++i) {
    const double y = i / 10.0;
    std::snprintf(buf, sizeof buf,
                  "<line x1=\"%g\" y1=\"%.1f\" x2=\"%g\" y2=\"%.1f\" stroke=\"#ddd\"/><text x=\"%g\" y=\"%.1f\" text-anchor=\"end\">%g</text>\n",
                  L, sy(y), W - R, sy(y), L - 6, sy(y) + 4, y);
    svg += buf;
  }
  std::snprintf(buf, sizeof buf,
                "<text x=\"%g\" y=\"%g\" text-anchor=\"middle\">false positives per scan</text>\n<text x=\"18\" y=\"%g\" "
                "transform=\"rotate(-90 18 %g)\" text-anchor=\"middle\">sensitivity (per polyp)</text>\n",
                L + (W - L - R) / 2, H - 16, T + (H - T - B) / 2, T + (H - T - B) / 2);
  svg += buf;
  const char* colours[] = {"#c0392b", "#2471a3", "#229954"};
  for (int k = 0; k < 3; ++k) {
    std::string pts;
    for (const FrocPoint& p : curve) {
      if (std::isnan(p.sensitivity[k])) continue;
      std::snprintf(buf, sizeof buf, "%.1f,%.1f ", sx(p.fp_per_scan), sy(p.sensitivity[k]));
      pts += buf;
    }
    std::snprintf(buf, sizeof buf, "<polyline fill=\"none\" stroke=\"%s\" stroke-width=\"2\" points=\"%s\"/>\n", colours[k], pts.c_str());
    svg += buf;
    for (const FrocPoint& p : curve)
      if (std::abs(p.threshold - default_threshold) < 1e-9 && !std::isnan(p.sensitivity[k])) {
        std::snprintf(buf, sizeof buf, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"5\" fill=\"%s\"/>\n", sx(p.fp_per_scan), sy(p.sensitivity[k]),
                      colours[k]);
        svg += buf;
      }
    std::snprintf(buf, sizeof buf,
                  "<line x1=\"%g\" y1=\"%g\" x2=\"%g\" y2=\"%g\" stroke=\"%s\" stroke-width=\"2\"/><text x=\"%g\" y=\"%g\">%s</text>\n",
                  W - R - 190, H - B - 70 + 16.0 * k, W - R - 165, H - B - 70 + 16.0 * k, colours[k], W - R - 158,
                  H - B - 66 + 16.0 * k, size_classes[k].name);
    svg += buf;
  }
  std::snprintf(buf, sizeof buf, "<text x=\"%g\" y=\"%g\">dots: the default threshold (%g)</text>\n</svg>\n", W - R - 190,
                H - B - 70 + 48.0, default_threshold);
  svg += buf;
  return svg;
}

// The goals of issue 25, met or not, and where they are not: each polyp missed at the threshold
// and why, each polyp >= 6 mm measured more than 1 mm off.
std::string goals_and_gaps(const std::vector<Scan>& scans, double threshold, const FrocPoint& at, int fp_max, int fp_on_devices,
                           double worst_size, double marked_worst) {
  double whole_colon_s = 0;
  bool whole_colon = false;
  for (const Scan& s : scans)
    if (s.size.z >= 400) whole_colon = true, whole_colon_s = std::max(whole_colon_s, s.seconds);
  const int small_found = at.found[2], small_total = at.total[2];
  const double small_share = small_total ? 100.0 * small_found / small_total : 100.0;
  std::string md = "\n## Goals\n\n| goal | measured | |\n| --- | --- | --- |\n";
  auto row = [&](const char* goal, const std::string& measured, bool met) {
    md += std::string("| ") + goal + " | " + measured + " | " + (met ? "met" : "**not met**") + " |\n";
  };
  char v[120];
  std::snprintf(v, sizeof v, "%d/%d", at.found[0] + at.found[1], at.total[0] + at.total[1]);
  row("every polyp >= 6 mm found", v, at.found[0] + at.found[1] == at.total[0] + at.total[1]);
  std::snprintf(v, sizeof v, "%d/%d (%.0f %%)", small_found, small_total, small_share);
  row(">= 90 % of the polyps of 3-5 mm found", v, small_share >= 90.0);
  std::snprintf(v, sizeof v, "at most %d in a scan", fp_max);
  row("<= 2 false positives per scan", v, fp_max <= 2);
  std::snprintf(v, sizeof v, "%d", fp_on_devices);
  row("no false positive on tagged stool, the rectal catheter or the ileocaecal valve", v, fp_on_devices == 0);
  std::snprintf(v, sizeof v, "worst %.2f mm", worst_size);
  row("largest diameter within 1 mm of the truth, polyps >= 6 mm", v, worst_size <= 1.0);
  std::snprintf(v, sizeof v, "at most %.2f %%", marked_worst);
  row("other wall under the viewer's candidate marks < 0.3 %", v, marked_worst < 0.3);
  if (whole_colon) {
    std::snprintf(v, sizeof v, "%.1f s", whole_colon_s);
    row("under 20 s for a 512 x 512 x 480 scan on 2 threads (the whole-colon presets)", v, whole_colon_s < 20.0);
  }
  md += "\n## Polyps not found at the default threshold, and why\n\n"
        "The best candidate that marks each one (at any score) and the factor of its score (mesh/polyp_candidates.hpp, step 5) "
        "that kept it below the threshold, or, where no candidate marks it, how far the wall mesh passes from the polyp's "
        "top. To see every candidate of a preset with its factors: `endocast polyps --phantom --preset PRESET --all "
        "--out c.json` (their `score_terms`).\n\n| preset | polyp | diameter (mm) | where | why |\n| --- | --- | --- | --- | --- |\n";
  std::size_t missed = 0;
  for (const Scan& s : scans)
    for (std::size_t i = 0; i < s.polyps.size(); ++i) {
      const Polyp& p = s.polyps[i];
      const bool found = std::any_of(s.candidates.begin(), s.candidates.end(),
                                     [&](const PolypCandidate& c) { return c.score >= threshold && marks(c, p); });
      if (found) continue;
      ++missed;
      char r[600];
      std::snprintf(r, sizeof r, "| %s | %s, %s | %.1f | %s | %s |\n", s.preset.c_str(), polyp_kind_name(p.kind), polyp_site_name(p.site),
                    p.diameter, polyp_location_name(p.location), why_missed(s, i).c_str());
      md += r;
    }
  if (missed == 0) md += "| none | | | | |\n";
  md += "\n## Polyps >= 6 mm measured more than 1 mm off\n\n| preset | polyp | diameter (mm) | where | measured (mm) | at the fluid line |\n| --- | --- | --- | --- | --- | --- |\n";
  std::size_t off = 0;
  for (const Scan& s : scans)
    for (const Polyp& p : s.polyps) {
      if (p.diameter < 6.0) continue;
      const auto c = std::find_if(s.candidates.begin(), s.candidates.end(), [&](const PolypCandidate& k) { return k.score >= threshold && marks(k, p); });
      if (c == s.candidates.end() || std::abs(c->diameter_mm - p.diameter) <= 1.0) continue;
      ++off;
      char r[400];
      std::snprintf(r, sizeof r, "| %s | %s, %s | %.1f | %s | %.2f | %s |\n", s.preset.c_str(), polyp_kind_name(p.kind), polyp_site_name(p.site),
                    p.diameter, polyp_location_name(p.location), c->diameter_mm, c->at_fluid_line ? "yes" : "no");
      md += r;
    }
  if (off == 0) md += "| none | | | | | |\n";
  else
    md += "\nA lesion the fluid line cuts is measured on its part in air and straight across the line's band to the line "
          "(mesh/polyp_candidates.hpp, step 4); its part under the fluid counts only where it is a candidate region of its "
          "own on the wall under the fluid, merged with the part in air (step 6). Where it is none, the lesion is "
          "measured short by that part.\n";
  return md;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int report_polyps(const std::filesystem::path& out_dir, unsigned threads, const std::vector<std::string>& presets) {
  std::filesystem::create_directories(out_dir / "images");
  const PolypCandidateParams defaults;
  std::vector<Scan> scans;
  for (const std::string& name : presets) {
    const Phantom ph(phantom_preset(name));
    const Volume<std::uint16_t> ct = ph.generate(threads);
    const auto t0 = std::chrono::steady_clock::now();
    CentrelineParams cp;
    cp.threads = threads;
    const Centreline line = find_centreline(ct, cp);
    ExtractionParams x;
    x.gravity = ph.gravity();
    x.threads = threads;
    x.seed = glm::dvec3(std::numeric_limits<double>::quiet_NaN());
    x.extra_seeds = line.points();
    const WallMesh mesh = extract_wall(ct, x);
    PolypCandidateParams q;
    q.all = true;
    q.threads = threads;
    Scan scan;
    scan.preset = name;
    scan.candidates = find_polyp_candidates(mesh, ct, line, q);
    scan.seconds = seconds_since(t0);
    scan.polyps = ph.polyps();
    scan.size = ct.size();
    for (const Polyp& p : scan.polyps) scan.wall_from_top_mm.push_back(nearest_vertex_mm(mesh, top_of(p)));
    for (const PolypCandidate& c : scan.candidates) {
      bool tp = false;
      for (const Polyp& p : scan.polyps) tp = tp || marks(c, p);
      scan.on.push_back(tp ? "" : lies_on(ph, c));
    }
    measure_marks(ph, ct, scan, defaults.threshold, threads);
    std::printf("%s: %zu candidates in %.1f s\n", name.c_str(), scan.candidates.size(), scan.seconds);
    std::fflush(stdout);
    scans.push_back(std::move(scan));
  }
  std::vector<FrocPoint> curve;
  for (int i = 0; i <= 20; ++i) curve.push_back(froc_at(scans, i / 20.0));

  ReportPage page("Polyp candidates: measured on the phantom", "endocast report polyps", threads);
  detail::JsonWriter& j = page.json;
  j.field("default_threshold", defaults.threshold);
  std::string& md = page.markdown;
  md +=
      "On each preset the wall is "
      "extracted from the centreline found in the volume (as `endocast polyps` does), the candidates found "
      "(mesh/polyp_candidates.hpp) and compared with the phantom's polyps: a candidate marks a polyp when its centre lies "
      "within half the polyp's diameter and 2 mm of the polyp's centre; any other candidate is a false positive, named by what "
      "it lies on (tagged stool, the rectal catheter, the ileocaecal valve, or the wall: folds and plain wall). Time: the "
      "centreline, the wall and the candidates, without the phantom's generation. Marks: on each preset's evaluation poses "
      "(fisheye, 160 x 160, the cleansing frames) the share of the wall's pixels inside the disc of a false positive's "
      "largest diameter where the viewer marks it (in view, no wall before it).\n\n";
  md += "![FROC](images/polyps-froc.svg)\n\n## At the default threshold (" + detail::format_g(defaults.threshold) + ")\n\n";
  md += "| preset | size | polyps found >= 10 / 6-9 / 3-5 mm | false positives (on what) | largest diameter error, polyps >= 6 mm "
        "(mean / worst, mm) | other wall under the viewer's marks | taken for the ileocaecal valve | time (s) |\n| --- | --- | --- | --- | --- | --- | --- | --- |\n";
  j.key("presets");
  j.array_begin();
  double worst_size = 0, marked_worst = 0;
  int fp_total = 0, fp_max = 0, fp_on_devices = 0;
  for (const Scan& s : scans) {
    int found[3] = {0, 0, 0}, total[3] = {0, 0, 0};
    double err_sum = 0, err_worst = 0;
    int err_n = 0;
    j.object_begin();
    j.field("preset", s.preset);
    j.field("seconds", s.seconds);
    j.objects("polyps", s.polyps, [&](const Polyp& p) {
      const int k = size_class(p.diameter);
      ++total[k];
      const PolypCandidate* best = nullptr;
      for (const PolypCandidate& c : s.candidates)
        if (c.score >= defaults.threshold && marks(c, p)) {
          best = &c;
          break;
        }
      j.field("diameter_mm", p.diameter);
      j.field("kind", std::string(polyp_kind_name(p.kind)));
      j.field("location", std::string(polyp_location_name(p.location)));
      j.field("site", std::string(polyp_site_name(p.site)));
      j.field("found", best != nullptr);
      if (!best) {
        j.field("why_missed", why_missed(s, static_cast<std::size_t>(&p - s.polyps.data())));
        return;
      }
      ++found[k];
      j.field("score", best->score);
      j.field("measured_diameter_mm", best->diameter_mm);
      if (p.diameter >= 6.0) {
        const double e = best->diameter_mm - p.diameter;
        err_sum += std::abs(e), ++err_n, err_worst = std::abs(e) > std::abs(err_worst) ? e : err_worst;
      }
    });
    std::string on;
    int fp = 0;
    for (std::size_t c = 0; c < s.candidates.size(); ++c)
      if (s.candidates[c].score >= defaults.threshold && !s.on[c].empty()) {
        ++fp;
        on += (on.empty() ? "" : ", ") + s.on[c];
        fp_on_devices += s.on[c] != "wall";
      }
    // what the candidate taken for the valve lies on: the valve, a polyp (missed unless another
    // candidate marks it), or the wall
    std::string valve = "none";
    for (std::size_t c = 0; c < s.candidates.size(); ++c)
      if (s.candidates[c].ileocaecal_valve) valve = s.on[c].empty() ? "a polyp" : "the " + s.on[c];
    j.field("ileocaecal_valve_taken_on", valve);
    fp_total += fp, fp_max = std::max(fp_max, fp);
    worst_size = std::max(worst_size, std::abs(err_worst));
    j.field("false_positives", double(fp));
    j.field("size_error_mean_mm", err_n ? err_sum / err_n : std::nan(""));
    j.field("size_error_worst_mm", err_worst);
    const double marked = s.surface_px > 0 ? 100.0 * s.marked_px / s.surface_px : 0.0;
    marked_worst = std::max(marked_worst, marked);
    j.field("other_wall_marked_percent", marked);
    j.object_end();
    char row[600];
    std::snprintf(row, sizeof row, "| %s | %llu x %llu x %llu | %d/%d, %d/%d, %d/%d | %d%s%s%s | %.2f / %+.2f | %.2f %% | %s | %.1f |\n", s.preset.c_str(),
                  static_cast<unsigned long long>(s.size.x), static_cast<unsigned long long>(s.size.y),
                  static_cast<unsigned long long>(s.size.z), found[0], total[0], found[1], total[1], found[2], total[2], fp,
                  fp ? " (" : "", on.c_str(), fp ? ")" : "", err_n ? err_sum / err_n : 0.0, err_worst, marked, valve.c_str(), s.seconds);
    md += row;
  }
  j.array_end();
  j.objects("froc", curve, [&](const FrocPoint& p) {
    j.field("threshold", p.threshold);
    j.field("false_positives_per_scan", p.fp_per_scan);
    j.key("sensitivity");
    j.array_begin();
    for (double v : p.sensitivity) j.number(v);
    j.array_end();
  });
  j.object_end();
  md += "\n## The FROC\n\n| threshold | false positives per scan | sensitivity >= 10 mm | 6-9 mm | 3-5 mm |\n| --- | --- | --- | --- | --- |\n";
  for (const FrocPoint& p : curve) {
    char row[300];
    std::snprintf(row, sizeof row, "| %.2f | %.2f | %d/%d | %d/%d | %d/%d |\n", p.threshold, p.fp_per_scan, p.found[0], p.total[0], p.found[1],
                  p.total[1], p.found[2], p.total[2]);
    md += row;
  }
  const FrocPoint at = froc_at(scans, defaults.threshold);
  char summary[900];
  std::snprintf(summary, sizeof summary,
                "\nAt the default threshold over the %zu scans: %d/%d polyps >= 6 mm and %d/%d of 3-5 mm found; %d false positives "
                "(at most %d in a scan, %d on stool, the catheter or the valve); the largest diameter of polyps >= 6 mm within "
                "%.2f mm of the truth; at most %.2f %% of the wall's pixels of a scan's evaluation poses under the viewer's marks of "
                "false positives.\n",
                scans.size(), at.found[0] + at.found[1], at.total[0] + at.total[1], at.found[2], at.total[2], fp_total, fp_max,
                fp_on_devices, worst_size, marked_worst);
  md += summary;
  md += goals_and_gaps(scans, defaults.threshold, at, fp_max, fp_on_devices, worst_size, marked_worst);
  write_text(out_dir / "images" / "polyps-froc.svg", froc_svg(curve, defaults.threshold));
  write_text(out_dir / "polyp-report.json", j.str() + "\n");
  write_text(out_dir / "polyp-report.md", md);
  std::printf("%s", summary);
  std::printf("wrote %s, %s and %s\n", (out_dir / "polyp-report.md").string().c_str(), (out_dir / "polyp-report.json").string().c_str(),
              (out_dir / "images" / "polyps-froc.svg").string().c_str());
  return 0;
}

}  // namespace endocast::cli
