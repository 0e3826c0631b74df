// endocast report cleansing: the cleansing ray program against the plain iso-surface on every
// evaluation pose of the phantom, measured against the phantom's ground truth.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <endocast/cleansing_renderer.hpp>
#include <endocast/detail/json_writer.hpp>
#include <endocast/detail/parallel.hpp>
#include <endocast/io/png.hpp>
#include <endocast/phantom.hpp>
#include <endocast/simple_shading.hpp>

#include "report.hpp"

namespace endocast::cli {

namespace {

struct Stats {
  std::vector<double> air, fluid, level;  // surface errors, mm
  std::size_t fluid_pixels = 0, false_surfaces = 0;
};

struct Summary {
  double median = 0, p95 = 0, max = 0;
  std::size_t count = 0;
};

Summary summarise(std::vector<double> v) {
  Summary s;
  s.count = v.size();
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  s.median = v[v.size() / 2];
  s.p95 = v[std::min(v.size() - 1, v.size() * 95 / 100)];
  s.max = v.back();
  return s;
}

double seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

Camera camera_of(const CameraPose& pose) {
  Camera c;
  c.eye = pose.position, c.direction = pose.direction, c.up = pose.up;
  c.model = Camera::Model::Fisheye;
  c.fov_degrees = 120;
  return c;
}

// Measures one frame against the ground truth, every `stride`-th pixel on both axes.
void measure(const Phantom& ph, const Camera& cam, const RenderBuffers& b, const RenderBuffers& baseline, int stride,
             Stats& st, unsigned threads) {
  const double level = ph.fluid_level();
  const glm::dvec3 up = -ph.gravity();
  std::vector<std::size_t> pixels;
  for (std::uint32_t y = 0; y < b.height; y += std::uint32_t(stride))
    for (std::uint32_t x = 0; x < b.width; x += std::uint32_t(stride)) pixels.push_back(std::size_t(y) * b.width + x);
  struct Result {
    int category = -1;  // 0 air, 1 fluid, 2 level
    double error = 0;
    bool fluid_pixel = false, false_surface = false;
  };
  std::vector<Result> results(pixels.size());
  detail::parallel_for(pixels.size(), threads, [&](std::uint64_t k) {
    const std::size_t i = pixels[k];
    Result& r = results[k];
    if (!std::isfinite(b.depth[i]) || b.transition[i] == std::uint8_t(Transition::EyeInTissue)) return;
    const glm::dvec3 x(b.position[i]);
    const glm::dvec3 q = ph.closest_mucosa_point(x);
    r.error = glm::length(x - q);
    const double hq = ph.height(q);
    r.category = std::abs(hq - level) <= 2.0 ? 2 : (hq < level ? 1 : 0);
    // a ray that meets the fluid surface inside the lumen before the baseline's first surface
    const glm::dvec3 dir = glm::normalize(x - cam.eye);
    const double he = ph.height(cam.eye), rate = glm::dot(dir, up);
    if (he > level && rate < -1e-6 && std::isfinite(baseline.depth[i])) {
      const double t_level = (level - he) / rate;
      const glm::dvec3 xl = cam.eye + dir * t_level;
      if (ph.lumen_function(xl) < 0 && baseline.depth[i] >= t_level - 1.0) {
        r.fluid_pixel = true;
        r.false_surface = std::abs(double(b.depth[i]) - t_level) < 1.0 && r.error > 1.0;
      }
    }
  });
  for (const Result& r : results) {
    if (r.category == 0) st.air.push_back(r.error);
    if (r.category == 1) st.fluid.push_back(r.error);
    if (r.category == 2) st.level.push_back(r.error);
    st.fluid_pixels += r.fluid_pixel;
    st.false_surfaces += r.false_surface;
  }
}

// pixels whose surface lies on a polyp (within half a millimetre of its surface's extent)
std::vector<int> polyp_pixels(const Phantom& ph, const RenderBuffers& b) {
  std::vector<int> counts(ph.polyps().size(), 0);
  for (std::size_t i = 0; i < b.depth.size(); ++i) {
    if (!std::isfinite(b.depth[i])) continue;
    const glm::dvec3 x(b.position[i]);
    for (std::size_t k = 0; k < ph.polyps().size(); ++k) {
      const Polyp& p = ph.polyps()[k];
      const double reach = 0.5 * p.diameter + 0.5;
      if (glm::length(x - p.centre) < reach && ph.distance_to_mucosa(x) < 1.0) ++counts[k];
    }
  }
  return counts;
}

std::string fmt(const char* f, double a) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, a);
  return buf;
}

}  // namespace

int report_cleansing(const std::filesystem::path& out_dir, unsigned threads) {
  std::filesystem::create_directories(out_dir / "images" / "cleansing");
  detail::JsonWriter j;
  j.object_begin();
  j.key("command");
  j.string("endocast report cleansing");
  j.key("phantoms");
  j.array_begin();
  std::string md =
      "# Cleansing: measured on the phantom\n\nMade by `endocast report cleansing` (Release build, the project's "
      "2-core Debian 12 machine, 2 threads). Every evaluation pose of the phantom, fisheye 120 degrees, rendered "
      "with the plain first iso-surface (baseline) and with cleansing, default parameters. Surface error: distance "
      "from each pixel's surface point to the true mucosa (every 2nd pixel of a 256 x 256 frame), split by where "
      "the closest mucosa point lies: wall in air, wall under fluid, or within 2 mm of the fluid level (the "
      "three-material region). False surfaces: of the pixels whose ray meets the air-fluid interface inside the "
      "lumen, the share whose surface lies on that interface (within 1 mm) and more than 1 mm from the wall. "
      "Times: 512 x 512 frames.\n";
  struct Goals {
    std::string tag;
    double false_share = 0, median_air = 0, median_fluid = 0, ms = 0, ratio = 0, ratio_eye_in_air = 0;
  };
  std::vector<Goals> goals;
  for (const glm::u64vec3 size : {glm::u64vec3(256, 256, 256), glm::u64vec3(512, 512, 400)}) {
    PhantomParams params;
    params.size = size;
    const Phantom ph(params);
    const auto tg = std::chrono::steady_clock::now();
    const Volume<std::uint16_t> ct = ph.generate(threads);
    std::printf("phantom %llux%llux%llu generated in %.2f s\n", (unsigned long long)size.x, (unsigned long long)size.y,
                (unsigned long long)size.z, seconds(tg));
    const CleansingRenderer<std::uint16_t> renderer(ct, threads);
    RenderParams q;
    q.gravity = ph.gravity();
    const RenderPlan plan = plan_from_histogram(ct);
    const std::string tag = std::to_string(size.x) + "x" + std::to_string(size.y) + "x" + std::to_string(size.z);
    md += "\n## Phantom " + tag + "\n\n| pose | baseline ms | cleansing ms | ratio | false surfaces baseline | cleansing |"
          " median error air baseline / cleansing (mm) | under fluid | at the level |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
    Stats all_base, all_clean;
    double time_base = 0, time_clean = 0, air_base = 0, air_clean = 0;
    std::map<std::size_t, std::pair<int, int>> polyp_seen;  // polyp -> (baseline pixels, cleansing pixels)
    j.object_begin();
    j.key("size");
    j.string(tag);
    j.key("poses");
    j.array_begin();
    for (const CameraPose& pose : ph.poses()) {
      const Camera cam = camera_of(pose);
      auto t0 = std::chrono::steady_clock::now();
      (void)renderer.render(cam, 512, 512, q, plan, true, threads);
      const double tb = seconds(t0) * 1000;
      t0 = std::chrono::steady_clock::now();
      (void)renderer.render(cam, 512, 512, q, plan, false, threads);
      const double tc = seconds(t0) * 1000;
      time_base += tb, time_clean += tc;
      if (ph.height(pose.position) > ph.fluid_level()) air_base += tb, air_clean += tc;  // the baseline can see from here
      const RenderBuffers base = renderer.render(cam, 256, 256, q, plan, true, threads);
      const RenderBuffers clean = renderer.render(cam, 256, 256, q, plan, false, threads);
      Stats sb, sc;
      measure(ph, cam, base, base, 2, sb, threads);
      measure(ph, cam, clean, base, 2, sc, threads);
      const auto pb = polyp_pixels(ph, base), pc = polyp_pixels(ph, clean);
      for (std::size_t k = 0; k < pb.size(); ++k) polyp_seen[k].first += pb[k], polyp_seen[k].second += pc[k];
      const std::pair<Stats*, Stats*> merges[] = {{&sb, &all_base}, {&sc, &all_clean}};
      for (const auto& [from, to] : merges) {
        to->air.insert(to->air.end(), from->air.begin(), from->air.end());
        to->fluid.insert(to->fluid.end(), from->fluid.begin(), from->fluid.end());
        to->level.insert(to->level.end(), from->level.begin(), from->level.end());
        to->fluid_pixels += from->fluid_pixels, to->false_surfaces += from->false_surfaces;
      }
      if (size.x == 256) {
        const Image8 a = shade(base, cam), b = shade(clean, cam);
        write_png(out_dir / "images" / "cleansing" / (pose.name + "_baseline.png"), a.width, a.height, 3, a.pixels.data());
        write_png(out_dir / "images" / "cleansing" / (pose.name + "_cleansing.png"), b.width, b.height, 3, b.pixels.data());
      }
      auto share = [](const Stats& s) { return s.fluid_pixels ? double(s.false_surfaces) / double(s.fluid_pixels) : 0.0; };
      const Summary ab = summarise(sb.air), ac = summarise(sc.air), fb = summarise(sb.fluid), fc = summarise(sc.fluid),
                    lb = summarise(sb.level), lc = summarise(sc.level);
      md += "| " + pose.name + " | " + fmt("%.0f", tb) + " | " + fmt("%.0f", tc) + " | " + fmt("%.2f", tc / tb) + " | " +
            (sb.fluid_pixels ? fmt("%.1f %%", 100 * share(sb)) : std::string("-")) + " | " +
            (sc.fluid_pixels ? fmt("%.1f %%", 100 * share(sc)) : std::string("-")) + " | " + fmt("%.3f", ab.median) +
            " / " + fmt("%.3f", ac.median) + " | " + (fb.count ? fmt("%.3f", fb.median) : "-") + " / " +
            (fc.count ? fmt("%.3f", fc.median) : "-") + " | " + (lb.count ? fmt("%.3f", lb.median) : "-") + " / " +
            (lc.count ? fmt("%.3f", lc.median) : "-") + " |\n";
      std::printf("  %-14s baseline %6.0f ms, cleansing %6.0f ms; false surfaces %5.1f%% -> %5.1f%% of %zu fluid pixels\n",
                  pose.name.c_str(), tb, tc, 100 * share(sb), 100 * share(sc), sb.fluid_pixels);
      j.object_begin();
      j.key("name");
      j.string(pose.name);
      j.key("baseline_ms");
      j.number(tb);
      j.key("cleansing_ms");
      j.number(tc);
      j.key("fluid_pixels");
      j.number(double(sb.fluid_pixels));
      j.key("false_surface_share_baseline");
      j.number(share(sb));
      j.key("false_surface_share_cleansing");
      j.number(share(sc));
      const std::pair<const char*, const Summary*> summaries[] = {{"air", &ac}, {"fluid", &fc}, {"level", &lc},
                                                                  {"air_baseline", &ab}, {"fluid_baseline", &fb},
                                                                  {"level_baseline", &lb}};
      for (const auto& [name, s] : summaries) {
        j.key(std::string("error_mm_") + name);
        j.object_begin();
        j.key("median");
      j.number(s->median);
        j.key("p95"), j.number(s->p95);
        j.key("max");
      j.number(s->max);
        j.key("pixels");
      j.number(double(s->count));
        j.object_end();
      }
      j.object_end();
    }
    j.array_end();
    // totals
    auto share = [](const Stats& s) { return s.fluid_pixels ? double(s.false_surfaces) / double(s.fluid_pixels) : 0.0; };
    md += "\nAll poses: time " + fmt("%.0f", time_base / double(ph.poses().size())) + " ms (baseline) and " +
          fmt("%.0f", time_clean / double(ph.poses().size())) + " ms (cleansing) per 512 x 512 frame, ratio " +
          fmt("%.2f", time_clean / time_base) + "; false surfaces " + fmt("%.1f %%", 100 * share(all_base)) + " -> " +
          fmt("%.2f %%", 100 * share(all_clean)) + " of " + std::to_string(all_base.fluid_pixels) + " fluid pixels.\n\n";
    md += "| surface error (mm) | pixels | median | 95th percentile | max |\n| --- | --- | --- | --- | --- |\n";
    j.key("totals");
    j.object_begin();
    j.key("baseline_ms_per_frame");
      j.number(time_base / double(ph.poses().size()));
    j.key("cleansing_ms_per_frame");
      j.number(time_clean / double(ph.poses().size()));
    j.key("ratio");
      j.number(time_clean / time_base);
    j.key("false_surface_share_baseline");
      j.number(share(all_base));
    j.key("false_surface_share_cleansing");
      j.number(share(all_clean));
    const std::pair<const char*, const std::vector<double>*> totals[] = {
        {"wall in air, baseline", &all_base.air},           {"wall in air, cleansing", &all_clean.air},
        {"wall under fluid, baseline", &all_base.fluid},    {"wall under fluid, cleansing", &all_clean.fluid},
        {"at the level, baseline", &all_base.level},        {"at the level, cleansing", &all_clean.level}};
    for (const auto& [name, v] : totals) {
      const Summary s = summarise(*v);
      md += std::string("| ") + name + " | " + std::to_string(s.count) + " | " + fmt("%.3f", s.median) + " | " +
            fmt("%.3f", s.p95) + " | " + fmt("%.2f", s.max) + " |\n";
      j.key(name);
      j.object_begin();
      j.key("median");
      j.number(s.median);
      j.key("p95"), j.number(s.p95);
      j.key("max");
      j.number(s.max);
      j.object_end();
    }
    j.object_end();
    md += "\n| polyp | kind | diameter (mm) | lies | pixels on it, baseline | cleansing |\n| --- | --- | --- | --- | --- | --- |\n";
    j.key("polyps");
    j.array_begin();
    for (std::size_t k = 0; k < ph.polyps().size(); ++k) {
      const Polyp& p = ph.polyps()[k];
      const char* where = p.location == Polyp::Location::Air ? "in air" : p.location == Polyp::Location::Fluid ? "under fluid" : "at the level";
      md += "| " + std::to_string(k) + " | " + (p.kind == Polyp::Kind::Sessile ? "sessile" : "pedunculated") + " | " +
            fmt("%.1f", p.diameter) + " | " + where + " | " + std::to_string(polyp_seen[k].first) + " | " +
            std::to_string(polyp_seen[k].second) + " |\n";
      j.object_begin();
      j.key("index");
      j.number(double(k));
      j.key("lies");
      j.string(where);
      j.key("pixels_baseline");
      j.number(polyp_seen[k].first);
      j.key("pixels_cleansing");
      j.number(polyp_seen[k].second);
      j.object_end();
    }
    j.array_end();
    j.object_end();
    goals.push_back({tag, share(all_clean), summarise(all_clean.air).median, summarise(all_clean.fluid).median,
                     time_clean / double(ph.poses().size()), time_clean / time_base, air_clean / air_base});
    std::printf("phantom %s: %.0f / %.0f ms per frame, false surfaces %.1f%% -> %.2f%%\n", tag.c_str(),
                time_base / double(ph.poses().size()), time_clean / double(ph.poses().size()), 100 * share(all_base),
                100 * share(all_clean));
  }
  j.array_end();

  md += "\n## Goals\n\n| goal | " + goals[0].tag + " | " + goals[1].tag + " |\n| --- | --- | --- |\n";
  auto row = [&](const std::string& name, double a, double b, const char* f, double limit) {
    auto cell = [&](double v) { return fmt(f, v) + (v <= limit ? " (met)" : " (not met)"); };
    md += "| " + name + " | " + cell(a) + " | " + cell(b) + " |\n";
  };
  row("false surfaces in fluid regions < 1 %", 100 * goals[0].false_share, 100 * goals[1].false_share, "%.2f %%", 1.0);
  row("median surface error in air < 0.2 mm", goals[0].median_air, goals[1].median_air, "%.3f mm", 0.2);
  row("median surface error under fluid < 0.4 mm", goals[0].median_fluid, goals[1].median_fluid, "%.3f mm", 0.4);
  row("512 x 512 frame on 2 threads < 250 ms (cleansing, mean over poses)", goals[0].ms, goals[1].ms, "%.0f ms", 250);
  row("cleansing / baseline time <= 1.5 (all poses)", goals[0].ratio, goals[1].ratio, "%.2f", 1.5);
  row("the same over the poses with the eye in air", goals[0].ratio_eye_in_air, goals[1].ratio_eye_in_air, "%.2f", 1.5);
  md += "\nWhy the unmet goals are not met: under fluid on the 512 x 512 x 400 phantom the median error is "
        "raised by the rule-2 blend where p lies between 0 and 1 (soft or tilted edges near the folds put the surface "
        "between the false and the true one; the mask marks those pixels); the frame time is spent in the march's "
        "tricubic samples near the wall (about 100 ns each on one core, docs/kernels.md), and cleansing adds a "
        "second march through the fluid and the partial-volume samples. With the eye in fluid the baseline stops at "
        "once (it takes the fluid for tissue), so those poses inflate the all-poses ratio.\n";

  // error against run time over the knobs, on the 256^3 phantom's fluid_pool pose
  {
    const Phantom ph(PhantomParams{});
    const Volume<std::uint16_t> ct = ph.generate(threads);
    const CleansingRenderer<std::uint16_t> renderer(ct, threads);
    const RenderPlan plan = plan_from_histogram(ct);
    const CameraPose* pose = &ph.poses()[0];
    for (const auto& p : ph.poses())
      if (p.name == "fluid_pool") pose = &p;
    const Camera cam = camera_of(*pose);
    struct Knob {
      std::string name;
      RenderParams q;
    };
    std::vector<Knob> knobs;
    RenderParams base;
    base.gravity = ph.gravity();
    knobs.push_back({"defaults", base});
    for (double s : {0.25, 1.0}) knobs.push_back({"step " + fmt("%.2f", s), base}), knobs.back().q.step_voxels = s;
    for (int r : {0, 4}) knobs.push_back({"refine steps " + std::to_string(r), base}), knobs.back().q.refine_steps = r;
    knobs.push_back({"Illinois 3", base}), knobs.back().q.refinement = Refinement::Illinois, knobs.back().q.refine_steps = 3;
    for (int n : {3, 7}) knobs.push_back({"n " + std::to_string(n), base}), knobs.back().q.classifier.mip_samples = n;
    for (int k : {6, 24}) knobs.push_back({"k " + std::to_string(k), base}), knobs.back().q.k = k;
    for (int s : {0, 8}) knobs.push_back({"sub-samples " + std::to_string(s), base}), knobs.back().q.subsamples = s;
    md += "\n## Error against run time over the knobs\n\nPose `fluid_pool` of the 256^3 phantom, 256 x 256, every 2nd pixel "
          "measured; each row changes one knob from the defaults (step 0.5 voxel, bisection 10 steps, n 5, k 12, 4 "
          "sub-samples).\n\n| knob | ms | median error air (mm) | under fluid | at the level | false surfaces |\n| --- | --- | --- | --- | --- | --- |\n";
    std::vector<PlotSeries> series(1);
    series[0].name = "cleansing, fluid_pool (median error under fluid, mm)";
    j.key("knobs");
    j.array_begin();
    const RenderBuffers reference_base = renderer.render(cam, 256, 256, base, plan, true, threads);
    for (const Knob& k : knobs) {
      const auto t0 = std::chrono::steady_clock::now();
      const RenderBuffers b = renderer.render(cam, 256, 256, k.q, plan, false, threads);
      const double ms = seconds(t0) * 1000;
      Stats st;
      measure(ph, cam, b, reference_base, 2, st, threads);
      const Summary a = summarise(st.air), f = summarise(st.fluid), l = summarise(st.level);
      const double share = st.fluid_pixels ? double(st.false_surfaces) / double(st.fluid_pixels) : 0.0;
      md += "| " + k.name + " | " + fmt("%.0f", ms) + " | " + fmt("%.3f", a.median) + " | " + fmt("%.3f", f.median) + " | " +
            fmt("%.3f", l.median) + " | " + fmt("%.2f %%", 100 * share) + " |\n";
      series[0].points.push_back({ms, f.median, k.name});
      j.object_begin();
      j.key("knob");
      j.string(k.name);
      j.key("ms");
      j.number(ms);
      j.key("median_error_air_mm");
      j.number(a.median);
      j.key("median_error_fluid_mm");
      j.number(f.median);
      j.key("median_error_level_mm");
      j.number(l.median);
      j.key("false_surface_share");
      j.number(share);
      j.object_end();
      std::printf("  knob %-16s %5.0f ms, median error air %.3f, fluid %.3f, level %.3f mm\n", k.name.c_str(), ms, a.median,
                  f.median, l.median);
    }
    j.array_end();
    write_text(out_dir / "images" / "cleansing-knobs.svg",
               svg_plot("cleansing: error against run time", "time per 256 x 256 frame (ms)", "median surface error under fluid (mm)", series));
    md += "\n![knobs](images/cleansing-knobs.svg)\n";
    md += "\n## Pictures (256^3 phantom; left baseline, right cleansing; brown: reconstructed areas)\n\n";
    for (const auto& p : ph.poses())
      md += "`" + p.name + "`\n\n![](images/cleansing/" + p.name + "_baseline.png) ![](images/cleansing/" + p.name +
            "_cleansing.png)\n\n";
  }
  j.object_end();
  write_text(out_dir / "cleansing-report.json", j.str() + "\n");
  write_text(out_dir / "cleansing-report.md", md);
  std::printf("wrote %s and %s\n", (out_dir / "cleansing-report.md").string().c_str(),
              (out_dir / "cleansing-report.json").string().c_str());
  return 0;
}

}  // namespace endocast::cli
