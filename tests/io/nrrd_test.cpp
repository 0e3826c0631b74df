#include <endocast/io/nrrd.hpp>
#include <endocast/io/volume_file.hpp>

#include <gtest/gtest.h>

#include "io_test_util.hpp"

using namespace endocast;
using namespace endocast::test;

template <class T>
class NrrdRoundTrip : public ::testing::Test {};
using VoxelTypes = ::testing::Types<std::uint8_t, std::int16_t, std::uint16_t, float>;
TYPED_TEST_SUITE(NrrdRoundTrip, VoxelTypes, endocast::test::VoxelTypeNames);

TYPED_TEST(NrrdRoundTrip, EveryEncodingEndiannessAndLayoutReadsBackBitExactly) {
  const auto dir = temp_dir();
  const Volume<TypeParam> v = sample_volume<TypeParam>();
  int n = 0;
  for (const char* ext : {".nrrd", ".nhdr"})
    for (Encoding enc : {Encoding::Raw, Encoding::Gzip})
      for (Endian endian : {Endian::Little, Endian::Big}) {
        const auto path = dir / ("v" + std::to_string(n++) + ext);
        write_nrrd(path, v, {enc, endian});
        SCOPED_TRACE(path.string());
        expect_same_volume(v, read_nrrd(path));
        expect_same_volume(v, read_volume(path));
      }
  // detached files leave exactly header + data, attached ones one file; no temporaries
  EXPECT_EQ(files_in(dir).size(), 4u + 4u * 2u);
}

TEST(Nrrd, DetachedHeaderNamesItsDataFileBesideIt) {
  const auto dir = temp_dir();
  write_nrrd(dir / "colon.nhdr", sample_volume<std::uint16_t>(), {Encoding::Gzip, Endian::Little});
  EXPECT_EQ(files_in(dir), (std::vector<std::string>{"colon.nhdr", "colon.raw.gz"}));
  const std::string header = read_file(dir / "colon.nhdr");
  EXPECT_NE(header.find("data file: colon.raw.gz\n"), std::string::npos);
  EXPECT_NE(header.find("encoding: gzip\n"), std::string::npos);
  EXPECT_NE(header.find("space: left-posterior-superior\n"), std::string::npos);
}

TEST(Nrrd, ReadsMultiFilePatternWithSkipsAndStep) {
  const auto dir = temp_dir();
  // 2 x 2 x 3 int16 big endian, one slice per file, each with a text line and 3 junk bytes
  std::int16_t expected[12];
  for (int i = 0; i < 12; ++i) expected[i] = static_cast<std::int16_t>(i * 1000 - 4000);
  for (int z = 0; z < 3; ++z) {
    std::string bytes = "junk line\nabc";
    for (int i = 0; i < 4; ++i) {
      const auto u = static_cast<std::uint16_t>(expected[z * 4 + i]);
      bytes += static_cast<char>(u >> 8);
      bytes += static_cast<char>(u & 0xFF);
    }
    char name[32];
    std::snprintf(name, sizeof name, "slice%03d.raw", 10 + 2 * z);
    write_file(dir / name, bytes);
  }
  write_file(dir / "v.nhdr",
             "NRRD0004\n# comment\ntype: short\ndimension: 3\nsizes: 2 2 3\nspacings: 0.5 0.5 2\n"
             "endian: big\nencoding: raw\nline skip: 1\nbyte skip: 3\n"
             "data file: slice%03d.raw 10 14 2 2\n");
  const auto any = read_nrrd(dir / "v.nhdr");
  const auto& v = std::get<Volume<std::int16_t>>(any);
  EXPECT_EQ(v.size(), glm::u64vec3(2, 2, 3));
  EXPECT_EQ(v.geometry().spacing, glm::dvec3(0.5, 0.5, 2));
  for (int i = 0; i < 12; ++i) EXPECT_EQ(v.data()[i], expected[i]) << i;
}

TEST(Nrrd, ReadsDataFileListAndByteSkipMinusOne) {
  const auto dir = temp_dir();
  write_file(dir / "a.bin", std::string("PREFIX") + std::string("\x01\x02", 2));
  write_file(dir / "b.bin", std::string("\x03\x04", 2));
  write_file(dir / "v.nhdr",
             "NRRD0005\ntype: uchar\ndimension: 3\nsizes: 2 1 2\nencoding: raw\nbyte skip: -1\n"
             "data file: LIST\na.bin\nb.bin\n");
  const auto any = read_nrrd(dir / "v.nhdr");
  const auto& v = std::get<Volume<std::uint8_t>>(any);
  EXPECT_EQ(v.data()[0], 1);
  EXPECT_EQ(v.data()[1], 2);
  EXPECT_EQ(v.data()[2], 3);
  EXPECT_EQ(v.data()[3], 4);
}

TEST(Nrrd, ReadsAttachedAsciiWithSpaceDirectionsAndOrigin) {
  const auto dir = temp_dir();
  write_file(dir / "v.nrrd",
             "NRRD0004\ntype: float\ndimension: 3\nspace: right-anterior-superior\nsizes: 2 1 1\n"
             "space directions: (0,0.5,0) (-2,0,0) (0,0,3)\nspace origin: (1, 2, 3)\n"
             "kinds: domain domain domain\nencoding: ascii\nmy key:=my value\n\n1.5 -2.25\n");
  const NrrdHeader h = read_nrrd_header(dir / "v.nrrd");
  EXPECT_EQ(h.key_values.at("my key"), "my value");
  EXPECT_EQ(h.geometry.space, "right-anterior-superior");
  const auto any = read_nrrd(dir / "v.nrrd");
  const auto& v = std::get<Volume<float>>(any);
  EXPECT_EQ(v.data()[0], 1.5f);
  EXPECT_EQ(v.data()[1], -2.25f);
  const Geometry& g = v.geometry();
  EXPECT_EQ(g.spacing, glm::dvec3(0.5, 2, 3));
  EXPECT_EQ(g.direction[0], glm::dvec3(0, 1, 0));
  EXPECT_EQ(g.direction[1], glm::dvec3(-1, 0, 0));
  EXPECT_EQ(g.origin, glm::dvec3(1, 2, 3));
  EXPECT_EQ(g.index_to_world({1, 1, 0}), glm::dvec3(-1, 2.5, 3));
}

TEST(Nrrd, AttachedLineSkipAndCrLfHeader) {
  const auto dir = temp_dir();
  write_file(dir / "v.nrrd",
             std::string("NRRD0004\r\ntype: uint8\r\ndimension: 3\r\nsizes: 1 1 2\r\nencoding: raw\r\n"
                         "line skip: 1\r\n\r\nskipped\n") + std::string("\x07\x09", 2));
  const auto any = read_nrrd(dir / "v.nrrd");
  const auto& v = std::get<Volume<std::uint8_t>>(any);
  EXPECT_EQ(v.data()[0], 7);
  EXPECT_EQ(v.data()[1], 9);
}
