// Getting started, step 1: read a CT volume, sample it with the tricubic B-spline (value,
// gradient and Hessian in world mm) and take the surface's curvature there.
// Usage: first_sample FILE (docs/examples/data/colon-small.nrrd: a small phantom, in the repository)
#include <endocast/sampling/cubic_bspline.hpp>
#include <endocast/sampling/curvature.hpp>
#include <endocast/io/volume_file.hpp>

#include <cstdio>
#include <variant>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: first_sample FILE\n");
    return 2;
  }
  try {
    const endocast::AnyVolume ct = endocast::read_volume(argv[1]);
    const endocast::Geometry& g = endocast::geometry(ct);
    std::printf("%llu x %llu x %llu voxels, spacing %.3g x %.3g x %.3g mm\n", (unsigned long long)g.size.x,
                (unsigned long long)g.size.y, (unsigned long long)g.size.z, g.spacing.x, g.spacing.y, g.spacing.z);
    std::visit([&](const auto& volume) {
      using T = typename std::decay_t<decltype(volume)>::value_type;
      const endocast::WorldSampler sampler(endocast::CubicBSplineSampler<T, double>(volume), g);
      const glm::dvec3 p = g.index_to_world({31.0, 24.0, 32.0});  // index -> world mm: on the colon wall
      const auto d = sampler.sample(p);                          // value, gradient /mm, Hessian /mm^2
      const auto c = endocast::curvature(d.gradient, d.hessian);
      std::printf("at (%.1f, %.1f, %.1f) mm: value %.1f, |gradient| %.1f per mm\n", p.x, p.y, p.z, d.value,
                  glm::length(d.gradient));
      std::printf("iso-surface there: k1 %.4f, k2 %.4f per mm (valid: %s)\n", c.k1, c.k2, c.valid ? "yes" : "no");
    }, ct);
  } catch (const endocast::Error& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  return 0;
}
