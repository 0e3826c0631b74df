#include <endocast/detail/random.hpp>
#include <endocast/ray/hit_search.hpp>

#include <gtest/gtest.h>

#include <cmath>

using namespace endocast;
using dvec3 = glm::dvec3;

namespace {
const dvec3 origin{0, 0, 0}, dir{1, 0, 0};
}

TEST(HitSearch, FindsRisingAndFallingCrossingsOfALinearRamp) {
  auto ramp = [](dvec3 p) { return 100.0 * p.x; };
  const auto b = find_crossing(ramp, origin, dir, 0.0, 10.0, 0.5, 333.0, Crossing::Rising);
  ASSERT_TRUE(b.found);
  EXPECT_DOUBLE_EQ(b.t_lo, 3.0);
  EXPECT_DOUBLE_EQ(b.t_hi, 3.5);
  for (auto method : {Refinement::Bisection, Refinement::Illinois}) {
    const double t = refine_crossing(ramp, origin, dir, 333.0, Crossing::Rising, b, method, 10);
    EXPECT_NEAR(t, 3.33, method == Refinement::Bisection ? 0.5 / 2048 : 1e-12);
  }
  auto down = [](dvec3 p) { return 1000.0 - 100.0 * p.x; };
  const auto f = find_crossing(down, origin, dir, 0.0, 10.0, 0.5, 333.0, Crossing::Falling);
  ASSERT_TRUE(f.found);
  EXPECT_NEAR(refine_crossing(down, origin, dir, 333.0, Crossing::Falling, f, Refinement::Illinois, 10), 6.67, 1e-12);
  EXPECT_FALSE(find_crossing(down, origin, dir, 0.0, 10.0, 0.5, 333.0, Crossing::Rising).found);
}

TEST(HitSearch, BisectionErrorHalvesEachStep) {
  auto f = [](dvec3 p) { return std::tanh(p.x - 2.345); };
  const auto b = find_crossing(f, origin, dir, 0.0, 5.0, 1.0, 0.0, Crossing::Rising);
  for (int steps = 0; steps <= 20; ++steps) {
    const double t = refine_crossing(f, origin, dir, 0.0, Crossing::Rising, b, Refinement::Bisection, steps);
    EXPECT_LE(std::abs(t - 2.345), (b.t_hi - b.t_lo) / std::pow(2.0, steps + 1) + 1e-15) << steps;
  }
  // Illinois: superlinear on the smooth crossing
  EXPECT_NEAR(refine_crossing(f, origin, dir, 0.0, Crossing::Rising, b, Refinement::Illinois, 8), 2.345, 1e-10);
}

TEST(HitSearch, StepsPlateausAndNanNeverLeaveTheBracket) {
  detail::Random rng(9);
  const std::vector<std::function<double(dvec3)>> fields = {
      [](dvec3 p) { return p.x < 1.2345 ? -1000.0 : 1000.0; },                        // a step
      [](dvec3 p) { return p.x < 1.0 ? -1.0 : (p.x < 3.0 ? 0.0 : 1.0); },            // a plateau at the threshold
      [](dvec3 p) { return (p.x > 1.5 && p.x < 1.7) ? std::nan("") : p.x - 1.6; },  // NaN around the root
      [](dvec3 p) { return std::floor(p.x * 3) - 4.0; },                            // a staircase
  };
  for (const auto& f : fields) {
    const auto b = find_crossing(f, origin, dir, 0.0, 5.0, 0.7, 0.0, Crossing::Rising);
    ASSERT_TRUE(b.found);
    EXPECT_LT(b.g_lo, 0.0);
    EXPECT_GE(b.g_hi, 0.0);
    for (auto method : {Refinement::Bisection, Refinement::Illinois})
      for (int steps : {0, 1, 5, 10, 60}) {
        const double t = refine_crossing(f, origin, dir, 0.0, Crossing::Rising, b, method, steps);
        EXPECT_TRUE(t >= b.t_lo && t <= b.t_hi) << t;
      }
  }
  // the step: both methods close in on it
  auto step = fields[0];
  const auto b = find_crossing(step, origin, dir, 0.0, 5.0, 0.7, 0.0, Crossing::Rising);
  EXPECT_NEAR(refine_crossing(step, origin, dir, 0.0, Crossing::Rising, b, Refinement::Bisection, 30), 1.2345, 1e-8);
  EXPECT_NEAR(refine_crossing(step, origin, dir, 0.0, Crossing::Rising, b, Refinement::Illinois, 60), 1.2345, 1e-6);
}

TEST(HitSearch, NanSamplesNeverOpenOrCloseABracket) {
  auto f = [](dvec3 p) { return p.x < 2.0 ? std::nan("") : p.x - 3.0; };
  const auto b = find_crossing(f, origin, dir, 0.0, 6.0, 0.5, 0.0, Crossing::Rising);
  ASSERT_TRUE(b.found);
  EXPECT_DOUBLE_EQ(b.t_lo, 2.5);
  auto all_nan = [](dvec3) { return std::nan(""); };
  EXPECT_FALSE(find_crossing(all_nan, origin, dir, 0.0, 6.0, 0.5, 0.0, Crossing::Rising).found);
}

TEST(HitSearch, DegenerateRangesAndStepsTerminate) {
  int calls = 0;
  auto counting = [&calls](dvec3 p) { ++calls; return p.x - 1e9; };
  EXPECT_FALSE(find_crossing(counting, origin, dir, 0.0, 1e12, 1e-9, 0.0, Crossing::Rising).found);
  EXPECT_LE(calls, max_march_steps + 1);
  for (double step : {0.0, -1.0, std::nan("")})
    EXPECT_FALSE(find_crossing(counting, origin, dir, 0.0, 1.0, step, 0.0, Crossing::Rising).found);
  EXPECT_FALSE(find_crossing(counting, origin, dir, 5.0, 1.0, 0.1, 0.0, Crossing::Rising).found);
  // a start already above the threshold is no crossing
  auto high = [](dvec3) { return 10.0; };
  EXPECT_FALSE(find_crossing(high, origin, dir, 0.0, 1.0, 0.1, 0.0, Crossing::Rising).found);
}

TEST(HitSearch, MaxAlongSkipsNan) {
  auto f = [](dvec3 p) { return p.x == 3.0 ? std::nan("") : p.x; };
  EXPECT_DOUBLE_EQ(max_along(f, origin, dir, 1.0, 5), 5.0);
  EXPECT_DOUBLE_EQ(max_along(f, origin, -dir, 1.0, 4), -1.0);
}
