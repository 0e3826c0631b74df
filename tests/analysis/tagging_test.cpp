// The tagging measurement (tagging.hpp): exact on analytic volumes, defined on degenerate ones,
// and the phantom presets land where docs/phantom.md says real CT colonography lies.
#include <endocast/render/params.hpp>
#include <endocast/analysis/intensity_check.hpp>
#include <endocast/io/volume_file.hpp>
#include <endocast/phantom/phantom.hpp>
#include <endocast/analysis/tagging.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <optional>
#include <limits>

#include "../test_util.hpp"
#include "../small_phantom.hpp"

using namespace endocast;

namespace {

// Air over fluid in a closed box of tissue: the level a plane at y = level_y (index), blurred
// by an erf of `sigma` voxels along y, plus `noise` HU of deterministic noise.
Volume<float> pool(double level_y, double sigma, double fluid_hu, double noise) {
  Geometry g;
  g.size = {48, 64, 40};
  g.spacing = {0.8, 0.7, 1.1};
  Volume<float> v(g, 0.0f);
  std::uint64_t i = 0;
  for (std::uint64_t z = 0; z < g.size.z; ++z)
    for (std::uint64_t y = 0; y < g.size.y; ++y)
      for (std::uint64_t x = 0; x < g.size.x; ++x, ++i) {
        const bool inside = x >= 4 && x < 44 && y >= 6 && y < 58 && z >= 4 && z < 36;  // the lumen
        double hu = 40.0;
        if (inside) {
          // fluid below level_y (gravity -y), air above
          const double s = 0.5 * std::erfc((double(y) - level_y) / (sigma * std::sqrt(2.0)));
          hu = -1000.0 + (fluid_hu + 1000.0) * s;
        }
        v(x, y, z) = float(hu + noise * detail::normal_deviate(7, i));
      }
  return v;
}

}  // namespace

TEST(Tagging, MeasuresAnAnalyticPoolExactly) {
  const double sigma = 1.0, level_y = 30.3;
  const Volume<float> v = pool(level_y, sigma, 800.0, 0.0);
  const TaggingMeasurement m = measure_tagging(v, glm::dvec3(0, -1, 0));
  ASSERT_EQ(m.levels.size(), 1u) << m.note;
  EXPECT_EQ(m.axis, 1);
  // the level plane: height = -dot(x, gravity) = y in mm
  EXPECT_NEAR(m.levels[0].height_mm, level_y * 0.7, 0.05);
  EXPECT_NEAR(m.levels[0].flat_share, 1.0, 1e-12);
  // 10-90 % of an erf step: 2 * 1.2816 sigma, sampled at voxel centres and interpolated linearly
  EXPECT_NEAR(m.edge_width_voxels, 2.5631 * sigma, 0.25);
  EXPECT_NEAR(m.edge_width_mm, m.edge_width_voxels * 0.7, 1e-12);
  EXPECT_NEAR(m.fluid_hu, 800.0, 5.0);
  EXPECT_NEAR(m.air_hu, -995.0, 10.0);   // the 10 HU bin holding -1000
  EXPECT_NEAR(m.tissue_hu, 45.0, 10.0);  // the bin holding +40
  // the pool runs from the level down to the tissue floor at y = 6
  EXPECT_NEAR(m.pool_depth_mm, (level_y - 5.5) * 0.7, 1.0);
  // the level map marks the bricks around the plane, not those far from it
  EXPECT_FALSE(std::isnan(level_at_index(m, {24, level_y, 20})));
  EXPECT_TRUE(std::isnan(level_at_index(m, {24, level_y + 16, 20})));
  EXPECT_TRUE(std::isnan(level_at_index(m, {24, 6, 20})));
}

// Gravity from the fluid (fluid_gravity): decisive on the prone and supine phantoms, where it is
// the phantom's gravity; not decisive on a dry phantom, nor when the rule asks for more area or a
// larger lead than the levels have.
TEST(Tagging, FluidGravityIsDecisiveOnlyWithWideLevelsAlongOneDirection) {
  for (const char* preset : {"prone", "clinical"}) {
    PhantomParams p = phantom_preset(preset);
    p.size = {128, 128, 160}, p.spacing = {1.2, 1.2, 1.25};
    const Phantom phantom(p);
    const Volume<std::uint16_t> ct = phantom.generate();
    const TaggingMeasurement m = measure_tagging(ct);
    const FluidGravity f = fluid_gravity(m);
    ASSERT_TRUE(f.gravity.has_value()) << preset << ": " << f.reason;
    EXPECT_GT(glm::dot(*f.gravity, phantom.gravity()), 0.999) << preset;
    EXPECT_GE(f.level_area_mm2, 3.0 * f.runner_up_level_area_mm2) << preset;
    EXPECT_FALSE(fluid_gravity(m, 1e9).gravity.has_value()) << preset;  // too little area
  }
  // the rule itself: at least min_area, and min_ratio times the runner-up
  TaggingMeasurement r;
  r.gravity = {0, -1, 0}, r.gravity_found = true, r.levels.resize(1);
  r.level_area_mm2 = 500, r.runner_up_level_area_mm2 = 200;
  EXPECT_FALSE(fluid_gravity(r).gravity.has_value());  // 500 < 3 x 200
  EXPECT_NE(fluid_gravity(r).reason.find("not decisive"), std::string::npos);
  EXPECT_TRUE(fluid_gravity(r, 150.0, 2.0).gravity.has_value());
  EXPECT_FALSE(fluid_gravity(r, 600.0, 2.0).gravity.has_value());
  EXPECT_NE(fluid_gravity(r, 600.0, 2.0).reason.find("too little level area"), std::string::npos);
  PhantomParams dry = test::small_phantom_params();
  dry.fluid_depth_mm = 0;
  const FluidGravity none = fluid_gravity(measure_tagging(Phantom(dry).generate()));
  EXPECT_FALSE(none.gravity.has_value());
  // a measurement along a given gravity says nothing about which way it points
  EXPECT_FALSE(fluid_gravity(measure_tagging(Phantom(dry).generate(), glm::dvec3(0, 1, 0))).gravity.has_value());
}

TEST(Tagging, FindsGravityAndNoise) {
  const Volume<float> v = pool(30.0, 1.0, 600.0, 30.0);
  const TaggingMeasurement m = measure_tagging(v);  // gravity found from the voxels
  EXPECT_TRUE(m.gravity_found);
  EXPECT_NEAR(m.gravity.y, -1.0, 1e-12);
  ASSERT_FALSE(m.levels.empty());
  EXPECT_NEAR(m.air_noise_sd_hu, 30.0, 3.0);
  EXPECT_NEAR(m.fluid_hu, 600.0, 25.0);
  // the same volume seen with gravity the other way has no air over fluid
  const TaggingMeasurement up = measure_tagging(v, glm::dvec3(0, 1, 0));
  EXPECT_TRUE(up.levels.empty());
  EXPECT_FALSE(up.note.empty());
}

TEST(Tagging, DegenerateVolumesGiveNaNNotThrows) {
  Geometry g;
  g.size = {20, 20, 20};
  const Volume<std::int16_t> air(g, std::int16_t{-1000});
  const TaggingMeasurement a = measure_tagging(air, glm::dvec3(0, -1, 0));
  EXPECT_TRUE(a.levels.empty());
  EXPECT_TRUE(std::isnan(a.tissue_hu));
  EXPECT_TRUE(std::isnan(a.edge_width_voxels));
  EXPECT_TRUE(std::isnan(a.fluid_hu));
  EXPECT_NEAR(a.air_noise_sd_hu, 0.0, 1e-12);
  // NaN voxels are neither air nor fluid
  Volume<float> nan(g, std::numeric_limits<float>::quiet_NaN());
  EXPECT_NO_THROW((void)measure_tagging(nan));
  // gravity far from every index axis: nothing measured along it, and the note says why
  const TaggingMeasurement oblique = measure_tagging(pool(30, 1, 800, 0), glm::dvec3(1, -1, 1));
  EXPECT_EQ(oblique.axis, -1);
  EXPECT_NE(oblique.note.find("25 degrees"), std::string::npos);
  EXPECT_EQ(measure_tagging(air, glm::dvec3(0, 0, 0)).note, "gravity is not a finite non-zero vector");
  // the derived defaults fall back to the paper's where nothing was measured
  const RenderParams q = resolve_render_params(RenderParams{}, a, g);
  EXPECT_TRUE(q.resolved());
  EXPECT_EQ(q.second_iso_hu, RenderParams::paper().second_iso_hu);
  EXPECT_EQ(q.classifier.mip_hi_hu, RenderParams::paper().classifier.mip_hi_hu);
}

// docs/phantom.md, "Presets": the clinical presets land in the ranges measured on real scans,
// the paper's phantom where it always was.
TEST(Tagging, PresetsLandWhereRealScansAre) {
  struct Expect {
    const char* preset;
    double edge_lo, edge_hi, noise_lo, noise_hi, fluid_lo, fluid_hi, depth_max_lo, depth_max_hi;
  };
  for (const Expect& e : {Expect{"paper", 1.7, 2.4, 13, 17, 750, 850, 12, 15},
                          Expect{"clinical", 2.2, 3.2, 30, 38, 650, 1000, 4, 9},
                          Expect{"low-tag", 2.2, 3.2, 30, 38, 350, 600, 4, 9},
                          Expect{"anisotropic", 2.0, 3.2, 30, 38, 650, 1000, 4, 9},
                          Expect{"prone", 2.2, 3.2, 30, 38, 650, 1000, 4, 9}}) {
    const Phantom ph(phantom_preset(e.preset));
    const TaggingMeasurement m = measure_tagging(ph.generate(), ph.gravity());
    ASSERT_FALSE(m.levels.empty()) << e.preset << ": " << m.note;
    EXPECT_GE(m.edge_width_voxels, e.edge_lo) << e.preset;
    EXPECT_LE(m.edge_width_voxels, e.edge_hi) << e.preset;
    EXPECT_GE(m.air_noise_sd_hu, e.noise_lo) << e.preset;
    EXPECT_LE(m.air_noise_sd_hu, e.noise_hi) << e.preset;
    EXPECT_GE(m.fluid_hu, e.fluid_lo) << e.preset;
    EXPECT_LE(m.fluid_hu, e.fluid_hi) << e.preset;
    EXPECT_GE(m.pool_depth_mm_max, e.depth_max_lo) << e.preset;
    EXPECT_LE(m.pool_depth_mm_max, e.depth_max_hi) << e.preset;
    for (const FluidLevel& l : m.levels) EXPECT_NEAR(l.height_mm, ph.fluid_level(), 0.75) << e.preset;
  }
  // prone: gravity is found the other way round from the voxels alone
  const Phantom prone(phantom_preset("prone"));
  const TaggingMeasurement found = measure_tagging(prone.generate());
  EXPECT_NEAR(found.gravity.y, -1.0, 1e-12);  // anterior, LPS
  // thin pools: shallow, and some run into the volume's border
  const Phantom thin(phantom_preset("thin-pools"));
  const TaggingMeasurement t = measure_tagging(thin.generate(), thin.gravity());
  ASSERT_FALSE(t.levels.empty());
  EXPECT_LE(t.pool_depth_mm_max, 6.5);
  bool cut = false;
  for (const FluidLevel& l : t.levels) cut = cut || l.cut_by_border;
  EXPECT_TRUE(cut);
}

// A scan that does not look like CT in HU says so, and what to do.
TEST(IntensityCheck, FindsTheOffsetOfAScanStoredWithoutRescale) {
  // the phantom: air at -1000 HU
  PhantomParams p = phantom_preset("clinical");
  p.size = {96, 96, 128}, p.spacing = {1.5, 1.5, 1.5};
  const Phantom ph(p);
  Volume<std::uint16_t> v = ph.generate();
  const IntensityCheck ok = check_ct_intensities(v);
  EXPECT_TRUE(ok.looks_like_ct()) << (ok.warnings.empty() ? "" : ok.warnings.front());
  EXPECT_NEAR(ok.air_peak_hu, -1000, 20);
  // the same voxels stored as HU + 1024 with no rescale: air at +24, and the fix is named
  v.rescale() = Rescale{};
  const IntensityCheck off = check_ct_intensities(v);
  ASSERT_EQ(off.warnings.size(), 1u);
  EXPECT_NEAR(off.air_peak_hu, 24, 20);
  EXPECT_NE(off.warnings[0].find("--rescale-intercept -1024"), std::string::npos) << off.warnings[0];
  // VTK's head CT (stored HU + 1024, no rescale): the same warning
  const AnyVolume head = read_volume(test::data_dir() / "vtk-headsq" / "quarter.nhdr");
  const IntensityCheck h = std::visit([](const auto& x) { return check_ct_intensities(x); }, head);
  ASSERT_FALSE(h.looks_like_ct());
  EXPECT_NE(h.warnings[0].find("not near -1000 HU"), std::string::npos) << h.warnings[0];
  // advice that would corrupt data is not given: a tiny volume (too few voxels), a dark population
  // beyond the CT range (clamped at its end), or one whose shift would leave the tissue far from CT
  auto offset_volume = [](glm::uvec3 size, float dark, float bright) {
    Geometry gg;
    gg.size = size;
    Volume<float> w(gg, bright);
    for (std::uint64_t i = 0; i < w.voxel_count(); i += 3) w.data()[i] = dark;
    return w;
  };
  for (const auto& [w, reason] : {std::pair{offset_volume({8, 8, 8}, -3000.0f, 40.0f), "too few"},
                                  std::pair{offset_volume({20, 20, 20}, -30000.0f, 40.0f), "end of any CT range"},
                                  std::pair{offset_volume({20, 20, 20}, 1000.0f, 6000.0f), "brightest 5 %"}}) {
    const IntensityCheck weak = check_ct_intensities(w);
    ASSERT_EQ(weak.warnings.size(), 1u);
    EXPECT_EQ(weak.suggested_intercept_shift, 0.0);
    EXPECT_EQ(weak.warnings[0].find("--rescale-intercept"), std::string::npos) << weak.warnings[0];
    EXPECT_NE(weak.warnings[0].find("no rescale is suggested"), std::string::npos) << weak.warnings[0];
    EXPECT_NE(weak.warnings[0].find(reason), std::string::npos) << weak.warnings[0];
  }
  // the same offset as a sizeable volume: the evidence is strong and the advice given
  const IntensityCheck strong = check_ct_intensities(offset_volume({20, 20, 20}, 24.0f, 1064.0f));
  ASSERT_EQ(strong.warnings.size(), 1u);
  EXPECT_NE(strong.warnings[0].find("--rescale-intercept -1024"), std::string::npos) << strong.warnings[0];
  // soft tissue only: no air lumen; all NaN: nothing to look at
  Geometry g;
  g.size = {20, 20, 20};
  Volume<float> tissue(g, 40.0f);
  for (std::uint64_t i = 0; i < 20; ++i) tissue.data()[i] = -1000.0f;  // a few air voxels, 0.25 %
  const IntensityCheck t = check_ct_intensities(tissue);
  ASSERT_EQ(t.warnings.size(), 1u);
  EXPECT_NE(t.warnings[0].find("no air lumen found"), std::string::npos) << "the darkest 5 % are tissue: " << t.warnings[0];
  const IntensityCheck nan = check_ct_intensities(Volume<float>(g, std::numeric_limits<float>::quiet_NaN()));
  ASSERT_EQ(nan.warnings.size(), 1u);
  EXPECT_NE(nan.warnings[0].find("NaN"), std::string::npos);
  // a measurement without fluid: nothing to cleanse
  TaggingMeasurement dry;
  const IntensityCheck d = check_ct_intensities(ph.generate(), &dry);
  ASSERT_EQ(d.warnings.size(), 1u);
  EXPECT_NE(d.warnings[0].find("no tagged fluid found"), std::string::npos);
}

TEST(Tagging, TheMeasurementDoesNotDependOnTheNumberOfThreads) {
  PhantomParams p = phantom_preset("clinical");
  p.size = {96, 96, 128}, p.spacing = {1.5, 1.5, 1.5};
  const Phantom ph(p);
  const Volume<std::uint16_t> ct = ph.generate();
  for (const std::optional<glm::dvec3> gravity : {std::optional<glm::dvec3>(ph.gravity()), std::optional<glm::dvec3>()}) {
    const TaggingMeasurement one = measure_tagging(ct, gravity, 1);
    ASSERT_FALSE(one.levels.empty());
    for (const unsigned threads : {2u, 3u, 7u}) {
      const TaggingMeasurement m = measure_tagging(ct, gravity, threads);
      ASSERT_EQ(m.levels.size(), one.levels.size());
      for (std::size_t i = 0; i < m.levels.size(); ++i) {
        EXPECT_EQ(m.levels[i].height_mm, one.levels[i].height_mm);
        EXPECT_EQ(m.levels[i].area_mm2, one.levels[i].area_mm2);
        EXPECT_EQ(m.levels[i].columns, one.levels[i].columns);
      }
      EXPECT_EQ(m.gravity, one.gravity);
      EXPECT_EQ(m.fluid_voxels, one.fluid_voxels);
      EXPECT_EQ(m.fluid_hu_p10, one.fluid_hu_p10);
      EXPECT_EQ(m.edge_width_voxels_p90, one.edge_width_voxels_p90);
      EXPECT_EQ(m.pool_depth_mm_max, one.pool_depth_mm_max);
      ASSERT_EQ(m.brick_level_mm.size(), one.brick_level_mm.size());
      EXPECT_EQ(0, std::memcmp(m.brick_level_mm.data(), one.brick_level_mm.data(), m.brick_level_mm.size() * sizeof(float)));
    }
  }
}
