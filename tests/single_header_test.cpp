// The generated single header alone (no include/ on the path) gives the same library.
#include <endocast/endocast.hpp>

#include <gtest/gtest.h>

#include "test_util.hpp"

TEST(SingleHeader, ReadsWritesAndMakesThePhantom) {
  const auto dir = endocast::test::temp_dir();
  const auto any = endocast::read_volume(endocast::test::data_dir() / "threejs-stent" / "stent.nrrd");
  endocast::write_volume(dir / "s.mha", any, {true, endocast::Endian::Little});
  EXPECT_EQ(endocast::geometry(endocast::read_volume(dir / "s.mha")).size, glm::u64vec3(128, 128, 256));
  const endocast::Phantom phantom(endocast::PhantomParams{});
  EXPECT_EQ(phantom.polyps().size(), 8u);
}
