// bisect_crossings() (ray/bisect_crossings.hpp), the bracket bisection of many rays on the
// batched B-spline's lanes, against the plain bisection at the same float points.
#include <endocast/ray/bisect_crossings.hpp>
#include <endocast/ray/hit_search.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "../sampling/kernel_test_util.hpp"

namespace endocast {
namespace {

using test::random_volume;
const auto& kPaths = test::simd_paths;

// bisect_crossings() against the plain bisection over sample() at the same float points: rays
// through a random field, brackets from a fixed-step search, some near every border,
// one through a NaN voxel; on every path the CPU has, uint16 and float voxels.
template <class T>
void check_bisection(double lo_value, double hi_value) {
  auto v = random_volume<T>({24, 20, 18}, lo_value, hi_value, 21);
  if constexpr (std::is_floating_point_v<T>) v.data()[v.voxel_count() / 2 + 24 * 3 + 5] = std::numeric_limits<T>::quiet_NaN();
  const CubicBSplineSampler<T, float> s(v);
  const CrossingTest test{2.0f, -float(0.5 * (lo_value + hi_value)), 0.0f, 1.0f};  // g = 2 v - (lo + hi) - 0
  auto value_at = [&](const glm::dvec3& o, const glm::dvec3& d, double t) { return s.template sample<NeedValue>(glm::vec3(o + d * t)).value; };
  auto far = [&](float x) { return test.sign * ((test.scale * x + test.offset) - test.iso) >= 0.0f; };
  std::vector<glm::dvec3> origins, directions;
  std::vector<double> lo, hi;
  std::vector<int> steps;
  detail::Random rng(5);
  while (origins.size() < 600) {
    const glm::dvec3 o(rng.uniform(-1, 24), rng.uniform(-1, 20), rng.uniform(-1, 18));
    const glm::dvec3 d = glm::normalize(glm::dvec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)));
    const double step = 0.45;
    for (int k = 0; k < 40; ++k) {
      const float a = value_at(o, d, step * k), b = value_at(o, d, step * (k + 1));
      if (!far(a) && far(b)) {
        origins.push_back(o), directions.push_back(d), lo.push_back(step * k), hi.push_back(step * (k + 1));
        steps.push_back(int(origins.size() % 13));  // 0 (left alone) to 12
        break;
      }
    }
  }
  // the reference: hit_search.inl's bisection, step by step, at the float points
  std::vector<double> want_lo = lo, want_hi = hi;
  for (std::size_t i = 0; i < lo.size(); ++i)
    for (int k = 0; k < steps[i]; ++k) {
      const double mid = 0.5 * (want_lo[i] + want_hi[i]);
      (far(value_at(origins[i], directions[i], mid)) ? want_hi[i] : want_lo[i]) = mid;
    }
  for (SimdPath path : kPaths) {
    if (!simd_path_available(path)) continue;
    SCOPED_TRACE(simd_path_name(path));
    std::vector<double> got_lo = lo, got_hi = hi;
    bisect_crossings(s, origins.data(), directions.data(), got_lo.data(), got_hi.data(), steps.data(), lo.size(), test, path);
    std::size_t same = 0;
    for (std::size_t i = 0; i < lo.size(); ++i) {
      if (steps[i] == 0) {
        EXPECT_EQ(got_lo[i], lo[i]);
        EXPECT_EQ(got_hi[i], hi[i]);
      }
      EXPECT_DOUBLE_EQ(got_hi[i] - got_lo[i], want_hi[i] - want_lo[i]) << "ray " << i;
      // a halving may go the other way only where the field is within roundings of the threshold
      // at that midpoint: the answers then lie within the interval of that step
      EXPECT_NEAR(0.5 * (got_lo[i] + got_hi[i]), 0.5 * (want_lo[i] + want_hi[i]), 1e-3) << "ray " << i;
      same += got_lo[i] == want_lo[i];
    }
    EXPECT_GE(same, lo.size() * 97 / 100);
    if (path == SimdPath::Scalar) {
      EXPECT_EQ(same, lo.size());
    }
  }
}

TEST(BisectCrossings, BisectionOfCrossingsIsThePlainBisectionAtTheSameFloatPoints) {
  check_bisection<std::uint16_t>(0, 4000);
  check_bisection<float>(-1000, 1000);
}

}  // namespace
}  // namespace endocast
