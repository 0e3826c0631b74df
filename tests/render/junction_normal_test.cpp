// The wall's normal where it crosses a fluid level (kernels/ray_program.inl, ray_junction):
// the normal CDF it models the blur with, and a blurred, noise-free wall meeting a pool, steep
// and tilted, rendered with and without the correction; and where the wall just below the
// level, and a floor the rays graze under fluid, lie (ray_shore's endocast_fluid_beside_wall,
// the half maximum's fluid there).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <endocast/render/cleansing_renderer.hpp>

#include "../blurred_volume.hpp"

using namespace endocast;

TEST(JunctionNormal, NormalCdfIsWithinTwoTenMillionthsOfTheExactOne) {
  detail::shared::RayProgram<double, void, RayFeatures<true, true, true>> k;
  double worst = 0;
  for (double x = -8.0; x <= 8.0; x += 0.01) worst = std::max(worst, std::abs(k.endocast_normal_cdf(x) - 0.5 * std::erfc(-x / std::sqrt(2.0))));
  EXPECT_LT(worst, 2e-7);
  EXPECT_NEAR(k.endocast_normal_cdf(0.0), 0.5, 1e-8);
  EXPECT_EQ(k.endocast_normal_cdf(-std::numeric_limits<double>::infinity()), 0.0);
  EXPECT_EQ(k.endocast_normal_cdf(std::numeric_limits<double>::infinity()), 1.0);
}

namespace {

// Tissue (+40 HU) behind a plane wall through (16, 28) mm whose normal into the lumen is
// (cos a, -sin a, 0) (a: its tilt towards up, gravity +y), a ceiling, a floor and a far wall;
// in the lumen air (-1000 HU) above and fluid (+800 HU) below the level y = 28 mm. Gaussian
// blur of sigma 1 voxel, 1 mm voxels, no noise.
struct Pool {
  glm::dvec3 wall_normal;
  Volume<float> v;
  explicit Pool(double tilt_degrees) : wall_normal(std::cos(tilt_degrees * M_PI / 180), -std::sin(tilt_degrees * M_PI / 180), 0.0), v(make(wall_normal)) {}
  static Volume<float> make(const glm::dvec3& n) {
    Geometry g;
    g.size = {56, 48, 16};
    g.spacing = {1.0, 1.0, 1.0};
    return test::blurred_volume(
        g,
        [n](glm::dvec3 p) {
          const bool tissue = glm::dot(p - glm::dvec3(16, 28, 0), n) < 0 || p.y < 6 || p.y > 42 || p.x > 50;
          return tissue ? 40.0 : p.y >= 28 ? 800.0 : -1000.0;
        },
        1.0, 4);
  }
};

struct Errors {
  std::vector<double> deg;
  // 180 degrees for no pixel: a test whose scene lost its junction fails rather than crashes
  double median() { std::sort(deg.begin(), deg.end()); return deg.empty() ? 180.0 : deg[deg.size() / 2]; }
  double worst() { return deg.empty() ? 180.0 : *std::max_element(deg.begin(), deg.end()); }
  double p95() { std::sort(deg.begin(), deg.end()); return deg.empty() ? 180.0 : deg[deg.size() * 95 / 100]; }
};

// The angle between each pixel's normal and the wall's, for the pixels whose surface lies on
// the wall within 1.5 mm of the level.
Errors junction_errors(const Pool& pool, bool junction_normals) {
  const CleansingRenderer<float> r(pool.v, 1);
  RenderParams q;
  q.gravity = {0.0, 1.0, 0.0};
  q.junction_normals = junction_normals;
  const RenderPlan plan = plan_from_histogram(pool.v);
  EXPECT_TRUE(plan.fluid);
  EXPECT_GE(r.tagging(q.gravity).levels.size(), 1u);
  Camera cam;
  cam.model = Camera::Model::Pinhole;
  cam.eye = glm::dvec3(16, 28, 8) + 14.0 * pool.wall_normal + glm::dvec3(0, -5, 0);
  cam.direction = glm::normalize(glm::dvec3(16, 28, 8) - cam.eye);
  cam.up = {0.0, -1.0, 0.0};
  cam.fov_degrees = 40;
  const RenderBuffers b = r.render(cam, 96, 96, q, plan, false, 1);
  Errors e;
  for (std::size_t i = 0; i < b.depth.size(); ++i) {
    if (!std::isfinite(b.depth[i])) continue;
    const glm::dvec3 x(b.position[i]);
    EXPECT_NEAR(glm::length(b.normal[i]), 1.0f, 1e-4f) << i;  // and so no NaN
    if (std::abs(x.y - 28) > 1.5 || std::abs(glm::dot(x - glm::dvec3(16, 28, 0), pool.wall_normal)) > 1.5) continue;
    e.deg.push_back(std::acos(std::clamp(glm::dot(glm::dvec3(b.normal[i]), pool.wall_normal), -1.0, 1.0)) * 180 / M_PI);
  }
  EXPECT_GT(e.deg.size(), 200u);
  return e;
}

}  // namespace

TEST(JunctionNormal, ASteepWallAtTheFluidLineKeepsItsOwnNormal) {
  const Pool pool(0.0);
  Errors with = junction_errors(pool, true), without = junction_errors(pool, false);
  EXPECT_GT(without.median(), 20.0) << "the level edge no longer tilts the plain gradient: the test lost its point";
  EXPECT_LT(with.median(), 3.0);
  EXPECT_LT(with.worst(), 6.0);
}

TEST(JunctionNormal, AWallTiltedTowardsTheLevelKeepsItsOwnNormal) {
  for (double tilt : {30.0, 50.0}) {
    const Pool pool(tilt);
    Errors with = junction_errors(pool, true), without = junction_errors(pool, false);
    EXPECT_GT(without.median(), 30.0) << tilt;
    EXPECT_LT(with.median(), 6.0) << tilt;
    // just above the level the air-tissue iso lies off the wall's own half-way point, which the
    // model takes the point to be: there the passes drift up to 50 degrees towards up
    EXPECT_LT(with.p95(), 50.0) << tilt;
    EXPECT_LT(with.p95(), 0.6 * without.p95()) << tilt;
  }
}

TEST(JunctionNormal, ALevelSurfaceTheClassifierLeavesInPlaceKeepsItsNormal) {
  // MIP and film edges no fluid reaches: p stays 0 and the first surface, the level, is kept
  // with noise (20 HU, seeded): the level's sideways gradient is then noise, not zero
  Pool pool(0.0);
  std::mt19937 random(7);
  std::normal_distribution<float> noise(0.0f, 20.0f);
  for (std::uint64_t k = 0; k < pool.v.voxel_count(); ++k) pool.v.data()[k] += noise(random);
  const CleansingRenderer<float> r(pool.v, 1);
  RenderParams q;
  q.gravity = {0.0, 1.0, 0.0};
  q.classifier.mip_lo_hu = 5000, q.classifier.mip_hi_hu = 6000, q.classifier.film_lo_hu = 5000, q.classifier.film_hi_hu = 6000;
  Camera cam;
  cam.model = Camera::Model::Pinhole;
  cam.eye = {36.0, 18.0, 8.0};
  cam.direction = glm::normalize(glm::dvec3(30, 28, 8) - cam.eye);
  cam.up = {0.0, -1.0, 0.0};
  cam.fov_degrees = 30;
  const RenderBuffers b = r.render(cam, 64, 64, q, plan_from_histogram(pool.v), false, 1);
  Errors e;
  for (std::size_t i = 0; i < b.depth.size(); ++i) {
    if (!std::isfinite(b.depth[i])) continue;
    const glm::dvec3 x(b.position[i]);
    if (std::abs(x.y - 27.5) > 1.5 || x.x < 22 || x.x > 46) continue;  // on the level, away from the walls
    e.deg.push_back(std::acos(std::clamp(double(b.normal[i].y) * -1.0, -1.0, 1.0)) * 180 / M_PI);
  }
  ASSERT_GT(e.deg.size(), 500u);
  EXPECT_LT(e.median(), 3.0);
  EXPECT_LT(e.worst(), 10.0);
}

TEST(JunctionNormal, TheLevelSeenFromBelowBesideAShoreIsNoWall) {
  // the eye in the fluid of a pool whose wall, tilted 40 degrees towards up, is a shore: rays
  // rising through the level beside it cross only a thin wedge of air before the shore, whose
  // field never falls to the iso there. That falling crossing on the level plane, its gradient
  // down along gravity, is the level seen from below (kernels/ray_program.inl, ray_shore); the
  // wall is the shore beyond it, met from air
  const Pool pool(40.0);
  const CleansingRenderer<float> r(pool.v, 1);
  RenderParams q;
  q.gravity = {0.0, 1.0, 0.0};
  Camera cam;
  cam.model = Camera::Model::Pinhole;
  cam.eye = {16.0 + 4.0 + 5.0 * std::tan(40.0 * M_PI / 180), 33.0, 8.0};  // 5 mm below the level
  cam.direction = glm::normalize(glm::dvec3(16, 27, 8) - cam.eye);
  cam.up = {0.0, -1.0, 0.0};
  cam.fov_degrees = 50;
  const RenderBuffers b = r.render(cam, 96, 96, q, plan_from_histogram(pool.v), false, 1);
  std::size_t on_level = 0;
  Errors e;
  for (std::size_t i = 0; i < b.depth.size(); ++i) {
    if (!std::isfinite(b.depth[i])) continue;
    const glm::dvec3 x(b.position[i]);
    const double to_wall = glm::dot(x - glm::dvec3(16, 28, 0), pool.wall_normal);
    // drawn on the level, facing down at the eye, within 2 mm of the shore
    if (std::abs(x.y - 28) < 0.75 && b.normal[i].y > 0.9 && to_wall < 2.0) ++on_level;
    if (std::abs(x.y - 28) < 1.5 && std::abs(to_wall) < 1.5)
      e.deg.push_back(std::acos(std::clamp(glm::dot(glm::dvec3(b.normal[i]), pool.wall_normal), -1.0, 1.0)) * 180 / M_PI);
  }
  EXPECT_LT(on_level, 40u);  // 384 of them when the crossing was taken for a wall
  ASSERT_GT(e.deg.size(), 300u);
  EXPECT_LT(e.median(), 10.0);  // 101 degrees then
}

namespace {
// A frame of `v` (1 thread, gravity +y, default parameters) through a pinhole at `eye` looking
// along `direction`, image up -y.
RenderBuffers pinhole_frame(const Volume<float>& v, const glm::dvec3& eye, const glm::dvec3& direction, double fov_degrees,
                            std::uint32_t pixels) {
  const CleansingRenderer<float> r(v, 1);
  RenderParams q;
  q.gravity = {0.0, 1.0, 0.0};
  Camera cam;
  cam.model = Camera::Model::Pinhole;
  cam.eye = eye;
  cam.direction = glm::normalize(direction);
  cam.up = {0.0, -1.0, 0.0};
  cam.fov_degrees = fov_degrees;
  return r.render(cam, pixels, pixels, q, plan_from_histogram(v), false, 1);
}

// A vertical wall (tissue +40 HU at x < 15.5 mm, the plane between voxel centres) meeting a
// level at y = 27.5 mm (fluid +800 HU below, gravity +y; air -1000 HU above), blurred by one
// voxel of 1 mm, seen from above the level: the distances (mm, positive in the lumen) from the
// wall plane of the surface points drawn on it between 0.5 and 3 mm below the level. Their rays
// come down through the level, so the fluid's peak in front of the wall lies nearer the level.
std::vector<double> wall_offsets_below_the_level() {
  Geometry g;
  g.size = {48, 48, 16};
  g.spacing = {1.0, 1.0, 1.0};
  const Volume<float> v = test::blurred_volume(
      g, [](glm::dvec3 p) { return p.x < 15.5 || p.y < 6 || p.y > 42 || p.x > 42 ? 40.0 : p.y > 27.5 ? 800.0 : -1000.0; }, 1.0, 4);
  const glm::dvec3 eye(25.5, 21.5, 8.0);
  const RenderBuffers b = pinhole_frame(v, eye, glm::dvec3(15.5, 29.5, 8) - eye, 40, 96);
  std::vector<double> offsets;
  for (std::size_t i = 0; i < b.depth.size(); ++i) {
    if (!std::isfinite(b.depth[i]) || !(b.reconstructed[i] > 0.5f)) continue;
    const glm::dvec3 x(b.position[i]);
    if (x.y < 28.0 || x.y > 30.5 || std::abs(x.x - 15.5) > 3.0 || x.z < 2 || x.z > 14) continue;
    offsets.push_back(x.x - 15.5);
  }
  std::sort(offsets.begin(), offsets.end());
  return offsets;
}

// The median and the 5th and 95th percentiles of sorted offsets (mm), printed.
struct OffsetSpread {
  double median, p5, p95;
  explicit OffsetSpread(const std::vector<double>& sorted)
      : median(sorted[sorted.size() / 2]), p5(sorted[sorted.size() / 20]), p95(sorted[sorted.size() * 19 / 20]) {
    std::printf("%zu pixels, offset median %+.3f, 5th / 95th percentile %+.3f / %+.3f mm\n", sorted.size(), median, p5, p95);
  }
};
}  // namespace

TEST(JunctionNormal, TheWallJustBelowTheLevelSeenFromAboveLiesOnItsPlane) {
  const std::vector<double> off = wall_offsets_below_the_level();
  ASSERT_GT(off.size(), 100u);
  const OffsetSpread o(off);
  // with the ray's own peak alone: median -0.41, 5th percentile -1.34 mm (behind the wall)
  EXPECT_LT(std::abs(o.median), 0.1);
  EXPECT_GT(o.p5, -0.8);
  EXPECT_LT(o.p95, 0.3);
}

namespace {
// A floor under deep fluid (tissue +40 HU at y > 36.5 mm, the plane between voxel centres;
// fluid +800 HU above it up to a level at y = 8.5 mm, air -1000 HU above that; gravity +y),
// blurred by one voxel of 1 mm, seen from an eye in the fluid 3.5 mm above the floor looking
// along it, 5 to 20 degrees down: the distances (mm, positive in the lumen) from the floor's
// plane of the surface points drawn on it. Grazing rays stay within a few millimetres of the
// floor, so the field along them peaks at the floor's blurred edge, below the fluid's value.
std::vector<double> grazed_floor_offsets() {
  Geometry g;
  g.size = {64, 48, 16};
  g.spacing = {1.0, 1.0, 1.0};
  const Volume<float> v = test::blurred_volume(
      g, [](glm::dvec3 p) { return p.y > 36.5 ? 40.0 : p.y > 8.5 ? 800.0 : -1000.0; }, 1.0, 4);
  const double down = 12.5 * M_PI / 180;
  const RenderBuffers b = pinhole_frame(v, {3.0, 33.0, 8.0}, {std::cos(down), std::sin(down), 0.0}, 15, 64);
  std::vector<double> offsets;
  for (std::size_t i = 0; i < b.depth.size(); ++i) {
    if (!std::isfinite(b.depth[i])) continue;
    const glm::dvec3 x(b.position[i]);
    if (std::abs(x.y - 36.5) > 3.0 || x.x < 8 || x.x > 56 || x.z < 3 || x.z > 13) continue;
    offsets.push_back(36.5 - x.y);
  }
  std::sort(offsets.begin(), offsets.end());
  return offsets;
}
}  // namespace

TEST(JunctionNormal, AFloorUnderFluidGrazedByTheRaysLiesOnItsPlane) {
  const std::vector<double> off = grazed_floor_offsets();
  ASSERT_GT(off.size(), 500u);
  const OffsetSpread o(off);
  // with the ray's own peak alone (the field beside the wall only within 3 sigma below a
  // level): median -0.26, 5th percentile -0.45 mm (behind the floor)
  EXPECT_LT(std::abs(o.median), 0.1);
  EXPECT_GT(o.p5, -0.3);
  EXPECT_LT(o.p95, 0.3);
}

namespace {
// An analytic field for the ray program's kernels alone: tissue (+40 HU) to fluid (+800 HU)
// across the plane dot(x, n) = 0, blurred by a Gaussian of 1 mm (the exact erf profile), its
// gradient by central differences; a level plane at height `level` along up = +y (NaN: none).
struct EdgeField {
  glm::dvec3 n{1.0, 0.0, 0.0};
  double level = std::numeric_limits<double>::quiet_NaN();
  bool nan = false, nan_beyond = false, flat = false;  // NaN everywhere, or from 1 mm into the fluid on
  double field_w(const glm::dvec3& w) const {
    if (nan || (nan_beyond && glm::dot(w, n) > 1.0)) return std::numeric_limits<double>::quiet_NaN();
    return flat ? 420.0 : 40.0 + 760.0 * 0.5 * std::erfc(-glm::dot(w, n) / std::sqrt(2.0));
  }
  glm::dvec3 gradient_w(const glm::dvec3& w) const {
    glm::dvec3 g(0.0);
    for (int a = 0; a < 3; ++a) {
      glm::dvec3 d(0.0);
      d[a] = 1e-4;
      g[a] = (field_w(w + d) - field_w(w - d)) / 2e-4;
    }
    return g;
  }
  double level_height(const glm::dvec3&) const { return std::isnan(level) ? -3.0e38 : level; }
};
using EdgeProgram = detail::shared::RayProgram<double, EdgeField, RayFeatures<true, true, true>>;
EdgeProgram edge_program(EdgeField& field, double level_sigma) {
  EdgeProgram k;
  k.backend = &field;
  k.endocast_q.tissue = 40.0;
  k.endocast_q.level_sigma = level_sigma;
  k.endocast_q.gravity_up = {0.0, 1.0, 0.0};
  return k;
}
}  // namespace

TEST(JunctionNormal, TheFluidBesideAWallIsTheFieldThreeSigmasUpItsGradientBoundByTheRaysPeak) {
  EdgeField field;
  EdgeProgram k = edge_program(field, 0.8);
  const glm::dvec3 w(-0.5, 0.0, 0.0);
  const double beside = field.field_w(w + glm::dvec3(2.4, 0.0, 0.0));  // 3 sigma along the gradient
  EXPECT_NEAR(k.endocast_fluid_beside_wall(w, 700.0), beside, 1e-6);
  // a ray whose peak is low: the half maximum at most three quarters of the way to it
  EXPECT_NEAR(k.endocast_fluid_beside_wall(w, 300.0), 40.0 + 1.5 * (300.0 - 40.0), 1e-9);
  // within 3 sigma below a level: along the gradient's level part, unbounded
  field.n = glm::normalize(glm::dvec3(1.0, 1.0, 0.0));
  field.level = 1.0;  // w lies 1 mm below it, 1.25 sigma
  const double level_part = field.field_w(w + glm::dvec3(2.4, 0.0, 0.0));
  EXPECT_NEAR(k.endocast_fluid_beside_wall(w, 100.0), level_part, 1e-6);
  field.level = -1.0;  // w above the plane: along the full gradient again
  EXPECT_NEAR(k.endocast_fluid_beside_wall(w, 700.0), field.field_w(w + field.n * 2.4), 1e-6);
}

TEST(JunctionNormal, TheFluidBesideAWallIsMinusInfinityAtDegeneratePoints) {
  EdgeField field;
  const double inf = std::numeric_limits<double>::infinity();
  const glm::dvec3 w(-0.5, 0.0, 0.0);
  EXPECT_EQ(edge_program(field, 0.0).endocast_fluid_beside_wall(w, 700.0), -inf);  // level_sigma 0
  field.flat = true;  // zero gradient
  EXPECT_EQ(edge_program(field, 0.8).endocast_fluid_beside_wall(w, 700.0), -inf);
  field.flat = false;
  field.nan = true;  // NaN samples (a NaN gradient as well)
  EXPECT_EQ(edge_program(field, 0.8).endocast_fluid_beside_wall(w, 700.0), -inf);
  field.nan = false;
  field.nan_beyond = true;  // a finite gradient, a NaN sample beside the wall
  EXPECT_EQ(edge_program(field, 0.8).endocast_fluid_beside_wall(w, 700.0), -inf);
  field.nan_beyond = false;
  field.n = {0.0, 1.0, 0.0};  // within the band, a gradient with no level part
  field.level = 0.5;
  EXPECT_EQ(edge_program(field, 0.8).endocast_fluid_beside_wall(w, 700.0), -inf);
  // no samples behind the wall: the bound is -inf, and so is the fluid
  field.level = std::numeric_limits<double>::quiet_NaN();
  field.n = {1.0, 0.0, 0.0};
  EXPECT_EQ(edge_program(field, 0.8).endocast_fluid_beside_wall(w, -inf), -inf);
}
