// How well the viewer's polyp lookup marks polyps on the phantom, against its threshold: over
// every evaluation pose (CPU reference buffers, 256 x 256 fisheye), the share of polyp-head
// pixels the lookup marks (weight >= 0.5), and the share of the other wall pixels it marks too,
// over its threshold and its roundness.
// A pixel is polyp head when its surface point lies within 1.2 times the largest semi-axis of a
// polyp's centre. Prints a table; `polyp_enhancement_report [SIZE]` (phantom voxels, default 256).
#include <endocast/render/cleansing_renderer.hpp>
#include <endocast/phantom/phantom.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "procedural_textures.hpp"

using namespace endocast;

int main(int argc, char** argv) {
  PhantomParams params;
  if (argc > 1) {
    const auto n = std::strtoull(argv[1], nullptr, 10);
    if (n < 64 || n > 1024) {
      std::fprintf(stderr, "usage: polyp_enhancement_report [SIZE in 64..1024]\n");
      return 2;
    }
    params.size = {n, n, n};
  }
  const Phantom phantom(params);
  const Volume<std::uint16_t> ct = phantom.generate();
  const CleansingRenderer<std::uint16_t> renderer(ct);
  RenderParams q;
  q.gravity = phantom.gravity();
  const RenderPlan plan = plan_from_histogram(ct);
  std::vector<RenderBuffers> frames;
  const auto t0 = std::chrono::steady_clock::now();
  for (const CameraPose& pose : phantom.poses()) {
    Camera c;
    c.eye = pose.position, c.direction = pose.direction, c.up = pose.up;
    frames.push_back(renderer.render(c, 256, 256, q, plan));
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("phantom %llu^3, %zu poses at 256 x 256 (%.1f s on the CPU)\n", (unsigned long long)params.size.x,
              frames.size(), seconds);
  struct PerPolyp {
    float k, roundness;
    std::vector<std::size_t> seen, marked;
  };
  std::vector<PerPolyp> per_polyp;
  struct Setting {
    float k, roundness;
  };
  const std::vector<Setting> settings{{0.06f, 0.5f}, {0.08f, 0.5f}, {0.1f, 0.5f}, {0.12f, 0.5f}, {0.15f, 0.5f},
                                      {0.2f, 0.5f},  {0.1f, 0.0f},  {0.1f, 0.25f}, {0.1f, 0.75f}};
  std::printf("| threshold k (1/mm) | roundness | polyp-head pixels marked | other wall pixels marked |\n|---|---|---|---|\n");
  for (const auto [k, roundness] : settings) {
    constexpr int n = 64;
    const float range = 4 * k;
    const std::vector<std::uint8_t> lookup = viewer::polyp_lookup(n, range, k, roundness);
    auto weight = [&](float k1, float k2) {  // bilinear, as the GPU samples it
      const float x = std::clamp(k1 / (2 * range) + 0.5f, 0.0f, 1.0f) * n - 0.5f;
      const float y = std::clamp(k2 / (2 * range) + 0.5f, 0.0f, 1.0f) * n - 0.5f;
      const int x0 = int(std::floor(x)), y0 = int(std::floor(y));
      const float fx = x - float(x0), fy = y - float(y0);
      auto at = [&](int i, int j) {
        return float(lookup[std::size_t(std::clamp(j, 0, n - 1) * n + std::clamp(i, 0, n - 1))]) / 255.0f;
      };
      return (1 - fy) * ((1 - fx) * at(x0, y0) + fx * at(x0 + 1, y0)) + fy * ((1 - fx) * at(x0, y0 + 1) + fx * at(x0 + 1, y0 + 1));
    };
    std::size_t head = 0, head_marked = 0, wall = 0, wall_marked = 0;
    std::vector<std::size_t> seen(phantom.polyps().size()), marked_of(phantom.polyps().size());
    for (const RenderBuffers& b : frames)
      for (std::size_t i = 0; i < b.depth.size(); ++i) {
        if (!std::isfinite(b.depth[i])) continue;
        const glm::dvec3 x(b.position[i]);
        const bool marked = weight(b.k1[i], b.k2[i]) >= 0.5f;
        bool on_head = false;
        for (std::size_t j = 0; j < phantom.polyps().size(); ++j) {
          const Polyp& p = phantom.polyps()[j];
          if (glm::length(x - p.centre) < 1.2 * std::max({p.axes.x, p.axes.y, p.axes.z})) {
            on_head = true;
            seen[j] += 1;
            marked_of[j] += marked;
          }
        }
        (on_head ? head : wall) += 1;
        (on_head ? head_marked : wall_marked) += marked;
      }
    per_polyp.push_back({k, roundness, seen, marked_of});
    std::printf("| %.2f | %.2f | %.1f %% of %zu | %.2f %% of %zu |\n", double(k), double(roundness), 100.0 * double(head_marked) / double(std::max<std::size_t>(head, 1)),
                head, 100.0 * double(wall_marked) / double(std::max<std::size_t>(wall, 1)), wall);
  }
  std::printf("\nper polyp (diameter mm, where): head pixels seen over all poses, marked at each setting above\n");
  for (std::size_t j = 0; j < phantom.polyps().size(); ++j) {
    const Polyp& p = phantom.polyps()[j];
    const char* where[] = {"air", "fluid", "level"};
    std::printf("%4.1f mm %-5s %6zu:", p.diameter, where[int(p.location)], per_polyp.front().seen[j]);
    for (const PerPolyp& r : per_polyp) std::printf(" %6zu", r.marked[j]);
    std::printf("\n");
  }
  return 0;
}
