#include <endocast/io/nrrd.hpp>
#include <endocast/io/volume_file.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#if ENDOCAST_WITH_BZIP2
#include <bzlib.h>
#endif

#include "io_test_util.hpp"

using namespace endocast;
using namespace endocast::test;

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
  EXPECT_EQ(h.geometry.space, "left-posterior-superior");  // RAS converted into the world frame
  const auto any = read_nrrd(dir / "v.nrrd");
  const auto& v = std::get<Volume<float>>(any);
  EXPECT_EQ(v.data()[0], 1.5f);
  EXPECT_EQ(v.data()[1], -2.25f);
  const Geometry& g = v.geometry();
  EXPECT_EQ(g.spacing, glm::dvec3(0.5, 2, 3));
  // RAS (0, 0.5, 0) is LPS (0, -0.5, 0): x and y negate, z stays
  EXPECT_EQ(g.direction[0], glm::dvec3(0, -1, 0));
  EXPECT_EQ(g.direction[1], glm::dvec3(1, 0, 0));
  EXPECT_EQ(g.origin, glm::dvec3(-1, -2, 3));
  EXPECT_EQ(g.index_to_world({1, 1, 0}), glm::dvec3(1, -2.5, 3));
}

// Every NRRD space lands in LPS: a voxel's patient position is the same whichever frame the
// file was written in, and the writer states LPS.
TEST(Nrrd, SpacesAreConvertedIntoLps) {
  const auto dir = temp_dir();
  struct Case {
    const char* space;
    glm::dvec3 flip;
    bool patient;
  };
  for (const Case& c : {Case{"right-anterior-superior", {-1, -1, 1}, true}, Case{"RAS", {-1, -1, 1}, true},
                        Case{"left-anterior-superior", {1, -1, 1}, true}, Case{"LPS", {1, 1, 1}, true},
                        Case{"left-posterior-superior", {1, 1, 1}, true}, Case{"scanner-xyz", {1, 1, 1}, true},
                        Case{"3D-right-handed", {1, 1, 1}, false}}) {
    write_file(dir / "s.nrrd", std::string("NRRD0004\ntype: uint8\ndimension: 3\nspace: ") + c.space +
                                   "\nsizes: 1 1 2\nspace directions: (0.6,0.8,0) (0,0,1) (0.8,-0.6,0)\n"
                                   "space origin: (10,20,30)\nencoding: raw\n\n\x01\x02");
    const Geometry g = geometry(read_nrrd(dir / "s.nrrd"));
    const glm::dvec3 stated = glm::dvec3(10, 20, 30) + glm::dvec3(0.8, -0.6, 0);  // voxel (0,0,1) in the file's frame
    EXPECT_LT(glm::length(g.index_to_world({0, 0, 1}) - stated * c.flip), 1e-12) << c.space;
    EXPECT_EQ(g.has_patient_frame(), c.patient) << c.space;
    EXPECT_NEAR(glm::determinant(g.direction), c.flip.x * c.flip.y * c.flip.z * 1.0 * glm::determinant(glm::dmat3(
                                                   glm::dvec3(0.6, 0.8, 0), glm::dvec3(0, 0, 1), glm::dvec3(0.8, -0.6, 0))), 1e-12);
    write_nrrd(dir / "o.nrrd", std::get<Volume<std::uint8_t>>(read_nrrd(dir / "s.nrrd")));
    const std::string h = read_file(dir / "o.nrrd");
    EXPECT_NE(h.find(c.patient ? "space: left-posterior-superior\n" : "space: 3D-right-handed\n"), std::string::npos) << c.space;
    EXPECT_LT(glm::length(geometry(read_nrrd(dir / "o.nrrd")).index_to_world({0, 0, 1}) - stated * c.flip), 1e-12);
  }
  // a geometry in memory that claims another anatomical frame is refused by the writer
  Volume<std::uint8_t> v(Geometry{{1, 1, 1}, {1, 1, 1}, {0, 0, 0}, glm::dmat3(1.0), "right-anterior-superior", {}}, 0);
  EXPECT_THROW(write_nrrd(dir / "r.nrrd", v), Error);
}

TEST(Nrrd, PatientPositionTravelsAsAKeyValue) {
  const auto dir = temp_dir();
  write_file(dir / "p.nrrd", "NRRD0004\ntype: uint8\ndimension: 3\nspace: LPS\nsizes: 1 1 1\nencoding: raw\n"
                             "PatientPosition:=HFP\n\n\x01");
  const auto any = read_nrrd(dir / "p.nrrd");
  ASSERT_TRUE(geometry(any).patient_position.has_value());
  EXPECT_EQ(*geometry(any).patient_position, PatientPosition::Prone);
  write_volume(dir / "q.nrrd", any);
  EXPECT_NE(read_file(dir / "q.nrrd").find("PatientPosition:=prone\n"), std::string::npos);
  write_file(dir / "b.nrrd", "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 1 1 1\nencoding: raw\n"
                             "PatientPosition:=upside-down\n\n\x01");
  expect_read_error(dir / "b.nrrd", "unknown patient position 'upside-down'");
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

namespace {
template <class S>
std::string element_bytes(const std::vector<S>& values, bool big) {
  std::string out;
  for (S v : values) {
    char b[sizeof(S)];
    std::memcpy(b, &v, sizeof(S));
    if (big) std::reverse(b, b + sizeof(S));
    out.append(b, sizeof(S));
  }
  return out;
}
}  // namespace

// int8, int32, uint32 and double are converted on read: int8 to int16 exactly, the others to
// float (exact for the integers CT holds, rounded to nearest for double).
TEST(Nrrd, ConvertedTypesReadInBothByteOrders) {
  const auto dir = temp_dir();
  const std::vector<std::int8_t> i8{-128, -1, 0, 127};
  const std::vector<std::int32_t> i32{-2000000, -1024, 0, 3071};
  const std::vector<std::uint32_t> u32{0, 1024, 4095, 16777216};
  const std::vector<double> f64{-1000.25, 0.1, 1e-30, std::numeric_limits<double>::quiet_NaN()};
  for (bool big : {false, true}) {
    const std::string head = std::string("NRRD0004\ndimension: 3\nsizes: 4 1 1\nencoding: raw\nendian: ") +
                             (big ? "big" : "little") + "\n";
    write_file(dir / "i8.nrrd", head + "type: int8\n\n" + element_bytes(i8, big));
    write_file(dir / "i32.nrrd", head + "type: int\n\n" + element_bytes(i32, big));
    write_file(dir / "u32.nrrd", head + "type: unsigned int\n\n" + element_bytes(u32, big));
    write_file(dir / "f64.nrrd", head + "type: double\n\n" + element_bytes(f64, big));
    EXPECT_EQ(read_nrrd_header(dir / "i32.nrrd").stored, StoredType::Int32);
    const auto a = std::get<Volume<std::int16_t>>(read_nrrd(dir / "i8.nrrd"));
    const auto b = std::get<Volume<float>>(read_nrrd(dir / "i32.nrrd"));
    const auto c = std::get<Volume<float>>(read_nrrd(dir / "u32.nrrd"));
    const auto d = std::get<Volume<float>>(read_nrrd(dir / "f64.nrrd"));
    for (std::size_t i = 0; i < 4; ++i) {
      EXPECT_EQ(a.data()[i], i8[i]);
      EXPECT_EQ(b.data()[i], float(i32[i]));
      EXPECT_EQ(c.data()[i], float(u32[i]));
      if (i < 3) {
        EXPECT_EQ(d.data()[i], float(f64[i]));
      }
    }
    EXPECT_TRUE(std::isnan(d.data()[3]));
  }
  write_file(dir / "big.nrrd", "NRRD0004\ndimension: 3\nsizes: 1 1 1\nencoding: ascii\ntype: double\n\n1e300\n");
  expect_read_error(dir / "big.nrrd", "voxel 0 holds the value 1e+300, beyond the range of float");
  // MetaImage's names for the same types
  write_file(dir / "m.mha", "ObjectType = Image\nNDims = 3\nDimSize = 4 1 1\nElementType = MET_INT\n"
                            "ElementDataFile = LOCAL\n" + element_bytes(i32, false));
  EXPECT_EQ(std::get<Volume<float>>(read_volume(dir / "m.mha")).data()[0], -2000000.0f);
  write_file(dir / "c.mha", "ObjectType = Image\nNDims = 3\nDimSize = 4 1 1\nElementType = MET_CHAR\n"
                            "ElementDataFile = LOCAL\n" + element_bytes(i8, false));
  EXPECT_EQ(std::get<Volume<std::int16_t>>(read_volume(dir / "c.mha")).data()[0], -128);
}

#if ENDOCAST_WITH_BZIP2
// NRRD's bzip2 encoding: one stream, concatenated streams, and the faults.
TEST(Nrrd, Bzip2EncodingReadsAndItsFaultsAreNamed) {
  const auto dir = temp_dir();
  std::vector<std::uint16_t> v(3000);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<std::uint16_t>(i * 7 % 4096);
  auto compress = [](const std::string& raw) {
    std::vector<char> out(raw.size() + raw.size() / 100 + 600);
    auto n = static_cast<unsigned int>(out.size());
    EXPECT_EQ(BZ2_bzBuffToBuffCompress(out.data(), &n, const_cast<char*>(raw.data()), static_cast<unsigned int>(raw.size()), 9, 0, 0), BZ_OK);
    return std::string(out.data(), n);
  };
  const std::string raw = element_bytes(v, true);
  const std::string head = "NRRD0004\ntype: ushort\ndimension: 3\nsizes: 30 10 10\nendian: big\nencoding: bzip2\n\n";
  write_file(dir / "a.nrrd", head + compress(raw));
  const auto a = std::get<Volume<std::uint16_t>>(read_nrrd(dir / "a.nrrd"));
  EXPECT_TRUE(std::equal(v.begin(), v.end(), a.data()));
  write_file(dir / "two.nrrd", head + compress(raw.substr(0, 2000)) + compress(raw.substr(2000)));
  const auto two = std::get<Volume<std::uint16_t>>(read_nrrd(dir / "two.nrrd"));
  EXPECT_TRUE(std::equal(v.begin(), v.end(), two.data()));
  const std::string packed = compress(raw);
  write_file(dir / "short.nrrd", head + packed.substr(0, packed.size() / 2));
  expect_read_error(dir / "short.nrrd", "bzip2 data");
  write_file(dir / "long.nrrd", head + compress(raw + "xx"));
  expect_read_error(dir / "long.nrrd", "holds more than the 6000 bytes");
  write_file(dir / "junk.nrrd", head + "BZh9 not bzip2 at all");
  expect_read_error(dir / "junk.nrrd", "bzip2 data is corrupt");
}
#endif

TEST(ReadVolumeAs, ConvertsWhateverTheFileHolds) {
  const auto dir = temp_dir();
  write_file(dir / "i.nrrd", "NRRD0004\ntype: int16\ndimension: 3\nsizes: 2 1 1\nencoding: ascii\n\n-1000 40\n");
  const Volume<float> f = read_volume_as<float>(dir / "i.nrrd");
  EXPECT_EQ(f.data()[0], -1000.0f);
  EXPECT_EQ(f.data()[1], 40.0f);
  try {
    (void)read_volume_as<std::uint8_t>(dir / "i.nrrd");
    ADD_FAILURE() << "-1000 fits no uint8";
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), (dir / "i.nrrd").string());
  }
}
