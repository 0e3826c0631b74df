// What a reader saw of the wall (mesh/wall_coverage.hpp): the rule against analytic planes, the
// side of the wall, degenerate pixels, the patches, and an examination of a phantom.
#include <gtest/gtest.h>

#include <endocast/analysis/centreline.hpp>
#include <endocast/mesh/surface_extraction.hpp>
#include <endocast/mesh/wall_coverage.hpp>
#include <endocast/phantom/phantom.hpp>
#include <endocast/render/cleansing_renderer.hpp>

#include <cmath>
#include <limits>

#include "../small_phantom.hpp"

using namespace endocast;

namespace {

constexpr double pi = 3.14159265358979323846;

// A square grid of `side` mm at height z, `spacing` apart, normal +z (or -z when `down`).
void add_plane(WallMesh& m, double side, double spacing, double z, bool down = false, std::uint8_t wall = 0,
               glm::dvec2 offset = glm::dvec2(0.0)) {
  const int n = int(std::lround(side / spacing)) + 1;
  const auto first = std::uint32_t(m.positions.size());
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      m.positions.emplace_back(float(offset.x - side / 2 + i * spacing), float(offset.y - side / 2 + j * spacing), float(z));
      m.normals.emplace_back(0.0f, 0.0f, down ? -1.0f : 1.0f);
      m.k1.push_back(0), m.k2.push_back(0), m.p.push_back(0), m.wall.push_back(wall), m.reconstructed.push_back(wall);
    }
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      const std::uint32_t a = first + std::uint32_t(j * n + i), b = a + 1, c = a + std::uint32_t(n), d = c + 1;
      m.triangles.emplace_back(a, b, c);
      m.triangles.emplace_back(b, d, c);
    }
}

// The frame a camera sees of the plane z = 0 facing +z: exact positions, depths and normals.
RenderBuffers frame_of_plane(const Camera& c, std::uint32_t size) {
  RenderBuffers b;
  b.resize(size, size);
  for (std::uint32_t y = 0; y < size; ++y)
    for (std::uint32_t x = 0; x < size; ++x) {
      const std::size_t i = std::size_t(y) * size + x;
      b.depth[i] = std::numeric_limits<float>::infinity();
      const auto ray = c.ray(x, y, size, size);
      if (!ray || ray->z > -1e-6) continue;
      const double t = -c.eye.z / ray->z;
      b.depth[i] = float(t);
      b.position[i] = glm::vec3(c.eye + *ray * t);
      b.normal[i] = glm::vec3(0, 0, 1);
      b.transition[i] = std::uint8_t(Transition::AirTissue);
    }
  return b;
}

Camera looking_down(double height, double fov, Camera::Model model = Camera::Model::Pinhole) {
  Camera c;
  c.model = model;
  c.fov_degrees = fov;
  c.eye = {0, 0, height};
  c.direction = {0, 0, -1};
  c.up = {0, 1, 0};
  return c;
}

// radius of the plane's vertices seen: the largest seen, the smallest unseen
std::pair<double, double> seen_radii(const WallCoverage& cov) {
  double largest_seen = 0, smallest_unseen = std::numeric_limits<double>::infinity();
  for (std::size_t v = 0; v < cov.seen().size(); ++v) {
    const glm::vec3 p = cov.mesh().positions[v];
    if (p.z != 0.0f) continue;
    const double r = std::hypot(double(p.x), double(p.y));
    if (cov.seen()[v]) largest_seen = std::max(largest_seen, r);
    else smallest_unseen = std::min(smallest_unseen, r);
  }
  return {largest_seen, smallest_unseen};
}

// A plane of `side` mm at z = 0 (vertices every `spacing` mm) marked from one pinhole frame of
// `pixels` squared, `height` mm above it looking down with a `fov` degree field of view.
struct PlaneSeenFromAbove {
  WallMesh mesh;
  WallCoverage coverage;
  std::size_t shown;
  PlaneSeenFromAbove(double side, double spacing, double height, double fov, std::uint32_t pixels, const SeenRule& rule)
      : mesh(plane(side, spacing)), coverage(mesh), shown(mark(coverage, looking_down(height, fov), pixels, rule)) {}

private:
  static WallMesh plane(double side, double spacing) {
    WallMesh m;
    add_plane(m, side, spacing, 0);
    return m;
  }
  static std::size_t mark(WallCoverage& coverage, const Camera& c, std::uint32_t pixels, const SeenRule& rule) {
    return coverage.mark(frame_of_plane(c, pixels), c, rule, SeenAntegrade);
  }
};

}  // namespace

TEST(WallCoverage, AreasAddUpToThePlane) {
  WallMesh m;
  add_plane(m, 40, 0.5, 0);
  const WallCoverage cov(m);
  EXPECT_NEAR(cov.area_mm2(), 1600.0, 1e-6);
  EXPECT_EQ(cov.share(SeenAntegrade), 0.0);
  const auto patches = cov.unseen_patches(SeenAntegrade);
  ASSERT_EQ(patches.size(), 1u);
  EXPECT_NEAR(patches[0].area_mm2, 1600.0, 1e-6);
  EXPECT_NEAR(glm::length(patches[0].centroid_mm), 0.0, 1e-6);
  EXPECT_NEAR(patches[0].normal.z, 1.0, 1e-9);
}

TEST(WallCoverage, TheDistanceLimitBoundsWhatIsSeen) {
  // from 20 mm above, 50 mm reach: the disc of radius sqrt(50^2 - 20^2) = 45.83 mm, within
  // the marking radius at its edge (0.71 of the footprint, 1.3 mm there, plus 0.5 mm)
  const PlaneSeenFromAbove seen_plane(130, 0.5, 20, 160, 128, SeenRule{});
  const WallCoverage& cov = seen_plane.coverage;
  EXPECT_GT(seen_plane.shown, 1000u);
  const double edge = std::sqrt(50.0 * 50.0 - 20.0 * 20.0);
  const auto [seen, unseen] = seen_radii(cov);
  EXPECT_GT(unseen, edge - 0.5);  // everything inside is seen (up to the vertex spacing)
  EXPECT_LT(seen, edge + 0.5);  // the marks stop at the rule's limit
  EXPECT_GT(cov.share(SeenAntegrade), pi * (edge - 0.5) * (edge - 0.5) / (130.0 * 130.0));
  EXPECT_LT(cov.share(SeenAntegrade), pi * (edge + 0.5) * (edge + 0.5) / (130.0 * 130.0));
  EXPECT_EQ(cov.share(SeenRetrograde), 0.0);
}

TEST(WallCoverage, TheIncidenceLimitBoundsWhatIsSeen) {
  // from 5 mm above, reach unlimited: the disc where the view is within 75 degrees of the
  // normal, radius 5 tan 75 = 18.66 mm
  SeenRule rule;
  rule.max_distance_mm = 1000;
  const PlaneSeenFromAbove seen_plane(60, 0.25, 5, 170, 256, rule);
  const WallCoverage& cov = seen_plane.coverage;
  const double edge = 5.0 * std::tan(75.0 * pi / 180.0);
  const auto [seen, unseen] = seen_radii(cov);
  EXPECT_GT(unseen, edge - 0.25);
  EXPECT_LT(seen, edge + 2.0);
}

TEST(WallCoverage, AFisheyeFrameCoversTheWallBetweenItsPixels) {
  // a coarse 32-pixel frame marks as much as a 256-pixel one: the marking radius follows the
  // footprint
  WallMesh m;
  add_plane(m, 100, 0.5, 0);
  const Camera c = looking_down(15, 180, Camera::Model::Fisheye);
  WallCoverage fine(m), coarse(m);
  fine.mark(frame_of_plane(c, 256), c, SeenRule{}, SeenAntegrade);
  coarse.mark(frame_of_plane(c, 32), c, SeenRule{}, SeenAntegrade);
  const auto [fine_seen, fine_unseen] = seen_radii(fine);
  EXPECT_GT(fine_unseen, std::sqrt(50.0 * 50.0 - 15.0 * 15.0) - 0.5);
  EXPECT_NEAR(coarse.share(SeenAntegrade), fine.share(SeenAntegrade), 0.03);
  const auto [coarse_seen, coarse_unseen] = seen_radii(coarse);
  EXPECT_GT(coarse_unseen, 0.8 * fine_unseen);  // no holes near the middle
}

TEST(WallCoverage, TheOtherSideOfAThinWallIsNotMarked) {
  // a fold 1 mm thick: the camera sees its top; the bottom face (normal down) lies within the
  // marking radius but faces away
  WallMesh m;
  add_plane(m, 40, 0.5, 0);
  add_plane(m, 40, 0.5, -1.0, true);
  WallCoverage cov(m);
  const Camera c = looking_down(10, 160);
  cov.mark(frame_of_plane(c, 128), c, SeenRule{}, SeenAntegrade);
  std::size_t top = 0, bottom = 0;
  for (std::size_t v = 0; v < m.positions.size(); ++v) (m.positions[v].z == 0 ? top : bottom) += cov.seen()[v] != 0;
  EXPECT_GT(top, 1000u);
  EXPECT_EQ(bottom, 0u);
}

TEST(WallCoverage, DegeneratePixelsMarkNothing) {
  WallMesh m;
  add_plane(m, 40, 0.5, 0);
  WallCoverage cov(m);
  const Camera c = looking_down(10, 120);
  RenderBuffers b = frame_of_plane(c, 64);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (std::size_t i = 0; i < b.depth.size(); ++i) {
    switch (i % 4) {
      case 0: b.position[i] = glm::vec3(nan); break;
      case 1: b.normal[i] = glm::vec3(nan); break;
      case 2: b.transition[i] = std::uint8_t(Transition::EyeInTissue); break;
      default: b.transition[i] = std::uint8_t(Transition::LeftVolume); break;
    }
  }
  EXPECT_EQ(cov.mark(b, c, SeenRule{}, SeenAntegrade), 0u);
  EXPECT_EQ(cov.share(SeenAntegrade), 0.0);
  // a normal facing away from the eye: seen from behind
  RenderBuffers back = frame_of_plane(c, 64);
  for (auto& n : back.normal) n = -n;
  EXPECT_EQ(cov.mark(back, c, SeenRule{}, SeenAntegrade), 0u);
}

TEST(WallCoverage, PatchesAreSeparateLargestFirstWithTheirFluidAndArc) {
  WallMesh m;
  add_plane(m, 10, 0.5, 0, false, std::uint8_t(Wall::Air), {-30, 0});
  add_plane(m, 20, 0.5, 0, false, std::uint8_t(Wall::Fluid), {30, 0});
  const WallCoverage cov(m);
  CentrelineSegment line;
  for (int k = 0; k <= 100; ++k) line.points_mm.emplace_back(-50.0 + k, 0.0, 10.0);
  line.length_mm = 100;
  const auto patches = cov.unseen_patches(SeenAntegrade | SeenRetrograde, &line);
  ASSERT_EQ(patches.size(), 2u);
  EXPECT_NEAR(patches[0].area_mm2, 400.0, 1e-6);
  EXPECT_TRUE(patches[0].under_fluid);
  EXPECT_NEAR(patches[0].centroid_mm.x, 30.0, 1e-6);
  EXPECT_NEAR(patches[0].arc_mm, 80.0, 1e-9);
  EXPECT_NEAR(patches[1].area_mm2, 100.0, 1e-6);
  EXPECT_FALSE(patches[1].under_fluid);
  EXPECT_NEAR(patches[1].arc_mm, 20.0, 1e-9);
  const glm::vec3 anchor = m.positions[patches[1].anchor];
  EXPECT_NEAR(anchor.x, -30.0f, 1e-4);
  EXPECT_NEAR(anchor.y, 0.0f, 1e-4);
}

TEST(WallCoverage, BadInputIsNamed) {
  WallMesh m;
  add_plane(m, 4, 1, 0);
  m.triangles.emplace_back(0u, 1u, 999u);
  EXPECT_THROW(WallCoverage{m}, Error);
  WallMesh short_normals;
  add_plane(short_normals, 4, 1, 0);
  short_normals.normals.pop_back();
  EXPECT_THROW(WallCoverage{short_normals}, Error);
  CoverageParams q;
  q.rule.max_incidence_degrees = 95;
  EXPECT_THROW(q.validate(), Error);
  q = {};
  q.width = 2;
  EXPECT_THROW(q.validate(), Error);
  WallMesh ok;
  add_plane(ok, 4, 1, 0);
  WallCoverage cov(ok);
  EXPECT_THROW(examine(cov, CentrelineSegment{}, CoverageParams{}, [](const Camera&, std::uint32_t, std::uint32_t) {
                 return RenderBuffers{};
               }),
               Error);
}

TEST(WallCoverageExamination, BothWaysSeeMoreThanEitherAndVisitsMore) {
  PhantomParams p = test::small_phantom_params();
  const Phantom ph(p);
  const auto v = ph.generate();
  const Centreline line = find_centreline(v, CentrelineParams{});
  ASSERT_FALSE(line.segments.empty());
  ExtractionParams x;
  x.seed = glm::dvec3(std::numeric_limits<double>::quiet_NaN());
  x.extra_seeds = line.segments.front().points_mm;
  x.gravity = ph.gravity();
  const WallMesh mesh = extract_wall(v, x);
  WallCoverage cov(mesh);
  RenderParams rp;
  rp.gravity = ph.gravity();
  const CleansingRenderer<std::uint16_t> renderer(v);
  const RenderPlan plan = plan_from_histogram(v, rp.classifier, true);
  CoverageParams q;
  q.width = q.height = 64;
  q.gravity = ph.gravity();
  std::size_t frames = 0;
  const CoverageResult r = examine(cov, line.segments.front(), q, [&](const Camera& c, std::uint32_t w, std::uint32_t h) {
    ++frames;
    return renderer.render(c, w, h, rp, plan, false);
  });
  EXPECT_EQ(frames, r.frames + r.visits + r.patches_visited);  // and one 1 x 1 probe per visited patch
  EXPECT_GT(r.antegrade, 0.5);
  EXPECT_GT(r.retrograde, 0.5);
  EXPECT_GT(r.both, std::max(r.antegrade, r.retrograde));
  EXPECT_GE(r.after_visits, r.both);
  EXPECT_GT(r.both, 0.9);
  EXPECT_NEAR(r.wall_area_mm2, cov.area_mm2(), 1e-9);
  double unseen = 0;
  for (const WallPatch& w : r.unseen_after_visits) unseen += w.area_mm2;
  EXPECT_NEAR(unseen / cov.area_mm2(), 1.0 - r.after_visits, 1e-9);
  for (const WallPatch& w : r.unseen_after_visits) EXPECT_LT(w.area_mm2, q.visit_area_mm2 + 1e-9) << "a large patch left unvisited";
  const std::string json = coverage_json(r, q, 0.0);
  EXPECT_NE(json.find("\"seen_share\":{\"retrograde\":"), std::string::npos);
  EXPECT_NE(json.find("\"unseen_patches\":["), std::string::npos);
  const std::string vtp = coverage_vtp(cov);
  EXPECT_NE(vtp.find("Name=\"seen\""), std::string::npos);
}
