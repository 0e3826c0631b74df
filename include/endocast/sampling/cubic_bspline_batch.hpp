#pragma once
/// @file cubic_bspline_batch.hpp
/// @brief The tricubic B-spline at many points per call, vectorised over the points.
///
/// `sample_many()` fills one `Derivatives` per point, `sample_values()` (the ray-packet form:
/// coordinates as separate columns, values out) one value per point; `sample_many()` with a
/// curvature array adds k1, k2 through `principal_curvatures()`. Each gives what
/// `CubicBSplineSampler::sample()` gives at the same point (frame: index space; borders,
/// non-finite points and NaN voxels as there), computed 16 points at a time with AVX-512 or 8
/// with AVX2 and FMA, chosen at run time (simd_path.hpp); `SimdPath::Scalar` is the plain loop
/// over sample().
///
/// Vectorised: samplers of `float` (`CubicBSplineSampler<T, float>`) over volumes of fewer than
/// 2^31 voxels of at least 5 x 4 x 4, points in float or double (the fraction taken in the
/// point's precision, as in sample()). `float`, `int16_t` and `uint16_t` voxels are gathered
/// by the hardware, other voxel types lane by lane. Points whose 4^3 stencil touches the border,
/// and non-finite points go through sample(). A double
/// sampler, or a volume outside those limits, runs the scalar path. Under clang the lane
/// kernels carry no debug information (clang 14 crashes emitting it for them at -O2 -g).
///
/// Error: the same sums as sample() in the same order (sample()'s value alone of 16-bit voxels in
/// float sums in another order: value_of_rows); with FMA the compiler fuses some
/// multiply-adds that the scalar path rounds twice, so a result may differ from sample()'s by a
/// few float roundings of the stencil's variation (cubic_bspline_batch_test bounds it by 1e-6
/// of the stencil's range). The scalar path gives sample()'s bits.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <vector>

#include <glm/common.hpp>
#include <glm/vector_relational.hpp>

#include "cubic_bspline.hpp"
#include "curvature.hpp"
#include "simd_path.hpp"

namespace endocast {
namespace detail {

// What a lane kernel reads and writes; coordinates of point i at x[i * stride] etc.
template <class T, class P>
struct BatchArgs {
  const T* data;
  std::int32_t nx, ny, nz;
  const P *x, *y, *z;
  std::size_t stride;
  Derivatives<float>* out;  // or null
  float* values;            // or null
  PrincipalCurvatures<float>* curvatures;  // with needs & batch_curvatures
  float orientation, min_gradient;
  const std::uint32_t* order;  // the points in the order they are sampled, or null for 0, 1, ...
};

// Added to `needs` inside the batch: k1, k2 as well.
constexpr unsigned batch_curvatures = 8u;

}  // namespace detail

namespace detail {

// What the bisection lane kernel (ray/bisect_crossings.hpp drives it) reads and writes, per ray r = rays[i].
template <class T>
struct BisectArgs {
  const T* data;
  std::int32_t nx, ny;
  const glm::dvec3 *origins, *directions;
  double *lo, *hi;
  const glm::ivec3* cells;  // the cell that holds the ray's bracket
  const int* steps;
  const std::uint32_t* rays;
  float scale, offset, iso, sign;  // the far side where sign * ((scale * value + offset) - iso) >= 0
};

}  // namespace detail
}  // namespace endocast

#if ENDOCAST_SIMD_X86
// The lane kernels once per instruction set: 16 lanes in simd_avx512, 8 in simd_avx2.
#define ENDOCAST_DETAIL_LANES 16
#include "detail/bspline_lanes.inl"
#define ENDOCAST_DETAIL_LANES 8
#include "detail/bspline_lanes.inl"
#endif

namespace endocast {
namespace detail {

template <class T, class real>
bool batch_vectorisable(const CubicBSplineSampler<T, real>& s) noexcept {
  const glm::u64vec3& n = s.volume().size();
  return std::is_same_v<real, float> && n.x >= 5 && n.y >= 4 && n.z >= 4 &&
         s.volume().voxel_count() < (std::uint64_t(1) << 31) - 1;
}

// The points ordered by the 4 x 4 column of voxel rows (y, z) they fall in, by a counting sort:
// neighbours in that order share stencil rows, so a batch of scattered points reads the volume
// through the caches (scattered points in a volume larger than the caches gain most).
template <class T, class P>
std::vector<std::uint32_t> slab_order(const glm::u64vec3& n, const detail::BatchArgs<T, P>& a, std::size_t count) {
  const std::uint32_t by = std::uint32_t(n.y / 4 + 1), bz = std::uint32_t(n.z / 4 + 1);
  auto key = [&](std::size_t i) {
    const P y = a.y[i * a.stride], z = a.z[i * a.stride];
    const std::uint32_t ky = y > P(0) ? std::min(std::uint32_t(std::min(y, P(n.y))) / 4, by - 1) : 0u;  // NaN: 0
    const std::uint32_t kz = z > P(0) ? std::min(std::uint32_t(std::min(z, P(n.z))) / 4, bz - 1) : 0u;
    return kz * by + ky;
  };
  std::vector<std::uint32_t> start(std::size_t(by) * bz + 1, 0u), order(count);
  for (std::size_t i = 0; i < count; ++i) ++start[key(i) + 1];
  for (std::size_t b = 1; b < start.size(); ++b) start[b] += start[b - 1];
  for (std::size_t i = 0; i < count; ++i) order[start[key(i)]++] = std::uint32_t(i);
  return order;
}

// Runs the lane kernel of `path` over all points, then sample() for the lanes it left.
template <unsigned needs, class T, class real, class P, class Scalar>
void run_batch(const CubicBSplineSampler<T, real>& s, const detail::BatchArgs<T, P>& a, std::size_t count, SimdPath path,
               Scalar&& scalar) {
  path = resolved_simd_path(path);
  if constexpr (ENDOCAST_SIMD_X86 && std::is_same_v<real, float>) {
    if (path != SimdPath::Scalar && batch_vectorisable(s)) {
#if ENDOCAST_SIMD_X86
      const std::size_t w = path == SimdPath::Avx512 ? 16 : 8;
      std::vector<std::uint32_t> order;
      detail::BatchArgs<T, P> sorted = a;
      if (count >= 4096 && count < 0xffffffffu && s.volume().voxel_count() * sizeof(T) > (std::uint64_t(1) << 21)) {
        order = slab_order(s.volume().size(), a, count);
        sorted.order = order.data();
      }
      for (std::size_t first = 0; first < count; first += w) {
        const std::size_t m = std::min(w, count - first);
        std::uint32_t left = path == SimdPath::Avx512 ? simd_avx512::bspline_block<needs, T, P>(sorted, first, m)
                                                      : simd_avx2::bspline_block<needs, T, P>(sorted, first, m);
        for (; left; left &= left - 1) {
          const std::size_t i = first + std::size_t(__builtin_ctz(left));
          scalar(sorted.order ? sorted.order[i] : i);
        }
      }
      return;
#endif
    }
  }
  for (std::size_t i = 0; i < count; ++i) scalar(i);
}

template <class T, class real, class P>
detail::BatchArgs<T, P> batch_args(const CubicBSplineSampler<T, real>& s, const P* x, const P* y, const P* z,
                                   std::size_t stride) noexcept {
  const glm::u64vec3& n = s.volume().size();
  return {s.volume().data(), std::int32_t(n.x), std::int32_t(n.y), std::int32_t(n.z), x, y, z, stride, nullptr, nullptr, nullptr, 1.0f, 0.0f, nullptr};
}

}  // namespace detail

/// Value, gradient and/or Hessian (`needs`) at `count` index points: out[i] is what
/// `sampler.sample<needs>(points[i])` gives, within the file comment's bound.
template <unsigned needs = NeedAll, class T, class real, class P>
void sample_many(const CubicBSplineSampler<T, real>& sampler, const glm::vec<3, P>* points, std::size_t count,
                 Derivatives<real>* out, SimdPath path = SimdPath::Best) {
  static_assert(std::is_floating_point_v<P>, "points of float or double");
  if (count == 0) return;
  auto a = detail::batch_args(sampler, &points[0].x, &points[0].y, &points[0].z, 3);
  if constexpr (std::is_same_v<real, float>) a.out = out;
  detail::run_batch<needs>(sampler, a, count, path, [&](std::size_t i) { out[i] = sampler.template sample<needs>(points[i]); });
}

/// As above, and the principal curvatures k1 >= k2 of the iso-surface through each point
/// (`principal_curvatures()` of the sampled gradient and Hessian, seen from `orientation`).
template <class T, class real, class P>
void sample_many(const CubicBSplineSampler<T, real>& sampler, const glm::vec<3, P>* points, std::size_t count,
                 Derivatives<real>* out, PrincipalCurvatures<real>* curvatures,
                 Orientation orientation = Orientation::FromLow, real min_gradient = real(1e-6),
                 SimdPath path = SimdPath::Best) {
  static_assert(std::is_floating_point_v<P>, "points of float or double");
  if (count == 0) return;
  auto a = detail::batch_args(sampler, &points[0].x, &points[0].y, &points[0].z, 3);
  if constexpr (std::is_same_v<real, float>) {
    a.out = out, a.curvatures = curvatures;
    a.orientation = float(static_cast<int>(orientation)), a.min_gradient = min_gradient;
  }
  detail::run_batch<NeedAll | detail::batch_curvatures>(sampler, a, count, path, [&](std::size_t i) {
    out[i] = sampler.template sample<NeedAll>(points[i]);
    curvatures[i] = principal_curvatures(out[i].gradient, out[i].hessian, orientation, min_gradient);
  });
}

/// The ray-packet form: the value at the `count` index points (x[i], y[i], z[i]).
template <class T, class real, class P>
void sample_values(const CubicBSplineSampler<T, real>& sampler, const P* x, const P* y, const P* z, std::size_t count,
                   real* values, SimdPath path = SimdPath::Best) {
  static_assert(std::is_floating_point_v<P>, "points of float or double");
  if (count == 0) return;
  auto a = detail::batch_args(sampler, x, y, z, 1);
  if constexpr (std::is_same_v<real, float>) a.values = values;
  detail::run_batch<NeedValue>(sampler, a, count, path, [&](std::size_t i) {
    values[i] = sampler.template sample<NeedValue>(glm::vec<3, P>(x[i], y[i], z[i])).value;
  });
}

}  // namespace endocast
