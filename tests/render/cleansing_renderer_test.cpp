#include <endocast/render/cleansing_renderer.hpp>
#include <endocast/phantom/phantom.hpp>

#include <gtest/gtest.h>

#include <algorithm>

#include <cmath>
#include <cstring>
#include <optional>

#include "../blurred_volume.hpp"
#include "../small_phantom.hpp"

using namespace endocast;

namespace {

const Phantom& small_phantom() {
  static const Phantom ph(test::small_phantom_params());
  return ph;
}

const Volume<std::uint16_t>& small_volume() {
  static const Volume<std::uint16_t> v = small_phantom().generate();
  return v;
}

Camera camera_at(const CameraPose& pose) {
  Camera c;
  c.eye = pose.position, c.direction = pose.direction, c.up = pose.up;
  return c;
}

const CameraPose& pose_named(const Phantom& ph, const std::string& name) {
  for (const auto& p : ph.poses())
    if (p.name == name) return p;
  throw std::runtime_error("no pose " + name);
}

void expect_no_nan(const RenderBuffers& b) {
  for (std::size_t i = 0; i < b.depth.size(); ++i) {
    ASSERT_FALSE(std::isnan(b.depth[i]));
    ASSERT_FALSE(std::isnan(b.initial_depth[i]));
    ASSERT_FALSE(std::isnan(b.fluid_depth[i]));
    ASSERT_FALSE(std::isnan(b.p[i]) || std::isnan(b.k1[i]) || std::isnan(b.k2[i]));
    for (int k = 0; k < 3; ++k) ASSERT_FALSE(std::isnan(b.normal[i][k]) || std::isnan(b.position[i][k]));
    if (std::isfinite(b.depth[i])) {
      EXPECT_NEAR(glm::length(b.normal[i]), 1.0f, 1e-4f);
    }
  }
}

}  // namespace

TEST(CleansingRenderer, RemovesTheFalseFluidSurfaceAndFindsTheWallUnderIt) {
  const Phantom& ph = small_phantom();
  const CleansingRenderer<std::uint16_t> r(small_volume());
  RenderParams q;
  // edges are softer at 1.5 mm voxels than at the defaults' 0.7 mm: lower the gradient cue
  q.classifier.gradient_lo = 250, q.classifier.gradient_hi = 450, q.classifier.mip_step_mm = 1.5;
  const RenderPlan plan = plan_from_histogram(small_volume());
  ASSERT_TRUE(plan.fluid);
  const Camera cam = camera_at(pose_named(ph, "fluid_pool"));
  const RenderBuffers base = r.render(cam, 64, 64, q, plan, true);
  const RenderBuffers clean = r.render(cam, 64, 64, q, plan, false);
  expect_no_nan(base);
  expect_no_nan(clean);
  // pixels whose baseline surface is the flat fluid level: cleansing goes through to the wall
  int on_level = 0, cleansed = 0;
  double err_base = 0, err_clean = 0;
  for (std::size_t i = 0; i < base.depth.size(); ++i) {
    if (!std::isfinite(base.depth[i])) continue;
    const glm::dvec3 x(base.position[i]);
    if (std::abs(ph.height(x) - ph.fluid_level()) > 1.0 || ph.distance_to_mucosa(x) < 2.0) continue;
    ++on_level;
    err_base += ph.distance_to_mucosa(x);
    const glm::dvec3 y(clean.position[i]);
    err_clean += ph.distance_to_mucosa(y);
    cleansed += clean.reconstructed[i] > 0 && clean.p[i] > 0.5f;
  }
  ASSERT_GT(on_level, 100);
  EXPECT_GT(cleansed, on_level * 9 / 10);
  EXPECT_LT(err_clean / on_level, 0.25 * err_base / on_level);  // mm, with 1.5 mm voxels
  EXPECT_GT(err_base / on_level, 4.0);  // the fluid level lies several mm above the wall here
}

TEST(CleansingRenderer, OutputDoesNotDependOnThreadCount) {
  const CleansingRenderer<std::uint16_t> r(small_volume());
  const Camera cam = camera_at(pose_named(small_phantom(), "polyp_level_0"));
  const RenderPlan plan = plan_from_histogram(small_volume());
  const RenderBuffers a = r.render(cam, 48, 40, RenderParams{}, plan, false, 1);
  const RenderBuffers b = r.render(cam, 48, 40, RenderParams{}, plan, false, 3);
  EXPECT_EQ(std::memcmp(a.depth.data(), b.depth.data(), a.depth.size() * sizeof(float)), 0);
  EXPECT_EQ(std::memcmp(a.normal.data(), b.normal.data(), a.normal.size() * sizeof(glm::vec3)), 0);
  EXPECT_EQ(a.transition, b.transition);
  EXPECT_EQ(std::memcmp(a.k1.data(), b.k1.data(), a.k1.size() * sizeof(float)), 0);
}

TEST(CleansingRenderer, EmptySpaceSkippingLeavesTheImageUnchanged) {
  // the bricks leave out only grid samples they prove to lie before the crossing: the same
  // brackets, so the same buffers bit for bit, with cleansing and without
  const CleansingRenderer<std::uint16_t> r(small_volume());
  const RenderPlan plan = plan_from_histogram(small_volume());
  for (const char* pose : {"air_0", "polyp_level_0", "grazing"}) {
    SCOPED_TRACE(pose);
    const Camera cam = camera_at(pose_named(small_phantom(), pose));
    RenderParams every;
    every.skip_empty_space = false;
    for (bool baseline : {true, false}) {
      const RenderBuffers a = r.render(cam, 40, 32, RenderParams{}, plan, baseline, 2);
      const RenderBuffers b = r.render(cam, 40, 32, every, plan, baseline, 2);
      EXPECT_EQ(std::memcmp(a.depth.data(), b.depth.data(), a.depth.size() * sizeof(float)), 0);
      EXPECT_EQ(std::memcmp(a.normal.data(), b.normal.data(), a.normal.size() * sizeof(glm::vec3)), 0);
      EXPECT_EQ(a.transition, b.transition);
    }
  }
}

TEST(CleansingRenderer, BrickDistancesAreTheChessboardDistancesToTheBricksThatMayHoldTheCrossing) {
  // against a brute-force search over every brick, for both crossings; and the map is cached
  const CleansingRenderer<std::uint16_t> r(small_volume());
  const RenderParams q = r.resolve(RenderParams{});
  const glm::i64vec3 n(r.brick_grid());
  for (const Crossing crossing : {Crossing::Rising, Crossing::Falling}) {
    const float iso = float(crossing == Crossing::Rising ? q.iso_hu : q.second_iso_hu);
    const auto d = r.brick_distances(iso, crossing);
    ASSERT_EQ(d->size(), std::size_t(n.x * n.y * n.z));
    EXPECT_EQ(d.get(), r.brick_distances(iso, crossing).get());
    std::vector<glm::i64vec3> may_hold;
    for (std::int64_t z = 0; z < n.z; ++z)
      for (std::int64_t y = 0; y < n.y; ++y)
        for (std::int64_t x = 0; x < n.x; ++x) {
          const std::size_t b = std::size_t(x + n.x * (y + n.y * z));
          const bool holds = crossing == Crossing::Rising ? r.brick_max()[b] >= iso : r.brick_min()[b] <= iso;
          if (holds) may_hold.emplace_back(x, y, z);
        }
    ASSERT_FALSE(may_hold.empty());
    std::size_t far = 0;
    for (std::int64_t b = 0; b < n.x * n.y * n.z; b += 5) {
      const glm::i64vec3 p(b % n.x, (b / n.x) % n.y, b / (n.x * n.y));
      std::int64_t best = 255;
      for (const auto& o : may_hold) {
        const glm::i64vec3 e = glm::abs(o - p);
        best = std::min(best, std::max(e.x, std::max(e.y, e.z)));
      }
      ASSERT_EQ(int((*d)[std::size_t(b)]), int(best)) << "brick " << p.x << ", " << p.y << ", " << p.z;
      far += best >= 3;
    }
    // in air the map jumps farther than a brick (the falling crossing's empty bricks lie deep in
    // fluid, which this phantom's 1.5 mm voxels leave few of)
    if (crossing == Crossing::Rising) {
      EXPECT_GT(far, 0u);
    }
  }
}

TEST(CleansingRenderer, PacketMarchFindsTheCrossingsOfAPlainFixedStepSearch) {
  // the first hits, marched as packets in float index space, against find_crossing over the
  // renderer's own field in double world coordinates, on the same grid, refined the same way
  const CleansingRenderer<std::uint16_t> r(small_volume());
  const RenderParams q = r.resolve(RenderParams{});
  const double step = q.step_voxels * r.mean_spacing();
  std::size_t compared = 0;
  for (const char* pose : {"air_0", "air_1", "grazing"}) {
    const Camera cam = camera_at(pose_named(small_phantom(), pose));
    const RenderBuffers b = r.render(cam, 32, 32, q, RenderPlan{false, false}, true, 1);
    auto field = [&](const glm::dvec3& p) { return double(r.hu(p)); };
    for (std::uint32_t y = 0; y < 32; ++y)
      for (std::uint32_t x = 0; x < 32; ++x) {
        const glm::dvec3 dir = *cam.ray(x, y, 32, 32);
        const auto bracket = find_crossing(field, cam.eye, dir, 0.0, q.max_distance_mm, step, q.iso_hu, Crossing::Rising);
        const float depth = b.initial_depth[std::size_t(y) * 32 + x];
        if (!bracket.found || !std::isfinite(depth)) continue;  // the box exit comes first: checked elsewhere
        const double t = refine_crossing(field, cam.eye, dir, q.iso_hu, Crossing::Rising, bracket);
        EXPECT_NEAR(depth, t, 2e-3) << pose << " pixel " << x << ", " << y;
        ++compared;
      }
  }
  EXPECT_GT(compared, 2000u);
}

TEST(CleansingRenderer, PlanWithoutFluidIsTheBaselineAndComesFromTheHistogram) {
  PhantomParams p = test::small_phantom_params();
  p.fluid_depth_mm = 0;
  p.stool_count = 0;
  p.vertebra = false;
  const Phantom dry(p);
  const Volume<std::uint16_t> v = dry.generate();
  const RenderPlan plan = plan_from_histogram(v);
  EXPECT_FALSE(plan.fluid);
  const CleansingRenderer<std::uint16_t> r(v);
  const Camera cam = camera_at(dry.poses().front());
  const RenderBuffers a = r.render(cam, 40, 40, RenderParams{}, plan, false);
  const RenderBuffers b = r.render(cam, 40, 40, RenderParams{}, plan, true);
  EXPECT_EQ(std::memcmp(a.depth.data(), b.depth.data(), a.depth.size() * sizeof(float)), 0);
  for (std::size_t i = 0; i < a.p.size(); ++i) {
    EXPECT_EQ(a.p[i], 0.0f);
    EXPECT_EQ(a.reconstructed[i], 0.0f);
  }
}

TEST(CleansingRenderer, EyeInFluidFindsTheWallAndEyeInTissueIsMarked) {
  const Phantom& ph = small_phantom();
  const CleansingRenderer<std::uint16_t> r(small_volume());
  const RenderPlan plan = plan_from_histogram(small_volume());
  const RenderBuffers in_fluid = r.render(camera_at(pose_named(ph, "in_fluid")), 32, 32, RenderParams{}, plan);
  expect_no_nan(in_fluid);
  int fluid_tissue = 0, wall = 0, far = 0;
  for (std::size_t i = 0; i < in_fluid.transition.size(); ++i) {
    const auto t = in_fluid.transition[i];
    fluid_tissue += t == std::uint8_t(Transition::FluidTissue);
    if (t != std::uint8_t(Transition::FluidTissue) && t != std::uint8_t(Transition::AirTissue)) continue;
    ++wall;
    const glm::dvec3 x(in_fluid.position[i]);
    far += glm::length(x - ph.closest_mucosa_point(x)) > 1.5;  // a voxel: the surface is the wall, not the level
  }
  EXPECT_GT(fluid_tissue, 32 * 32 / 3);
  EXPECT_GT(wall, 32 * 32 * 3 / 4);
  EXPECT_LT(far, wall / 20);  // 92 of 812 before grazing rays passed the level into the air
  // an eye inside the wall
  const Polyp& polyp = ph.polyps().front();
  Camera cam;
  cam.eye = polyp.base - polyp.normal * 1.0;
  cam.direction = polyp.normal;
  cam.up = glm::abs(polyp.normal.y) < 0.9 ? glm::dvec3(0, 1, 0) : glm::dvec3(1, 0, 0);
  const RenderBuffers inside = r.render(cam, 16, 16, RenderParams{}, plan);
  expect_no_nan(inside);
  for (std::size_t i = 0; i < inside.depth.size(); ++i)
    if (std::isfinite(inside.depth[i])) {
      EXPECT_EQ(inside.transition[i], std::uint8_t(Transition::EyeInTissue));
    }
}

TEST(CleansingRenderer, AGrazingRayFromTheFluidPassesTheLevelToTheWallInTheAir) {
  // fluid below a level (y > 24 mm, gravity +y), air above, a tissue wall at z >= 48 mm; the
  // eye in the fluid, 1.5 mm below the level, looks towards the wall, climbing 0.12 per mm: it
  // meets the level at about 12 mm, where its path across the air-fluid edge is 8 times the
  // edge's width, and the wall in the air 3 mm above the level (before, the level was taken for
  // a fluid-tissue wall there)
  Geometry g;
  g.size = {48, 48, 64};
  Volume<std::int16_t> v(g, std::int16_t{-1000});
  for (std::uint64_t z = 0; z < 64; ++z)
    for (std::uint64_t y = 0; y < 48; ++y)
      for (std::uint64_t x = 0; x < 48; ++x) v(x, y, z) = std::int16_t(z >= 48 ? 40 : y > 24 ? 800 : -1000);
  const CleansingRenderer<std::int16_t> r(v);
  RenderParams q;
  q.gravity = {0, 1, 0};
  Camera cam;
  cam.eye = {24, 26, 10};
  cam.direction = glm::normalize(glm::dvec3(0, -0.12, 1));
  cam.up = {0, -1, 0};
  cam.fov_degrees = 10;
  const RenderBuffers b = r.render(cam, 9, 9, q, plan_from_histogram(v));
  expect_no_nan(b);
  const std::size_t centre = 4 * 9 + 4;
  const glm::dvec3 d = glm::normalize(*cam.ray(4, 4, 9, 9));
  ASSERT_TRUE(std::isfinite(b.depth[centre]));
  const double to_wall = (47.5 - cam.eye.z) / d.z;  // the iso lies half way between the voxels
  EXPECT_NEAR(b.depth[centre], to_wall, 0.5);
  EXPECT_NEAR(b.position[centre].z, 47.5f, 0.5f);
  EXPECT_GT(b.normal[centre].z, -1.01f);
  EXPECT_LT(b.normal[centre].z, -0.95f);  // the wall's normal, not the level's (0, -1, 0)
}

TEST(CleansingRenderer, AHeadTouchingTheLevelFromBelowIsNotPassedFromTheFluid) {
  // a polyp's head, a tissue ball of radius 1.7 mm whose top lies 0.1 mm below a level (fluid
  // +475 HU at y > 20.5 mm, air -1000 HU at y < 20.5 mm, gravity +y), blurred by one voxel of
  // 1 mm; the eye in the fluid 12 mm in front of it and 3 mm below the level looks at its upper
  // half. A ray through the head crosses the second iso in the head's flat blurred field, and the
  // thin fluid above the head leads it on into the air within the grazing ray's stretched settle
  // distance: taken for a level seen from below, the head was passed and the wall 13 mm beyond it
  // drawn (the rays through the head's upper part, 0.6 mm or more inside it). Rays through its
  // outer rim, which the blur merges into the level's edge, are not checked.
  Geometry g;
  g.size = {48, 48, 40};
  g.spacing = {1.0, 1.0, 1.0};
  const glm::dvec3 centre(24.0, 20.5 + 0.1 + 1.7, 20.0);
  const double radius = 1.7;
  const Volume<float> v = test::blurred_volume(
      g,
      [&](glm::dvec3 p) {
        if (p.y > 40 || p.z > 34 || glm::length(p - centre) < radius) return 40.0;
        return p.y > 20.5 ? 475.0 : -1000.0;
      },
      1.0, 4);
  const CleansingRenderer<float> r(v, 1);
  RenderParams q;
  q.gravity = {0.0, 1.0, 0.0};
  Camera cam;
  cam.model = Camera::Model::Pinhole;
  cam.eye = {24.0, 23.5, 8.0};
  cam.direction = glm::normalize(glm::dvec3(centre.x, centre.y - 0.5 * radius, centre.z) - cam.eye);
  cam.up = {0.0, -1.0, 0.0};
  cam.fov_degrees = 8;
  const RenderBuffers b = r.render(cam, 9, 9, q, plan_from_histogram(v), false, 1);
  expect_no_nan(b);
  int through = 0;
  for (std::uint32_t y = 0; y < 9; ++y)
    for (std::uint32_t x = 0; x < 9; ++x) {
      const std::optional<glm::dvec3> ray = cam.ray(x, y, 9, 9);
      ASSERT_TRUE(ray.has_value());
      const glm::dvec3 d = glm::normalize(*ray);
      const double along = glm::dot(centre - cam.eye, d), miss = glm::length(cam.eye + d * along - centre);
      if (!(miss < 0.65 * radius)) continue;  // no pixel's miss lies within 0.015 mm of the cut
      ++through;  // the ray passes through the head: drawn on it, or in front of it
      const double half_chord = std::sqrt(radius * radius - miss * miss);
      const std::size_t i = std::size_t(y) * 9 + x;
      EXPECT_LE(b.depth[i], along + half_chord) << "pixel " << x << ", " << y << ": drawn beyond the head";
      // in front of it at most by the blurred head's merge with the level's edge
      EXPECT_GE(b.depth[i], along - half_chord - 2.5) << "pixel " << x << ", " << y;
    }
  EXPECT_GT(through, 20);
}

TEST(CleansingRenderer, StiffAndDegenerateScenesGiveDefinedResults) {
  const RenderPlan plan{true, true};
  // a constant volume: no surface anywhere
  Geometry g;
  g.size = {32, 32, 32};
  Volume<std::int16_t> flat(g, std::int16_t{-1000});
  const CleansingRenderer<std::int16_t> rf(flat);
  Camera cam;
  cam.eye = {16, 16, 16};
  cam.direction = {0, 0, 1};
  const RenderBuffers none = rf.render(cam, 16, 16, RenderParams{}, plan);
  expect_no_nan(none);
  for (float d : none.depth) EXPECT_TRUE(std::isinf(d));
  // a one-voxel tissue wall between air and fluid, hit head-on and at grazing angles
  Volume<std::int16_t> wall(g, std::int16_t{-1000});
  for (std::uint64_t z = 0; z < 32; ++z)
    for (std::uint64_t y = 0; y < 32; ++y)
      for (std::uint64_t x = 20; x < 32; ++x) wall(x, y, z) = std::int16_t(x == 20 ? 40 : 800);
  const CleansingRenderer<std::int16_t> rw(wall);
  cam.eye = {8, 16, 16};
  cam.direction = {1, 0, 0};
  for (Camera::Model model : {Camera::Model::Pinhole, Camera::Model::Fisheye}) {
    cam.model = model;
    cam.fov_degrees = model == Camera::Model::Fisheye ? 180 : 150;
    RenderParams q;
    q.gravity = {-1, 0, 0};  // the wall's normal points up: a fluid level for the classifier
    const RenderBuffers b = rw.render(cam, 24, 24, q, plan);
    expect_no_nan(b);
    EXPECT_TRUE(std::isfinite(b.depth[12 * 24 + 12]));
    // one voxel of tissue between air and fluid cannot be told from the air-fluid partial-volume
    // layer: the ray passes it into fluid that runs out of the volume (x = 31) with no wall, so
    // it ends at the exit as LeftVolume, marked reconstructed, not on a fake floor
    const glm::dvec3 centre = *cam.ray(12, 12, 24, 24);
    EXPECT_NEAR(b.depth[12 * 24 + 12], (31.0 - 8.0) / centre.x, 0.01);  // the exit at x = 31
    EXPECT_EQ(b.transition[12 * 24 + 12], std::uint8_t(Transition::LeftVolume));
    EXPECT_EQ(b.reconstructed[12 * 24 + 12], 1.0f);
    // the paper's method, kept selectable, ends in the fluid just behind the layer
    RenderParams paper = RenderParams::paper();
    paper.gravity = q.gravity;
    const RenderBuffers bp = rw.render(cam, 24, 24, paper, plan);
    EXPECT_GT(bp.depth[12 * 24 + 12], 11.0f);
    EXPECT_LT(bp.depth[12 * 24 + 12], 16.0f);
  }
  // a fluid level exactly at a voxel plane (y = 15 holds the mean of air and fluid) over a
  // tissue floor at y < 4, seen from above: cleansing reaches the floor
  Volume<std::int16_t> pool(g, std::int16_t{-1000});
  for (std::uint64_t z = 0; z < 32; ++z)
    for (std::uint64_t y = 0; y < 32; ++y)
      for (std::uint64_t x = 0; x < 32; ++x)
        pool(x, y, z) = std::int16_t(y < 4 ? 40 : (y < 15 ? 800 : (y == 15 ? -100 : -1000)));
  const CleansingRenderer<std::int16_t> rp(pool);
  Camera down;
  down.eye = {16, 26, 16};
  down.direction = {0, -1, 0};
  down.up = {0, 0, 1};
  down.model = Camera::Model::Pinhole;
  down.fov_degrees = 40;
  RenderParams pool_params;
  pool_params.gravity = {0, -1, 0};  // this pool lies towards -y
  const RenderBuffers pb = rp.render(down, 16, 16, pool_params, plan);
  expect_no_nan(pb);
  const RenderBuffers pbase = rp.render(down, 16, 16, pool_params, plan, true);
  EXPECT_NEAR(pbase.depth[8 * 16 + 8], 26.0f - 15.0f, 1.0f);  // the baseline stops at the level
  // cleansing reaches the floor; rule 1 blends in the little opacity the partial-volume pass
  // gathered at the level, which lifts the surface by about a voxel on this hard step
  EXPECT_NEAR(pb.depth[8 * 16 + 8], 26.0f - 3.5f, 2.0f);
  EXPECT_EQ(pb.transition[8 * 16 + 8], std::uint8_t(Transition::AirFluidTissue));
  // NaN voxels: no NaN in the buffers
  Volume<float> nan_volume(g, -1000.0f);
  for (std::uint64_t z = 0; z < 32; ++z)
    for (std::uint64_t y = 0; y < 32; ++y)
      for (std::uint64_t x = 0; x < 32; ++x)
        if (x > 22) nan_volume(x, y, z) = (x + y) % 3 == 0 ? std::nanf("") : 800.0f;
  const CleansingRenderer<float> rn(nan_volume);
  cam.model = Camera::Model::Fisheye;
  expect_no_nan(rn.render(cam, 24, 24, RenderParams{}, plan));
  // an eye outside the volume: rays enter at the box
  cam.eye = {-20, 16, 16};
  expect_no_nan(rw.render(cam, 16, 16, RenderParams{}, plan));
}

// Tagged stool in air in front of a flat wall: the ray passes the stool, leaves it into air and
// finds the wall behind; the curvature then belongs to that flat wall (seen from the air), not to
// the stool's round front.
TEST(CleansingRenderer, CurvatureComesFromTheFinalSurfaceBehindTaggedStool) {
  // smooth edges (2 voxels), so that the stool's front is round at the voxel scale too
  Geometry g;
  g.size = {48, 48, 64};
  Volume<float> v(g, -1000.0f);
  for (std::uint64_t z = 0; z < 64; ++z)
    for (std::uint64_t y = 0; y < 48; ++y)
      for (std::uint64_t x = 0; x < 48; ++x) {
        const double dx = double(x) - 24, dy = double(y) - 24, dz = double(z) - 24;
        const double ball = std::clamp((8.0 - std::sqrt(dx * dx + dy * dy + dz * dz)) / 2 + 0.5, 0.0, 1.0);
        const double wall = std::clamp(double(z) - 43.0, 0.0, 1.0);
        v(x, y, z) = float(-1000 + 1900 * ball + 1040 * wall * (1 - ball));  // stool 900, wall 40 HU
      }
  const CleansingRenderer<float> r(v);
  Camera cam;
  cam.eye = {24, 24, 6};
  cam.direction = {0, 0, 1};
  cam.model = Camera::Model::Pinhole;
  cam.fov_degrees = 20;
  RenderParams q;
  q.gravity = {0, 0, 1};  // the stool's front faces up, as a fluid level would
  const std::size_t centre = 4 * 9 + 4;
  const RenderBuffers base = r.render(cam, 9, 9, q, RenderPlan{true, true}, true);
  EXPECT_GT(base.k2[centre], 0.05f);  // the stool's front: a cap
  const RenderBuffers b = r.render(cam, 9, 9, q, RenderPlan{true, true});
  ASSERT_GT(b.p[centre], 0.5f);
  EXPECT_GT(b.depth[centre], 30.0f);  // passed the stool (front at 9.5 mm) towards the wall
  EXPECT_LT(std::abs(b.k1[centre]), 0.01f);  // the flat wall, seen from the air
  EXPECT_LT(std::abs(b.k2[centre]), 0.01f);
}

TEST(CleansingRenderer, BadCamerasAndParametersAreErrors) {
  const CleansingRenderer<std::uint16_t> r(small_volume());
  Camera cam = camera_at(small_phantom().poses().front());
  cam.up = cam.direction;
  EXPECT_THROW((void)r.render(cam, 8, 8, RenderParams{}, RenderPlan{}), Error);
  cam = camera_at(small_phantom().poses().front());
  cam.fov_degrees = 0;
  EXPECT_THROW((void)r.render(cam, 8, 8, RenderParams{}, RenderPlan{}), Error);
  cam.fov_degrees = 90;
  cam.eye.x = std::nan("");
  EXPECT_THROW((void)r.render(cam, 8, 8, RenderParams{}, RenderPlan{}), Error);
  cam = camera_at(small_phantom().poses().front());
  RenderParams q;
  q.step_voxels = 0;
  EXPECT_THROW((void)r.render(cam, 8, 8, q, RenderPlan{}), Error);
  EXPECT_THROW((void)r.render(cam, 0, 8, RenderParams{}, RenderPlan{}), Error);
}

TEST(Camera, FisheyeIsEquidistantAndPinholeKeepsStraightLines) {
  Camera c;
  c.direction = {0, 0, 1};
  c.up = {0, 1, 0};
  c.fov_degrees = 180;
  const auto centre = c.ray(50, 50, 101, 101);
  ASSERT_TRUE(centre);
  EXPECT_NEAR(centre->z, 1.0, 1e-12);
  const auto edge = c.ray(100, 50, 101, 101);  // image edge: 90 degrees off axis
  ASSERT_TRUE(edge);
  EXPECT_NEAR(std::acos(edge->z) * 180 / 3.14159265358979, 90.0 * (100.5 / 101 * 2 - 1), 1e-9);
  EXPECT_FALSE(c.ray(0, 0, 101, 101));  // outside the image circle
  c.model = Camera::Model::Pinhole;
  c.fov_degrees = 90;
  const auto top = c.ray(50, 0, 101, 101);
  ASSERT_TRUE(top);
  EXPECT_NEAR(top->y / top->z, (1 - 1.0 / 101), 1e-9);
}

TEST(Camera, ProjectIsTheInverseOfRay) {
  for (auto model : {Camera::Model::Fisheye, Camera::Model::Pinhole}) {
    Camera c;
    c.model = model;
    c.fov_degrees = model == Camera::Model::Fisheye ? 180 : 120;
    c.eye = {3, -2, 7};
    c.direction = {0.3, -0.2, 0.9};
    c.up = {0, 1, 0.1};
    int checked = 0;
    for (std::uint32_t y = 0; y < 48; y += 5)
      for (std::uint32_t x = 0; x < 64; x += 3) {
        const auto ray = c.ray(x, y, 64, 48);
        if (!ray) continue;
        const auto px = c.project(c.eye + *ray * 17.0, 64, 48);
        ASSERT_TRUE(px);
        EXPECT_NEAR(px->x, x + 0.5, 1e-9);
        EXPECT_NEAR(px->y, y + 0.5, 1e-9);
        ++checked;
      }
    EXPECT_GT(checked, 50);
    EXPECT_FALSE(c.project(c.eye, 64, 48));  // the eye itself
  }
  Camera pin;
  pin.model = Camera::Model::Pinhole;
  EXPECT_FALSE(pin.project(pin.eye - pin.direction, 8, 8));  // behind a pinhole
  Camera fish;
  fish.fov_degrees = 120;
  EXPECT_FALSE(fish.project(fish.eye + glm::dvec3(1, 0, 0), 8, 8));  // 90 degrees off a 120-degree fisheye
}

// The default classifier on the presets that break the paper's (docs/cleansing-report.md):
// of the rays that meet the air-fluid level, few end on it (residual level) or inside the fluid
// (wall inside fluid, by the ground truth); the paper's method on the same frames fails both.
TEST(CleansingRenderer, LevelsHoldOnTheClinicalPresets) {
  for (const char* preset : {"clinical", "low-tag"}) {
    const Phantom ph(phantom_preset(preset));
    const Volume<std::uint16_t> ct = ph.generate();
    const CleansingRenderer<std::uint16_t> r(ct);
    const RenderPlan plan = plan_from_histogram(ct);
    RenderParams levels, paper = RenderParams::paper();
    levels.gravity = paper.gravity = ph.gravity();
    const CameraPose* pose = nullptr;
    for (const auto& p : ph.poses())
      if (p.name == "fluid_pool") pose = &p;
    ASSERT_NE(pose, nullptr);
    Camera cam;
    cam.eye = pose->position, cam.direction = pose->direction, cam.up = pose->up;
    const glm::dvec3 up = -ph.gravity();
    auto shares = [&](const RenderParams& q) {
      const RenderBuffers b = r.render(cam, 96, 96, q, plan);
      std::size_t level = 0, residual = 0, in_fluid = 0;
      for (std::uint32_t y = 0; y < b.height; ++y)
        for (std::uint32_t x = 0; x < b.width; ++x) {
          const auto dir = cam.ray(x, y, b.width, b.height);
          const std::size_t i = std::size_t(y) * b.width + x;
          if (!dir || !std::isfinite(b.depth[i]) || b.transition[i] == std::uint8_t(Transition::LeftVolume)) continue;
          const double rate = glm::dot(*dir, up);
          if (!(rate < -1e-6)) continue;
          const double t_level = (ph.fluid_level() - ph.height(cam.eye)) / rate;
          const glm::dvec3 xl = cam.eye + *dir * t_level;
          if (!(ph.lumen_function(xl) < 0) || ph.material(xl + *dir * 0.3) != Material::Fluid) continue;
          ++level;
          const glm::dvec3 x0(b.position[i]);
          residual += std::abs(double(b.depth[i]) - t_level) < 1.0 && ph.material(x0 + *dir * 1.0) == Material::Fluid;
          in_fluid += ph.material(x0 - *dir * 1.0) == Material::Fluid && ph.material(x0 + *dir * 1.0) == Material::Fluid;
        }
      return std::pair<double, double>{double(residual) / double(level), double(in_fluid) / double(level)};
    };
    const auto [residual, in_fluid] = shares(levels);
    const auto [paper_residual, paper_in_fluid] = shares(paper);
    EXPECT_LT(residual, 0.03) << preset;
    EXPECT_LT(in_fluid, 0.02) << preset;
    EXPECT_GT(paper_residual + paper_in_fluid, 0.2) << preset;  // the case this classifier exists for
  }
}
