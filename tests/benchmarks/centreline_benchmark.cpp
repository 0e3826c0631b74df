// Centreline on the 512 x 512 x 400 phantom and the whole colon (docs/centreline.md): seconds on
// 1 and 2 threads, and the agreement with the true centreline, per preset.
//   bench_centreline [PRESET ...]   (default: clinical prone thin-pools colon colon-prone)
#include <endocast/analysis/centreline.hpp>
#include <endocast/phantom/phantom.hpp>

#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

using namespace endocast;

int main(int argc, char** argv) {
  std::vector<std::string> presets;
  for (int i = 1; i < argc; ++i) presets.emplace_back(argv[i]);
  if (presets.empty()) presets = {"clinical", "prone", "thin-pools", "colon", "colon-prone"};
  std::printf("| preset | voxels | 1 thread s | 2 threads s | segments | gaps | ends | length mm (true) | mean error mm | max error mm | max error with the catheter mm | coverage within 5 mm %% | largest arc jump mm |\n");
  std::printf("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n");
  for (const std::string& name : presets) {
    PhantomParams p = phantom_preset(name);
    if (p.layout == PhantomParams::Layout::Tube) p.size = {512, 512, 400};
    const Phantom ph(p);
    const Volume<std::uint16_t> v = ph.generate();
    double seconds[2] = {0, 0};
    Centreline c;
    for (unsigned threads : {1u, 2u}) {
      CentrelineParams q;
      q.threads = threads;
      const auto t0 = std::chrono::steady_clock::now();
      c = find_centreline(v, q);
      seconds[threads - 1] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    }
    const std::string voxels = std::to_string(p.size.x) + " x " + std::to_string(p.size.y) + " x " + std::to_string(p.size.z);
    if (c.segments.empty()) {
      std::printf("| %s | %s | %.2f | %.2f | 0 | - | - | - | - | - | - | - | - |\n", name.c_str(), voxels.c_str(), seconds[0], seconds[1]);
      continue;
    }
    // the true line inside the volume; the whole colon's also outside the catheter (its tube and
    // balloon fill the lumen there, so no path can follow the true line through them)
    const Geometry g = ph.geometry();
    const auto& cath = ph.anatomy().catheter;
    auto skip = [&](const glm::dvec3& x) {
      if (!g.contains_index(g.world_to_index(x))) return true;
      if (!ph.whole_colon()) return false;
      return glm::length(x - cath.balloon_centre) < cath.balloon_radius + 3.0 || ph.arc_at(ph.closest_t(x)) < 20.0;
    };
    const auto a = centreline_agreement(c.segments.front().points_mm, ph.centreline_polyline(), 5.0, skip);
    const auto beside = centreline_agreement(c.segments.front().points_mm, ph.centreline_polyline(), 5.0,
                                             [](const glm::dvec3&) { return false; });
    std::printf("| %s | %s | %.2f | %.2f | %zu | %zu | %s | %.1f (%.1f) | %.2f | %.2f | %.2f | %.2f | %.1f |\n", name.c_str(),
                voxels.c_str(), seconds[0], seconds[1], c.segments.size(), c.gaps.size(),
                c.start_name.empty() ? "-" : (c.start_name + " to " + c.end_name).c_str(), c.segments.front().length_mm,
                ph.centreline_length(), a.mean_mm, a.max_mm, beside.max_mm, 100.0 * a.coverage, a.max_arc_jump_mm);
  }
}
