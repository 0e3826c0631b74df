#pragma once
// Analytic test volumes: a piecewise-constant image blurred by a separable Gaussian (the point
// spread function), the borders clamped.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include <glm/vec3.hpp>

#include <endocast/volume.hpp>

namespace endocast::test {

/// `a` blurred by a Gaussian of `sigma` voxels, cut at `radius` voxels, renormalised.
inline std::vector<double> gaussian_blur(std::vector<double> a, const glm::u64vec3& size, double sigma, int radius) {
  std::vector<double> w;
  double sum = 0;
  for (int d = -radius; d <= radius; ++d) w.push_back(std::exp(-0.5 * d * d / (sigma * sigma))), sum += w.back();
  const std::int64_t n[3] = {std::int64_t(size.x), std::int64_t(size.y), std::int64_t(size.z)};
  const std::int64_t stride[3] = {1, n[0], n[0] * n[1]};
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<double> b(a.size());
    for (std::int64_t k = 0; k < std::int64_t(a.size()); ++k) {
      const std::int64_t c = (k / stride[axis]) % n[axis];
      double s = 0;
      for (int d = -radius; d <= radius; ++d)
        s += w[std::size_t(d + radius)] * a[std::size_t(k + (std::clamp<std::int64_t>(c + d, 0, n[axis] - 1) - c) * stride[axis])];
      b[std::size_t(k)] = s / sum;
    }
    a.swap(b);
  }
  return a;
}

/// A volume of geometry `g` whose voxel at world point p holds `hu(p)` before the blur.
template <class F>
Volume<float> blurred_volume(const Geometry& g, F&& hu, double sigma, int radius) {
  std::vector<double> a(g.size.x * g.size.y * g.size.z);
  for (std::uint64_t z = 0, k = 0; z < g.size.z; ++z)
    for (std::uint64_t y = 0; y < g.size.y; ++y)
      for (std::uint64_t x = 0; x < g.size.x; ++x, ++k) a[k] = hu(g.index_to_world(glm::dvec3(double(x), double(y), double(z))));
  a = gaussian_blur(std::move(a), g.size, sigma, radius);
  Volume<float> v(g);
  for (std::size_t k = 0; k < a.size(); ++k) v.data()[k] = float(a[k]);
  return v;
}

}  // namespace endocast::test
