// The batched B-spline (cubic_bspline_batch.hpp) against the point sampler, on every SIMD path
// this CPU has: the same results within a few float roundings of the stencil's range, the
// border and non-finite points through the point sampler, the last voxel read in bounds,
// the sorted order of large batches invisible, curvature lanes equal to principal_curvatures().
// The bisection of many rays on these lanes: tests/ray/bisect_crossings_test.cpp.
#include <endocast/sampling/cubic_bspline_batch.hpp>
#include <endocast/detail/random.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <type_traits>
#include <vector>

#include "kernel_test_util.hpp"

namespace endocast {
namespace {

using test::random_volume;
const auto& kPaths = test::simd_paths;

template <class P>
std::vector<glm::vec<3, P>> test_points(glm::u64vec3 n, std::size_t count, std::uint64_t seed) {
  detail::Random rng(seed);
  std::vector<glm::vec<3, P>> p(count);
  for (auto& q : p) q = glm::vec<3, P>(P(rng.uniform(-3, double(n.x) + 2)), P(rng.uniform(-3, double(n.y) + 2)),
                                       P(rng.uniform(-3, double(n.z) + 2)));
  const P inf = std::numeric_limits<P>::infinity(), nan = std::numeric_limits<P>::quiet_NaN();
  p[3].x = nan, p[10].y = inf, p[17].z = -inf, p[25] = glm::vec<3, P>(P(n.x) - P(1.5), P(n.y) - P(1.5), P(n.z) - P(1.5));
  p[26] = glm::vec<3, P>(P(2), P(2), P(2));
  return p;
}

void expect_same(const Derivatives<float>& got, const Derivatives<float>& want, float tolerance, const char* what) {
  if (std::isnan(want.value)) {
    EXPECT_TRUE(std::isnan(got.value)) << what;
    return;
  }
  EXPECT_NEAR(got.value, want.value, tolerance) << what;
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(got.gradient[a], want.gradient[a], tolerance) << what;
    for (int b = 0; b < 3; ++b) EXPECT_NEAR(got.hessian[a][b], want.hessian[a][b], tolerance) << what;
  }
}

template <class T, class P>
void check_against_point_sampler(const Volume<T>& v, double range) {
  const CubicBSplineSampler<T, float> s(v);
  const auto points = test_points<P>(v.size(), 1000, 7);
  std::vector<Derivatives<float>> want(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) want[i] = s.template sample<NeedAll>(points[i]);
  // a few roundings of float of the stencil's range (the sums run relative to one voxel)
  const float tolerance = float(2e-6 * range);
  for (SimdPath path : kPaths) {
    SCOPED_TRACE(simd_path_name(path));
    if (!simd_path_available(path)) continue;
    std::vector<Derivatives<float>> got(points.size());
    sample_many<NeedAll>(s, points.data(), points.size(), got.data(), path);
    for (std::size_t i = 0; i < points.size(); ++i) expect_same(got[i], want[i], tolerance, "NeedAll");
    if (path == SimdPath::Scalar) {  // the plain loop over sample(): its bits
      for (std::size_t i = 0; i < points.size(); ++i) {
        if (!std::isnan(want[i].value)) {
          EXPECT_EQ(got[i].hessian[0][1], want[i].hessian[0][1]);
        }
      }
    }
    // fewer outputs asked: the others stay as sample() leaves them (zero)
    sample_many<NeedValue>(s, points.data(), points.size(), got.data(), path);
    for (std::size_t i = 0; i < points.size(); ++i) {
      if (std::isnan(want[i].value)) continue;
      EXPECT_NEAR(got[i].value, want[i].value, tolerance);
      EXPECT_EQ(got[i].gradient, glm::vec3(0.0f));
      EXPECT_EQ(got[i].hessian, glm::mat3(0.0f));
    }
    // the ray-packet form: columns in, values out
    std::vector<P> x, y, z;
    for (const auto& p : points) x.push_back(p.x), y.push_back(p.y), z.push_back(p.z);
    std::vector<float> values(points.size());
    sample_values(s, x.data(), y.data(), z.data(), points.size(), values.data(), path);
    for (std::size_t i = 0; i < points.size(); ++i) {
      if (std::isnan(want[i].value)) {
        EXPECT_TRUE(std::isnan(values[i]));
      } else {
        EXPECT_NEAR(values[i], want[i].value, tolerance);
      }
    }
  }
}

TEST(CubicBSplineBatch, EveryPathGivesThePointSamplersResultsForEveryVoxelType) {
  const glm::u64vec3 n{13, 9, 11};
  {
    SCOPED_TRACE("float, float points");
    check_against_point_sampler<float, float>(random_volume<float>(n, -1000, 1000, 1), 2000);
  }
  {
    SCOPED_TRACE("float, double points");
    check_against_point_sampler<float, double>(random_volume<float>(n, -1000, 1000, 2), 2000);
  }
  {
    SCOPED_TRACE("uint16");
    check_against_point_sampler<std::uint16_t, float>(random_volume<std::uint16_t>(n, 0, 4000, 3), 4000);
  }
  {
    SCOPED_TRACE("int16");
    check_against_point_sampler<std::int16_t, double>(random_volume<std::int16_t>(n, -1024, 3000, 4), 4024);
  }
  {
    SCOPED_TRACE("uint8 (gathered lane by lane)");
    check_against_point_sampler<std::uint8_t, float>(random_volume<std::uint8_t>(n, 0, 255, 5), 255);
  }
}

TEST(CubicBSplineBatch, ReproducesAffineDataAndItsZeroHessian) {
  const auto v = test::field_volume({20, 20, 20}, [](glm::dvec3 p) { return 3 * p.x - 2 * p.y + 0.5 * p.z + 10; });
  const CubicBSplineSampler<float, float> s(v);
  std::vector<glm::vec3> points;
  detail::Random rng(3);
  for (int i = 0; i < 100; ++i) points.emplace_back(rng.uniform(2, 17), rng.uniform(2, 17), rng.uniform(2, 17));
  for (SimdPath path : kPaths) {
    if (!simd_path_available(path)) continue;
    SCOPED_TRACE(simd_path_name(path));
    std::vector<Derivatives<float>> d(points.size());
    sample_many<NeedAll>(s, points.data(), points.size(), d.data(), path);
    for (std::size_t i = 0; i < points.size(); ++i) {
      const glm::vec3 p = points[i];
      EXPECT_NEAR(d[i].value, 3 * p.x - 2 * p.y + 0.5f * p.z + 10, 1e-4f);
      EXPECT_NEAR(d[i].gradient.x, 3.0f, 1e-5f);
      EXPECT_NEAR(d[i].gradient.y, -2.0f, 1e-5f);
      EXPECT_NEAR(d[i].gradient.z, 0.5f, 1e-5f);
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) EXPECT_NEAR(d[i].hessian[a][b], 0.0f, 1e-5f);
    }
  }
}

TEST(CubicBSplineBatch, TheLastVoxelOfASixteenBitVolumeIsReadInBounds) {
  // the stencil of a point just inside the far corner ends at the last voxel: the lanes' 4-byte
  // gathers of voxel pairs must end there (ASan in the asan preset)
  const auto v = random_volume<std::uint16_t>({6, 5, 5}, 0, 60000, 9);
  const CubicBSplineSampler<std::uint16_t, float> s(v);
  const glm::vec3 corner(3.5f, 2.5f, 2.5f);  // taps 2..5, 1..4, 1..4: the last is voxel (5, 4, 4)
  std::vector<glm::vec3> points = {corner, glm::vec3(3.2f, 2.4f, 2.7f), glm::vec3(1.1f, 1.2f, 1.3f)};
  for (SimdPath path : kPaths) {
    if (!simd_path_available(path)) continue;
    std::vector<Derivatives<float>> d(points.size());
    sample_many<NeedAll>(s, points.data(), points.size(), d.data(), path);
    for (std::size_t i = 0; i < points.size(); ++i)
      expect_same(d[i], s.sample<NeedAll>(points[i]), 0.2f, simd_path_name(path));
  }
}

TEST(CubicBSplineBatch, ALargeBatchIsSortedForTheCachesAndAnsweredInItsOwnOrder) {
  // 3.4 MB of float voxels and 20000 scattered points: the batch is sampled in slab order
  const auto v = random_volume<float>({96, 96, 96}, -1000, 1000, 11);
  const CubicBSplineSampler<float, float> s(v);
  const auto points = test_points<float>(v.size(), 20000, 12);
  std::vector<PrincipalCurvatures<float>> k(points.size());
  for (SimdPath path : kPaths) {
    if (!simd_path_available(path)) continue;
    SCOPED_TRACE(simd_path_name(path));
    std::vector<Derivatives<float>> d(points.size());
    sample_many(s, points.data(), points.size(), d.data(), k.data(), Orientation::FromLow, 1e-6f, path);
    for (std::size_t i = 0; i < points.size(); i += 7) expect_same(d[i], s.sample<NeedAll>(points[i]), 4e-3f, "sorted");
  }
}

TEST(CubicBSplineBatch, CurvatureLanesEqualPrincipalCurvaturesDegeneratePointsIncluded) {
  // a sphere's distance field (k1 = k2 = 1 / r), a flat region (zero gradient) and an infinite voxel
  auto v = test::field_volume({40, 40, 40}, [](glm::dvec3 p) {
    return p.x < 8 ? 5.0 : glm::length(p - glm::dvec3(24, 20, 20));
  });
  v(30, 30, 30) = std::numeric_limits<float>::infinity();
  const CubicBSplineSampler<float, float> s(v);
  std::vector<glm::vec3> points;
  detail::Random rng(5);
  for (int i = 0; i < 400; ++i) points.emplace_back(rng.uniform(1, 38), rng.uniform(1, 38), rng.uniform(1, 38));
  points.emplace_back(4.0f, 20.0f, 20.0f);     // flat: not valid
  points.emplace_back(30.2f, 29.9f, 30.1f);    // next to the infinite voxel: not valid
  for (SimdPath path : kPaths) {
    if (!simd_path_available(path)) continue;
    SCOPED_TRACE(simd_path_name(path));
    for (Orientation side : {Orientation::FromLow, Orientation::FromHigh}) {
      std::vector<Derivatives<float>> d(points.size());
      std::vector<PrincipalCurvatures<float>> k(points.size());
      sample_many(s, points.data(), points.size(), d.data(), k.data(), side, 1e-3f, path);
      std::size_t valid = 0;
      for (std::size_t i = 0; i < points.size(); ++i) {
        const auto want = principal_curvatures(d[i].gradient, d[i].hessian, side, 1e-3f);
        ASSERT_EQ(k[i].valid, want.valid) << i;
        const float scale = std::max(1.0f, std::abs(want.k1)) * 1e-5f;
        EXPECT_NEAR(k[i].k1, want.k1, scale) << i;
        EXPECT_NEAR(k[i].k2, want.k2, scale) << i;
        valid += want.valid;
      }
      EXPECT_FALSE(k[points.size() - 2].valid);
      EXPECT_EQ(k[points.size() - 2].k1, 0.0f);
      EXPECT_FALSE(k[points.size() - 1].valid);
      EXPECT_GT(valid, 300u);
    }
  }
}

TEST(CubicBSplineBatch, ADoubleSamplerRunsThePointSampler) {
  const auto v = random_volume<float>({10, 10, 10}, -1, 1, 13);
  const CubicBSplineSampler<float, double> s(v);
  const auto points = test_points<double>(v.size(), 64, 14);
  std::vector<Derivatives<double>> d(points.size());
  sample_many<NeedAll>(s, points.data(), points.size(), d.data());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const auto want = s.sample<NeedAll>(points[i]);
    if (std::isnan(want.value)) {
      EXPECT_TRUE(std::isnan(d[i].value));
    } else {
      EXPECT_EQ(d[i].hessian, want.hessian);
    }
  }
}

TEST(CubicBSplineBatch, PathsResolveToOnesThisCpuHas) {
  EXPECT_EQ(resolved_simd_path(SimdPath::Scalar), SimdPath::Scalar);
  for (SimdPath path : kPaths) EXPECT_TRUE(simd_path_available(resolved_simd_path(path)));
  EXPECT_NE(resolved_simd_path(SimdPath::Best), SimdPath::Best);
  if (!simd_path_available(SimdPath::Avx512)) {
    EXPECT_NE(resolved_simd_path(SimdPath::Avx512), SimdPath::Avx512);
  }
  EXPECT_STREQ(simd_path_name(SimdPath::Avx2), "avx2");
}
}  // namespace
}  // namespace endocast
