#pragma once
/// @file statistics.hpp
/// @brief Voxel statistics (min, max, mean, percentiles, non-finite count) and a content hash.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>
#include <vector>

#include "../volume.hpp"

namespace endocast {

/// Summary of the stored voxel values (not rescaled).
struct Statistics {
  double min = 0, max = 0, mean = 0, stddev = 0;
  double p1 = 0, p50 = 0, p99 = 0;  ///< lower nearest-rank percentiles (exact for integer types,
                                    ///< within 1e-3 or 1e-6 of the value for float, whatever the
                                    ///< outliers)
  std::uint64_t count = 0;          ///< finite voxels
  std::uint64_t non_finite = 0;     ///< NaN or infinite voxels (float only), left out of the rest
};

/// Computes `Statistics` with 65536-bin histograms: two passes for integer voxels, a few more
/// per percentile for float ones (narrowing to the bin that holds it).
template <class V>
Statistics compute_statistics(const V& volume) {
  const auto v = const_view(volume);
  using T = typename decltype(v)::value_type;
  Statistics s;
  const std::uint64_t n = v.voxel_count();
  const T* d = v.data();
  double lo = std::numeric_limits<double>::max(), hi = std::numeric_limits<double>::lowest();
  double sum = 0, sum2 = 0;
  for (std::uint64_t i = 0; i < n; ++i) {
    const double x = static_cast<double>(d[i]);
    if (!std::isfinite(x)) {
      ++s.non_finite;
      continue;
    }
    lo = std::min(lo, x), hi = std::max(hi, x);
    sum += x, sum2 += x * x;
    ++s.count;
  }
  if (s.count == 0) return s;
  s.min = lo, s.max = hi, s.mean = sum / double(s.count);
  s.stddev = std::sqrt(std::max(0.0, sum2 / double(s.count) - s.mean * s.mean));
  constexpr std::size_t bins = 65536;
  std::vector<std::uint64_t> histogram(bins, 0);
  // integer voxels get one bin per value, so their percentiles are exact; float voxels are
  // found by narrowing: the bin that holds the rank, then a histogram of that bin alone, until
  // the bin is narrower than 1e-3 or 1e-6 of its value (so that one absurd
  // voxel, 3.4e38 among 40 HU, does not squash the rest into the first bin)
  const bool exact = std::is_integral_v<T> && hi - lo < double(bins);
  if (exact) {  // one pass for all three
    for (std::uint64_t i = 0; i < n; ++i) ++histogram[static_cast<std::size_t>(static_cast<double>(d[i]) - lo)];
    auto at_rank = [&](double p) {
      const auto rank = static_cast<std::uint64_t>(std::floor(p / 100.0 * double(s.count - 1)));
      std::uint64_t seen = 0;
      for (std::size_t b = 0; b < bins; ++b)
        if ((seen += histogram[b]) > rank) return lo + double(b);
      return hi;
    };
    s.p1 = at_rank(1), s.p50 = at_rank(50), s.p99 = at_rank(99);
    return s;
  }
  std::vector<double> bin_min(bins);
  auto percentile = [&](double p) {
    const auto rank = static_cast<std::uint64_t>(std::floor(p / 100.0 * double(s.count - 1)));
    double a = lo, b = hi;  // the rank-th value lies in [a, b]
    for (int pass = 0; pass < 64; ++pass) {
      if (!(b > a)) return a;
      const double scale = double(bins - 1) / (b - a);
      std::fill(histogram.begin(), histogram.end(), 0);
      std::fill(bin_min.begin(), bin_min.end(), std::numeric_limits<double>::infinity());
      std::uint64_t seen = 0;  // finite values below a
      for (std::uint64_t i = 0; i < n; ++i) {
        const double x = static_cast<double>(d[i]);
        if (!std::isfinite(x) || x > b) continue;
        if (x < a) {
          ++seen;
          continue;
        }
        const std::size_t k = std::min(bins - 1, static_cast<std::size_t>((x - a) * scale));
        ++histogram[k];
        bin_min[k] = std::min(bin_min[k], x);
      }
      std::size_t k = 0;
      while (k + 1 < bins && seen + histogram[k] <= rank) seen += histogram[k++];
      const double na = a + double(k) / scale;
      const double nb = k + 1 == bins ? b : std::nextafter(a + double(k + 1) / scale, a);  // the next bin's start excluded
      if (nb - na <= std::max(1e-3, 1e-6 * std::abs(na))) return std::isfinite(bin_min[k]) ? bin_min[k] : na;  // a value
      a = na, b = std::max(na, nb);
    }
    return a;
  };
  s.p1 = percentile(1), s.p50 = percentile(50), s.p99 = percentile(99);
  return s;
}

/// FNV-1a 64-bit hash of the voxel bytes in memory order (little-endian machines agree).
template <class V>
std::uint64_t hash_voxels(const V& volume) noexcept {
  const auto v = const_view(volume);
  using T = typename decltype(v)::value_type;
  std::uint64_t h = 0xcbf29ce484222325ull;
  const auto* p = reinterpret_cast<const unsigned char*>(v.data());
  const std::uint64_t bytes = v.voxel_count() * sizeof(T);
  for (std::uint64_t i = 0; i < bytes; ++i) h = (h ^ p[i]) * 0x100000001b3ull;
  return h;
}

}  // namespace endocast
