// What an automatic examination sees of the whole colon (docs/coverage.md): the shares seen
// antegrade, retrograde, both ways and after the visits, the seconds of each stage on the CPU
// path, and what a coarser frame or step costs in accuracy against the full-resolution run
// (512 x 512 frames): the share of the wall whose seen-both-ways mark differs from it.
//   bench_coverage [--quick] [PRESET ...]   (default: colon colon-prone; --quick leaves out the
//                                            512 x 512 reference and the other settings)
#include <endocast/analysis/centreline.hpp>
#include <endocast/mesh/surface_extraction.hpp>
#include <endocast/mesh/wall_coverage.hpp>
#include <endocast/phantom/phantom.hpp>
#include <endocast/render/cleansing_renderer.hpp>

#include <chrono>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

using namespace endocast;

namespace {
double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  std::vector<std::string> presets;
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == "--quick") quick = true;
    else presets.emplace_back(argv[i]);
  }
  if (presets.empty()) presets = {"colon", "colon-prone"};
  struct Setting {
    std::uint32_t size;
    double step;
    Camera::Model model;
    double fov;
    double tolerance = SeenRule{}.tolerance_mm;
  };
  const CoverageParams defaults;
  const Setting standard{defaults.width, defaults.step_mm, Camera::Model::Fisheye, 120};
  std::vector<Setting> settings{standard};  // the default first
  if (!quick)
    settings.insert(settings.end(), {{512, standard.step, Camera::Model::Fisheye, 120},
                                     {64, standard.step, Camera::Model::Fisheye, 120},
                                     {128, standard.step, Camera::Model::Fisheye, 120},
                                     {256, standard.step, Camera::Model::Fisheye, 120},
                                     {standard.size, 5, Camera::Model::Fisheye, 120},
                                     {standard.size, 10, Camera::Model::Fisheye, 120},
                                     {standard.size, standard.step, Camera::Model::Pinhole, 90},
                                     {standard.size, standard.step, Camera::Model::Fisheye, 180},
                                     {standard.size, standard.step, Camera::Model::Fisheye, 120, 0.5},
                                     {512, standard.step, Camera::Model::Fisheye, 120, 0.5}});
  std::printf("| preset | frames | lens | step mm | tolerance mm | frames rendered | centreline s | wall mesh s | flights and visits s | total s | "
              "antegrade %% | retrograde %% | both %% | after visits %% | unseen patches >= 100 mm^2 after both, after visits | polyps seen antegrade, retrograde, both, after visits |\n");
  std::printf("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
  for (const std::string& name : presets) {
    const Phantom ph(phantom_preset(name));
    const Volume<std::uint16_t> v = ph.generate();
    auto t0 = std::chrono::steady_clock::now();
    const Centreline line = find_centreline(v, CentrelineParams{});
    const double t_line = since(t0);
    if (line.segments.empty()) {
      std::printf("| %s | no centreline | | | | | | | | | | | | | | |\n", name.c_str());
      continue;
    }
    t0 = std::chrono::steady_clock::now();
    RenderParams rp;
    rp.gravity = ph.gravity();
    ExtractionParams x = ExtractionParams::like(rp);
    x.seed = glm::dvec3(std::numeric_limits<double>::quiet_NaN());
    x.extra_seeds = line.points();
    const WallMesh mesh = extract_wall(v, x);
    const double t_mesh = since(t0);
    // each polyp's wall: the vertices within its half diameter (plus 1 mm) of its centre
    std::vector<std::vector<std::uint32_t>> polyp_wall;
    for (const Polyp& polyp : ph.polyps()) {
      polyp_wall.emplace_back();
      for (std::uint32_t i = 0; i < mesh.positions.size(); ++i)
        if (glm::length(glm::dvec3(mesh.positions[i]) - polyp.centre) <= 0.5 * polyp.diameter + 1.0) polyp_wall.back().push_back(i);
    }
    const CleansingRenderer<std::uint16_t> renderer(v);
    const RenderPlan plan = plan_from_histogram(v, rp.classifier, true);
    std::vector<std::uint8_t> reference;  // seen both ways at 512 x 512
    std::vector<std::pair<Setting, std::vector<std::uint8_t>>> runs;
    for (const Setting& s : settings) {
      WallCoverage cov(mesh);
      CoverageParams q;
      q.width = q.height = s.size;
      q.step_mm = s.step;
      q.lens.model = s.model;
      q.lens.fov_degrees = s.fov;
      q.rule.tolerance_mm = s.tolerance;
      q.gravity = ph.gravity();
      std::size_t rendered = 0;
      t0 = std::chrono::steady_clock::now();
      const CoverageResult r = examine(cov, line.segments.front(), q, [&](const Camera& c, std::uint32_t w, std::uint32_t h) {
        ++rendered;
        return renderer.render(c, w, h, rp, plan, false);
      });
      const double t_fly = since(t0);
      auto big = [&](const std::vector<WallPatch>& ps) {
        std::size_t n = 0;
        for (const WallPatch& p : ps) n += p.area_mm2 >= q.visit_area_mm2;
        return n;
      };
      // a polyp counts as seen by a pass when the pass saw half of its wall's vertices
      auto polyps_seen = [&](std::uint8_t passes) {
        std::size_t n = 0;
        for (const auto& wall : polyp_wall) {
          std::size_t seen = 0;
          for (std::uint32_t i : wall) seen += (cov.seen()[i] & passes) != 0;
          n += !wall.empty() && 2 * seen >= wall.size();
        }
        return n;
      };
      std::vector<std::uint8_t> both(cov.seen().size());
      for (std::size_t i = 0; i < both.size(); ++i) both[i] = (cov.seen()[i] & (SeenAntegrade | SeenRetrograde)) != 0;
      if (s.size == 512 && s.step == standard.step && s.tolerance == SeenRule{}.tolerance_mm) reference = both;
      runs.emplace_back(s, both);
      std::printf("| %s | %u x %u | %s %.0f | %.3g | %.2g | %zu | %.2f | %.2f | %.1f | %.1f | %.2f | %.2f | %.2f | %.2f | %zu, %zu | %zu, %zu, %zu, %zu of %zu |\n",
                  name.c_str(), s.size, s.size, s.model == Camera::Model::Pinhole ? "pinhole" : "fisheye", s.fov, s.step, s.tolerance, rendered,
                  t_line, t_mesh, t_fly, t_line + t_mesh + t_fly, 100 * r.antegrade, 100 * r.retrograde, 100 * r.both,
                  100 * r.after_visits, big(r.unseen_after_flights), big(r.unseen_after_visits), polyps_seen(SeenAntegrade),
                  polyps_seen(SeenRetrograde), polyps_seen(SeenAntegrade | SeenRetrograde),
                  polyps_seen(SeenAntegrade | SeenRetrograde | SeenOnVisit), polyp_wall.size());
      std::fflush(stdout);
    }
    if (!reference.empty()) {
      const WallCoverage areas(mesh);
      std::printf("\n%s, the seen-both-ways marks against the 512 x 512 run (share of the wall's area):\n\n", name.c_str());
      std::printf("| frames | lens | step mm | tolerance mm | differs %% | seen only here %% | seen only at 512 x 512 %% |\n"
                  "| --- | --- | --- | --- | --- | --- | --- |\n");
      for (const auto& [s, both] : runs) {
        double here = 0, there = 0;
        for (std::size_t i = 0; i < both.size(); ++i) {
          if (both[i] && !reference[i]) here += areas.vertex_area_mm2()[i];
          if (!both[i] && reference[i]) there += areas.vertex_area_mm2()[i];
        }
        std::printf("| %u x %u | %s %.0f | %.3g | %.2g | %.3f | %.3f | %.3f |\n", s.size, s.size,
                    s.model == Camera::Model::Pinhole ? "pinhole" : "fisheye", s.fov, s.step, s.tolerance, 100 * (here + there) / areas.area_mm2(),
                    100 * here / areas.area_mm2(), 100 * there / areas.area_mm2());
      }
      std::printf("\n");
    }
  }
}
