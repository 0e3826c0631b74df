// Centreline on the 512 x 512 x 400 phantom (docs/centreline.md): seconds on 1 and 2 threads,
// and the error against the true centreline, per preset.
//   bench_centreline [PRESET ...]   (default: clinical prone thin-pools)
#include <endocast/analysis/centreline.hpp>
#include <endocast/phantom/phantom.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

using namespace endocast;

namespace {
double distance_to_polyline(const glm::dvec3& x, const std::vector<glm::dvec3>& p) {
  double best = 1e300;
  for (std::size_t i = 1; i < p.size(); ++i) {
    const glm::dvec3 a = p[i - 1], b = p[i];
    const double u = std::clamp(glm::dot(x - a, b - a) / glm::dot(b - a, b - a), 0.0, 1.0);
    best = std::min(best, glm::length(x - (a + (b - a) * u)));
  }
  return best;
}
}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> presets;
  for (int i = 1; i < argc; ++i) presets.emplace_back(argv[i]);
  if (presets.empty()) presets = {"clinical", "prone", "thin-pools"};
  std::printf("| preset | 1 thread s | 2 threads s | segments | length mm | mean error mm | max error mm | coverage %% |\n");
  std::printf("| --- | --- | --- | --- | --- | --- | --- | --- |\n");
  for (const std::string& name : presets) {
    PhantomParams p = phantom_preset(name);
    p.size = {512, 512, 400};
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
    if (c.segments.empty()) {
      std::printf("| %s | %.2f | %.2f | 0 | - | - | - | - |\n", name.c_str(), seconds[0], seconds[1]);
      continue;
    }
    const auto& s = c.segments.front();
    const auto truth = ph.centreline_polyline();
    double sum = 0, worst = 0;
    for (const auto& x : s.points_mm) {
      const double d = distance_to_polyline(x, truth);
      sum += d, worst = std::max(worst, d);
    }
    const Geometry g = ph.geometry();
    int inside = 0, covered = 0;
    for (double t = 0; t <= 1; t += 1e-3) {
      const glm::dvec3 x = ph.centreline(t);
      if (!g.contains_index(g.world_to_index(x))) continue;
      ++inside, covered += distance_to_polyline(x, s.points_mm) < 4.0;
    }
    std::printf("| %s | %.2f | %.2f | %zu | %.1f | %.3f | %.3f | %.1f |\n", name.c_str(), seconds[0], seconds[1],
                c.segments.size(), s.length_mm, sum / double(s.points_mm.size()), worst, 100.0 * covered / inside);
  }
}
