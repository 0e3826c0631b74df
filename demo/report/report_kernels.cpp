// endocast report kernels: error against run time of every filter and refinement variant,
// measured on the same points, written as a table, a plot and JSON.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include <endocast/sampling/bspline_prefilter.hpp>
#include <endocast/sampling/cubic_bspline.hpp>
#include <endocast/sampling/curvature.hpp>
#include <endocast/detail/json_writer.hpp>
#include <endocast/detail/random.hpp>
#include <endocast/sampling/gpu_bspline.hpp>
#include <endocast/ray/hit_search.hpp>
#include <endocast/phantom/phantom.hpp>
#include <endocast/sampling/trilinear.hpp>

#include "report.hpp"

namespace endocast::cli {

namespace {

using dvec3 = glm::dvec3;

struct Row {
  std::string group, name;
  double error = 0;       // the headline error (see `unit`)
  std::string unit;
  double time_ns = 0;     // per sample or per ray
  std::string extra;      // further figures, as text
};

double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

/// Times fn over all points (best of three runs), in ns per point.
template <class Fn>
double time_per_point(std::size_t n, Fn&& fn) {
  double best = 1e300;
  for (int run = 0; run < 3; ++run) {
    const double t0 = now_s();
    fn();
    best = std::min(best, now_s() - t0);
  }
  return best / double(n) * 1e9;
}

Volume<float> analytic_volume(unsigned n, const std::function<double(dvec3)>& f) {
  Geometry g;
  g.size = {n, n, n};
  Volume<float> v(g);
  for (std::uint64_t z = 0; z < n; ++z)
    for (std::uint64_t y = 0; y < n; ++y)
      for (std::uint64_t x = 0; x < n; ++x) v(x, y, z) = static_cast<float>(f(dvec3(x, y, z)));
  return v;
}

// Filter variants: value error on a smooth field, gradient angle and curvature on a sphere.
template <class real, class Sampler>
Row filter_row(const std::string& name, const Sampler& trig_sampler, const Sampler& sphere_sampler, bool has_hessian,
               const std::vector<dvec3>& trig_points, const std::function<double(dvec3)>& trig,
               const std::vector<dvec3>& sphere_points, dvec3 centre, double radius) {
  using vec3 = glm::vec<3, real>;
  double value_error = 0, angle_error = 0, curvature_error = 0;
  for (const dvec3& p : trig_points)
    value_error = std::max(value_error, std::abs(double(trig_sampler.template sample<NeedValue>(vec3(p)).value) - trig(p)));
  for (const dvec3& p : sphere_points) {
    if constexpr (std::is_same_v<Sampler, TrilinearSampler<float, real>>) {
      const auto d = sphere_sampler.template sample<NeedGradient>(vec3(p));
      const double c = glm::dot(glm::normalize(dvec3(d.gradient)), glm::normalize(p - centre));
      angle_error = std::max(angle_error, std::acos(std::min(1.0, c)) * 180 / 3.14159265358979);
    } else {
      const auto d = sphere_sampler.template sample<NeedAll>(vec3(p));
      const double c = glm::dot(glm::normalize(dvec3(d.gradient)), glm::normalize(p - centre));
      angle_error = std::max(angle_error, std::acos(std::min(1.0, c)) * 180 / 3.14159265358979);
      const auto k = curvature(d.gradient, d.hessian, Orientation::FromHigh, real(1e-6));
      curvature_error = std::max({curvature_error, std::abs(double(k.k1) * radius - 1), std::abs(double(k.k2) * radius - 1)});
    }
  }
  float sink = 0;
  std::vector<vec3> pts(sphere_points.begin(), sphere_points.end());
  const double ns = time_per_point(pts.size(), [&] {
    for (const vec3& p : pts) {
      if constexpr (std::is_same_v<Sampler, TrilinearSampler<float, real>>) {
        const auto d = sphere_sampler.template sample<NeedValue | NeedGradient>(p);
        sink += float(d.value + d.gradient.x);
      } else {
        const auto d = sphere_sampler.template sample<NeedAll>(p);
        sink += float(curvature(d.gradient, d.hessian, Orientation::FromHigh, real(1e-6)).k1);
      }
    }
  });
  volatile float keep = sink;  // the timed loop must not be optimised away
  (void)keep;
  char extra[200];
  std::snprintf(extra, sizeof extra, "value error %.3g (of amplitude 100), gradient %.3g deg, k1/k2 %s", value_error,
                angle_error, has_hessian ? (std::to_string(curvature_error * 100).substr(0, 5) + " %").c_str() : "n/a");
  return {"filter", name, angle_error, "deg gradient angle", ns, extra};
}

}  // namespace

int report_kernels(const std::filesystem::path& out_dir, unsigned threads) {
  (void)threads;
  std::vector<Row> rows;
  detail::Random rng(42);
  // --- filters ---------------------------------------------------------------------------
  const double w = 2 * 3.14159265358979 / 12;
  auto trig = [w](dvec3 p) { return 100 * std::sin(w * p.x) * std::cos(w * p.y) * std::sin(w * p.z); };
  const dvec3 centre{24.3, 23.8, 24.1};
  const double radius = 10;
  auto sphere = [centre](dvec3 p) { return glm::length(p - centre); };
  const Volume<float> trig_v = analytic_volume(48, trig), sphere_v = analytic_volume(48, sphere);
  const Volume<float> trig_c = bspline_prefilter(trig_v), sphere_c = bspline_prefilter(sphere_v);
  std::vector<dvec3> trig_points, sphere_points;
  for (int i = 0; i < 20000; ++i) {
    trig_points.emplace_back(rng.uniform(6, 41), rng.uniform(6, 41), rng.uniform(6, 41));
    const dvec3 d = glm::normalize(dvec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)));
    sphere_points.push_back(centre + d * radius);
  }
  std::printf("filters: 20000 points; value on 100 sin(wx) cos(wy) sin(wz), w = 2 pi / 12 voxels; gradient and\n"
              "curvature on the distance field of a sphere of radius 10 voxels\n");
  auto add = [&](Row r) {
    std::printf("  %-34s %8.1f ns  %s\n", r.name.c_str(), r.time_ns, r.extra.c_str());
    rows.push_back(std::move(r));
  };
  add(filter_row<float>("trilinear, float", TrilinearSampler<float, float>(trig_v), TrilinearSampler<float, float>(sphere_v),
                        false, trig_points, trig, sphere_points, centre, radius));
  add(filter_row<double>("trilinear, double", TrilinearSampler<float, double>(trig_v),
                         TrilinearSampler<float, double>(sphere_v), false, trig_points, trig, sphere_points, centre, radius));
  add(filter_row<float>("B-spline approximating, float", CubicBSplineSampler<float, float>(trig_v),
                        CubicBSplineSampler<float, float>(sphere_v), true, trig_points, trig, sphere_points, centre, radius));
  add(filter_row<double>("B-spline approximating, double", CubicBSplineSampler<float, double>(trig_v),
                         CubicBSplineSampler<float, double>(sphere_v), true, trig_points, trig, sphere_points, centre, radius));
  add(filter_row<float>("B-spline interpolating, float", CubicBSplineSampler<float, float>(trig_c),
                        CubicBSplineSampler<float, float>(sphere_c), true, trig_points, trig, sphere_points, centre, radius));
  add(filter_row<double>("B-spline interpolating, double", CubicBSplineSampler<float, double>(trig_c),
                         CubicBSplineSampler<float, double>(sphere_c), true, trig_points, trig, sphere_points, centre, radius));
  add(filter_row<float>("GPU formulation, exact weights", GpuBSplineSampler<float, float>(trig_v, 0),
                        GpuBSplineSampler<float, float>(sphere_v, 0), true, trig_points, trig, sphere_points, centre, radius));
  add(filter_row<float>("GPU formulation, 8-bit weights", GpuBSplineSampler<float, float>(trig_v, 8),
                        GpuBSplineSampler<float, float>(sphere_v, 8), true, trig_points, trig, sphere_points, centre, radius));

  // --- hit refinement on the phantom --------------------------------------------------------
  const Phantom phantom(PhantomParams{});
  const Volume<std::uint16_t> ct = phantom.generate();
  const Geometry& g = ct.geometry();
  const CubicBSplineSampler<std::uint16_t, float> sf(ct);
  const CubicBSplineSampler<std::uint16_t, double> sd(ct);
  const float threshold = float(Phantom::rescale().from_hu(-500.0));
  auto field_f = [&](const glm::vec3& p) { return sf.value(p); };
  auto field_d = [&](const dvec3& p) { return sd.value(p); };
  struct Ray { glm::vec3 o, d; };
  std::vector<Ray> rays;
  for (const auto& pose : phantom.poses())
    for (int i = 0; i < 1000; ++i) {
      const dvec3 jitter{rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5)};
      const dvec3 dir_world = glm::normalize(pose.direction + jitter * 1.2);
      // index-space ray: origin and unit direction (t in voxels)
      const dvec3 o = g.world_to_index(pose.position);
      const dvec3 d = glm::normalize(g.world_to_index(pose.position + dir_world) - o);
      rays.push_back({glm::vec3(o), glm::vec3(d)});
    }
  // reference: 0.125-voxel march, 60 bisection steps in double
  std::vector<double> reference(rays.size(), -1);
  for (std::size_t i = 0; i < rays.size(); ++i) {
    const dvec3 o(rays[i].o), d(rays[i].d);
    const auto b = find_crossing(field_d, o, d, 0.0, 400.0, 0.125, double(threshold), Crossing::Rising);
    if (b.found) reference[i] = refine_crossing(field_d, o, d, double(threshold), Crossing::Rising, b, Refinement::Bisection, 60);
  }
  std::printf("hit refinement: %zu rays from the %zu evaluation poses of the 256^3 phantom, threshold -500 HU,\n"
              "approximating B-spline in float; error against a 0.125-voxel march refined to 1e-15 in double\n",
              rays.size(), phantom.poses().size());
  auto refine_row = [&](Refinement method, int steps, float step) {
    std::vector<Bracket<float>> brackets(rays.size());
    const double march_ns = time_per_point(rays.size(), [&] {
      for (std::size_t i = 0; i < rays.size(); ++i)
        brackets[i] = find_crossing(field_f, rays[i].o, rays[i].d, 0.0f, 400.0f, step, threshold, Crossing::Rising);
    });
    std::vector<double> t(rays.size(), -1);
    const double refine_ns = time_per_point(rays.size(), [&] {
      for (std::size_t i = 0; i < rays.size(); ++i)
        if (brackets[i].found)
          t[i] = refine_crossing(field_f, rays[i].o, rays[i].d, threshold, Crossing::Rising, brackets[i], method, steps);
    });
    std::vector<double> errors;
    int misses = 0;
    for (std::size_t i = 0; i < rays.size(); ++i) {
      if (!brackets[i].found || reference[i] < 0) {
        if (brackets[i].found != (reference[i] >= 0)) ++misses;
        continue;
      }
      if (std::abs(t[i] - reference[i]) > 2 * double(step)) ++misses;  // a different (thin) surface
      else errors.push_back(std::abs(t[i] - reference[i]));
    }
    std::sort(errors.begin(), errors.end());
    const double median = errors.empty() ? 0 : errors[errors.size() / 2];
    const double p95 = errors.empty() ? 0 : errors[errors.size() * 95 / 100];
    const double worst = errors.empty() ? 0 : errors.back();
    char name[96], extra[240];
    std::snprintf(name, sizeof name, "%s %d, step %.3g", method == Refinement::Bisection ? "bisection" : "Illinois", steps,
                  double(step));
    std::snprintf(extra, sizeof extra,
                  "median %.2g, 95%% %.2g, max %.2g voxel; march %.0f ns per ray; other surface on %.2f%% of rays",
                  median, p95, worst, march_ns, 100.0 * misses / double(rays.size()));
    add({"refinement", name, p95, "95th percentile voxel", refine_ns, extra});
  };
  for (int steps : {0, 2, 4, 6, 8, 10, 12}) refine_row(Refinement::Bisection, steps, 0.5f);
  for (int steps : {1, 2, 3, 4, 6}) refine_row(Refinement::Illinois, steps, 0.5f);
  for (float step : {0.25f, 1.0f}) refine_row(Refinement::Bisection, 10, step);

  // --- outputs -------------------------------------------------------------------------------
  std::filesystem::create_directories(out_dir / "images");
  detail::JsonWriter j = report_json("endocast report kernels");
  j.objects("rows", rows, [&](const Row& r) {
    j.field("group", r.group); j.field("name", r.name);
    j.field("error", r.error); j.field("error_unit", r.unit);
    j.field("time_ns", r.time_ns); j.field("details", r.extra);
  });
  j.object_end();
  write_text(out_dir / "kernels-report.json", j.str() + "\n");

  std::string md = "# Kernels: error against run time\n\nMade by `endocast report kernels` (single thread, Release build); "
                   "the figures of the run that wrote this file. Machine: the project's 2-core Debian 12 machine.\n\n";
  md += "![filters: error against run time](images/kernels-filters-error-vs-time.svg)\n\n"
        "![hit refinement: error against run time](images/kernels-refinement-error-vs-time.svg)\n\n";
  for (const char* group : {"filter", "refinement"}) {
    md += std::string("\n## ") + (std::string(group) == "filter" ? "Filters (value + gradient + Hessian + k1, k2 per sample; trilinear: value + gradient)"
                                                                   : "Hit refinement (time per ray for the refinement alone; the march is in the details)") +
          "\n\n| variant | time | headline error | details |\n| --- | --- | --- | --- |\n";
    for (const Row& r : rows)
      if (r.group == group) {
        char line[512];
        std::snprintf(line, sizeof line, "| %s | %.1f ns | %.3g %s | %s |\n", r.name.c_str(), r.time_ns, r.error,
                      r.unit.c_str(), r.extra.c_str());
        md += line;
      }
  }
  write_text(out_dir / "kernels-report.md", md);

  // one quantity per plot: the filters' gradient angle in degrees, the refinement's error in voxels
  std::vector<PlotSeries> filters(1), refinement(1);
  filters[0].name = "filters";
  refinement[0].name = "hit refinement";
  for (const Row& r : rows)
    if (r.error > 0) (r.group == "filter" ? filters : refinement)[0].points.push_back({r.time_ns, r.error, r.name});
  write_text(out_dir / "images" / "kernels-filters-error-vs-time.svg",
             svg_plot("filters: gradient direction error against run time", "time per sample (ns)",
                      "largest gradient direction error (degrees)", filters));
  write_text(out_dir / "images" / "kernels-refinement-error-vs-time.svg",
             svg_plot("hit refinement: position error against run time", "time per ray (ns)",
                      "hit position error, 95th percentile (voxels)", refinement));
  std::printf("wrote %s, %s and the plots %s, %s\n", (out_dir / "kernels-report.md").string().c_str(),
              (out_dir / "kernels-report.json").string().c_str(),
              (out_dir / "images" / "kernels-filters-error-vs-time.svg").string().c_str(),
              (out_dir / "images" / "kernels-refinement-error-vs-time.svg").string().c_str());
  return 0;
}

}  // namespace endocast::cli
