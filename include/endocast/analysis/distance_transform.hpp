#pragma once
/// @file distance_transform.hpp
/// @brief The exact Euclidean distance of every voxel to a set of voxels, in mm.
///
/// `squared_distance_mm2(inside, size, spacing)`: for each voxel centre the squared distance
/// (mm^2) to the nearest voxel centre whose `inside` is non-zero (0 on the set itself), by the
/// lower envelope of parabolas along each index axis in turn (Felzenszwalb and Huttenlocher,
/// "Distance Transforms of Sampled Functions", 2012): exact for the grid of centres, O(voxels).
/// Frame: index axes scaled by `spacing` (a direction matrix is a rotation and changes nothing;
/// the grid's own shear, which `Geometry` does not have, is not modelled). Degenerate input: an
/// empty set gives +infinity everywhere; a size with a zero axis gives an empty result.
/// Error: float rounding of the squared distance, below 1e-6 relative.

#include <cstdint>
#include <limits>
#include <vector>

#include <glm/ext/vector_uint3_sized.hpp>
#include <glm/vec3.hpp>

#include "../detail/parallel.hpp"
#include "../error.hpp"

namespace endocast {

namespace detail {

// One line (in: strided; out: contiguous): out[i] = min_j in[j] + (spacing (i - j))^2 over
// the j with a finite in[j]. `site`, `bound` and `value` are scratch of the line's length (+1).
inline void distance_line(const float* in, float* out, std::int64_t n, std::int64_t stride, double spacing, std::vector<std::int64_t>& site,
                          std::vector<double>& bound, std::vector<float>& value) {
  constexpr double inf = std::numeric_limits<double>::infinity();
  const double s2 = spacing * spacing;
  std::int64_t k = -1;  // the last parabola of the envelope
  for (std::int64_t q = 0; q < n; ++q) {
    const double fq = in[q * stride];
    value[std::size_t(q)] = float(fq);
    if (fq == inf) continue;
    while (k >= 0) {
      const std::int64_t p = site[std::size_t(k)];
      const double fp = value[std::size_t(p)];
      // where the parabolas of p and q meet, in index units
      const double x = ((fq + s2 * double(q) * double(q)) - (fp + s2 * double(p) * double(p))) / (2.0 * s2 * double(q - p));
      if (x > bound[std::size_t(k)]) {
        ++k;
        site[std::size_t(k)] = q, bound[std::size_t(k)] = x;
        break;
      }
      --k;
    }
    if (k < 0) k = 0, site[0] = q, bound[0] = -inf;
  }
  if (k < 0) {
    for (std::int64_t i = 0; i < n; ++i) out[i] = std::numeric_limits<float>::infinity();
    return;
  }
  bound[std::size_t(k + 1)] = inf;
  std::int64_t j = 0;
  for (std::int64_t i = 0; i < n; ++i) {
    while (bound[std::size_t(j + 1)] < double(i)) ++j;
    const std::int64_t p = site[std::size_t(j)];
    const double d = double(i - p) * spacing;
    out[i] = float(double(value[std::size_t(p)]) + d * d);
  }
}

}  // namespace detail

/// Squared distance in mm^2 from each voxel centre to the nearest centre where `inside` is
/// non-zero (see the file comment). `inside` holds size.x * size.y * size.z bytes, x fastest.
/// Throws `Error` when its length does not match `size` or a spacing is not positive.
inline std::vector<float> squared_distance_mm2(const std::vector<std::uint8_t>& inside, const glm::u64vec3& size, const glm::dvec3& spacing,
                                               unsigned threads = 0) {
  const std::uint64_t count = size.x * size.y * size.z;
  if (inside.size() != count) throw Error("distance transform", "the mask's length does not match its size");
  if (!(spacing.x > 0 && spacing.y > 0 && spacing.z > 0)) throw Error("distance transform", "spacing must be positive");
  std::vector<float> d(count);
  if (count == 0) return d;
  for (std::uint64_t i = 0; i < count; ++i) d[i] = inside[i] ? 0.0f : std::numeric_limits<float>::infinity();
  const auto nx = std::int64_t(size.x), ny = std::int64_t(size.y), nz = std::int64_t(size.z);
  const std::int64_t dims[3] = {nx, ny, nz}, strides[3] = {1, nx, nx * ny};
  for (int a = 0; a < 3; ++a) {
    const std::int64_t n = dims[a], stride = strides[a];
    // the lines along axis a: one per (other two) index pair
    const std::int64_t u_count = a == 0 ? ny : nx, v_count = a == 2 ? ny : nz;
    const std::int64_t u_stride = a == 0 ? nx : 1, v_stride = a == 2 ? nx : nx * ny;
    detail::parallel_for(std::uint64_t(v_count), threads, [&](std::uint64_t v) {
      std::vector<std::int64_t> site(static_cast<std::size_t>(n) + 1);
      std::vector<double> bound(static_cast<std::size_t>(n) + 1);
      std::vector<float> value(static_cast<std::size_t>(n)), line(static_cast<std::size_t>(n));
      for (std::int64_t u = 0; u < u_count; ++u) {
        float* base = d.data() + std::int64_t(v) * v_stride + u * u_stride;
        detail::distance_line(base, line.data(), n, stride, spacing[a], site, bound, value);
        for (std::int64_t i = 0; i < n; ++i) base[i * stride] = line[std::size_t(i)];
      }
    });
  }
  return d;
}

}  // namespace endocast
