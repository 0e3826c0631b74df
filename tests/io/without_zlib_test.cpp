// Built against endocast::endocast alone (no zlib): compressed data is refused with an error
// that says how to enable it, and everything else still works.

#include <endocast/io/png.hpp>
#include <endocast/io/volume_file.hpp>

#include <gtest/gtest.h>

#include "../test_util.hpp"

using namespace endocast;
using namespace endocast::test;

static_assert(ENDOCAST_WITH_ZLIB == 0, "this test must be built without zlib");

TEST(WithoutZlib, GzipNrrdNamesTheMissingTarget) {
  try {
    (void)read_volume(data_dir() / "threejs-stent" / "stent.nrrd");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(e.reason().find("endocast::zlib"), std::string::npos) << e.what();
  }
}

TEST(WithoutZlib, RawFilesAndStoredPngsStillWork) {
  const auto dir = temp_dir();
  const auto any = read_volume(data_dir() / "vtk-headsq" / "quarter.nhdr");
  EXPECT_EQ(geometry(any).size, glm::u64vec3(64, 64, 93));
  write_volume(dir / "h.mha", any);
  EXPECT_EQ(geometry(read_volume(dir / "h.mha")).size, glm::u64vec3(64, 64, 93));
  EXPECT_THROW(write_volume(dir / "c.mha", any, {true, Endian::Little}), Error);
  const std::uint8_t px[4] = {1, 2, 3, 4};
  write_png(dir / "p.png", 2, 2, 1, px);
  EXPECT_TRUE(std::filesystem::exists(dir / "p.png"));
  EXPECT_FALSE(std::filesystem::exists(dir / "c.mha"));
}
