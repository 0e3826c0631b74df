#include <endocast/sampling/bspline_prefilter.hpp>
#include <endocast/sampling/cubic_bspline.hpp>
#include <endocast/detail/random.hpp>
#include <endocast/sampling/gpu_bspline.hpp>

#include <gtest/gtest.h>

#include "kernel_test_util.hpp"

using namespace endocast;
using namespace endocast::test;
using dvec3 = glm::dvec3;

TEST(BSplineWeights, PartitionOfUnityAndSharedSourceMatchesCpuCopy) {
  detail::shared::SharedKernels<double, void> k{};
  for (double a : {0.0, 0.1, 0.25, 0.5, 0.75, 0.999999}) {
    double w[4], dw[4], d2w[4];
    detail::bspline_weights(a, w, dw, d2w, NeedAll);
    const glm::dvec4 sw = k.endocast_bspline_w(a), sdw = k.endocast_bspline_dw(a), sd2w = k.endocast_bspline_d2w(a);
    for (int i = 0; i < 4; ++i) {
      EXPECT_NEAR(w[i], sw[i], 1e-16);
      EXPECT_NEAR(dw[i], sdw[i], 1e-16);
      EXPECT_NEAR(d2w[i], sd2w[i], 1e-16);
    }
    EXPECT_NEAR(w[0] + w[1] + w[2] + w[3], 1.0, 1e-15);
    EXPECT_NEAR(dw[0] + dw[1] + dw[2] + dw[3], 0.0, 1e-15);
    EXPECT_NEAR(d2w[0] + d2w[1] + d2w[2] + d2w[3], 0.0, 1e-15);
    // first moments: sum (k - a) w = 0 (centred), sum (k - a) dw = -1 (derivative of x)
    double m = 0, dm = 0;
    for (int i = 0; i < 4; ++i) m += (i - 1 - a) * w[i], dm += (i - 1 - a) * dw[i];
    EXPECT_NEAR(m, 0.0, 1e-15);
    EXPECT_NEAR(dm, 1.0, 1e-15);
  }
}

TEST(CubicBSpline, ReproducesAffineDataExactly) {
  const auto v = field_volume({12, 11, 10}, [](dvec3 p) { return 3 * p.x - 2 * p.y + 0.5 * p.z + 7; });
  const CubicBSplineSampler<float, double> s(v);
  detail::Random rng(1);
  for (int i = 0; i < 500; ++i) {
    const dvec3 p{rng.uniform(1, 9), rng.uniform(1, 8), rng.uniform(1, 7)};  // stencil inside
    const auto d = s.derivatives(p);
    EXPECT_NEAR(d.value, 3 * p.x - 2 * p.y + 0.5 * p.z + 7, 1e-12);
    EXPECT_NEAR(d.gradient.x, 3, 1e-12);
    EXPECT_NEAR(d.gradient.y, -2, 1e-12);
    EXPECT_NEAR(d.gradient.z, 0.5, 1e-12);
    for (int c = 0; c < 3; ++c)
      for (int r = 0; r < 3; ++r) EXPECT_NEAR(d.hessian[c][r], 0.0, 1e-12);
  }
}

TEST(CubicBSpline, MapsXSquaredToXSquaredPlusAThird) {
  const auto v = field_volume({16, 6, 6}, [](dvec3 p) { return p.x * p.x; });
  const CubicBSplineSampler<float, double> s(v);
  for (double x = 1.0; x <= 13.0; x += 0.37) {
    const auto d = s.derivatives({x, 2.5, 2.5});
    EXPECT_NEAR(d.value, x * x + 1.0 / 3.0, 1e-12) << x;
    EXPECT_NEAR(d.gradient.x, 2 * x, 1e-12) << x;
    EXPECT_NEAR(d.hessian[0][0], 2.0, 1e-12) << x;
    EXPECT_NEAR(d.gradient.y, 0.0, 1e-12);
  }
}

TEST(CubicBSpline, FastPathEqualsSharedTapsKernelEverywhere) {
  detail::Random rng(2);
  const auto v = field_volume({9, 7, 5}, [&](dvec3) { return rng.uniform(-1000, 3000); });
  const CubicBSplineSampler<float, double> fast(v);
  const SharedTapsSampler<float, double> taps(v);
  for (int i = 0; i < 2000; ++i) {
    const dvec3 p{rng.uniform(-4, 12), rng.uniform(-4, 10), rng.uniform(-4, 8)};  // also beyond borders
    const auto a = fast.derivatives(p), b = taps.derivatives(p);
    EXPECT_NEAR(a.value, b.value, 1e-9);
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(a.gradient[c], b.gradient[c], 1e-9);
      for (int r = 0; r < 3; ++r) EXPECT_NEAR(a.hessian[c][r], b.hessian[c][r], 1e-9);
    }
  }
}

template <class T>
void value_alone_equals_the_full_sample(double lo, double hi) {
  // the value-only interior path of 16-bit voxels (four lanes) against the separable sums of
  // the full request, and against the double sampler, inside and across the borders
  detail::Random rng(11);
  Geometry g;
  g.size = {12, 9, 7};
  Volume<T> v(g);
  for (std::uint64_t z = 0; z < 7; ++z)
    for (std::uint64_t y = 0; y < 9; ++y)
      for (std::uint64_t x = 0; x < 12; ++x) v(x, y, z) = static_cast<T>(std::lround(rng.uniform(lo, hi)));
  v(5, 4, 3) = static_cast<T>(hi), v(6, 4, 3) = static_cast<T>(lo);  // the extremes side by side
  const CubicBSplineSampler<T, float> s(v);
  const CubicBSplineSampler<T, double> exact(v);
  for (int i = 0; i < 4000; ++i) {
    const dvec3 p{rng.uniform(-3, 14), rng.uniform(-3, 11), rng.uniform(-3, 9)};
    const float alone = s.template sample<NeedValue>(p).value;
    EXPECT_NEAR(alone, s.template sample<NeedAll>(p).value, 1e-6 * (hi - lo)) << p.x << " " << p.y << " " << p.z;
    EXPECT_NEAR(alone, exact.template sample<NeedValue>(p).value, 1e-6 * (hi - lo));
  }
  EXPECT_TRUE(std::isnan(s.template sample<NeedValue>(dvec3(std::nan(""), 1, 1)).value));
}

TEST(CubicBSpline, ValueAloneOfSixteenBitVoxelsEqualsTheFullSample) {
  value_alone_equals_the_full_sample<std::uint16_t>(0, 65535);
  value_alone_equals_the_full_sample<std::int16_t>(-32768, 32767);
}

TEST(CubicBSpline, GpuFormulationEqualsTheTapsUpToRoundingIncludingHalfVoxel) {
  detail::Random rng(3);
  const auto v = field_volume({10, 9, 8}, [&](dvec3) { return rng.uniform(-1000, 3000); });
  const CubicBSplineSampler<float, double> taps(v);
  const GpuBSplineSampler<float, double> gpu(v, 0);
  auto check = [&](dvec3 p) {
    const auto a = taps.derivatives(p), b = gpu.sample(p);
    EXPECT_NEAR(a.value, b.value, 1e-8) << p.x << "," << p.y << "," << p.z;
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(a.gradient[c], b.gradient[c], 1e-8);
      for (int r = 0; r < 3; ++r) {
        EXPECT_TRUE(std::isfinite(b.hessian[c][r]));
        EXPECT_NEAR(a.hessian[c][r], b.hessian[c][r], 1e-7);
      }
    }
  };
  for (int i = 0; i < 1000; ++i) check({rng.uniform(-3, 12), rng.uniform(-3, 11), rng.uniform(-3, 10)});
  // fractional position 0.5, where the second-derivative weights give g0 = 0
  check({4.5, 3.5, 2.5});
  check({0.5, 0.5, 0.5});
  check({8.5, 7.5, 6.5});
}

TEST(CubicBSpline, GpuFormulationWithEightBitWeightsStaysWithinItsStatedError) {
  detail::Random rng(4);
  // a smooth field of range 2000 (a CT edge scale)
  const auto v = field_volume({20, 20, 20}, [](dvec3 p) { return 1000 * std::sin(0.3 * p.x) * std::cos(0.2 * p.y) + 30 * p.z; });
  const CubicBSplineSampler<float, double> taps(v);
  const GpuBSplineSampler<float, double> gpu8(v, 8);
  double worst = 0;
  for (int i = 0; i < 2000; ++i) {
    const dvec3 p{rng.uniform(2, 17), rng.uniform(2, 17), rng.uniform(2, 17)};
    worst = std::max(worst, std::abs(taps.value(p) - gpu8.value(p)));
  }
  // documented bound: a few 1e-3 of the intensity range (2000): 8-bit positions
  EXPECT_LT(worst, 0.005 * 2000);
  EXPECT_GT(worst, 0.0);  // the emulation does quantise
}

TEST(CubicBSpline, InterpolatingSplineReproducesSamplesIncludingBorders) {
  detail::Random rng(5);
  for (glm::u64vec3 size : {glm::u64vec3(1, 1, 1), glm::u64vec3(2, 2, 2), glm::u64vec3(3, 1, 7), glm::u64vec3(17, 6, 40)}) {
    const auto v = field_volume(size, [&](dvec3) { return rng.uniform(-1000, 3000); });
    const Volume<float> c = bspline_prefilter(v);
    const CubicBSplineSampler<float, double> s(c);
    for (std::uint64_t z = 0; z < size.z; ++z)
      for (std::uint64_t y = 0; y < size.y; ++y)
        for (std::uint64_t x = 0; x < size.x; ++x)
          EXPECT_NEAR(s.value(dvec3(x, y, z)), v(x, y, z), 2e-3) << size.x << "x" << size.y << "x" << size.z;
  }
}

TEST(CubicBSpline, SmoothFieldErrorsWithinStatedBounds) {
  // f = sin(wx) cos(wy) sin(wz) with w = 2 pi / 16 voxels: the interpolating spline is 4th
  // order; the approximating one smooths by the B-spline's variance (1/3 voxel^2 per axis).
  const double w = 2 * 3.14159265358979 / 16;
  auto f = [w](dvec3 p) { return std::sin(w * p.x) * std::cos(w * p.y) * std::sin(w * p.z); };
  const auto v = field_volume({32, 32, 32}, f);
  const Volume<float> c = bspline_prefilter(v);
  const CubicBSplineSampler<float, double> interp(c), approx(v);
  detail::Random rng(6);
  double e_interp = 0, e_approx = 0, e_grad = 0;
  for (int i = 0; i < 3000; ++i) {
    const dvec3 p{rng.uniform(4, 27), rng.uniform(4, 27), rng.uniform(4, 27)};
    const auto d = interp.derivatives(p);
    e_interp = std::max(e_interp, std::abs(d.value - f(p)));
    const dvec3 g{w * std::cos(w * p.x) * std::cos(w * p.y) * std::sin(w * p.z),
                  -w * std::sin(w * p.x) * std::sin(w * p.y) * std::sin(w * p.z),
                  w * std::sin(w * p.x) * std::cos(w * p.y) * std::cos(w * p.z)};
    e_grad = std::max(e_grad, glm::length(d.gradient - g));
    // the approximating spline of a pure sine is the sine times (2 + cos(w)) / 3 per axis
    const double gain = std::pow((2 + std::cos(w)) / 3, 3);
    e_approx = std::max(e_approx, std::abs(approx.value(p) - gain * f(p)));
  }
  EXPECT_LT(e_interp, 1e-3);   // 5/384 (w h)^4 = 3.1e-4 per axis, measured 3.9e-4
  EXPECT_LT(e_grad, 2e-3 * w * 16);
  EXPECT_LT(e_approx, 2e-4);
}

TEST(CubicBSpline, StiffAndExtremeInputsGiveFiniteResults) {
  // a 2000 HU step inside one voxel, one-voxel walls, 12-bit extremes
  Geometry g;
  g.size = {8, 8, 8};
  Volume<std::uint16_t> step(g);
  for (std::uint64_t z = 0; z < 8; ++z)
    for (std::uint64_t y = 0; y < 8; ++y)
      for (std::uint64_t x = 0; x < 8; ++x)
        step(x, y, z) = static_cast<std::uint16_t>(x < 4 ? 24 : (x == 4 ? 4095 : ((x + y + z) % 2 ? 0 : 4095)));
  const CubicBSplineSampler<std::uint16_t, float> s(step);
  const GpuBSplineSampler<std::uint16_t, float> gpu(step, 8);
  detail::Random rng(7);
  for (int i = 0; i < 3000; ++i) {
    const glm::vec3 p{float(rng.uniform(-50, 60)), float(rng.uniform(-3, 11)), float(rng.uniform(-1e6, 1e6))};
    const auto d = s.derivatives(p);
    const auto e = gpu.sample(p);
    ASSERT_TRUE(std::isfinite(d.value) && std::isfinite(e.value));
    for (int c = 0; c < 3; ++c) {
      ASSERT_TRUE(std::isfinite(d.gradient[c]) && std::isfinite(e.gradient[c]));
      for (int r = 0; r < 3; ++r) ASSERT_TRUE(std::isfinite(d.hessian[c][r]) && std::isfinite(e.hessian[c][r]));
    }
    EXPECT_GE(d.value, -1e-3f);
    EXPECT_LE(d.value, 4095.001f);  // convex weights: no overshoot
  }
  // constant volumes: exact value, zero derivatives
  Volume<float> flat(g, 123.0f);
  const auto d = CubicBSplineSampler<float, double>(flat).derivatives({3.3, -7, 100});
  EXPECT_NEAR(d.value, 123.0, 1e-12);
  EXPECT_NEAR(glm::length(d.gradient), 0.0, 1e-12);
}

TEST(CubicBSpline, TinyVolumesAndBorders) {
  Geometry g;
  g.size = {1, 1, 1};
  Volume<std::int16_t> one(g, std::int16_t{-5});
  const CubicBSplineSampler<std::int16_t, double> s(one);
  for (double x : {-3.0, 0.0, 0.5, 2.0}) {
    const auto d = s.derivatives({x, x, -x});
    EXPECT_NEAR(d.value, -5.0, 1e-12);
    EXPECT_NEAR(glm::length(d.gradient), 0.0, 1e-12);
  }
  g.size = {2, 2, 2};
  const auto two = field_volume({2, 2, 2}, [](dvec3 p) { return p.x + 10 * p.y + 100 * p.z; });
  const CubicBSplineSampler<float, double> t(two);
  const auto d = t.derivatives({0.5, 0.5, 0.5});
  EXPECT_NEAR(d.value, 55.5, 1e-12);  // symmetric stencil: the mean
  EXPECT_TRUE(std::isfinite(d.gradient.x));
}

TEST(CubicBSpline, NanVoxelsStayLocalAndNanPointsGiveNan) {
  auto v = field_volume({12, 12, 12}, [](dvec3 p) { return p.x; });
  v(6, 6, 6) = std::nanf("");
  const CubicBSplineSampler<float, float> s(v);
  EXPECT_TRUE(std::isnan(s.value({6.2f, 6.0f, 5.5f})));  // its stencil holds the NaN
  EXPECT_FLOAT_EQ(s.value({2.5f, 3.0f, 3.0f}), 2.5f);     // far from it: untouched
  EXPECT_TRUE(std::isnan(s.value({std::nanf(""), 1.0f, 1.0f})));
  EXPECT_TRUE(std::isnan(s.gradient({1.0f, INFINITY, 1.0f}).x));
  // an infinite voxel: infinite or NaN where its stencil reaches, finite elsewhere
  v(3, 3, 3) = INFINITY;
  EXPECT_FALSE(std::isfinite(s.value({3.0f, 3.5f, 3.0f})));
  EXPECT_TRUE(std::isfinite(s.value({9.0f, 9.0f, 9.0f})));
}

TEST(CubicBSpline, WorldFrameDerivativesFollowSpacingAndDirection) {
  Geometry g;
  g.size = {12, 12, 12};
  g.spacing = {0.7, 0.9, 1.5};
  g.origin = {10, -20, 5};
  const double c = std::cos(0.4), s = std::sin(0.4);
  g.direction = glm::dmat3(glm::dvec3(c, s, 0), glm::dvec3(-s, c, 0), glm::dvec3(0, 0, 1));
  // an affine field of world position: f = a . w + b, and a quadratic in world x
  const glm::dvec3 a{2.0, -1.0, 0.25};
  Volume<float> v(g);
  for (std::uint64_t z = 0; z < 12; ++z)
    for (std::uint64_t y = 0; y < 12; ++y)
      for (std::uint64_t x = 0; x < 12; ++x) v(x, y, z) = static_cast<float>(glm::dot(a, g.index_to_world(dvec3(x, y, z))));
  const WorldSampler<CubicBSplineSampler<float, double>> ws(CubicBSplineSampler<float, double>(v), g);
  const dvec3 p = g.index_to_world({5.3, 6.1, 4.7});
  const auto d = ws.sample(p);
  EXPECT_NEAR(d.value, glm::dot(a, p), 1e-4);
  EXPECT_NEAR(d.gradient.x, a.x, 1e-5);
  EXPECT_NEAR(d.gradient.y, a.y, 1e-5);
  EXPECT_NEAR(d.gradient.z, a.z, 1e-5);
}
