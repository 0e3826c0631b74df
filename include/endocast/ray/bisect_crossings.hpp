#pragma once
/// @file ray/bisect_crossings.hpp
/// @brief The bracket bisection of hit_search.hpp for many rays at once (the ray packets of the
/// CPU renderer): a bracket inside one voxel cell is bisected on its 4^3 stencil gathered once
/// (the SIMD cell kernel of sampling/detail/bspline_lanes.inl), the others by batched samples.

#include <cmath>
#include <cstddef>
#include <cstdint>

#include <glm/common.hpp>
#include <glm/vector_relational.hpp>

#include "../sampling/cubic_bspline_batch.hpp"

namespace endocast {

/// Which side of a crossing a sampled value lies on, for `bisect_crossings()`: g = sign *
/// ((scale * value + offset) - iso), the far side where g >= 0 (a NaN value: the near side).
/// scale and offset map stored values to the threshold's units (a volume's rescale, for HU).
struct CrossingTest {
  float scale = 1.0f, offset = 0.0f, iso = 0.0f, sign = 1.0f;
};

/// Bisection of crossings along many rays (the ray-packet form of hit_search.hpp's
/// Refinement::Bisection): ray i runs through the index points origins[i] + directions[i] t,
/// its bracket [lo[i], hi[i]] (t) has the near side of `test` at lo and the far side at hi;
/// each of its steps[i] halvings samples the midpoint, rounded to float index coordinates as
/// `sample_values()` takes them, and keeps the half that holds the crossing. lo and hi are
/// updated in place; the refined crossing is their midpoint.
///
/// A bracket inside one voxel cell (the fraction's floor the same at both ends, the stencil
/// inside the volume) has its 4^3 stencil gathered once for all its steps; the others take
/// batched steps (`sample_values()`) until theirs is. Error: the samples are sample_values()'s
/// (within its bound of sample(), in the same sums); a point rounded to float may leave the
/// cell by an ulp, where the cell's polynomial, continued, differs from its neighbour's by
/// O(ulp^3) (the B-spline is C2). Degenerate: steps <= 0 leaves a ray alone; a NaN value
/// counts as the near side; non-finite rays go through sample().
template <class T>
void bisect_crossings(const CubicBSplineSampler<T, float>& sampler, const glm::dvec3* origins, const glm::dvec3* directions,
                      double* lo, double* hi, const int* steps, std::size_t count, const CrossingTest& test,
                      SimdPath path = SimdPath::Best) {
  const glm::vec<3, std::int64_t> n(sampler.volume().size());
  path = resolved_simd_path(path);
  const bool lanes = ENDOCAST_SIMD_X86 && path != SimdPath::Scalar && detail::batch_vectorisable(sampler);
  auto far = [&](float v) { return test.sign * ((test.scale * v + test.offset) - test.iso) >= 0.0f; };
  constexpr std::size_t chunk = 64;  // rays at a time, on the stack: a call for one ray allocates nothing
  for (std::size_t c0 = 0; c0 < count; c0 += chunk) {
    const std::size_t m = std::min(chunk, count - c0);
    const glm::dvec3 *o = origins + c0, *d = directions + c0;
    double *l = lo + c0, *h = hi + c0;
    auto point = [&](std::size_t i, double t) { return glm::vec3(o[i] + d[i] * t); };
    int left[chunk];
    glm::ivec3 cells[chunk];
    std::uint32_t local[chunk], stepping[chunk];
    float xs[chunk], ys[chunk], zs[chunk], values[chunk];
    std::size_t locals = 0, stepped = 0;
    for (std::size_t i = 0; i < m; ++i) {
      left[i] = steps[c0 + i];
      if (left[i] > 0) stepping[stepped++] = std::uint32_t(i);
    }
    while (stepped > 0) {
      // the rays whose bracket has come to lie in one inner cell leave for the cell kernel
      std::size_t kept = 0;
      for (std::size_t j = 0; j < stepped; ++j) {
        const std::uint32_t i = stepping[j];
        if (lanes) {
          const glm::vec3 a = point(i, l[i]), b = point(i, h[i]);
          const glm::vec<3, std::int64_t> ca(glm::floor(a)), cb(glm::floor(b));
          const bool finite = std::isfinite(a.x + a.y + a.z) && std::isfinite(b.x + b.y + b.z);
          if (finite && ca == cb && glm::all(glm::greaterThanEqual(ca, glm::vec<3, std::int64_t>(1))) &&
              glm::all(glm::lessThan(ca + std::int64_t(2), n))) {
            cells[i] = glm::ivec3(ca);
            local[locals++] = i;
            continue;
          }
        }
        stepping[kept++] = i;
      }
      if (kept == 0) break;
      // one batched step for the others
      for (std::size_t j = 0; j < kept; ++j) {
        const std::uint32_t i = stepping[j];
        const glm::vec3 p = point(i, 0.5 * (l[i] + h[i]));
        xs[j] = p.x, ys[j] = p.y, zs[j] = p.z;
      }
      sample_values(sampler, xs, ys, zs, kept, values, path);
      stepped = 0;
      for (std::size_t j = 0; j < kept; ++j) {
        const std::uint32_t i = stepping[j];
        (far(values[j]) ? h[i] : l[i]) = 0.5 * (l[i] + h[i]);
        if (--left[i] > 0) stepping[stepped++] = i;
      }
    }
#if ENDOCAST_SIMD_X86
    if (locals > 0) {
      const auto size = sampler.volume().size();
      const detail::BisectArgs<T> a{sampler.volume().data(), std::int32_t(size.x), std::int32_t(size.y), o, d, l, h,
                                    cells, left, local, test.scale, test.offset, test.iso, test.sign};
      const std::size_t w = path == SimdPath::Avx512 ? 16 : 8;
      for (std::size_t first = 0; first < locals; first += w) {
        const std::size_t k = std::min(w, locals - first);
        if (path == SimdPath::Avx512) detail::simd_avx512::bisect_block<T>(a, first, k);
        else detail::simd_avx2::bisect_block<T>(a, first, k);
      }
    }
#endif
  }
}

}  // namespace endocast
