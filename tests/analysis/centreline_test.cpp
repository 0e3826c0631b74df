// The lumen's centreline on the phantom written to a file and read back (its truth not used),
// against the true centreline; and the degenerate volumes.

#include <endocast/analysis/centreline.hpp>
#include <endocast/io/nrrd.hpp>
#include <endocast/phantom/phantom.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "../test_util.hpp"

using namespace endocast;
using namespace endocast::test;

namespace {

double distance_to_polyline(const glm::dvec3& x, const std::vector<glm::dvec3>& p) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 1; i < p.size(); ++i) {
    const glm::dvec3 a = p[i - 1], b = p[i];
    const double u = std::clamp(glm::dot(x - a, b - a) / glm::dot(b - a, b - a), 0.0, 1.0);
    best = std::min(best, glm::length(x - (a + (b - a) * u)));
  }
  return best;
}

Volume<float> tubes(const std::vector<std::pair<glm::dvec3, glm::dvec3>>& axes, double radius) {
  Geometry g;
  g.size = {80, 80, 80};
  g.space = lps_space;
  Volume<float> v(g, 40.0f);  // soft tissue
  for (std::uint64_t z = 0; z < 80; ++z)
    for (std::uint64_t y = 0; y < 80; ++y)
      for (std::uint64_t x = 0; x < 80; ++x) {
        const glm::dvec3 p(x, y, z);
        if (x < 2 || y < 2 || x > 77 || y > 77) v(x, y, z) = -1000.0f;  // air around the body
        for (const auto& [a, b] : axes)
          if (distance_to_polyline(p, {a, b}) < radius) v(x, y, z) = -1000.0f;
      }
  return v;
}

}  // namespace

// docs/centreline.md: within 1.5 mm mean and 4 mm max of the true centreline, covering at least
// 95 % of its length (the part inside the volume), supine, prone and with pools cut by the border.
TEST(Centreline, FollowsTheTrueCentrelineOfThePhantomReadFromAFile) {
  const auto dir = temp_dir();
  for (const char* preset : {"clinical", "prone", "thin-pools"}) {
    const Phantom ph(phantom_preset(preset));
    write_nrrd(dir / "p.nrrd", ph.generate());
    const AnyVolume v = read_nrrd(dir / "p.nrrd");
    const Centreline c = std::visit([](const auto& vol) { return find_centreline(vol); }, v);
    ASSERT_EQ(c.segments.size(), 1u) << preset << ": " << c.note;
    const CentrelineSegment& s = c.segments.front();
    const std::vector<glm::dvec3> truth = ph.centreline_polyline();
    double sum = 0, worst = 0;
    for (std::size_t i = 0; i < s.points_mm.size(); ++i) {
      const double d = distance_to_polyline(s.points_mm[i], truth);
      sum += d, worst = std::max(worst, d);
      if (i) {
        EXPECT_LE(glm::length(s.points_mm[i] - s.points_mm[i - 1]), 1.0 + 1e-9);
      }
    }
    EXPECT_LT(sum / double(s.points_mm.size()), 1.5) << preset;
    EXPECT_LT(worst, 4.0) << preset;
    const Geometry g = ph.geometry();
    int inside = 0, covered = 0;
    for (double t = 0; t <= 1; t += 1e-3) {
      const glm::dvec3 x = ph.centreline(t);
      if (!g.contains_index(g.world_to_index(x))) continue;
      ++inside;
      covered += distance_to_polyline(x, s.points_mm) < 4.0;
    }
    EXPECT_GE(double(covered) / inside, 0.95) << preset;
    // ordered along the segment: the arc length of the truth grows along it
    const double t0 = ph.closest_t(s.points_mm.front()), t1 = ph.closest_t(s.points_mm.back());
    double last = t0;
    int backwards = 0;
    for (std::size_t i = 0; i < s.points_mm.size(); i += 10) {
      const double t = ph.closest_t(s.points_mm[i]);
      backwards += (t1 > t0) ? t < last - 1e-3 : t > last + 1e-3;
      last = t;
    }
    EXPECT_EQ(backwards, 0) << preset;
  }
}

// The whole colon (docs/centreline.md, at 1.5 mm voxels here; bench_centreline measures the
// full-resolution presets): one path from the rectum to the caecum, across the collapsed
// segment by one reported gap, in the true order however the loops touch. (Its own suite: the
// ThreadSanitizer run, which takes Centreline.*, has the threads covered by the smaller tests.)
TEST(WholeColonCentreline, FollowsTheColonFromTheRectumToTheCaecum) {
  for (const char* preset : {"colon", "colon-prone"}) {
    PhantomParams p = phantom_preset(preset);
    p.size = {256, 256, 320};
    p.spacing = {1.5, 1.5, 1.5};
    const Phantom ph(p);
    const Volume<std::uint16_t> volume = ph.generate();
    const Centreline c = find_centreline(volume);
    ASSERT_FALSE(c.segments.empty()) << c.note;
    EXPECT_EQ(c.start_name, "rectum");
    EXPECT_EQ(c.end_name, "caecum");
    const ColonAnatomy& anatomy = ph.anatomy();
    ASSERT_EQ(c.gaps.size(), 1u) << preset;
    const double closed = 0.5 * (anatomy.collapse.closed_begin + anatomy.collapse.closed_end);
    EXPECT_LT(ph.arc_at(ph.closest_t(c.gaps[0].from)), closed);
    EXPECT_GT(ph.arc_at(ph.closest_t(c.gaps[0].to)), closed);
    EXPECT_NEAR(c.gaps[0].arc_mm, anatomy.collapse.arc_begin, 40.0);
    const auto& cath = anatomy.catheter;
    const auto a = centreline_agreement(c.segments.front().points_mm, ph.centreline_polyline(), 5.0, [&](const glm::dvec3& x) {
      return glm::length(x - cath.balloon_centre) < cath.balloon_radius + 3.0 || ph.arc_at(ph.closest_t(x)) < 20.0;
    });
    EXPECT_GE(a.coverage, 0.96) << preset;
    EXPECT_LT(a.mean_mm, 2.0) << preset;
    EXPECT_NEAR(a.length_ratio, 1.0, 0.05) << preset;
    EXPECT_LT(a.max_arc_jump_mm, 30.0) << preset << ": no jump between touching loops";
    EXPECT_EQ(a.backward_steps, 0) << preset;
    EXPECT_LT(a.first_arc_mm, 60.0);
    EXPECT_GT(a.last_arc_mm, ph.centreline_length() - 40.0);
    if (std::string(preset) != "colon") continue;
    // the same voxels stored the other way up give the same direction
    Volume<std::uint16_t> flipped = volume.clone();
    Geometry& g = flipped.geometry();
    const auto nz = g.size.z;
    for (std::uint64_t z = 0; z < nz / 2; ++z)
      for (std::uint64_t y = 0; y < g.size.y; ++y)
        for (std::uint64_t x = 0; x < g.size.x; ++x) std::swap(flipped(x, y, z), flipped(x, y, nz - 1 - z));
    g.origin = g.index_to_world(glm::dvec3(0, 0, double(nz - 1)));
    g.direction[2] = -g.direction[2];
    const Centreline d = find_centreline(flipped);
    ASSERT_FALSE(d.segments.empty());
    EXPECT_LT(glm::length(d.segments.front().points_mm.front() - c.segments.front().points_mm.front()), 5.0) << preset;
  }
}

TEST(Centreline, SegmentsSeedOutsideAirAndDegenerateVolumes) {
  // two separate tubes: two segments, longest first; a seed keeps the one it lies in
  const Volume<float> two = tubes({{{20, 20, 5}, {20, 20, 75}}, {{55, 55, 20}, {55, 55, 60}}}, 6.0);
  const Centreline both = find_centreline(two, [] {
    CentrelineParams p;
    p.min_volume_ml = 1;
    return p;
  }());
  ASSERT_EQ(both.segments.size(), 2u) << both.note;
  EXPECT_GT(both.segments[0].length_mm, both.segments[1].length_mm);
  for (const glm::dvec3& x : both.segments[1].points_mm) EXPECT_LT(glm::length(glm::dvec2(x.x - 55, x.y - 55)), 1.0);
  EXPECT_NE(both.note.find("1 air component at the side faces (outside air)"), std::string::npos) << both.note;
  CentrelineParams seeded;
  seeded.seed = glm::dvec3(54, 56, 40);
  const Centreline one = find_centreline(two, seeded);
  ASSERT_EQ(one.segments.size(), 1u);
  EXPECT_NEAR(one.segments[0].points_mm.front().x, 55, 1.0);
  // small components are left out by default (20 ml)
  EXPECT_TRUE(find_centreline(two).segments.empty());
  // no air at all, and a volume of NaN
  Geometry g;
  g.size = {40, 40, 40};
  const Centreline none = find_centreline(Volume<float>(g, 40.0f));
  EXPECT_TRUE(none.segments.empty());
  EXPECT_NE(none.note.find("no lumen"), std::string::npos) << none.note;
  EXPECT_TRUE(find_centreline(Volume<float>(g, std::numeric_limits<float>::quiet_NaN())).segments.empty());
  // parameters out of range
  CentrelineParams bad;
  bad.cell_mm = 0;
  EXPECT_THROW((void)find_centreline(two, bad), Error);
  bad = {};
  bad.point_spacing_mm = 2;
  EXPECT_THROW((void)find_centreline(two, bad), Error);
  // the JSON and the VTK polyline carry every point
  const std::string json = centreline_json(both);
  EXPECT_NE(json.find("\"frame\":\"LPS\""), std::string::npos);
  EXPECT_NE(centreline_vtp(both).find("NumberOfLines=\"2\""), std::string::npos);
}

TEST(Centreline, ReportsProgressThatNeverDecreasesAndEndsAtOne) {
  const Volume<float> two = tubes({{{20, 20, 5}, {20, 20, 75}}, {{55, 55, 20}, {55, 55, 60}}}, 6.0);
  CentrelineParams p;
  p.min_volume_ml = 1;
  std::vector<double> heard;
  p.progress = [&](double f) { heard.push_back(f); };
  ASSERT_EQ(find_centreline(two, p).segments.size(), 2u);
  ASSERT_GE(heard.size(), 4u);  // the grid, each of the two segments, the end
  for (std::size_t i = 1; i < heard.size(); ++i) EXPECT_GE(heard[i], heard[i - 1]);
  EXPECT_GE(heard.front(), 0.0);
  EXPECT_EQ(heard.back(), 1.0);
}
