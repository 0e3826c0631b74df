#include <endocast/io/raw.hpp>

#include <gtest/gtest.h>

#include "io_test_util.hpp"

using namespace endocast;
using namespace endocast::test;

TEST(Raw, RoundTripsEveryTypeInBothByteOrders) {
  const auto dir = temp_dir();
  auto check = [&](auto v) {
    using T = typename decltype(v)::value_type;
    for (Endian e : {Endian::Little, Endian::Big}) {
      const auto path = dir / "v.raw";
      write_raw(path, v, e);
      RawLayout layout{v.geometry(), voxel_type_of<T>(), e, 0, v.rescale()};
      expect_same_volume(v, read_raw(path, layout));
    }
  };
  check(sample_volume<std::uint8_t>());
  check(sample_volume<std::int16_t>());
  check(sample_volume<std::uint16_t>());
  check(sample_volume<float>());
}

TEST(Raw, HeaderBytesAreSkipped) {
  const auto dir = temp_dir();
  write_file(dir / "v.raw", std::string("XYZ\x01\x00\x02\x00", 7));
  RawLayout layout;
  layout.geometry.size = {2, 1, 1};
  layout.type = VoxelType::Int16;
  layout.header_bytes = 3;
  const auto any = read_raw(dir / "v.raw", layout);
  EXPECT_EQ(std::get<Volume<std::int16_t>>(any).data()[1], 2);
}

TEST(Raw, LengthThatDisagreesWithTheLayoutIsAnError) {
  const auto dir = temp_dir();
  write_file(dir / "v.raw", std::string(10, '\0'));
  RawLayout layout;
  layout.geometry.size = {2, 2, 2};
  layout.type = VoxelType::UInt8;
  try {
    (void)read_raw(dir / "v.raw", layout);
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(e.reason().find("has 10 bytes"), std::string::npos) << e.what();
  }
}
