// The whole-colon presets (docs/phantom.md, "The whole colon"): the anatomy, the same patient
// prone, and the volume against its own ground truth.
#include <endocast/phantom/phantom.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <string>
#include <vector>

using namespace endocast;

namespace {

const Phantom& colon() {
  static const Phantom ph(phantom_preset("colon"));
  return ph;
}

// lumen to lumen between the loops at arc lengths a and b (mm), with both radii
double gap_between(const Phantom& ph, double a, double b) {
  const double ta = ph.t_at(a), tb = ph.t_at(b);
  return glm::length(ph.centreline(ta) - ph.centreline(tb)) - ph.radius(ta) - ph.radius(tb);
}

}  // namespace

TEST(WholeColon, RunsFromTheRectumToTheCaecumLaidOutAsInABody) {
  const Phantom& ph = colon();
  EXPECT_TRUE(ph.whole_colon());
  EXPECT_FALSE(Phantom(phantom_preset("clinical")).whole_colon());
  EXPECT_GE(ph.centreline_length(), 1300.0);
  EXPECT_LE(ph.centreline_length(), 1600.0);
  const ColonAnatomy& a = ph.anatomy();
  const std::vector<std::string> names{"rectum",     "sigmoid",         "descending", "splenic_flexure",
                                       "transverse", "hepatic_flexure", "ascending",  "caecum"};
  ASSERT_EQ(a.segments.size(), names.size());
  for (std::size_t i = 0; i < names.size(); ++i) {
    EXPECT_EQ(a.segments[i].name, names[i]);
    EXPECT_LT(a.segments[i].arc_begin, a.segments[i].arc_end);
    if (i) { EXPECT_DOUBLE_EQ(a.segments[i].arc_begin, a.segments[i - 1].arc_end); }
  }
  EXPECT_DOUBLE_EQ(a.segments.front().arc_begin, 0.0);
  EXPECT_NEAR(a.segments.back().arc_end, ph.centreline_length(), 1e-6);
  auto centre_of = [&](const std::string& name) {
    for (const auto& s : a.segments)
      if (s.name == name) return ph.centreline(ph.t_at(0.5 * (s.arc_begin + s.arc_end)));
    return glm::dvec3(0.0);
  };
  // LPS: the descending colon on the patient's left (+x) of the ascending, the splenic flexure
  // above the hepatic, the transverse colon in front (-y) of both, the rectum lowest
  EXPECT_GT(centre_of("descending").x, centre_of("ascending").x + 150.0);
  EXPECT_GT(centre_of("splenic_flexure").z, centre_of("hepatic_flexure").z);
  EXPECT_LT(centre_of("transverse").y, centre_of("ascending").y - 40.0);
  EXPECT_LT(centre_of("transverse").y, centre_of("descending").y - 40.0);
  EXPECT_LT(centre_of("rectum").z, centre_of("caecum").z);
  // in the body, clear of the volume's faces; the lumen is air along the centreline (fluid in pools)
  const Geometry g = ph.geometry();
  int lumen = 0, stations = 0;
  for (double s = 0; s <= ph.centreline_length(); s += 5.0) {
    const glm::dvec3 x = ph.centreline(ph.t_at(s));
    EXPECT_TRUE(g.contains_index(g.world_to_index(x))) << s;
    const bool collapsed = s > a.collapse.closed_begin && s < a.collapse.closed_end;
    const Material m = ph.material(x);
    ++stations;
    lumen += m == Material::Air || m == Material::Fluid || m == Material::Device || m == Material::Stool;
    if (collapsed) { EXPECT_LT(ph.lumen_function(x), 0.0) << "the slit stays open along the centreline at " << s; }
  }
  EXPECT_EQ(lumen, stations);
}

TEST(WholeColon, ThreeLoopsTouchAndNoOthers) {
  const Phantom& ph = colon();
  const ColonAnatomy& a = ph.anatomy();
  ASSERT_GE(a.contacts.size(), 3u);
  for (const auto& c : a.contacts) {
    EXPECT_GE(c.gap, 0.0);
    EXPECT_LE(c.gap, 2.0);
    EXPECT_NEAR(gap_between(ph, c.arc_a, c.arc_b), c.gap, 0.05);
    EXPECT_GT(std::abs(c.arc_a - c.arc_b), 150.0);  // different loops, not the two sides of a bend
    // the point between them is wall; a millimetre past the gap on either side is lumen
    const glm::dvec3 pa = ph.centreline(ph.t_at(c.arc_a)), pb = ph.centreline(ph.t_at(c.arc_b));
    const glm::dvec3 dir = glm::normalize(pb - pa);
    EXPECT_GE(ph.lumen_function(c.point), -1e-6);
    EXPECT_LT(ph.lumen_function(c.point - dir * (0.5 * c.gap + 1.0)), 0.0);
    EXPECT_LT(ph.lumen_function(c.point + dir * (0.5 * c.gap + 1.0)), 0.0);
  }
  // elsewhere, loops farther apart along the colon than 150 mm keep at least 3 mm of wall between them
  const double L = ph.centreline_length();
  auto near_contact = [&](double s, double u) {
    for (const auto& c : a.contacts)
      if ((std::abs(s - c.arc_a) < 45 && std::abs(u - c.arc_b) < 45) || (std::abs(s - c.arc_b) < 45 && std::abs(u - c.arc_a) < 45))
        return true;
    return false;
  };
  for (double s = 0; s < L; s += 3.0)
    for (double u = s + 150.0; u < L; u += 3.0)
      if (!near_contact(s, u)) { ASSERT_GT(gap_between(ph, s, u), 3.0) << s << " " << u; }
}

TEST(WholeColon, CollapsedSegmentCatheterValveGasAndLungs) {
  const Phantom& ph = colon();
  const ColonAnatomy& a = ph.anatomy();
  // the collapse: at least 25 mm closed to a slit of about a millimetre, in the descending colon
  EXPECT_GE(a.collapse.closed_end - a.collapse.closed_begin, 25.0);
  EXPECT_EQ(a.segment_at(0.5 * (a.collapse.closed_begin + a.collapse.closed_end)).name, "descending");
  const double mid = ph.t_at(0.5 * (a.collapse.closed_begin + a.collapse.closed_end));
  const glm::dvec3 c = ph.centreline(mid);
  int open = 0;
  for (double angle = 0; angle < 6.28; angle += 0.1) {
    const glm::dvec3 T = ph.tangent(mid);
    const glm::dvec3 e1 = glm::normalize(glm::cross(T, glm::dvec3(1, 0, 0))), e2 = glm::cross(T, e1);
    open += ph.lumen_function(c + (e1 * std::cos(angle) + e2 * std::sin(angle)) * 2.0) < 0;
  }
  EXPECT_LT(open, 20) << "2 mm from the axis most directions are wall";
  EXPECT_GT(open, 0) << "but the slit runs across";
  // the catheter: its balloon in the rectum's air, its tube leaving the body below
  const auto& cath = a.catheter;
  EXPECT_EQ(a.segment_at(ph.arc_at(ph.closest_t(cath.balloon_centre))).name, "rectum");
  EXPECT_EQ(ph.material(cath.balloon_centre), Material::Air);
  EXPECT_EQ(ph.material(cath.balloon_centre + glm::dvec3(cath.balloon_radius - 0.4, 0, 0)), Material::Device);
  EXPECT_LT(ph.lumen_function(cath.balloon_centre + glm::dvec3(cath.balloon_radius + 1.0, 0, 0)), 0.0);
  EXPECT_LT(cath.shaft_begin.z, 0.0);
  // the valve in the caecum, on its medial side (towards the patient's left)
  EXPECT_EQ(a.segment_at(a.valve.arc).name, "caecum");
  EXPECT_LT(a.valve.normal.x, -0.5);  // its lips face the lumen from the medial wall
  EXPECT_GT(a.valve.centre.x, ph.centreline(ph.t_at(a.valve.arc)).x);
  EXPECT_EQ(ph.material(a.valve.lips[0].centre), Material::Tissue);
  // small-bowel gas: air in the body, well away from the colon
  EXPECT_GE(a.gas_pockets.size(), 4u);
  for (const auto& g : a.gas_pockets) {
    EXPECT_EQ(ph.material(g.centre), Material::Air);
    EXPECT_GT(ph.lumen_function(g.centre), 10.0);
  }
  // the lung bases above the colon, cut by the volume's top
  ASSERT_EQ(a.lungs.size(), 2u);
  const double top = ph.geometry().index_to_world(glm::dvec3(0, 0, double(ph.params().size.z - 1))).z;
  for (const auto& l : a.lungs) {
    EXPECT_LT(l.centre.z - l.axes.z, top);
    EXPECT_EQ(ph.material({l.centre.x, l.centre.y, top}), Material::Air);
  }
}

TEST(WholeColon, PolypsOfEveryKindAndSiteAlongTheWholeLength) {
  const Phantom& ph = colon();
  const auto& polyps = ph.polyps();
  ASSERT_GE(polyps.size(), 12u);
  std::set<Polyp::Kind> kinds;
  std::set<Polyp::Site> sites;
  std::set<Polyp::Location> locations;
  std::set<std::string> segments;
  double previous = -1;
  for (const Polyp& p : polyps) {
    EXPECT_GE(p.diameter, 3.0);
    EXPECT_LE(p.diameter, 15.0);
    kinds.insert(p.kind), sites.insert(p.site), locations.insert(p.location);
    const double s = ph.arc_at(p.t);
    segments.insert(ph.anatomy().segment_at(s).name);
    EXPECT_GT(s, previous) << "listed from the rectum to the caecum";
    previous = s;
    EXPECT_EQ(ph.material(p.centre), Material::Tissue);
    if (p.kind == Polyp::Kind::Flat) { EXPECT_LE(p.axes.z, 2.5); }
  }
  EXPECT_EQ(kinds.size(), 3u);
  EXPECT_EQ(sites.size(), 3u);
  EXPECT_EQ(locations.size(), 3u);
  EXPECT_GE(segments.size(), 5u);
  // the fluid: pools in the dependent parts, one level each
  ASSERT_GE(ph.pools().size(), 2u);
  for (const FluidPool& pool : ph.pools()) {
    int fluid = 0, stations = 0;
    for (double s = pool.arc_begin + 0.3 * (pool.arc_end - pool.arc_begin); s <= pool.arc_end - 0.3 * (pool.arc_end - pool.arc_begin); s += 1.0) {
      const double t = ph.t_at(s);
      const glm::dvec3 deep = ph.centreline(t) + ph.gravity() * (ph.radius(t) - 1.5);
      ++stations;
      fluid += ph.material(deep) == Material::Fluid;
      EXPECT_DOUBLE_EQ(ph.fluid_level_at(t), pool.level);
    }
    EXPECT_GT(fluid, stations / 2) << pool.arc_begin;
    EXPECT_GT(pool.depth, 1.0);
  }
}

TEST(WholeColon, ProneIsTheSamePatient) {
  const Phantom& supine = colon();
  const Phantom prone(phantom_preset("colon-prone"));
  EXPECT_EQ(prone.gravity(), glm::dvec3(0, -1, 0));
  EXPECT_DOUBLE_EQ(prone.centreline_length(), supine.centreline_length());
  ASSERT_EQ(prone.polyps().size(), supine.polyps().size());
  for (std::size_t i = 0; i < supine.polyps().size(); ++i) {
    EXPECT_EQ(prone.polyps()[i].base, supine.polyps()[i].base);
    EXPECT_EQ(prone.polyps()[i].diameter, supine.polyps()[i].diameter);
  }
  // the fluid moves: prone, the transverse colon (anterior) holds a pool
  bool transverse = false;
  for (const FluidPool& pool : prone.pools())
    transverse = transverse || prone.anatomy().segment_at(0.5 * (pool.arc_begin + pool.arc_end)).name == "transverse";
  EXPECT_TRUE(transverse);
  // and the single-frame prone preset keeps the clinical polyps too
  const Phantom clinical(phantom_preset("clinical")), prone_tube(phantom_preset("prone"));
  ASSERT_EQ(clinical.polyps().size(), prone_tube.polyps().size());
  for (std::size_t i = 0; i < clinical.polyps().size(); ++i)
    EXPECT_EQ(clinical.polyps()[i].base, prone_tube.polyps()[i].base);
}

TEST(WholeColon, TheVolumeMatchesItsGroundTruth) {
  // at 1.5 mm voxels (the same anatomy, an eighth of the voxels): away from interfaces, every
  // material has its intensity
  PhantomParams p = phantom_preset("colon");
  p.size = {256, 256, 320};
  p.spacing = {1.5, 1.5, 1.5};
  p.noise_sigma_hu = 0;
  const Phantom ph(p);
  const auto v = ph.generate(2);
  const Geometry& g = v.geometry();
  int checked = 0, wrong = 0;
  for (std::uint64_t z = 2; z + 2 < p.size.z; z += 11)
    for (std::uint64_t y = 2; y + 2 < p.size.y; y += 7)
      for (std::uint64_t x = 2; x + 2 < p.size.x; x += 7) {
        const glm::dvec3 w = g.index_to_world(glm::dvec3(x, y, z));
        // far enough from any interface for the blur (3 sigma): the same material 4.5 mm around
        const Material m = ph.material(w);
        bool uniform = true;
        for (int d = 0; d < 27 && uniform; ++d)
          if (d != 13) uniform = ph.material(w + 4.5 * glm::normalize(glm::dvec3(d % 3 - 1, d / 3 % 3 - 1, d / 9 - 1))) == m;
        if (!uniform || m == Material::Device) continue;
        double want = 0;
        switch (m) {
          case Material::Air: want = p.air_hu; break;
          case Material::Fluid: want = ph.fluid_hu_at(w); break;
          case Material::Stool: want = p.stool_hu; break;
          case Material::Tissue: want = p.tissue_hu; break;
          case Material::Fat: want = p.fat_hu; break;
          case Material::Bone: want = p.bone_hu; break;
          case Material::Device: break;
        }
        const double hu = double(v(x, y, z)) - 1024.0;
        ++checked;
        // lung is air of -850 HU
        if (std::abs(hu - want) > 30.0 && !(m == Material::Air && std::abs(hu - p.lung_hu) < 30.0)) {
          ++wrong;
          if (wrong < 10) std::printf("%s %.0f HU, want %.0f, at %.1f %.1f %.1f mm\n", material_name(m), hu, want, w.x, w.y, w.z);
        }
      }
  EXPECT_GT(checked, 10000);
  EXPECT_LT(wrong, checked / 2000) << wrong << " of " << checked;  // a few within the blur of a corner
}
