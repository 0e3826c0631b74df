#include <endocast/sampling/bspline_prefilter.hpp>
#include <endocast/sampling/cubic_bspline.hpp>
#include <endocast/sampling/curvature.hpp>
#include <endocast/detail/random.hpp>

#include <gtest/gtest.h>

#include <cstdio>

#include "kernel_test_util.hpp"

using namespace endocast;
using namespace endocast::test;
using dvec3 = glm::dvec3;
using dmat3 = glm::dmat3;

namespace {
// exact derivatives of the distance to a centre, |x - c|
void sphere_derivatives(dvec3 x, dvec3 c, dvec3& g, dmat3& H) {
  const dvec3 d = x - c;
  const double r = glm::length(d);
  g = d / r;
  H = (dmat3(1.0) - glm::outerProduct(g, g)) / r;
}
}  // namespace

TEST(Curvature, SphereFromOutsideAndInsideExactDerivatives) {
  dvec3 g;
  dmat3 H;
  sphere_derivatives({3, 4, 12}, {0, 0, 0}, g, H);  // r = 13
  // the field grows outward: the viewer outside is on the high side
  const auto out = curvature(g, H, Orientation::FromHigh);
  ASSERT_TRUE(out.valid);
  EXPECT_NEAR(out.k1, 1.0 / 13, 1e-15);
  EXPECT_NEAR(out.k2, 1.0 / 13, 1e-15);
  EXPECT_NEAR(out.shape_index(), 1.0, 1e-15);
  EXPECT_NEAR(out.curvedness(), 1.0 / 13, 1e-15);
  EXPECT_NEAR(glm::dot(out.normal, dvec3(3, 4, 12) / 13.0), 1.0, 1e-15);
  // umbilic: directions are still an orthonormal tangent frame
  EXPECT_NEAR(glm::length(out.e1), 1.0, 1e-12);
  EXPECT_NEAR(glm::dot(out.e1, out.normal), 0.0, 1e-12);
  EXPECT_NEAR(glm::dot(out.e2, out.e1), 0.0, 1e-12);
  const auto in = curvature(g, H, Orientation::FromLow);
  EXPECT_NEAR(in.k1, -1.0 / 13, 1e-15);
  EXPECT_NEAR(in.k2, -1.0 / 13, 1e-15);
  EXPECT_NEAR(in.shape_index(), -1.0, 1e-15);
  EXPECT_NEAR(in.gaussian(), 1.0 / 169, 1e-15);
}

TEST(Curvature, CylinderSaddleAndDirections) {
  // distance to the z axis: k = 1/R across, 0 along
  const dvec3 x{0, 5, 2};
  const dvec3 g{0, 1, 0};
  const dmat3 H(dvec3(1.0 / 5, 0, 0), dvec3(0, 0, 0), dvec3(0, 0, 0));
  const auto c = curvature(g, H, Orientation::FromHigh);
  EXPECT_NEAR(c.k1, 0.2, 1e-15);
  EXPECT_NEAR(c.k2, 0.0, 1e-15);
  EXPECT_NEAR(std::abs(c.e1.x), 1.0, 1e-12);  // the curved direction goes around the axis
  EXPECT_NEAR(std::abs(c.e2.z), 1.0, 1e-12);
  EXPECT_NEAR(c.shape_index(), 0.5, 1e-15);
  (void)x;
  // a saddle z = (x^2 - y^2) / 2 as f = z - (x^2 - y^2)/2 at the origin
  const auto s = curvature(dvec3(0, 0, 1), dmat3(dvec3(-1, 0, 0), dvec3(0, 1, 0), dvec3(0, 0, 0)), Orientation::FromLow);
  EXPECT_NEAR(s.k1, 1.0, 1e-15);
  EXPECT_NEAR(s.k2, -1.0, 1e-15);
  EXPECT_NEAR(s.shape_index(), 0.0, 1e-15);
  EXPECT_NEAR(s.mean(), 0.0, 1e-15);
}

TEST(Curvature, DegenerateInputsGiveInvalidZeros) {
  const dmat3 H(1.0);
  for (const dvec3 g : {dvec3(0), dvec3(1e-9, 0, 0), dvec3(std::nan(""), 1, 0), dvec3(INFINITY, 0, 0)}) {
    const auto c = curvature(g, H);
    EXPECT_FALSE(c.valid);
    EXPECT_EQ(c.k1, 0.0);
    EXPECT_EQ(c.k2, 0.0);
    EXPECT_EQ(glm::length(c.normal), 0.0);
    EXPECT_EQ(c.shape_index(), 0.0);
  }
  dmat3 bad(1.0);
  bad[1][2] = std::nan("");
  EXPECT_FALSE(curvature(dvec3(1, 0, 0), bad).valid);
  // a threshold of the caller's choosing
  EXPECT_FALSE(curvature(dvec3(0.5, 0, 0), H, Orientation::FromLow, 1.0).valid);
  EXPECT_TRUE(curvature(dvec3(1.5, 0, 0), H, Orientation::FromLow, 1.0).valid);
  // flat: valid, zero curvature
  const auto flat = curvature(dvec3(0, 0, 2), dmat3(0.0));
  EXPECT_TRUE(flat.valid);
  EXPECT_EQ(flat.k1, 0.0);
  EXPECT_EQ(flat.shape_index(), 0.0);
}

TEST(Curvature, FloatUmbilicClampsTheDiscriminant) {
  // rounding makes 2F^2 - T^2 slightly negative at umbilics: clamped, never NaN
  glm::vec3 g;
  glm::mat3 H;
  for (int i = 1; i < 200; ++i) {
    const glm::vec3 d = glm::normalize(glm::vec3(float(i), 0.37f * float(i % 7), 1.0f + float(i % 3)));
    const float r = 3.0f + 0.01f * float(i);
    g = d;
    H = (glm::mat3(1.0f) - glm::outerProduct(d, d)) / r;
    const auto c = curvature(g, H, Orientation::FromHigh);
    ASSERT_TRUE(c.valid);
    ASSERT_TRUE(std::isfinite(c.k1) && std::isfinite(c.k2));
    EXPECT_NEAR(c.k1, 1.0f / r, 2e-6f);
    EXPECT_NEAR(c.k2, 1.0f / r, 2e-6f);
    EXPECT_TRUE(std::isfinite(c.e1.x));
  }
}

namespace {
struct FieldCase {
  const char* name;
  std::function<double(dvec3)> f;
  dvec3 point;       // on the surface f = iso
  double iso, k1, k2;
};
}  // namespace

TEST(Curvature, SampledDistanceFieldsThroughTheSplines) {
  const dvec3 c{24, 24, 24};
  const std::vector<FieldCase> cases = {
      {"sphere r=10", [c](dvec3 p) { return glm::length(p - c); }, c + dvec3(10, 0, 0), 10, 0.1, 0.1},
      {"sphere r=6", [c](dvec3 p) { return glm::length(p - c); }, c + glm::normalize(dvec3(1, 2, 2)) * 6.0, 6, 1.0 / 6, 1.0 / 6},
      {"cylinder r=8", [c](dvec3 p) { return std::hypot(p.x - c.x, p.y - c.y); }, c + dvec3(0, 8, 0), 8, 0.125, 0},
      {"torus outer", [c](dvec3 p) { return std::hypot(std::hypot(p.x - c.x, p.y - c.y) - 12, p.z - c.z); },
       c + dvec3(16, 0, 0), 4, 0.25, 1.0 / 16},
      {"torus inner", [c](dvec3 p) { return std::hypot(std::hypot(p.x - c.x, p.y - c.y) - 12, p.z - c.z); },
       c + dvec3(8, 0, 0), 4, 0.25, -1.0 / 8},
  };
  for (const auto& fc : cases) {
    const auto v = field_volume({49, 49, 49}, fc.f);
    const Volume<float> coeff = bspline_prefilter(v);
    for (int interpolating = 0; interpolating < 2; ++interpolating) {
      const Volume<float>& source = interpolating ? coeff : v;
      const CubicBSplineSampler<float, double> s(source);
      const CubicBSplineSampler<float, float> sf(source);
      const auto d = s.derivatives(fc.point);
      const auto df = sf.derivatives(glm::vec3(fc.point));
      const auto k = curvature(d.gradient, d.hessian, Orientation::FromHigh);
      const auto kf = curvature(df.gradient, df.hessian, Orientation::FromHigh);
      ASSERT_TRUE(k.valid && kf.valid) << fc.name;
      // within 4% of the largest curvature for both kinds, in float and double (measured worst:
      // 2.1%, the torus tube of radius 4 voxels through the interpolating spline)
      const double tol = 0.04 * std::max(std::abs(fc.k1), std::abs(fc.k2));
      const char* kind = interpolating ? " interpolating" : " approximating";
      EXPECT_NEAR(k.k1, fc.k1, tol) << fc.name << kind;
      EXPECT_NEAR(k.k2, fc.k2, tol) << fc.name << kind;
      EXPECT_NEAR(kf.k1, k.k1, 1e-4 * std::abs(fc.k1) + 1e-6) << fc.name << kind << " float";
      EXPECT_NEAR(kf.k2, k.k2, 1e-4 * std::abs(fc.k1) + 1e-6) << fc.name << kind << " float";
      // the gradient is the unit normal of the distance field
      EXPECT_NEAR(glm::length(d.gradient), 1.0, 0.02) << fc.name << kind;  // smoothing: 1.3% on the torus
      if (interpolating) {
        EXPECT_NEAR(d.value, fc.iso, 2e-3) << fc.name;
      }
    }
  }
}

TEST(Curvature, PrincipalCurvaturesAloneEqualTheFullResultBitForBit) {
  detail::Random rng(7);
  for (int i = 0; i < 5000; ++i) {
    const glm::vec3 g(float(rng.uniform(-2, 2)), float(rng.uniform(-2, 2)), float(rng.uniform(-2, 2)));
    glm::mat3 H;
    for (int c = 0; c < 3; ++c)
      for (int r = c; r < 3; ++r) H[c][r] = H[r][c] = float(rng.uniform(-1, 1));
    for (const Orientation o : {Orientation::FromLow, Orientation::FromHigh}) {
      const auto full = curvature(g, H, o, 1e-3f);
      const auto k = principal_curvatures(g, H, o, 1e-3f);
      ASSERT_EQ(k.valid, full.valid);
      ASSERT_EQ(k.k1, full.k1) << i;
      ASSERT_EQ(k.k2, full.k2) << i;
    }
  }
  // degenerate points: invalid zeros, as curvature()
  for (const dvec3 g : {dvec3(0), dvec3(std::nan(""), 1, 0), dvec3(INFINITY, 0, 0)}) {
    const auto k = principal_curvatures(g, dmat3(1.0));
    EXPECT_FALSE(k.valid);
    EXPECT_EQ(k.k1, 0.0);
    EXPECT_EQ(k.k2, 0.0);
  }
}

TEST(Curvature, FloatSamplerAtDoublePointsKeepsK1K2WithinTenToTheMinusFiveOfDouble) {
  // a sphere's distance field far from the index origin, where a float point is rounded by
  // about 1e-5 voxel: fractions taken in double keep the float sampler close to the double one
  Geometry geo;
  geo.size = {48, 48, 48};
  Volume<float> v(geo);
  const dvec3 c(24.3, 23.8, 24.1);
  for (std::uint64_t z = 0; z < 48; ++z)
    for (std::uint64_t y = 0; y < 48; ++y)
      for (std::uint64_t x = 0; x < 48; ++x) v(x, y, z) = float(glm::length(dvec3(x, y, z) - c));
  const CubicBSplineSampler<float, float> fs(v);
  const CubicBSplineSampler<float, double> ds(v);
  detail::Random rng(3);
  double worst = 0;
  for (int i = 0; i < 2000; ++i) {
    const dvec3 dir = glm::normalize(dvec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)));
    const dvec3 p = c + dir * 12.0 + dvec3(rng.uniform(-0.3, 0.3));
    const auto a = ds.sample<NeedAll>(p);
    const auto b = fs.sample<NeedAll>(p);
    const auto ka = principal_curvatures(a.gradient, a.hessian);
    const auto kb = principal_curvatures(b.gradient, b.hessian);
    ASSERT_TRUE(ka.valid && kb.valid);
    worst = std::max({worst, std::abs(double(kb.k1) - ka.k1) / std::abs(ka.k1), std::abs(double(kb.k2) - ka.k2) / std::abs(ka.k1)});
  }
  EXPECT_LT(worst, 1e-5);
  std::printf("float sampler at double points: k1, k2 within %.2g relative of the double sampler\n", worst);
}
