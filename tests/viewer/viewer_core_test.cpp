// The viewer's parts that need no window: settings file, fly camera, procedural textures, what
// the reader has seen, and the shading sources (switched-off effects absent; every combination
// compiles).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>

#include <glm/geometric.hpp>

#include <endocast/phantom/phantom.hpp>
#include <endocast/render/cleansing_renderer.hpp>

#include "fly_camera.hpp"
#include "seen_wall.hpp"
#include "procedural_textures.hpp"
#include "shading_source.hpp"
#include "viewer_settings.hpp"
#include "../small_phantom.hpp"

using namespace endocast;
using namespace endocast::viewer;

TEST(ViewerSettings, RoundTripKeepsEveryValue) {
  Settings s;
  s.fisheye = false, s.fov_degrees = 77.5f, s.k = 9, s.ao_halo = true, s.mpr_level_hu = -123.25f;
  std::vector<std::string> warnings;
  const Settings back = parse_settings(format_settings(s), warnings);
  EXPECT_TRUE(warnings.empty());
  EXPECT_EQ(format_settings(back), format_settings(s));
  EXPECT_FALSE(back.fisheye);
  EXPECT_EQ(back.k, 9);
  EXPECT_FLOAT_EQ(back.mpr_level_hu, -123.25f);
}

TEST(ViewerSettings, BadLinesAreIgnoredWithAWarningEach) {
  const std::string text =
      "# a comment\n"
      "fov_degrees = 90   # trailing comment\n"
      "k = 1e9\n"                 // out of range
      "k = 3.5\n"                 // not an integer
      "iso_hu = nan\n"            // not finite
      "shininess = \n"            // empty
      "ambient_occlusion = maybe\n"
      "colour = red\n"            // unknown
      "just some words\n"         // no '='
      + std::string(5000, 'x') + "\n"
      "mip_samples=7\n";
  std::vector<std::string> warnings;
  const Settings s = parse_settings(text, warnings);
  EXPECT_EQ(warnings.size(), 8u);
  EXPECT_FLOAT_EQ(s.fov_degrees, 90);
  EXPECT_EQ(s.k, Settings{}.k);
  EXPECT_EQ(s.iso_hu, Settings{}.iso_hu);
  EXPECT_EQ(s.mip_samples, 7);
  EXPECT_NE(warnings[0].find("3: "), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[0].find("outside"), std::string::npos) << warnings[0];
  bool unknown = false;
  for (const auto& w : warnings) unknown = unknown || w.find("unknown setting 'colour'") != std::string::npos;
  EXPECT_TRUE(unknown);
}

TEST(ViewerSettings, HugeInputIsRefusedWhole) {
  std::vector<std::string> warnings;
  const Settings s = parse_settings(std::string(2 << 20, '\n') + "k = 3\n", warnings);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(s.k, Settings{}.k);
}

TEST(ViewerSettings, FileSaveIsAtomicAndLoadsBack) {
  const std::filesystem::path dir = std::filesystem::path(ENDOCAST_TEST_TMP) / "viewer_settings";
  std::filesystem::remove_all(dir);
  Settings s;
  s.render_scale = 0.5f;
  save_settings(dir / "sub" / "viewer.conf", s);
  EXPECT_FALSE(std::filesystem::exists(dir / "sub" / "viewer.conf.tmp"));
  std::vector<std::string> warnings;
  EXPECT_FLOAT_EQ(load_settings(dir / "sub" / "viewer.conf", warnings).render_scale, 0.5f);
  EXPECT_TRUE(warnings.empty());
  EXPECT_EQ(load_settings(dir / "missing.conf", warnings).render_scale, 1.0f);  // defaults, no warning
  EXPECT_TRUE(warnings.empty());
  std::filesystem::create_directories(dir / "blocked");
  EXPECT_THROW(save_settings(dir / "blocked", s), Error);  // a directory is in the way
  // a symbolic link loop and a dangling link: the defaults, with a warning that names the file
  std::filesystem::create_symlink(dir / "loop_b.conf", dir / "loop_a.conf");
  std::filesystem::create_symlink(dir / "loop_a.conf", dir / "loop_b.conf");
  EXPECT_EQ(load_settings(dir / "loop_a.conf", warnings).render_scale, 1.0f);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("loop_a.conf: cannot be read"), std::string::npos) << warnings[0];
  warnings.clear();
  std::filesystem::create_symlink(dir / "nothing.conf", dir / "dangling.conf");
  EXPECT_EQ(load_settings(dir / "dangling.conf", warnings).render_scale, 1.0f);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("a symbolic link to nothing"), std::string::npos) << warnings[0];
}

TEST(ViewerSettings, EveryTableEntryHasHelpAndARange) {
  for (const SettingInfo& info : setting_table()) {
    EXPECT_GT(std::string(info.help).size(), 10u) << info.name;
    if (!std::holds_alternative<bool Settings::*>(info.member)) {
      EXPECT_LT(info.lo, info.hi) << info.name;
    }
    Settings s;
    std::string why;
    EXPECT_FALSE(set_setting(s, info.name, "inf", why)) << info.name;
  }
}

namespace {
// a wall: everything at x >= 10 mm
bool wall_at_10(const glm::dvec3& p) { return p.x >= 10; }
}  // namespace

TEST(FlyCamera, StopsBeforeTheWallByTheClearance) {
  FlyCamera c({0, 0, 0}, {1, 0, 0}, {0, 1, 0});
  for (int i = 0; i < 100; ++i) c.move({0.5, 0, 0}, 2.0, wall_at_10);
  EXPECT_LT(c.eye().x, 10 - 2 + 1e-9);
  EXPECT_GT(c.eye().x, 10 - 2 - 0.5 - 1e-9);
}

TEST(FlyCamera, SlidesAlongTheWall) {
  FlyCamera c({7.9, 0, 0}, {1, 0, 0}, {0, 1, 0});
  EXPECT_TRUE(c.move({0.5, 0, 0.5}, 2.0, wall_at_10));
  EXPECT_NEAR(c.eye().x, 7.9, 1e-12);
  EXPECT_NEAR(c.eye().z, 0.5, 1e-12);
  EXPECT_FALSE(c.move({0.5, 0, 0}, 2.0, wall_at_10));  // straight at it: stays
}

TEST(FlyCamera, WallRuleLetsTheCameraIntoFluidButNotTissue) {
  const WallRule cleansing{-500, 300, true}, plain{-500, 300, false};
  EXPECT_FALSE(is_wall_hu(-1000, -1000, cleansing));  // air
  EXPECT_TRUE(is_wall_hu(40, 40, cleansing));         // soft tissue
  EXPECT_FALSE(is_wall_hu(800, 800, cleansing));      // tagged fluid
  EXPECT_FALSE(is_wall_hu(0, 800, cleansing));        // the air-fluid layer: fluid below it
  EXPECT_TRUE(is_wall_hu(800, 800, plain));           // without cleansing the fluid is a wall
  EXPECT_FALSE(is_wall_hu(std::nanf(""), 0, cleansing));
}

TEST(FlyCamera, BadMovesAreIgnored) {
  FlyCamera c({1, 2, 3}, {0, 0, 1}, {0, 1, 0});
  EXPECT_FALSE(c.move({std::nan(""), 0, 0}, 2.0, wall_at_10));
  EXPECT_FALSE(c.move({0, 0, 0}, 2.0, wall_at_10));
  EXPECT_EQ(c.eye(), glm::dvec3(1, 2, 3));
}

TEST(FlyCamera, TurnKeepsAnOrthonormalFrame) {
  FlyCamera c({0, 0, 0}, {0, 0, 1}, {0, 1, 0});
  const glm::dvec3 right = c.right();
  c.turn(90, 0);
  EXPECT_NEAR(glm::dot(c.forward(), right), 1, 1e-12);  // yaw to the right
  c.turn(0, 90);
  EXPECT_NEAR(glm::dot(c.forward(), glm::dvec3(0, 1, 0)), 1, 1e-12);  // pitch up
  for (int i = 0; i < 1000; ++i) c.turn(7.3, -3.1);
  EXPECT_NEAR(glm::dot(c.forward(), c.up()), 0, 1e-12);
  EXPECT_NEAR(glm::length(c.up()), 1, 1e-12);
  EXPECT_NEAR(glm::length(c.forward()), 1, 1e-12);
}

TEST(FlyCamera, FollowsAPolylineAndCarriesUp) {
  const std::vector<glm::dvec3> line{{0, 0, 0}, {0, 0, 50}, {50, 0, 50}};
  FlyCamera c({0, 0, 0}, {0, 0, 1}, {0, 1, 0});
  c.follow(line, 10);
  EXPECT_NEAR(glm::length(c.eye() - glm::dvec3(0, 0, 10)), 0, 1e-12);
  EXPECT_NEAR(glm::dot(c.forward(), glm::dvec3(0, 0, 1)), 1, 1e-12);
  c.follow(line, 70);
  EXPECT_NEAR(glm::length(c.eye() - glm::dvec3(20, 0, 50)), 0, 1e-12);
  EXPECT_NEAR(glm::dot(c.forward(), glm::dvec3(1, 0, 0)), 1, 1e-12);
  EXPECT_NEAR(glm::dot(c.up(), glm::dvec3(0, 1, 0)), 1, 1e-12);  // up was orthogonal all along
  EXPECT_NEAR(c.nearest_arc_length(line), 70, 1e-9);
}

TEST(FlyCamera, TheAutomaticFlightGoesBothWays) {
  // along a 100 mm path in 7 mm steps: out to 90 mm, back to 5 mm, and out again
  double s = 5, direction = 1;
  std::vector<double> turns;
  for (int k = 0; k < 40; ++k) {
    const double before = direction;
    s = advance_flight(s, direction, 100.0, 7.0);
    EXPECT_GE(s, 5.0);
    EXPECT_LE(s, 90.0);
    if (direction != before) turns.push_back(s);
  }
  ASSERT_GE(turns.size(), 3u);
  EXPECT_DOUBLE_EQ(turns[0], 90.0);
  EXPECT_DOUBLE_EQ(turns[1], 5.0);
  EXPECT_DOUBLE_EQ(turns[2], 90.0);
}

TEST(ProceduralTextures, VesselsAreDeterministicTileableAndSparse) {
  const int n = 256;
  const auto a = vessel_texture(n, 3), b = vessel_texture(n, 3), c = vessel_texture(n, 4);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  std::size_t vessel = 0;
  for (auto v : a) vessel += v > 128;
  EXPECT_GT(vessel, std::size_t(n * n / 100));  // some vessels ...
  EXPECT_LT(vessel, std::size_t(n * n / 3));    // ... on mostly plain mucosa
  // tileable: the step across the wrap-around seam is no larger than between neighbouring
  // columns inside (an untileable texture has a seam several times the typical step)
  auto step = [&](int x0, int x1) {
    double sum = 0;
    for (int y = 0; y < n; ++y) sum += std::abs(int(a[std::size_t(y * n + x1)]) - int(a[std::size_t(y * n + x0)]));
    return sum;
  };
  double largest_inside = 0;
  for (int x = 1; x < n; ++x) largest_inside = std::max(largest_inside, step(x - 1, x));
  EXPECT_LE(step(n - 1, 0), largest_inside);
}

TEST(ProceduralTextures, PolypLookupMarksCapsOnly) {
  const int n = 64;
  const float range = 0.4f, kmin = 0.1f;
  const auto lut = polyp_lookup(n, range, kmin, 0.5f);
  auto at = [&](float k1, float k2) {
    const int x = std::clamp(int((k1 / range + 1) * 0.5f * n), 0, n - 1), y = std::clamp(int((k2 / range + 1) * 0.5f * n), 0, n - 1);
    return int(lut[std::size_t(y * n + x)]);
  };
  EXPECT_EQ(at(0.3f, 0.2f), 255);   // a small cap
  EXPECT_EQ(at(0.3f, -0.2f), 0);    // a saddle
  EXPECT_EQ(at(-0.1f, -0.2f), 0);   // a cup (the lumen wall seen from inside)
  EXPECT_EQ(at(0.3f, 0.02f), 0);    // a ridge (a fold)
  EXPECT_EQ(at(0.1f, 0.3f), 0);     // k1 < k2 does not occur
  EXPECT_EQ(at(0.38f, 0.11f), 0);   // an elongated cap, k2 / k1 below 0.3: a fold crest's bump
  EXPECT_EQ(polyp_lookup(n, range, kmin, 0.0f)[std::size_t((int((0.11f / range + 1) * 0.5f * n)) * n + int((0.38f / range + 1) * 0.5f * n))], 255);
}

TEST(ShadingSource, SwitchedOffEffectsAreAbsent) {
  Settings none;
  none.perlin_normals = none.perlin_colour = none.vessels = none.ambient_occlusion = false;
  none.fluid_translucency = none.mask_colouring = none.polyp_enhancement = none.mpr_plane = none.unseen_tint = false;
  const std::string plain = shading_source(none, false);
  for (const char* absent : {"endocast_perlin(", "u_vessels,", "u_polyp_lookup,", "endocast_ambient(px)", "u_fluid_density *",
                             "u_mpr_normal)", "endocast_mask,", "endocast_unseen,", "\n#if"})
    EXPECT_EQ(plain.find(absent), std::string::npos) << absent;
  Settings all;
  all.mpr_plane = true;
  const std::string full = shading_source(all, false);
  for (const char* present : {"endocast_perlin(", "u_vessels,", "u_polyp_lookup,", "endocast_ambient(px)", "u_fluid_density *",
                              "u_mpr_normal)", "endocast_mask,", "endocast_unseen,"})
    EXPECT_NE(full.find(present), std::string::npos) << present;
  Settings halo;
  halo.ao_halo = true;
  EXPECT_EQ(shading_source(halo, true).find("smoothstep"), std::string::npos);  // no range check
  EXPECT_NE(shading_source(Settings{}, true).find("smoothstep"), std::string::npos);
}

TEST(ShadingSource, EveryCombinationCompiles) {
  if (std::system("glslangValidator --version > /dev/null 2>&1") != 0) GTEST_SKIP() << "glslangValidator missing";
  const std::filesystem::path dir = std::filesystem::path(ENDOCAST_TEST_TMP) / "viewer_glsl";
  std::filesystem::create_directories(dir);
  auto compiles = [&](const std::string& source, const std::string& name, const char* stage) {
    const std::filesystem::path file = dir / (name + "." + stage);
    std::ofstream(file) << source;
    const std::string cmd = "glslangValidator " + file.string() + " > " + file.string() + ".log 2>&1";
    return std::system(cmd.c_str()) == 0;
  };
  EXPECT_TRUE(compiles(fullscreen_vertex_source(), "fullscreen", "vert"));
  for (int halo = 0; halo < 2; ++halo) {
    Settings s;
    s.ao_halo = halo;
    EXPECT_TRUE(compiles(shading_source(s, true), "ao" + std::to_string(halo), "frag"));
  }
  for (int bits = 0; bits < 256; ++bits) {
    Settings s;
    bool* flags[] = {&s.perlin_normals, &s.perlin_colour, &s.vessels, &s.ambient_occlusion,
                     &s.fluid_translucency, &s.mask_colouring, &s.polyp_enhancement, &s.mpr_plane};
    for (int b = 0; b < 8; ++b) *flags[b] = (bits >> b) & 1;
    // the unseen tint only changes the albedo: on in half of the combinations, both ways beside
    // every other effect, rather than doubling the count
    s.unseen_tint = __builtin_popcount(unsigned(bits)) % 2 == 1;
    EXPECT_TRUE(compiles(shading_source(s, false), "shading" + std::to_string(bits), "frag")) << "effects " << bits;
  }
}

TEST(FlyCamera, TheWayToAVisitFollowsTheCentrelineEitherWay) {
  std::vector<glm::dvec3> line;
  for (int k = 0; k <= 100; ++k) line.emplace_back(0.0, 0.0, double(k));  // 100 mm along z
  const glm::dvec3 from(2, 0, 20), eye(5, 0, 70);
  const auto ahead = visit_path(from, line, 20.0, 70.0, eye);
  ASSERT_GE(ahead.size(), 4u);
  EXPECT_EQ(ahead.front(), from);
  EXPECT_EQ(ahead.back(), eye);
  EXPECT_NEAR(ahead[1].z, 20.0, 1e-9);
  for (std::size_t i = 2; i + 1 < ahead.size(); ++i) EXPECT_GT(ahead[i].z, ahead[i - 1].z);  // along the line, in order
  EXPECT_NEAR(ahead[ahead.size() - 2].z, 70.0, 1e-9);
  const auto back = visit_path(from, line, 20.0, 5.5, glm::dvec3(1, 0, 5));
  for (std::size_t i = 2; i + 1 < back.size(); ++i) EXPECT_LT(back[i].z, back[i - 1].z);  // and back
  EXPECT_NEAR(back[back.size() - 2].z, 5.5, 1e-9);
  EXPECT_EQ(visit_path(from, {}, 0, 0, eye).size(), 2u);  // no line: straight there
}

TEST(SeenWall, MarksWhatTheReaderSawAndVisitsTheRest) {
  PhantomParams p = test::small_phantom_params();
  const Phantom ph(p);
  const AnyVolume volume = ph.generate();
  const auto& v = std::get<Volume<std::uint16_t>>(volume);
  RenderParams rp;
  rp.gravity = ph.gravity();
  const CleansingRenderer<std::uint16_t> renderer(v);
  const RenderParams resolved = renderer.resolve(rp);
  SeenWall seen(volume, resolved, ph.centreline_polyline());
  EXPECT_EQ(seen.seen_share(), 0.0);
  EXPECT_GT(seen.wall_area_mm2(), 1000.0);
  const RenderPlan plan = plan_from_histogram(v, rp.classifier, true);
  // a 512-pixel frame read every 4th pixel marks about what a 128-pixel frame marks
  const CameraPose& pose = ph.poses().front();
  Camera c;
  c.eye = pose.position, c.direction = pose.direction, c.up = pose.up;
  seen.mark(renderer.render(c, 512, 512, rp, plan, false), c);
  const double share = seen.seen_share();
  EXPECT_GT(share, 0.02);
  WallCoverage coarse(seen.coverage().mesh());
  coarse.mark(renderer.render(c, 128, 128, rp, plan, false), c, SeenRule{}, SeenByReader);
  EXPECT_NEAR(coarse.share(SeenByAny), share, 0.1 * share);
  // the next unseen patch: a camera in the lumen that, once its frame is marked, leaves less unseen
  const std::size_t before = seen.unseen_patches(0.0);
  WallPatch patch;
  auto free_lumen = [&](const glm::dvec3& from, const glm::dvec3& direction) {  // the renderer's first surface
    Camera probe;
    probe.eye = from + direction * 0.5, probe.direction = direction, probe.up = up_against_gravity(ph.gravity(), direction);
    const RenderBuffers one = renderer.render(probe, 1, 1, rp, plan, false);
    return std::isfinite(one.depth[0]) ? double(one.depth[0]) : 60.0;
  };
  const auto visit = seen.next_unseen(0.0, 1.0, Camera{}, ph.gravity(), free_lumen, 100.0, &patch);
  ASSERT_TRUE(visit.has_value());
  EXPECT_GE(patch.area_mm2, 100.0);
  const RenderBuffers b = renderer.render(*visit, 128, 128, rp, plan, false);
  EXPECT_NE(b.transition[64 * 128 + 64], std::uint8_t(Transition::EyeInTissue));
  seen.mark(b, *visit);
  EXPECT_GT(seen.seen_share(), share);
  EXPECT_GT(before, 0u);
  const WallCoverage::UnseenGrid grid = seen.unseen_grid(3.0);
  ASSERT_EQ(grid.unseen.size(), std::size_t(grid.dims.x) * std::size_t(grid.dims.y) * std::size_t(grid.dims.z));
  std::size_t tinted = 0, clear = 0;
  for (std::uint8_t u : grid.unseen) tinted += u == 255, clear += u == 0;
  EXPECT_GT(tinted, 0u);
  EXPECT_GT(clear, 0u);
}
