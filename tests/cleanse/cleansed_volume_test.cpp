// The exact distance transform, and the cleansed volume against the phantom's truth.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include <endocast/analysis/distance_transform.hpp>
#include <endocast/cleanse/cleansed_volume.hpp>
#include <endocast/phantom/cleansed_volume_error.hpp>

#include "../blurred_volume.hpp"

using namespace endocast;

TEST(DistanceTransform, EqualsBruteForceOnAnAnisotropicGrid) {
  const glm::u64vec3 size{13, 9, 7};
  const glm::dvec3 spacing{0.7, 1.1, 2.5};
  std::mt19937 rng(5);
  std::vector<std::uint8_t> inside(size.x * size.y * size.z, 0);
  for (auto& b : inside) b = rng() % 23 == 0;
  const std::vector<float> d2 = squared_distance_mm2(inside, size, spacing, 2);
  for (std::uint64_t k = 0; k < inside.size(); ++k) {
    const glm::dvec3 p(double(k % size.x), double((k / size.x) % size.y), double(k / (size.x * size.y)));
    double best = std::numeric_limits<double>::infinity();
    for (std::uint64_t j = 0; j < inside.size(); ++j) {
      if (!inside[j]) continue;
      const glm::dvec3 q(double(j % size.x), double((j / size.x) % size.y), double(j / (size.x * size.y)));
      const glm::dvec3 d = (p - q) * spacing;
      best = std::min(best, glm::dot(d, d));
    }
    ASSERT_NEAR(d2[k], best, 1e-4 * (1 + best)) << k;
  }
}

TEST(DistanceTransform, EmptySetIsInfiniteAndBadInputIsAnError) {
  const std::vector<float> d2 = squared_distance_mm2(std::vector<std::uint8_t>(24, 0), {2, 3, 4}, {1, 1, 1});
  for (float v : d2) EXPECT_TRUE(std::isinf(v));
  EXPECT_THROW(squared_distance_mm2(std::vector<std::uint8_t>(5, 0), {2, 3, 4}, {1, 1, 1}), Error);
  EXPECT_THROW(squared_distance_mm2(std::vector<std::uint8_t>(24, 0), {2, 3, 4}, {1, 0, 1}), Error);
  EXPECT_TRUE(squared_distance_mm2({}, {0, 3, 4}, {1, 1, 1}).empty());
}

namespace {
// a phantom of the given preset at its own spacing, in a smaller volume for a unit test
struct SmallPhantom {
  explicit SmallPhantom(const std::string& preset)
      : ph([&] {
          PhantomParams p = phantom_preset(preset);
          p.size = {144, 144, 160};
          return p;
        }()),
        v(ph.generate()) {}
  CleanseParams params() const {
    CleanseParams q;
    q.gravity = ph.gravity();
    for (const auto& pose : ph.poses()) q.extra_seeds.push_back(pose.position);
    return q;
  }
  Phantom ph;
  Volume<std::uint16_t> v;
};
}  // namespace

TEST(CleansedVolume, TaggedMaterialBecomesAirAndTheWallUnderItStays) {
  for (const char* preset : {"paper", "clinical", "prone"}) {
    SmallPhantom c(preset);
    const CleansedVolume<std::uint16_t> out = cleanse_volume(c.v, c.params());
    ASSERT_TRUE(out.note.empty()) << preset << ": " << out.note;
    EXPECT_GT(out.tagged, 1000u) << preset;
    EXPECT_GT(out.layer, 100u) << preset;
    EXPECT_GT(out.wall, 100u) << preset;
    EXPECT_EQ(out.volume.geometry().size, c.v.geometry().size);
    EXPECT_EQ(out.volume.rescale(), c.v.rescale());
    const CleansedVolumeError e = measure_cleansed_volume(c.ph, c.v, out);
    // the goals of docs/volume-cleansing-report.md
    EXPECT_GT(e.under_fluid.count, 200u) << preset;
    EXPECT_LT(e.under_fluid.median, 0.3) << preset;
    EXPECT_LT(e.under_fluid.p95, 1.5) << preset;
    EXPECT_LT(std::abs(e.under_fluid.mean_signed), 0.2) << preset;
    EXPECT_LT(e.air_near_tagged.p95, 1.0) << preset;
    EXPECT_EQ(e.tagged_left, 0u) << preset;
    EXPECT_EQ(e.changed_far, 0u) << preset << ": max " << e.changed_max_mm << " mm";
    // a layer voxel lies within 0.9 edge widths of the tagged level along its gradient, a wall
    // voxel within 0.8 band widths of the half maximum: nothing changes much beyond the band
    // (2.5 mm here) from the fluid (prone reached 3.0 mm when the layer's reach was the probe)
    EXPECT_LT(e.changed_max_mm, 2.8) << preset;
    // the changes are what the mask says, and only there
    std::uint64_t differ = 0, unmarked = 0;
    for (std::uint64_t k = 0; k < c.v.voxel_count(); ++k) {
      const bool changed = out.volume.data()[k] != c.v.data()[k];
      differ += changed;
      unmarked += changed && out.changes.data()[k] == 0;
    }
    EXPECT_EQ(unmarked, 0u) << preset;
    EXPECT_LE(differ, out.tagged + out.layer + out.wall) << preset;
  }
}

TEST(CleansedVolume, DoesNotDependOnTheNumberOfThreads) {
  SmallPhantom c("clinical");
  CleanseParams q = c.params();
  q.threads = 1;
  const auto one = cleanse_volume(c.v, q);
  q.threads = 3;
  const auto three = cleanse_volume(c.v, q);
  for (std::uint64_t k = 0; k < c.v.voxel_count(); ++k) {
    ASSERT_EQ(one.volume.data()[k], three.volume.data()[k]) << k;
    ASSERT_EQ(one.changes.data()[k], three.changes.data()[k]) << k;
  }
}

TEST(CleansedVolume, WithoutTaggedMaterialNothingChanges) {
  PhantomParams dry = phantom_preset("clinical");
  dry.fluid_depth_mm = 0, dry.stool_count = 0;
  dry.size = {64, 64, 80}, dry.spacing = {1.5, 1.5, 1.5};
  const Phantom ph(dry);
  const Volume<std::uint16_t> v = ph.generate();
  CleanseParams q;
  q.seed = ph.poses().front().position;
  const auto out = cleanse_volume(v, q);
  EXPECT_FALSE(out.note.empty());
  EXPECT_EQ(out.tagged + out.layer + out.wall, 0u);
  for (std::uint64_t k = 0; k < v.voxel_count(); ++k) ASSERT_EQ(out.volume.data()[k], v.data()[k]);
}

TEST(CleansedVolume, NaNVoxelsStayAndBadSeedsAreErrorsNamingTheCleansing) {
  SmallPhantom c("paper");
  Volume<float> f(c.v.geometry());
  for (std::uint64_t k = 0; k < c.v.voxel_count(); ++k) f.data()[k] = float(c.v.data()[k]) - 1024.0f;
  f.data()[c.v.voxel_count() / 2 + 17] = std::numeric_limits<float>::quiet_NaN();
  const auto out = cleanse_volume(f, c.params());
  EXPECT_TRUE(std::isnan(out.volume.data()[c.v.voxel_count() / 2 + 17]));
  EXPECT_GT(out.tagged, 1000u);

  CleanseParams outside = c.params();
  outside.extra_seeds.clear();
  outside.seed = {-1000.0, 0.0, 0.0};
  try {
    (void)cleanse_volume(c.v, outside);
    FAIL() << "a seed outside the volume was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), "cleanse");
    EXPECT_NE(e.reason().find("outside the volume"), std::string::npos) << e.what();
  }
  CleanseParams band = c.params();
  band.band_mm = 0;
  EXPECT_THROW((void)cleanse_volume(c.v, band), Error);
  CleanseParams faint = c.params();
  faint.faint_share = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW((void)cleanse_volume(c.v, faint), Error);
}

namespace {
// A wall meeting a pool, blurred, noise-free: tissue (+40 HU) for x < 20, air (-1000) above,
// fluid (+800) below y = 30 (gravity +y), Gaussian blur of sigma 1 voxel, 1 mm voxels.
Volume<float> fluid_line_volume() {
  Geometry g;
  g.size = {48, 48, 16};
  g.spacing = {1.0, 1.0, 1.0};
  return test::blurred_volume(g, [](glm::dvec3 p) { return p.x < 20 ? 40.0 : p.y >= 30 ? 800.0 : -1000.0; }, 1.0, 4);
}
}  // namespace

TEST(CleansedVolume, TheWallAboveTheFluidLineKeepsItsPartialVolumeWithTheAir) {
  const Volume<float> v = fluid_line_volume();
  CleanseParams q;
  q.seed = {34.0, 10.0, 8.0};
  q.gravity = {0.0, 1.0, 0.0};
  q.iso_hu = -480.0, q.second_iso_hu = 420.0, q.tissue_hu = 40.0, q.edge_width_mm = 2.56;
  const auto out = cleanse_volume(v, q);
  ASSERT_TRUE(out.note.empty()) << out.note;
  EXPECT_GT(out.tagged, 1000u);
  EXPECT_GT(out.layer, 100u);
  // The wall's own partial volume with the air, a few voxels above the level: a voxel there
  // takes the iso downhill and the fluid below within the probe, but it holds no fluid.
  std::uint64_t wall_voxels = 0, changed = 0;
  for (std::uint64_t z = 0; z < 16; ++z)
    for (std::uint64_t y = 22; y <= 26; ++y)
      for (std::uint64_t x = 18; x <= 22; ++x) {
        const std::uint64_t k = x + 48 * (y + 48 * z);
        ++wall_voxels;
        if (out.volume.data()[k] != v.data()[k]) ++changed;
      }
  EXPECT_EQ(changed, 0u) << "of " << wall_voxels << " voxels of the wall in air 4 to 8 mm above the level";
  // and the pool's own surface is still removed: the layer at the level, away from the wall
  for (std::uint64_t y = 29; y <= 32; ++y) EXPECT_LT(out.volume.data()[34 + 48 * (y + 48 * 8)], -900.0f) << y;
}

// A shallow pool along one line: tissue, fluid, air, each edge blurred with its own width. The
// fit recovers the five parameters, and with them the fluid share at the wall, which the
// two-material share (f - tissue) / (peak - tissue) overstates.
TEST(FilmProfile, TheFitRecoversAThinPoolAndItsShareAtTheWall) {
  const double tissue = 40.0, air = -1000.0, du = 0.1;
  for (const double thickness : {1.2, 1.5, 2.5}) {
    detail::FilmProfile truth;
    truth.wall = 0.3, truth.thickness = thickness, truth.fluid = 800.0, truth.wall_sigma = 0.6, truth.top_sigma = 0.9;
    std::vector<float> f;
    for (int i = 0; i <= 60; ++i) f.push_back(float(truth.value_at(-2.0 + du * i, tissue, air)));
    // the profile from 2 mm behind the voxel to 4 mm ahead, fitted as the cleansing does it:
    // from its half-way crossings and an edge width 20 % off
    const detail::FilmProfile fit = detail::fit_film_line(f.data(), int(f.size()), 20, du, tissue, air, 0.72);
    EXPECT_LT(fit.rms, 0.05) << thickness;
    EXPECT_NEAR(fit.wall, truth.wall, 0.01) << thickness;
    EXPECT_NEAR(fit.thickness, truth.thickness, 0.02) << thickness;
    EXPECT_NEAR(fit.fluid, truth.fluid, 5.0) << thickness;
    // what is taken away at the voxel on the true wall: exactly the fluid's share there
    EXPECT_NEAR(fit.tagged_hu_at(truth.wall, air), truth.tagged_hu_at(truth.wall, air), 2.0) << thickness;
    // and the field less it is tissue's edge against air, crossing the iso at the wall
    const double cleansed = truth.value_at(truth.wall, tissue, air) - fit.tagged_hu_at(truth.wall, air);
    EXPECT_NEAR(cleansed, 0.5 * (tissue + air), 2.0) << thickness;
    // the two-material share, from the profile's own peak, takes more than that
    const double peak = *std::max_element(f.begin(), f.end());
    const double two_material = (truth.value_at(truth.wall, tissue, air) - tissue) / (peak - tissue) * (peak - air);
    if (thickness < 2.0) {
      EXPECT_GT(two_material, 1.2 * truth.tagged_hu_at(truth.wall, air)) << thickness;
    }
  }
  // a profile that only rises (deep fluid) is no film; NaN samples give no fit either
  std::vector<float> deep;
  for (int i = 0; i <= 60; ++i) deep.push_back(float(40.0 + 760.0 * detail::FilmProfile::normal_cdf((-2.0 + 0.1 * i) / 0.6)));
  EXPECT_FALSE(detail::fit_film_line(deep.data(), int(deep.size()), 20, 0.1, 40.0, -1000.0, 0.6).rms < 1e30);
  std::vector<float> bad(20, std::numeric_limits<float>::quiet_NaN());
  const detail::FilmProfile fit = detail::fit_film_line(bad.data(), int(bad.size()), 5, 0.1, 40.0, -1000.0, 0.6);
  EXPECT_FALSE(fit.rms < 1e30);
}

// The wall under shallow pools (the thin-pools preset, small): the three-material fit keeps
// the cleansed surface out of the wall where the two-material share alone would push it in
// (measured on this phantom without the fit: median 0.528 mm, signed mean +0.148 mm).
TEST(CleansedVolume, TheWallUnderShallowPoolsIsNotTakenAway) {
  SmallPhantom c("thin-pools");
  const CleansedVolume<std::uint16_t> out = cleanse_volume(c.v, c.params());
  ASSERT_TRUE(out.note.empty()) << out.note;
  const CleansedVolumeError e = measure_cleansed_volume(c.ph, c.v, out);
  EXPECT_LT(e.under_fluid.median, 0.51);
  EXPECT_LT(e.under_fluid.mean_signed, 0.12);
  EXPECT_LT(e.under_fluid.p95, 1.5);
  EXPECT_EQ(e.tagged_left, 0u);
  EXPECT_EQ(e.changed_far, 0u);
}
