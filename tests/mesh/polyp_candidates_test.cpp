// Polyp candidates: analytic shapes on a flat wall, and the phantom's polyps.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <random>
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

// The wall's thresholds of these scenes (tissue +40 HU, air -1000, fluid +800), the lumen seeded at `seed`.
ExtractionParams wall_params(glm::dvec3 seed = {16.0, 16.0, 24.0}) {
  ExtractionParams x;
  x.seed = seed;
  x.iso_hu = -480.0, x.second_iso_hu = 420.0, x.tissue_hu = 40.0, x.edge_width_mm = 0.9;
  return x;
}

std::vector<PolypCandidate> candidates_on(const Volume<float>& v, PolypCandidateParams params = {}) {
  const WallMesh mesh = extract_wall(v, wall_params());
  return find_polyp_candidates(mesh, v, Centreline{}, params);
}

// The candidate whose centre lies nearest `at` (null if none); it points into `found`.
const PolypCandidate* nearest_to(const std::vector<PolypCandidate>& found, glm::dvec3 at) {
  const PolypCandidate* best = nullptr;
  for (const PolypCandidate& c : found)
    if (!best || glm::length(c.centre_mm - at) < glm::length(best->centre_mm - at)) best = &c;
  return best;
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
  EXPECT_FALSE(c.near_resolution);
  EXPECT_LT(c.interior_hu, 100.0);
  EXPECT_GT(c.interior_hu, -100.0);
  EXPECT_TRUE(std::isnan(c.arc_mm));  // no centreline given
  EXPECT_NEAR(glm::length(c.diameter_ends_mm[0] - c.diameter_ends_mm[1]), c.diameter_mm, 0.5);
  // the score is its terms' product, each in [0, 1]; a dome this size is full size, raised and round
  const PolypScoreTerms& t = c.terms;
  EXPECT_NEAR(c.score, t.cap * t.size * t.raised * t.round * t.bends * t.solid, 1e-12);
  for (const double term : {t.cap, t.size, t.raised, t.round, t.bends, t.solid}) {
    EXPECT_GE(term, 0.0);
    EXPECT_LE(term, 1.0);
  }
  EXPECT_EQ(t.size, 1.0);
  EXPECT_EQ(t.raised, 1.0);
  EXPECT_FALSE(t.tagged);
  EXPECT_EQ(t.least(), std::min({t.cap, t.size, t.raised, t.round, t.bends, t.solid}));
}

TEST(PolypCandidates, ADomeOfTaggedStoolScoresZeroAndSaysSo) {
  // the 6 mm dome of the test above, of tagged stool (+300 HU: brighter than tissue, below the
  // fluid's second iso so the wall keeps it): as cap-like and as large, but bright inside
  const glm::dvec3 base{16.0, 16.0, 8.0};
  Geometry g;
  g.size = {64, 64, 56};
  g.spacing = {0.5, 0.5, 0.5};
  const Volume<float> v = test::blurred_volume(
      g, [&](glm::dvec3 p) { return p.z < 8.0 ? 40.0 : glm::length(p - base) < 3.0 ? 300.0 : -1000.0; }, 0.7, 3);
  EXPECT_TRUE(candidates_on(v).empty());
  PolypCandidateParams every;
  every.all = true;
  const auto found = candidates_on(v, every);
  const PolypCandidate* stool = nearest_to(found, base);
  ASSERT_NE(stool, nullptr);
  EXPECT_GT(stool->interior_hu, every.tagged_interior_hu);
  EXPECT_TRUE(stool->terms.tagged);
  EXPECT_EQ(stool->score, 0.0);
  EXPECT_STREQ(stool->terms.limiting(), "tagged");
  EXPECT_EQ(stool->terms.least(), 0.0);
  EXPECT_GT(stool->terms.cap * stool->terms.size * stool->terms.raised, 0.5);  // its shape is a polyp's
}

TEST(PolypCandidates, APlainWallAndALongRidgeAreNoCandidates) {
  EXPECT_TRUE(candidates_on(wall_with([](glm::dvec3) { return false; })).empty());
  // a fold: a half cylinder of radius 2 mm lying along x across the whole wall
  const auto ridge = candidates_on(wall_with([](glm::dvec3 p) { return std::hypot(p.y - 16.0, p.z - 8.0) < 2.0; }));
  EXPECT_TRUE(ridge.empty()) << ridge.size() << " candidates, the first " << ridge.front().diameter_mm << " x "
                             << ridge.front().width_mm << " mm, score " << ridge.front().score;
}

TEST(PolypCandidates, ADomeOnAFoldIsMeasuredWithoutTheFold) {
  // the fold of the test above, and a hemisphere of radius 3 mm (a 6 mm sessile polyp) on its
  // crest at (16, 16, 10): where the dome meets the crest the wall is a saddle whose bend across
  // the fold outweighs the concave one along it, so the lesion's extent would run on along the
  // crest without the rim's concavity limit
  const glm::dvec3 top{16.0, 16.0, 10.0};
  const Volume<float> v = wall_with([&](glm::dvec3 p) { return std::hypot(p.y - 16.0, p.z - 8.0) < 2.0 || glm::length(p - top) < 3.0; });
  const auto found = candidates_on(v);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_NEAR(found[0].diameter_mm, 6.0, 1.0);
  EXPECT_LT(glm::length(glm::dvec3(found[0].centre_mm.x, found[0].centre_mm.y, 0.0) - glm::dvec3(top.x, top.y, 0.0)), 0.5);
  PolypCandidateParams unlimited;
  unlimited.rim_concavity = 1e9;
  const auto along = candidates_on(v, unlimited);
  ASSERT_EQ(along.size(), 1u);
  EXPECT_GT(along[0].diameter_mm, found[0].diameter_mm + 1.0);
}

TEST(PolypCandidates, ASmallHeadTheBlurShrinksIsStillAPolyp) {
  // a pedunculated polyp of 3.2 mm (a ball of radius 1.6 mm whose centre stands 3.2 mm above
  // the wall at (16, 16, 8), on a stalk of radius 0.7 mm), blurred by 0.8 mm as the phantom's
  // scans are: the head peaks below tissue HU and its iso-surface is a smaller cap, so it is
  // scored neither on its size nor on the HU inside
  const glm::dvec3 head{16.0, 16.0, 11.2};
  const auto lesion = [&](glm::dvec3 p) {
    return p.z < 8.0 || glm::length(p - head) < 1.6 || (p.z < head.z && std::hypot(p.x - head.x, p.y - head.y) < 0.7) ? 40.0 : -1000.0;
  };
  Geometry g;
  g.size = {64, 64, 56};
  g.spacing = {0.5, 0.5, 0.5};
  const Volume<float> v = test::blurred_volume(g, lesion, 1.6, 6);
  const auto found = candidates_on(v);
  ASSERT_EQ(found.size(), 1u);
  const PolypCandidate& c = found.front();
  EXPECT_LT(glm::length(c.centre_mm - head), 1.6);
  EXPECT_LT(c.diameter_mm, 3.0);                          // what the blur leaves of it
  EXPECT_LT(c.interior_hu, -200.0);                       // partial volume inside: as hollow as the catheter's
  EXPECT_GE(c.height_mm, 0.3 * c.diameter_mm);
  EXPECT_GE(c.score, PolypCandidateParams{}.threshold);
  EXPECT_TRUE(c.near_resolution);
  PolypCandidateParams scored_on_size;
  scored_on_size.head_height_share = 0;
  scored_on_size.all = true;
  const auto as_before = candidates_on(v, scored_on_size);
  ASSERT_EQ(as_before.size(), 1u);
  EXPECT_LT(as_before[0].score, PolypCandidateParams{}.threshold) << as_before[0].score;
  EXPECT_FALSE(as_before[0].near_resolution);
  EXPECT_EQ(as_before[0].terms.solid, 0.0);  // its inside reads below hollow_interior_hu
  EXPECT_STREQ(as_before[0].terms.limiting(), "solid");  // what the report names for a miss
  EXPECT_LT(as_before[0].terms.size, 1.0);
  EXPECT_EQ(c.terms.size, 1.0);
  EXPECT_EQ(c.terms.solid, 1.0);
  // a low cap of the wall as narrow (a dome of radius 1.2 mm sunk 0.9 mm into the wall) stays
  // scored on its size
  PolypCandidateParams every;
  every.all = true;
  const auto low = candidates_on(test::blurred_volume(
      g, [&](glm::dvec3 p) { return p.z < 8.0 || glm::length(p - glm::dvec3(16.0, 16.0, 7.1)) < 1.2 ? 40.0 : -1000.0; }, 1.6, 6), every);
  ASSERT_FALSE(low.empty());
  for (const PolypCandidate& k : low) {
    EXPECT_LT(k.height_mm, 0.3 * k.diameter_mm) << "a low cap taken for a head";
    EXPECT_LT(k.score, PolypCandidateParams{}.threshold);
  }
}

TEST(PolypCandidates, UnderFluidTheRimLimitsAreTheFluidsOwn) {
  // a 10 mm dome on the plain wall, and the 6 mm dome on the fold's crest of the tests above,
  // under 10 mm of tagged fluid (+800 HU; the level at z = 18 mm, air above it, gravity -z),
  // blurred by 0.7 mm, with 15 HU of noise: with the rim limits of the wall under fluid, the
  // dome is measured to its base and the dome on the fold without the fold
  const glm::dvec3 base{16.0, 16.0, 8.0}, top{16.0, 16.0, 10.0};
  Geometry g;
  g.size = {64, 64, 56};
  g.spacing = {0.5, 0.5, 0.5};
  auto under_fluid = [&](const std::function<bool(glm::dvec3)>& tissue) {
    Volume<float> v = test::blurred_volume(g, [&](glm::dvec3 p) { return p.z < 8.0 || tissue(p) ? 40.0 : p.z < 18.0 ? 800.0 : -1000.0; }, 1.4, 4);
    std::mt19937 random(7);  // the noise's figures depend on the standard library; the bounds below do not
    std::normal_distribution<float> noise(0.0f, 15.0f);
    for (std::size_t k = 0; k < v.voxel_count(); ++k) v.data()[k] += noise(random);
    return v;
  };
  ExtractionParams x = wall_params();
  x.gravity = {0.0, 0.0, -1.0};
  const Volume<float> dome = under_fluid([&](glm::dvec3 p) { return glm::length(p - base) < 5.0; });
  const WallMesh dome_mesh = extract_wall(dome, x);
  const auto found = find_polyp_candidates(dome_mesh, dome, Centreline{});
  const PolypCandidate* c = nearest_to(found, base);
  ASSERT_NE(c, nullptr);
  EXPECT_TRUE(c->under_fluid);
  EXPECT_NEAR(c->diameter_mm, 10.0, 1.0);
  // the wall under fluid follows its own rim shape index, not the air's: a tight one stops the
  // lesion's extent on its flank, a loose one lets it run on over the wall around it
  PolypCandidateParams tight, loose;
  tight.fluid_rim_shape_index = 0.5, loose.fluid_rim_shape_index = -1.0;
  const auto on_the_flank = find_polyp_candidates(dome_mesh, dome, Centreline{}, tight);
  const auto beyond = find_polyp_candidates(dome_mesh, dome, Centreline{}, loose);
  const PolypCandidate* t = nearest_to(on_the_flank, base);
  const PolypCandidate* l = nearest_to(beyond, base);
  ASSERT_NE(t, nullptr);
  ASSERT_NE(l, nullptr);
  EXPECT_LT(t->vertices, c->vertices) << t->vertices << " against " << c->vertices;
  EXPECT_GT(l->vertices, c->vertices) << l->vertices << " against " << c->vertices;
  const Volume<float> on_fold = under_fluid([&](glm::dvec3 p) { return std::hypot(p.y - 16.0, p.z - 8.0) < 2.0 || glm::length(p - top) < 3.0; });
  const WallMesh fold_mesh = extract_wall(on_fold, x);
  const auto on_crest = find_polyp_candidates(fold_mesh, on_fold, Centreline{});
  const PolypCandidate* f = nearest_to(on_crest, top);
  ASSERT_NE(f, nullptr);
  EXPECT_TRUE(f->under_fluid);
  EXPECT_NEAR(f->diameter_mm, 6.0, 1.0);
  // it is the concavity limit under fluid that keeps the fold out
  PolypCandidateParams unlimited;
  unlimited.fluid_rim_concavity = std::numeric_limits<double>::infinity();
  const auto along = find_polyp_candidates(fold_mesh, on_fold, Centreline{}, unlimited);
  const PolypCandidate* u = nearest_to(along, top);
  ASSERT_NE(u, nullptr);
  EXPECT_GT(u->diameter_mm, f->diameter_mm + 1.0) << u->diameter_mm;
}

TEST(PolypCandidates, ADomeTheFluidLineCutsIsMeasuredAcrossTheLine) {
  // an 8 mm hemisphere on the wall at (16, 16, 8) with tagged fluid (+800 HU) filling the lumen
  // below a level through its centre (gravity +y, then turned about the wall's normal by 30 and
  // 45 degrees, so that the fluid line crosses the mesh's grid-aligned edges obliquely), blurred
  // by 0.7 mm. Near the line the wall's curvature is the junction's, so the region stops short
  // of it (more than 1 mm short measured so); measured on through the band to the line (each
  // step of the walk nearer the line by 0.9 of its length), the dome's largest diameter is its own
  const glm::dvec3 base{16.0, 16.0, 8.0};
  Geometry g;
  g.size = {64, 64, 56};
  g.spacing = {0.5, 0.5, 0.5};
  for (const double degrees : {0.0, 30.0, 45.0}) {
    SCOPED_TRACE(std::to_string(degrees) + " degrees");
    const double a = degrees * M_PI / 180.0;
    const glm::dvec3 down{std::sin(a), std::cos(a), 0.0};
    const Volume<float> v = test::blurred_volume(
        g,
        [&](glm::dvec3 p) {
          if (p.z < 8.0 || glm::length(p - base) < 4.0) return 40.0;
          return glm::dot(p - base, down) > 0.0 ? 800.0 : -1000.0;
        },
        1.4, 4);
    ExtractionParams x = wall_params(base + glm::dvec3(0.0, 0.0, 16.0) - 8.0 * down);
    x.gravity = down;
    const WallMesh mesh = extract_wall(v, x);
    ASSERT_GT(std::count(mesh.reconstructed.begin(), mesh.reconstructed.end(), 1), 100);
    PolypCandidateParams all;
    all.all = true;
    const auto across = find_polyp_candidates(mesh, v, Centreline{}, all);
    const PolypCandidate* c = nearest_to(across, base);
    ASSERT_NE(c, nullptr);
    EXPECT_LT(glm::length(c->centre_mm - base), 4.0);
    EXPECT_NEAR(c->diameter_mm, 8.0, 1.0);
    EXPECT_TRUE(c->at_fluid_line);
    PolypCandidateParams seen = all;
    seen.fluid_line_band_mm = 0;
    const auto as_seen = find_polyp_candidates(mesh, v, Centreline{}, seen);
    const PolypCandidate* s = nearest_to(as_seen, base);
    ASSERT_NE(s, nullptr);
    EXPECT_LT(glm::length(s->centre_mm - base), 4.0);
    EXPECT_LT(s->diameter_mm, c->diameter_mm - 0.5) << "measured as seen " << s->diameter_mm << " mm";
    EXPECT_EQ(s->score, c->score);  // scored on what is seen either way
    if (degrees == 0.0) {
      EXPECT_GT(std::abs(s->diameter_mm - 8.0), 1.0) << "measured as seen " << s->diameter_mm << " mm";
    }
  }
}

namespace {
// The lumen of a tube of radius 12 mm along x (a sigmoid's; axis at y = z = 16 mm; tissue,
// +40 HU, outside it) with `lesion` added (true inside), blurred by 1 mm as a CT scan is; 0.5 mm voxels, 48 x 64 x 64.
Volume<float> tube_with(const std::function<bool(glm::dvec3)>& lesion) {
  Geometry g;
  g.size = {48, 64, 64};
  g.spacing = {0.5, 0.5, 0.5};
  return test::blurred_volume(
      g, [&](glm::dvec3 p) { return std::hypot(p.y - 16.0, p.z - 16.0) >= 12.0 || lesion(p) ? 40.0 : -1000.0; }, 2.0, 6);
}

std::vector<PolypCandidate> candidates_in_tube(const Volume<float>& v, PolypCandidateParams params = {}) {
  const WallMesh mesh = extract_wall(v, wall_params({12.0, 16.0, 16.0}));
  Centreline line;
  line.segments.emplace_back();
  for (int i = 0; i <= 24; ++i) line.segments[0].points_mm.push_back({double(i), 16.0, 16.0});
  line.segments[0].length_mm = 24.0;
  return find_polyp_candidates(mesh, v, line, params);
}
}  // namespace

TEST(PolypCandidates, AFlatLesionOnATubeIsFoundAgainstTheTubesOwnBend) {
  // a flat lesion as the phantom places one (its flat lesions' semi-axis along the normal is
  // 0.18 diameters): a half ellipsoid 12 mm across and 2.2 mm high centred on the floor of the
  // tube at (12, 16, 4), whose flanks across the tube the rising wall partly buries
  const auto flat = [](glm::dvec3 p) {
    const glm::dvec3 q = (p - glm::dvec3(12.0, 16.0, 4.0)) / glm::dvec3(6.0, 6.0, 2.16);
    return glm::dot(q, q) < 1.0;
  };
  const Volume<float> v = tube_with(flat);
  const auto found = candidates_in_tube(v);
  ASSERT_EQ(found.size(), 1u);
  EXPECT_LT(glm::length(found[0].centre_mm - glm::dvec3(12.0, 16.0, 4.5)), 1.5);
  EXPECT_NEAR(found[0].diameter_mm, 12.0, 2.0);
  EXPECT_GT(found[0].normal.z, 0.9);
  // measured on the bent wall as it is, the same lesion is less of a cap: its shape index is
  // lowered by the tube's bend across it
  PolypCandidateParams plain;
  plain.tube_share = 0;
  const auto bent = candidates_in_tube(v, plain);
  ASSERT_EQ(bent.size(), 1u);
  EXPECT_GT(found[0].shape_index, bent[0].shape_index + 0.05);
  EXPECT_GE(found[0].score, bent[0].score);
  // and the tube's bend taken out leaves a plain tube without candidates
  const auto none = candidates_in_tube(tube_with([](glm::dvec3) { return false; }));
  EXPECT_TRUE(none.empty()) << none.size() << " candidates, the first scored " << none.front().score;
}

namespace {
// A dome of radius 6 mm (a 12 mm lesion, as large as a lip of the ileocaecal valve) on a wall
// that faces the patient's right (LPS -x: tissue where x > 24 mm) or left (tissue where x < 8 mm),
// and a centreline of a whole colon, `length` mm from a rectum on the left to a caecum, whose
// nearest point to the dome lies `from_end` mm before the caecal end.
struct ValveScene {
  Volume<float> volume;
  Centreline line;
};
ValveScene dome_near_the_caecum(bool medial_wall, double length, double from_end, bool caecum_named = true) {
  const double wall_x = medial_wall ? 24.0 : 8.0;
  const glm::dvec3 centre{wall_x, 16.0, 14.0};
  Geometry g;
  g.size = {64, 64, 56};
  g.spacing = {0.5, 0.5, 0.5};
  ValveScene s{test::blurred_volume(
                   g,
                   [&](glm::dvec3 p) {
                     const bool tissue = medial_wall ? p.x > wall_x : p.x < wall_x;
                     return tissue || glm::length(p - centre) < 6.0 ? 40.0 : -1000.0;
                   },
                   0.7, 3),
               {}};
  // straight along y through the dome's centre, 20 mm into the lumen from the wall
  const glm::dvec3 on_axis{medial_wall ? wall_x - 20.0 : wall_x + 20.0, 0.0, centre.z};
  s.line.segments.emplace_back();
  for (double a = 0; a <= length; a += 1.0) s.line.segments[0].points_mm.push_back(on_axis + glm::dvec3(0.0, centre.y - (length - from_end) + a, 0.0));
  s.line.segments[0].length_mm = length;
  s.line.start_name = caecum_named ? "rectum" : "inferior", s.line.end_name = caecum_named ? "caecum" : "superior";
  return s;
}
std::vector<PolypCandidate> candidates_of(const ValveScene& s, PolypCandidateParams params = {}) {
  params.tube_share = 0;  // the scene's wall is flat, and the line runs past it
  return find_polyp_candidates(extract_wall(s.volume, wall_params()), s.volume, s.line, params);
}
}  // namespace

TEST(PolypCandidates, ALargeBulgeOnTheCaecumsMedialWallIsTheValve) {
  // on the medial wall, 40 mm from the caecal end of a 1.2 m colon: the valve, scored 0, left
  // out at the default threshold, listed with `all`
  const ValveScene valve = dome_near_the_caecum(true, 1200.0, 40.0);
  EXPECT_TRUE(candidates_of(valve).empty());
  PolypCandidateParams all;
  all.all = true;
  const auto listed = candidates_of(valve, all);
  ASSERT_FALSE(listed.empty());
  EXPECT_TRUE(listed.front().ileocaecal_valve);
  EXPECT_EQ(listed.front().score, 0.0);
  EXPECT_NEAR(listed.front().diameter_mm, 12.0, 1.5);
  EXPECT_LT(listed.front().normal.x, -0.9);
  EXPECT_NE(polyp_candidates_json(listed, 0.3).find("\"ileocaecal_valve\":true"), std::string::npos);
  // without the valve rule it is a candidate like any lesion of its shape
  PolypCandidateParams no_valve;
  no_valve.valve_reach_mm = 0;
  const auto lesion = candidates_of(valve, no_valve);
  ASSERT_EQ(lesion.size(), 1u);
  EXPECT_FALSE(lesion.front().ileocaecal_valve);
  EXPECT_GE(lesion.front().score, PolypCandidateParams{}.threshold);
  // the same lesion elsewhere is a polyp candidate: on the lateral wall, farther from the caecal
  // end than the valve's reach, or under a centreline without a caecum (a crop's)
  for (const ValveScene& other : {dome_near_the_caecum(false, 1200.0, 40.0), dome_near_the_caecum(true, 1200.0, 150.0),
                                  dome_near_the_caecum(true, 300.0, 40.0, false)}) {
    const auto found = candidates_of(other);
    ASSERT_EQ(found.size(), 1u);
    EXPECT_FALSE(found.front().ileocaecal_valve);
    EXPECT_GE(found.front().score, PolypCandidateParams{}.threshold);
  }
  // and a valve's size is needed: with the least diameter above the dome's it stays a candidate
  PolypCandidateParams larger;
  larger.valve_min_diameter_mm = 14.0;
  const auto small = candidates_of(valve, larger);
  ASSERT_EQ(small.size(), 1u);
  EXPECT_FALSE(small.front().ileocaecal_valve);
  // a centreline in two segments (cores left unchained) does not say where the caecum is
  ValveScene pieces = dome_near_the_caecum(true, 1200.0, 40.0);
  pieces.line.segments.push_back(pieces.line.segments.front());
  const auto unsure = candidates_of(pieces);
  ASSERT_EQ(unsure.size(), 1u);
  EXPECT_FALSE(unsure.front().ileocaecal_valve);
}

TEST(PolypCandidates, BadParametersAreErrorsNamingTheCandidates) {
  const Volume<float> v = wall_with([](glm::dvec3) { return false; });
  const WallMesh empty;
  for (auto change : std::vector<std::function<void(PolypCandidateParams&)>>{
           [](PolypCandidateParams& q) { q.min_diameter_mm = 0; },
           [](PolypCandidateParams& q) { q.max_diameter_mm = 2; },
           [](PolypCandidateParams& q) { q.grow_shape_index = 0.95; },
           [](PolypCandidateParams& q) { q.smoothing_rings = -1; },
           [](PolypCandidateParams& q) { q.rim_concavity = -0.1; },
           [](PolypCandidateParams& q) { q.fluid_rim_concavity = std::nan(""); },
           [](PolypCandidateParams& q) { q.fluid_rim_shape_index = 0.6; },
           [](PolypCandidateParams& q) { q.rim_shape_index = -1.5; },
           [](PolypCandidateParams& q) { q.solid_interior_hu = q.hollow_interior_hu; },
           [](PolypCandidateParams& q) { q.lesion_curvedness = q.bulge_curvedness; },
           [](PolypCandidateParams& q) { q.tube_share = -0.1; },
           [](PolypCandidateParams& q) { q.tube_min_radius_mm = 0; },
           [](PolypCandidateParams& q) { q.valve_reach_mm = std::nan(""); },
           [](PolypCandidateParams& q) { q.valve_min_diameter_mm = -1; },
           [](PolypCandidateParams& q) { q.fluid_line_gap_mm = -1; },
           [](PolypCandidateParams& q) { q.fluid_line_band_mm = std::nan(""); },
           [](PolypCandidateParams& q) { q.fluid_line_band_mm = 1e-300; },
           [](PolypCandidateParams& q) { q.head_height_share = -0.1; },
           [](PolypCandidateParams& q) { q.head_height_share = std::nan(""); },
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
    // the size: measured down to where the wall turns concave around it; a lesion cut by the
    // fluid line is measured on across the junction's band to the line
    EXPECT_NEAR(c.diameter_mm, p.diameter, 1.2) << polyp_kind_name(p.kind) << " polyp in " << polyp_location_name(p.location);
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
