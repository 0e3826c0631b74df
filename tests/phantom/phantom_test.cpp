#include <endocast/phantom/phantom.hpp>
#include <endocast/analysis/statistics.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <vector>

#include "../small_phantom.hpp"

using namespace endocast;

namespace {

double hu_of(const PhantomParams& p, Material m) {
  switch (m) {
    case Material::Air: return p.air_hu;
    case Material::Fluid: return p.fluid_hu;
    case Material::Stool: return p.stool_hu;
    case Material::Tissue: return p.tissue_hu;
    case Material::Fat: return p.fat_hu;
    case Material::Bone: return p.bone_hu;
    case Material::Device: return p.device_hu;
  }
  return 0;
}

}  // namespace

TEST(Phantom, SameParametersGiveTheSameBytesForAnyThreadCount) {
  const Phantom a(test::small_phantom_params());
  const auto one = hash_voxels(a.generate(1));
  const auto two = hash_voxels(Phantom(test::small_phantom_params()).generate(2));
  const auto three = hash_voxels(a.generate(3));
  EXPECT_EQ(one, two);
  EXPECT_EQ(one, three);
  // The recorded hash of this definition of the phantom (ground truth "version": 1) on an
  // IEEE-754 machine with glibc's libm; it changes only when the phantom's definition changes.
  EXPECT_EQ(one, 0x982ab341cea2420eull) << std::hex << "hash is 0x" << one;
  PhantomParams other = test::small_phantom_params();
  other.seed = 2;
  EXPECT_NE(hash_voxels(Phantom(other).generate()), one);
}

TEST(Phantom, DefaultPhantomMeetsTheSpecification) {
  const Phantom ph(PhantomParams{});
  EXPECT_EQ(ph.polyps().size(), 8u);
  int level = 0, fluid = 0, air = 0, sessile = 0;
  for (const auto& p : ph.polyps()) {
    EXPECT_GE(p.diameter, 3.0);
    EXPECT_LE(p.diameter, 12.0);
    level += p.location == Polyp::Location::Level;
    fluid += p.location == Polyp::Location::Fluid;
    air += p.location == Polyp::Location::Air;
    sessile += p.kind == Polyp::Kind::Sessile;
  }
  EXPECT_GE(level, 2);
  EXPECT_GE(fluid, 1);
  EXPECT_GE(air, 1);
  EXPECT_GT(sessile, 0);
  EXPECT_LT(sessile, 8);
  ASSERT_GE(ph.folds().size(), 3u);
  for (std::size_t i = 0; i < ph.folds().size(); ++i) {
    const Fold& f = ph.folds()[i];
    EXPECT_GE(f.thickness, 2.0);
    EXPECT_LE(f.thickness, 4.0);
    EXPECT_LE(f.height, 8.0);
    EXPECT_GE(f.height, std::min(3.0, 0.35 * ph.radius(f.t)) - 1e-9);
  }
  for (int i = 0; i <= 100; ++i) {
    EXPECT_GE(ph.radius(i / 100.0), 10.0);
    EXPECT_LE(ph.radius(i / 100.0), 25.0);
  }
  EXPECT_GE(ph.wall_thickness(), 2.0);
  EXPECT_LE(ph.wall_thickness(), 4.0);
  EXPECT_FALSE(ph.stools().empty());
  bool stool_in_fluid = false, stool_in_air = false;
  for (const auto& s : ph.stools()) (s.in_fluid ? stool_in_fluid : stool_in_air) = true;
  EXPECT_TRUE(stool_in_fluid && stool_in_air);
}

TEST(Phantom, PolypsSitOnTheWall) {
  const Phantom ph(PhantomParams{});
  for (const auto& p : ph.polyps()) {
    const double protrusion = p.kind == Polyp::Kind::Sessile ? p.axes.z : p.stalk_length + p.diameter;
    // the base lies on the wall of the tube (folds keep clear of polyps)
    EXPECT_EQ(ph.material(p.base - p.normal * 0.5), Material::Tissue);
    // the polyp is tissue, and there is lumen just beyond its tip
    const glm::dvec3 inside = p.kind == Polyp::Kind::Sessile ? p.centre + p.normal * (0.5 * p.axes.z) : p.centre;
    EXPECT_EQ(ph.material(inside), Material::Tissue);
    EXPECT_LT(ph.lumen_function(p.base + p.normal * (protrusion + 1.0)), 0.0);
    EXPECT_GT(ph.lumen_function(inside), 0.0);
  }
}

TEST(Phantom, FluidLiesBelowItsLevelAndOnlyInTheLumen) {
  const Phantom ph(PhantomParams{});
  detail::Random rng(7);
  const glm::dvec3 extent = ph.geometry().extent_mm();
  int fluid = 0, air = 0;
  for (int i = 0; i < 20000; ++i) {
    const glm::dvec3 p{rng.uniform(0, extent.x), rng.uniform(0, extent.y), rng.uniform(0, extent.z)};
    const Material m = ph.material(p);
    if (m == Material::Fluid) {
      ++fluid;
      EXPECT_LT(ph.height(p), ph.fluid_level());
      EXPECT_LT(ph.lumen_function(p), 0.0);
    }
    if (m == Material::Air && ph.lumen_function(p) < 0) {
      ++air;
      EXPECT_GE(ph.height(p), ph.fluid_level());
    }
  }
  EXPECT_GT(fluid, 10);
  EXPECT_GT(air, 10);
}

TEST(Phantom, CentrelineAndEvaluationPosesAreInsideTheLumen) {
  const Phantom ph(PhantomParams{});
  for (const auto& c : ph.centreline_polyline()) EXPECT_LT(ph.lumen_function(c), -2.0);
  ASSERT_GE(ph.poses().size(), 6u);
  std::set<std::string> names;
  for (const auto& pose : ph.poses()) {
    names.insert(pose.name.substr(0, pose.name.find_last_of('_')));
    EXPECT_LT(ph.lumen_function(pose.position), -1.5) << pose.name;
    EXPECT_NEAR(glm::length(pose.direction), 1.0, 1e-12);
    EXPECT_NEAR(glm::length(pose.up), 1.0, 1e-12);
    EXPECT_NEAR(glm::dot(pose.up, pose.direction), 0.0, 1e-12);
    const Material m = ph.material(pose.position);
    EXPECT_TRUE(m == Material::Air || m == Material::Fluid) << pose.name;
    EXPECT_EQ(m == Material::Fluid, pose.name == "in_fluid" || pose.name == "polyp_fluid") << pose.name;
  }
  for (const char* want : {"air", "fluid", "grazing", "in", "polyp_level"})
    EXPECT_TRUE(names.count(want)) << want;
}

TEST(Phantom, DistanceToMucosaIsExactAlongTheNormal) {
  const Phantom ph(PhantomParams{});
  detail::Random rng(3);
  int checked = 0;
  for (int i = 0; i < 3000 && checked < 60; ++i) {
    const double t0 = rng.uniform(0.05, 0.95);
    const glm::dvec3 start = ph.centreline(t0) + glm::dvec3(rng.uniform(-5, 5), rng.uniform(-5, 5), 0);
    const glm::dvec3 q = ph.closest_mucosa_point(start + glm::dvec3(30, 0, 0));
    // away from folds and polyps the wall curves gently, so the normal line's foot is q
    const double t = ph.closest_t(q);
    bool near_feature = false;
    for (const auto& f : ph.folds())
      if (std::abs(t - f.t) * ph.centreline_length() < 12.0) near_feature = true;
    for (const auto& p : ph.polyps())
      if (std::abs(t - p.t) * ph.centreline_length() < 20.0) near_feature = true;
    if (near_feature) continue;
    EXPECT_LT(std::abs(ph.lumen_function(q)), 1e-6);
    const glm::dvec3 n = ph.mucosa_normal(q);
    ASSERT_NEAR(glm::length(n), 1.0, 1e-12);
    for (double delta : {-3.0, -0.7, 0.4, 2.0}) {
      const glm::dvec3 p = q + n * delta;
      EXPECT_NEAR(ph.signed_distance_to_mucosa(p), delta, 1e-4) << "t " << t;
    }
    ++checked;
  }
  EXPECT_GE(checked, 20);
}

TEST(Phantom, IdealIntensitiesAgreeWithTheLabels) {
  const PhantomParams params = test::small_phantom_params();
  const Phantom ph(params);
  const Volume<float> ideal = ph.ideal_image();
  const Geometry g = ideal.geometry();
  const double w = (g.spacing.x + g.spacing.y + g.spacing.z) / 3.0;
  detail::Random rng(11);
  std::map<Material, int> seen;
  for (int i = 0; i < 30000; ++i) {
    const glm::u64vec3 idx{static_cast<std::uint64_t>(rng.integer(0, 95)), static_cast<std::uint64_t>(rng.integer(0, 95)),
                           static_cast<std::uint64_t>(rng.integer(0, 127))};
    const glm::dvec3 p = g.index_to_world(glm::dvec3(idx));
    const Material m = ph.material(p);
    bool uniform = true;
    for (int dx = -1; dx <= 1 && uniform; ++dx)
      for (int dy = -1; dy <= 1 && uniform; ++dy)
        for (int dz = -1; dz <= 1 && uniform; ++dz)
          if (ph.material(p + glm::dvec3(dx, dy, dz) * w) != m) uniform = false;
    if (!uniform) continue;
    ++seen[m];
    EXPECT_FLOAT_EQ(ideal(idx.x, idx.y, idx.z), static_cast<float>(hu_of(params, m)))
        << material_name(m) << " at " << idx.x << "," << idx.y << "," << idx.z;
  }
  for (Material m : {Material::Air, Material::Fluid, Material::Tissue, Material::Fat})
    EXPECT_GT(seen[m], 20) << material_name(m);
}

TEST(Phantom, GeneratedVolumeHasTheStatedIntensitiesAndNoise) {
  PhantomParams params = test::small_phantom_params();
  const Phantom ph(params);
  const Volume<std::uint16_t> v = ph.generate();
  EXPECT_EQ(v.rescale(), (Rescale{1.0, -1024.0}));
  // deep in the body, 5 mm from every interface: tissue plus noise of the stated sigma
  double sum = 0, sum2 = 0;
  int n = 0;
  for (std::uint64_t z = 0; z < v.size().z; z += 3)
    for (std::uint64_t y = 0; y < v.size().y; y += 3)
      for (std::uint64_t x = 0; x < v.size().x; x += 3) {
        const glm::dvec3 p = v.geometry().index_to_world(glm::dvec3(x, y, z));
        bool deep = true;
        for (const glm::dvec3 d : {glm::dvec3(5, 0, 0), glm::dvec3(-5, 0, 0), glm::dvec3(0, 5, 0),
                                   glm::dvec3(0, -5, 0), glm::dvec3(0, 0, 5), glm::dvec3(0, 0, -5), glm::dvec3(0)})
          if (ph.material(p + d) != Material::Tissue) deep = false;
        if (!deep) continue;
        const double hu = v.rescale().to_hu(v(x, y, z));
        sum += hu, sum2 += hu * hu, ++n;
      }
  ASSERT_GT(n, 500);
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, params.tissue_hu, 3.0);
  EXPECT_NEAR(sd, params.noise_sigma_hu, 2.0);
}

TEST(Phantom, BadParametersAreRefused) {
  PhantomParams p;
  p.size = {32, 32, 32};
  EXPECT_THROW(Phantom{p}, Error);  // too small for the colon
  p = PhantomParams{};
  p.spacing.y = std::nan("");
  EXPECT_THROW(Phantom{p}, Error);
  p = PhantomParams{};
  p.gravity = {0, 0, 0};
  EXPECT_THROW(Phantom{p}, Error);
  p = PhantomParams{};
  p.noise_sigma_hu = -1;
  EXPECT_THROW(Phantom{p}, Error);
}

TEST(Phantom, DryPhantomHasNoFluid) {
  PhantomParams p = test::small_phantom_params();
  p.fluid_depth_mm = 0;
  const Phantom ph(p);
  for (const auto& polyp : ph.polyps()) EXPECT_EQ(polyp.location, Polyp::Location::Air);
  for (const auto& pose : ph.poses()) EXPECT_NE(ph.material(pose.position), Material::Fluid);
  const Volume<float> ideal = ph.ideal_image();
  float max_value = -2000;
  for (std::uint64_t i = 0; i < ideal.voxel_count(); ++i) max_value = std::max(max_value, ideal.data()[i]);
  EXPECT_LE(max_value, std::max(p.bone_hu, p.stool_hu));
}

TEST(Phantom, GroundTruthJsonCarriesTheEssentials) {
  const Phantom ph(test::small_phantom_params());
  const std::string json = ph.ground_truth_json();
  for (const char* key : {"\"seed\":1", "\"gravity\":", "\"fluid_level_mm\":", "\"centreline\":[[", "\"polyps\":[{",
                          "\"poses\":[{", "\"location\":\"level\""})
    EXPECT_NE(json.find(key), std::string::npos) << key;
}

// docs/phantom.md, "Presets": each preset has the property it is named for, in its ground truth.
TEST(PhantomPresets, EachHasWhatItIsNamedFor) {
  // paper is today's phantom, byte for byte (its recorded hash is checked above)
  EXPECT_EQ(hash_voxels(Phantom(phantom_preset("paper")).generate()), hash_voxels(Phantom(PhantomParams{}).generate()));
  EXPECT_THROW((void)phantom_preset("banana"), Error);
  for (const std::string& name : phantom_preset_names()) {
    const Phantom ph(phantom_preset(name));
    EXPECT_GE(ph.poses().size(), 5u) << name;
    for (const CameraPose& pose : ph.poses()) {
      EXPECT_LT(ph.lumen_function(pose.position), 0.0) << name << " " << pose.name;
      EXPECT_TRUE(ph.geometry().contains_index(ph.geometry().world_to_index(pose.position))) << name << " " << pose.name;
    }
  }
  // low-tag: fluid 350-600 HU, uneven within the pool
  {
    const Phantom ph(phantom_preset("low-tag"));
    double lo = 1e9, hi = -1e9;
    for (int i = 0; i < 2000; ++i) {
      const glm::dvec3 p(0.37 * i, 0.23 * i, 0.11 * i);
      lo = std::min(lo, ph.fluid_hu_at(p)), hi = std::max(hi, ph.fluid_hu_at(p));
    }
    EXPECT_LT(lo, 380.0);
    EXPECT_GT(hi, 570.0);
  }
  // thin-pools: the fluid runs into both z faces of the volume
  {
    const Phantom ph(phantom_preset("thin-pools"));
    const Geometry g = ph.geometry();
    int at_start = 0, at_end = 0;
    for (std::uint64_t x = 0; x < g.size.x; x += 2)
      for (std::uint64_t y = 0; y < g.size.y; y += 2) {
        at_start += ph.material(g.index_to_world({double(x), double(y), 0.0})) == Material::Fluid;
        at_end += ph.material(g.index_to_world({double(x), double(y), double(g.size.z - 1)})) == Material::Fluid;
      }
    EXPECT_GT(at_start, 0);
    EXPECT_GT(at_end, 0);
  }
  // coated: residue blobs inside the folds' tissue, above the level, and a coating in the lumen
  {
    const Phantom ph(phantom_preset("coated"));
    ASSERT_EQ(ph.residues().size(), 4u);
    for (const Stool& r : ph.residues()) {
      EXPECT_GT(ph.lumen_function(r.centre), 0.0);  // inside the wall, not in the lumen
      EXPECT_GT(ph.height(r.centre), ph.fluid_level());
      EXPECT_EQ(ph.material(r.centre), Material::Stool);
    }
    int coating = 0;
    for (const Fold& f : ph.folds()) {
      const glm::dvec3 c = ph.centreline(f.t);
      for (double a = 0; a < 6.28; a += 0.05) {
        const glm::dvec3 u = glm::normalize(glm::dvec3(std::cos(a), std::sin(a), 0.0));
        const glm::dvec3 p = c + u * (ph.radius(f.t) - f.height - 0.3);  // just inside the lumen at the crest
        coating += ph.material(p) == Material::Stool && ph.lumen_function(p) < 0;
      }
    }
    EXPECT_GT(coating, 0);
  }
  // prone: gravity anterior (-y in LPS), the spine still at the back (+y)
  {
    const Phantom supine(phantom_preset("clinical")), prone(phantom_preset("prone"));
    EXPECT_EQ(prone.gravity(), glm::dvec3(0, -1, 0));
    EXPECT_EQ(supine.gravity(), glm::dvec3(0, 1, 0));
    EXPECT_TRUE(prone.has_vertebra());
    EXPECT_TRUE(supine.has_vertebra());
    // the same colon: the centrelines agree
    EXPECT_LT(glm::length(prone.centreline(0.5) - supine.centreline(0.5)), 1e-9);
    EXPECT_GT(prone.fluid_level(), -1e29);
  }
  // anisotropic spacing
  EXPECT_EQ(phantom_preset("anisotropic").spacing, glm::dvec3(0.78, 0.78, 1.25));
}

// The phantom is stated in a true LPS frame: the spine lies posterior (+y) of the colon, supine
// (gravity +y) and prone (gravity -y) alike, and the fluid pools on the gravity side.
TEST(Phantom, StatesNoPatientPositionForAGravityBetweenThePositions) {
  PhantomParams p;  // the geometry is built, no voxel
  p.gravity = glm::normalize(glm::dvec3(0.3, 1.0, 0.0));
  EXPECT_FALSE(Phantom(p).geometry().patient_position.has_value());
  p.gravity = {-1.0, 0.0, 0.0};
  EXPECT_EQ(Phantom(p).geometry().patient_position, PatientPosition::RightDecubitus);
}

TEST(Phantom, StatesATrueLpsFrameWhoseAnatomyMatchesItsGravity) {
  for (const char* preset : {"clinical", "prone"}) {
    PhantomParams p = phantom_preset(preset);
    p.size = {160, 160, 160}, p.spacing = {1.2, 1.2, 1.5};
    const Phantom ph(p);
    const Geometry g = ph.geometry();
    EXPECT_EQ(g.space, "left-posterior-superior");
    EXPECT_EQ(g.direction[1], glm::dvec3(0, -1, 0));
    EXPECT_LT(glm::determinant(g.direction), 0.0);  // index y runs anterior
    ASSERT_TRUE(g.patient_position.has_value()) << preset << ": a written phantom carries its gravity";
    EXPECT_EQ(*g.patient_position, std::string(preset) == "prone" ? PatientPosition::Prone : PatientPosition::Supine);
    double bone_y = 0, colon_y = 0, fluid_h = 0, air_h = 0;
    int bone = 0, colon = 0, fluid = 0, air = 0;
    for (std::uint64_t k = 0; k < p.size.z; k += 4)
      for (std::uint64_t j = 0; j < p.size.y; j += 4)
        for (std::uint64_t i = 0; i < p.size.x; i += 4) {
          const glm::dvec3 w = g.index_to_world(glm::dvec3(i, j, k));
          const Material m = ph.material(w);
          if (m == Material::Bone) bone_y += w.y, ++bone;
          if (ph.lumen_function(w) < 0) colon_y += w.y, ++colon;
          if (m == Material::Fluid) fluid_h += glm::dot(w, ph.gravity()), ++fluid;
          if (m == Material::Air && ph.lumen_function(w) < 0) air_h += glm::dot(w, ph.gravity()), ++air;
        }
    ASSERT_GT(bone, 10) << preset;
    ASSERT_GT(fluid, 10) << preset;
    EXPECT_GT(bone_y / bone, colon_y / colon + 20.0) << preset << ": the spine is posterior";
    EXPECT_GT(fluid_h / fluid, air_h / air) << preset << ": fluid lies further along gravity than the air";
    EXPECT_NEAR(glm::dot(ph.gravity(), glm::dvec3(0, 1, 0)), std::string(preset) == "prone" ? -1.0 : 1.0, 1e-12);
  }
}

// The progress of generation: never decreasing, ending at 1, heard from the workers one at a
// time, and the bytes the same as without it.
TEST(Phantom, GenerationReportsProgressWithoutChangingTheBytes) {
  PhantomParams p = test::small_phantom_params();
  const Phantom ph(p);
  std::vector<double> heard;
  std::atomic<int> inside{0};
  bool overlapped = false;
  const Volume<std::uint16_t> with = ph.generate(2, [&](double f) {
    overlapped = overlapped || inside.fetch_add(1) != 0;
    heard.push_back(f);
    inside.fetch_sub(1);
  });
  const Volume<std::uint16_t> without = ph.generate(2);
  EXPECT_EQ(std::memcmp(with.data(), without.data(), with.voxel_count() * 2), 0);
  ASSERT_GE(heard.size(), 3u);
  EXPECT_FALSE(overlapped);
  EXPECT_TRUE(std::is_sorted(heard.begin(), heard.end()));
  EXPECT_EQ(heard.back(), 1.0);
  EXPECT_GE(heard.front(), 0.0);
}
