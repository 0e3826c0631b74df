// Polyp candidates: analytic shapes on a flat wall, and the phantom's polyps.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <endocast/analysis/centreline.hpp>
#include <endocast/mesh/polyp_candidates.hpp>
#include <endocast/mesh/surface_extraction.hpp>
#include <endocast/phantom/phantom.hpp>

#include "../blurred_volume.hpp"

using namespace endocast;

namespace {
// A wall (tissue, +40 HU, below z = 8 mm) with `shape` added (true inside), air above,
// blurred by a Gaussian of sigma 0.7 voxels; 0.5 mm voxels, 64 x 64 x 56.
Volume<float> wall_with(const std::function<bool(glm::dvec3)>& shape) {
  Geometry g;
  g.size = {64, 64, 56};
  g.spacing = {0.5, 0.5, 0.5};
  return test::blurred_volume(g, [&](glm::dvec3 p) { return p.z < 8.0 || shape(p) ? 40.0 : -1000.0; }, 0.7, 3);
}

std::vector<PolypCandidate> candidates_on(const Volume<float>& v, PolypCandidateParams params = {}) {
  ExtractionParams x;
  x.seed = {16.0, 16.0, 24.0};
  x.iso_hu = -480.0, x.second_iso_hu = 420.0, x.tissue_hu = 40.0, x.edge_width_mm = 0.9;
  const WallMesh mesh = extract_wall(v, x);
  return find_polyp_candidates(mesh, v, Centreline{}, params);
}
}  // namespace

TEST(PolypCandidates, ADomeOnAFlatWallIsOneCandidateOfItsSize) {
  // a hemisphere of radius 3 mm (a 6 mm sessile polyp) standing on the wall at (16, 16, 8)
  const glm::dvec3 base{16.0, 16.0, 8.0};
  const auto found = candidates_on(wall_with([&](glm::dvec3 p) { return glm::length(p - base) < 3.0; }));
  ASSERT_EQ(found.size(), 1u);
  const PolypCandidate& c = found.front();
  EXPECT_NEAR(c.diameter_mm, 6.0, 1.0);
  EXPECT_NEAR(c.height_mm, 3.0, 1.0);
  EXPECT_LT(glm::length(glm::dvec3(c.centre_mm.x, c.centre_mm.y, 0.0) - glm::dvec3(base.x, base.y, 0.0)), 0.5);
  EXPECT_GT(c.normal.z, 0.95);  // into the lumen
  EXPECT_GT(c.score, 0.5);
  EXPECT_FALSE(c.under_fluid);
  EXPECT_FALSE(c.at_fluid_line);
  EXPECT_LT(c.interior_hu, 100.0);
  EXPECT_GT(c.interior_hu, -250.0);
  EXPECT_TRUE(std::isnan(c.arc_mm));  // no centreline given
  EXPECT_NEAR(glm::length(c.diameter_ends_mm[0] - c.diameter_ends_mm[1]), c.diameter_mm, 0.5);
}

TEST(PolypCandidates, APlainWallAndALongRidgeAreNoCandidates) {
  EXPECT_TRUE(candidates_on(wall_with([](glm::dvec3) { return false; })).empty());
  // a fold: a half cylinder of radius 2 mm lying along x across the whole wall
  const auto ridge = candidates_on(wall_with([](glm::dvec3 p) { return std::hypot(p.y - 16.0, p.z - 8.0) < 2.0; }));
  EXPECT_TRUE(ridge.empty()) << ridge.size() << " candidates, the first " << ridge.front().diameter_mm << " x "
                             << ridge.front().width_mm << " mm, score " << ridge.front().score;
}

TEST(PolypCandidates, BadParametersAreErrorsNamingTheCandidates) {
  const Volume<float> v = wall_with([](glm::dvec3) { return false; });
  const WallMesh empty;
  for (auto change : std::vector<std::function<void(PolypCandidateParams&)>>{
           [](PolypCandidateParams& q) { q.min_diameter_mm = 0; },
           [](PolypCandidateParams& q) { q.max_diameter_mm = 2; },
           [](PolypCandidateParams& q) { q.grow_shape_index = 0.95; },
           [](PolypCandidateParams& q) { q.smoothing_rings = -1; },
       }) {
    PolypCandidateParams q;
    change(q);
    try {
      (void)find_polyp_candidates(empty, v, Centreline{}, q);
      FAIL() << "bad parameters accepted";
    } catch (const Error& e) {
      EXPECT_EQ(e.file(), "polyp candidates");
    }
  }
  EXPECT_TRUE(find_polyp_candidates(empty, v, Centreline{}).empty());
}

TEST(PolypCandidates, EveryPolypOfThePaperPhantomFoundOnceAndNothingElse) {
  const Phantom ph(phantom_preset("paper"));
  const Volume<std::uint16_t> v = ph.generate();
  const Centreline line = find_centreline(v, CentrelineParams{});
  ASSERT_FALSE(line.segments.empty()) << line.note;
  ExtractionParams x;
  x.gravity = ph.gravity();
  x.seed = glm::dvec3(std::numeric_limits<double>::quiet_NaN());
  x.extra_seeds = line.points();
  const WallMesh mesh = extract_wall(v, x);
  const std::vector<PolypCandidate> found = find_polyp_candidates(mesh, v, line);
  std::vector<int> hits(found.size(), 0);
  for (const Polyp& p : ph.polyps()) {
    int matched = -1;
    for (std::size_t c = 0; c < found.size(); ++c)
      if (glm::length(found[c].centre_mm - p.centre) <= 0.5 * p.diameter + 2.0) ++hits[c], matched = matched < 0 ? int(c) : matched;
    ASSERT_GE(matched, 0) << polyp_kind_name(p.kind) << " polyp of " << p.diameter << " mm in " << polyp_location_name(p.location)
                          << " missed";
    const PolypCandidate& c = found[std::size_t(matched)];
    // the size: measured down to where the wall turns concave around it, which a lesion cut by
    // the fluid line (its part under the fluid a separate sheet) shows in part
    EXPECT_NEAR(c.diameter_mm, p.diameter, p.location == Polyp::Location::Level ? 2.0 : 1.2) << polyp_kind_name(p.kind);
    EXPECT_FALSE(std::isnan(c.arc_mm));
    if (p.location == Polyp::Location::Fluid) {
      EXPECT_TRUE(c.under_fluid || c.at_fluid_line);
    }
  }
  for (std::size_t c = 0; c < found.size(); ++c)
    EXPECT_EQ(hits[c], 1) << "candidate " << c << " at (" << found[c].centre_mm.x << ", " << found[c].centre_mm.y << ", "
                          << found[c].centre_mm.z << ") score " << found[c].score;
  for (std::size_t c = 1; c < found.size(); ++c) EXPECT_GE(found[c - 1].score, found[c].score);
}
