// The viewer in a window (run under Xvfb): it starts, renders the phantom, writes a screenshot
// and exits 0; the screenshot is not blank; and switching an effect changes the picture where
// the effect applies (masks from the G-buffers, or the plane's coverage) and nowhere else.
// Effects: ambient occlusion, fluid translucency, mask colouring, polyp enhancement, MPR plane
// (of the original and of the cleansed volume).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <string>
#include <vector>

#define STB_IMAGE_IMPLEMENTATION
#include <stb_image.h>

namespace {

const std::filesystem::path out = std::filesystem::path(ENDOCAST_TEST_TMP) / "viewer_effects";

struct Picture {
  int width = 0, height = 0, channels = 0;
  std::vector<unsigned char> pixels;
};

Picture read_png(const std::filesystem::path& file) {
  Picture p;
  unsigned char* data = stbi_load(file.string().c_str(), &p.width, &p.height, &p.channels, 0);
  if (!data) return p;
  p.pixels.assign(data, data + std::size_t(p.width) * std::size_t(p.height) * std::size_t(p.channels));
  stbi_image_free(data);
  return p;
}

// runs the viewer on the small phantom with extra settings, into out/NAME.png (+ masks)
Picture run(const std::string& name, const std::string& settings) {
  std::filesystem::create_directories(out);
  const std::string cmd = std::string(ENDOCAST_VIEWER) + " --no-settings --size 256x256 --phantom-size 128 --spacing 1.4 " +
                          "--pose 0 --frames 2 --screenshot " + (out / (name + ".png")).string() + " --buffers " +
                          (out / name).string() + " " + settings + " > " + (out / (name + ".log")).string() + " 2>&1";
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  return read_png(out / (name + ".png"));
}

struct Difference {
  int changed = 0, outside = 0;
};

// pixels that differ by more than 2 levels in any channel, and how many of them lie outside
// the region where `mask` is set
Difference compare(const Picture& a, const Picture& b, const Picture& mask) {
  Difference d;
  EXPECT_EQ(a.pixels.size(), b.pixels.size());
  EXPECT_EQ(std::size_t(mask.width * mask.height), std::size_t(a.width * a.height));
  for (std::size_t i = 0; i < std::size_t(a.width * a.height) && i < std::size_t(mask.width * mask.height); ++i) {
    bool differs = false;
    for (std::size_t c = 0; c < 3; ++c) differs = differs || std::abs(int(a.pixels[3 * i + c]) - int(b.pixels[3 * i + c])) > 2;
    d.changed += differs;
    d.outside += differs && mask.pixels[i * std::size_t(mask.channels)] == 0;
  }
  return d;
}

class ViewerEffects : public ::testing::Test {
protected:
  static void SetUpTestSuite() {
    // made once for both suites (ViewerEffects, ViewerEffect) and kept to the end
    if (std::getenv("DISPLAY") && !base) base = new Picture(run("base", ""));
  }
  void SetUp() override {
    if (!std::getenv("DISPLAY")) GTEST_SKIP() << "no display: run under xvfb-run";
  }
  static Picture* base;
};
Picture* ViewerEffects::base = nullptr;

}  // namespace

TEST_F(ViewerEffects, ScreenshotIsNotBlank) {
  ASSERT_EQ(base->width, 256);
  ASSERT_EQ(base->height, 256);
  std::set<int> colours;
  int lit = 0;
  for (std::size_t i = 0; i < base->pixels.size() / 3; ++i) {
    const int r = base->pixels[3 * i], g = base->pixels[3 * i + 1], b = base->pixels[3 * i + 2];
    colours.insert((r << 16) | (g << 8) | b);
    lit += r + g + b > 30;
  }
  EXPECT_GT(lit, 256 * 256 / 2);  // the fisheye circle is 78 % of the picture
  EXPECT_GT(colours.size(), 2000u);
}

// One effect turned off (or the MPR plane on): pixels change, more than `at_least` of them, and
// only inside `mask`, a G-buffer mask that a run wrote (the base frame's, or the plane's own).
struct Effect {
  const char* name;
  const char* settings;
  const char* mask;
  int at_least;
};

class ViewerEffect : public ViewerEffects, public ::testing::WithParamInterface<Effect> {};

TEST_P(ViewerEffect, ChangesItsRegionOnly) {
  const Effect& e = GetParam();
  const Picture with = run(e.name, e.settings);
  const Difference d = compare(*base, with, read_png(out / e.mask));
  EXPECT_GT(d.changed, e.at_least);
  EXPECT_EQ(d.outside, 0);
}

INSTANTIATE_TEST_SUITE_P(
    Viewer, ViewerEffect,
    ::testing::Values(Effect{"no_ao", "--set ambient_occlusion=0", "base/surface.png", 500},
                      Effect{"no_fluid", "--set fluid_translucency=0", "base/fluid.png", 500},
                      Effect{"no_mask", "--set mask_colouring=0", "base/reconstructed.png", 500},
                      Effect{"no_polyps", "--set polyp_enhancement=0", "base/polyp.png", 200},
                      Effect{"mpr", "--set mpr_plane=1", "mpr/mpr.png", 500}),
    [](const ::testing::TestParamInfo<Effect>& info) { return std::string(info.param.name); });

TEST_F(ViewerEffects, CleansedMprPlaneShowsTheCleansedVolumeOnThePlaneOnly) {
  const std::string plane = "--set mpr_plane=1 --set mpr_pitch_degrees=-60 --set mpr_cut_mm=30";
  const Picture original = run("mpr_low", plane);
  const Picture cleansed = run("mpr_cleansed", plane + " --set mpr_cleansed=1");
  const Difference d = compare(original, cleansed, read_png(out / "mpr_low" / "mpr.png"));
  EXPECT_GT(d.changed, 200);  // the fluid on the plane turned to air
  EXPECT_EQ(d.outside, 0);
  std::ifstream log(out / "mpr_cleansed.log");
  const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("MPR plane: the cleansed volume ("), std::string::npos) << text;
}

TEST_F(ViewerEffects, FlightMovesTheCamera) {
  const Difference d = compare(*base, run("fly", "--fly --frames 20"), read_png(out / "base" / "surface.png"));
  EXPECT_GT(d.changed, 5000);
}
