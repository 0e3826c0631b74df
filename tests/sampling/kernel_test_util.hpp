#pragma once
// Volumes sampled from analytic fields, for the kernel tests.

#include <endocast/detail/random.hpp>
#include <endocast/sampling/simd_path.hpp>
#include <endocast/volume.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <functional>

namespace endocast::test {

/// A float volume with f(index) at every voxel centre (index space).
inline Volume<float> field_volume(glm::u64vec3 size, const std::function<double(glm::dvec3)>& f) {
  Geometry g;
  g.size = size;
  Volume<float> v(g);
  for (std::uint64_t z = 0; z < size.z; ++z)
    for (std::uint64_t y = 0; y < size.y; ++y)
      for (std::uint64_t x = 0; x < size.x; ++x) v(x, y, z) = static_cast<float>(f(glm::dvec3(x, y, z)));
  return v;
}

/// A double-precision-exact check: the values agree to `tolerance` and both are finite.
inline void expect_close(double got, double want, double tolerance, const char* what) {
  EXPECT_TRUE(std::isfinite(got)) << what;
  EXPECT_NEAR(got, want, tolerance) << what;
}

/// Every SIMD path (those this CPU lacks resolve to ones it has).
inline constexpr SimdPath simd_paths[] = {SimdPath::Scalar, SimdPath::Avx2, SimdPath::Avx512};

/// A volume of uniformly random voxels in [lo, hi).
template <class T>
Volume<T> random_volume(glm::u64vec3 size, double lo, double hi, std::uint64_t seed) {
  Geometry g;
  g.size = size;
  Volume<T> v(g);
  detail::Random rng(seed);
  for (std::uint64_t i = 0; i < v.voxel_count(); ++i) v.data()[i] = static_cast<T>(rng.uniform(lo, hi));
  return v;
}

}  // namespace endocast::test
