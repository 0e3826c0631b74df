#pragma once
/// @file non_finite.hpp
/// @brief Non-finite voxels (NaN, +inf, -inf in float volumes) replaced by finite values before
/// anything samples them, so that no mesh, statistic or decision inherits a NaN: values beyond
/// +-1e6 HU (no CT measures them; 3.4e38 overflows the filters' float sums) are clamped to it,
/// an infinity becomes the volume's finite extreme on its side (after the clamp), a NaN the mean
/// of its finite face neighbours, or, inside a region of NaN (a scanner's padding outside its
/// field of view), the volume's finite minimum. Integer volumes are left as they are.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "../volume.hpp"

namespace endocast {

/// What `repair_non_finite` replaced.
struct NonFiniteRepair {
  std::uint64_t nan = 0, positive_infinity = 0, negative_infinity = 0;
  std::uint64_t beyond_range = 0;  ///< finite, but beyond +-1e6 HU: clamped to it
  bool all_non_finite = false;  ///< no finite voxel at all: every voxel was set to 0
  [[nodiscard]] std::uint64_t total() const noexcept { return nan + positive_infinity + negative_infinity + beyond_range; }
  /// One line for a warning ("" when nothing was replaced).
  [[nodiscard]] std::string describe() const {
    if (total() == 0) return "";
    const std::uint64_t non_finite = nan + positive_infinity + negative_infinity;
    std::string s;
    if (non_finite > 0)
      s = std::to_string(non_finite) + " non-finite voxel" + (non_finite == 1 ? "" : "s") + " (" + std::to_string(nan) + " NaN, " +
          std::to_string(positive_infinity) + " +inf, " + std::to_string(negative_infinity) + " -inf)";
    if (beyond_range > 0)
      s += (s.empty() ? "" : " and ") + std::to_string(beyond_range) + " voxel" + (beyond_range == 1 ? "" : "s") +
           " beyond +-1e6 HU (clamped to it)";
    if (all_non_finite) return s + ": no voxel is finite; all set to 0";
    if (non_finite == 0) return s;
    return s + "; replaced: infinities by the volume's finite extremes, NaN by the mean of its finite neighbours (or the "
               "finite minimum inside a region of NaN, as padding outside the scan)";
  }
};

/// Replaces the non-finite voxels of a float volume in place (see the file comment). Linear in
/// the voxels; the replacements do not depend on the order of the visits.
template <class T>
NonFiniteRepair repair_non_finite(Volume<T>& volume) {
  NonFiniteRepair r;
  if constexpr (!std::is_floating_point_v<T>) {
    return r;
  } else {
    T* d = volume.data();
    const std::uint64_t n = volume.voxel_count();
    // +-1e6 HU in stored units (a negative slope swaps them)
    const Rescale rs = volume.rescale();
    const double s1 = rs.from_hu(-1e6), s2 = rs.from_hu(1e6);
    const T floor_stored = T(std::max(std::min(s1, s2), double(std::numeric_limits<T>::lowest())));
    const T ceiling_stored = T(std::min(std::max(s1, s2), double(std::numeric_limits<T>::max())));
    T lo = std::numeric_limits<T>::max(), hi = std::numeric_limits<T>::lowest();
    for (std::uint64_t i = 0; i < n; ++i) {
      T& x = d[i];
      if (std::isnan(x)) ++r.nan;
      else if (std::isinf(x)) ++(x > 0 ? r.positive_infinity : r.negative_infinity);
      else {
        if (x < floor_stored || x > ceiling_stored) x = std::clamp(x, floor_stored, ceiling_stored), ++r.beyond_range;
        lo = std::min(lo, x), hi = std::max(hi, x);
      }
    }
    const std::uint64_t non_finite = r.nan + r.positive_infinity + r.negative_infinity;
    if (non_finite == 0) return r;
    if (non_finite == n) {
      r.all_non_finite = true;
      std::fill(d, d + n, T(0));
      return r;
    }
    for (std::uint64_t i = 0; i < n; ++i)
      if (std::isinf(d[i])) d[i] = d[i] > 0 ? hi : lo;
    if (r.nan == 0) return r;
    const auto size = volume.size();
    const auto nx = std::int64_t(size.x), ny = std::int64_t(size.y), nz = std::int64_t(size.z);
    std::vector<std::pair<std::uint64_t, T>> fills;
    fills.reserve(std::size_t(r.nan));
    for (std::int64_t z = 0; z < nz; ++z)
      for (std::int64_t y = 0; y < ny; ++y)
        for (std::int64_t x = 0; x < nx; ++x) {
          const std::uint64_t i = std::uint64_t(x + nx * (y + ny * z));
          if (!std::isnan(d[i])) continue;
          double sum = 0;
          int count = 0;
          auto take = [&](std::int64_t xx, std::int64_t yy, std::int64_t zz) {
            if (xx < 0 || yy < 0 || zz < 0 || xx >= nx || yy >= ny || zz >= nz) return;
            const T v = d[std::uint64_t(xx + nx * (yy + ny * zz))];
            if (!std::isnan(v)) sum += double(v), ++count;
          };
          take(x - 1, y, z), take(x + 1, y, z), take(x, y - 1, z), take(x, y + 1, z), take(x, y, z - 1), take(x, y, z + 1);
          fills.emplace_back(i, count > 0 ? T(sum / count) : lo);
        }
    for (const auto& [i, v] : fills) d[i] = v;
    return r;
  }
}

}  // namespace endocast
