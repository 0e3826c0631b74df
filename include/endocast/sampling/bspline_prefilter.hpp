#pragma once
/// @file bspline_prefilter.hpp
/// @brief The recursive prefilter that turns samples into cubic B-spline coefficients, so
/// that sampling the coefficients with `CubicBSplineSampler` (CPU) or the GPU formulation
/// interpolates the original samples (Unser, Aldroubi and Eden 1991).
///
/// Per axis: gain 6, one causal and one anticausal first-order recursion with the pole
/// z = sqrt(3) - 2. Boundary: the samples are extended half-sample symmetrically
/// (f[-1 - k] = f[k], f[n + k] = f[n - 1 - k]), which gives coefficients with the same symmetry;
/// for every position inside [0, n - 1] the sampler then reads at most one coefficient beyond
/// each border, where that symmetry and the sampler's clamp-to-edge rule agree. So prefilter,
/// CPU sampler and GPU sampler use one boundary rule, and the interpolating spline reproduces
/// every sample, borders included.
///
/// Error: the causal initialisation sums the reflected sequence until |z|^k < 1e-17 (29 terms,
/// or the whole period for short axes, where it is exact), computed in double; coefficients are
/// stored as float (relative rounding 6e-8 of the largest coefficient). Axes of one voxel are
/// left unchanged (the constant is its own interpolant). NaN or infinite voxels spread along
/// their lines, as an IIR filter must.

#include <cmath>
#include <cstdint>
#include <vector>

#include "../detail/parallel.hpp"
#include "../volume.hpp"

namespace endocast {

namespace detail {

/// Prefilters one line of n values in place (stride apart), in double.
inline void bspline_prefilter_line(double* line, std::int64_t n) {
  if (n < 2) return;
  const double z = std::sqrt(3.0) - 2.0;
  const double lambda = (1.0 - z) * (1.0 - 1.0 / z);  // = 6
  for (std::int64_t k = 0; k < n; ++k) line[k] *= lambda;
  // causal initialisation: sum_k z^k f[-k] over the half-sample symmetric extension
  auto reflect = [n](std::int64_t k) {  // index of f[-k] for k >= 0
    std::int64_t m = (-k) % (2 * n);
    if (m < 0) m += 2 * n;
    return m < n ? m : 2 * n - 1 - m;
  };
  const std::int64_t horizon = std::min<std::int64_t>(2 * n, 29);
  double sum = 0.0, zk = 1.0;
  for (std::int64_t k = 0; k < horizon; ++k, zk *= z) sum += zk * line[reflect(k)];
  if (horizon == 2 * n) sum /= 1.0 - zk;  // the extension is 2n-periodic: the full geometric sum
  line[0] = sum;
  for (std::int64_t k = 1; k < n; ++k) line[k] += z * line[k - 1];
  // anticausal initialisation for the half-sample symmetric extension
  line[n - 1] = (z / (z - 1.0)) * line[n - 1];
  for (std::int64_t k = n - 2; k >= 0; --k) line[k] = z * (line[k + 1] - line[k]);
}

}  // namespace detail

/// Cubic B-spline coefficients of a volume (float), same geometry and rescale.
template <class V>
Volume<float> bspline_prefilter(const V& volume, unsigned threads = 0) {
  const auto v = const_view(volume);
  Volume<float> out(v.geometry(), v.rescale());
  const auto nx = static_cast<std::int64_t>(v.size().x), ny = static_cast<std::int64_t>(v.size().y),
             nz = static_cast<std::int64_t>(v.size().z);
  std::vector<double> buffer;
  // x lines: from the voxels into the output
  detail::parallel_for(static_cast<std::uint64_t>(ny * nz), threads, [&](std::uint64_t row) {
    std::vector<double> line(static_cast<std::size_t>(nx));
    const auto base = static_cast<std::int64_t>(row) * nx;
    for (std::int64_t x = 0; x < nx; ++x) line[static_cast<std::size_t>(x)] = static_cast<double>(v.data()[base + x]);
    detail::bspline_prefilter_line(line.data(), nx);
    for (std::int64_t x = 0; x < nx; ++x) out.data()[base + x] = static_cast<float>(line[static_cast<std::size_t>(x)]);
  });
  // y and z lines, in place
  auto pass = [&](std::int64_t n, std::int64_t stride, std::uint64_t lines, auto&& start_of) {
    detail::parallel_for(lines, threads, [&](std::uint64_t l) {
      std::vector<double> line(static_cast<std::size_t>(n));
      float* p = out.data() + start_of(static_cast<std::int64_t>(l));
      for (std::int64_t k = 0; k < n; ++k) line[static_cast<std::size_t>(k)] = p[k * stride];
      detail::bspline_prefilter_line(line.data(), n);
      for (std::int64_t k = 0; k < n; ++k) p[k * stride] = static_cast<float>(line[static_cast<std::size_t>(k)]);
    });
  };
  pass(ny, nx, static_cast<std::uint64_t>(nx * nz), [&](std::int64_t l) { return (l / nx) * nx * ny + l % nx; });
  pass(nz, nx * ny, static_cast<std::uint64_t>(nx * ny), [&](std::int64_t l) { return l; });
  return out;
}

}  // namespace endocast
