#include <endocast/io/metaimage.hpp>
#include <endocast/io/volume_file.hpp>

#include <gtest/gtest.h>

#include "io_test_util.hpp"

using namespace endocast;
using namespace endocast::test;

TEST(MetaImage, WritesTheFieldsItkExpects) {
  const auto dir = temp_dir();
  write_metaimage(dir / "c.mhd", sample_volume<std::int16_t>(), {true, Endian::Little});
  EXPECT_EQ(files_in(dir), (std::vector<std::string>{"c.mhd", "c.zraw"}));
  const std::string h = read_file(dir / "c.mhd");
  for (const char* line : {"ObjectType = Image\n", "NDims = 3\n", "CompressedData = True\n",
                           "ElementType = MET_SHORT\n", "DimSize = 7 5 3\n", "ElementDataFile = c.zraw\n",
                           "AnatomicalOrientation = RAI\n"})
    EXPECT_NE(h.find(line), std::string::npos) << line;
  EXPECT_EQ(h.substr(h.size() - 25), "ElementDataFile = c.zraw\n");
}

TEST(MetaImage, TransformMatrixListsAxisDirectionsInOrder) {
  const auto dir = temp_dir();
  write_file(dir / "t.mha",
             std::string("ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
                         "TransformMatrix = 0 1 0 -1 0 0 0 0 1\nOffset = 1 2 3\nElementSpacing = 0.5 0.6 0.7\n"
                         "DimSize = 2 1 1\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n") +
                 std::string("\x05\x06", 2));
  const auto any = read_metaimage(dir / "t.mha");
  const Geometry& g = geometry(any);
  EXPECT_EQ(g.direction[0], glm::dvec3(0, 1, 0));  // index axis x runs along world +y
  EXPECT_EQ(g.direction[1], glm::dvec3(-1, 0, 0));
  EXPECT_EQ(g.index_to_world({1, 0, 0}), glm::dvec3(1, 2.5, 3));
  EXPECT_EQ(std::get<Volume<std::uint8_t>>(any).data()[1], 6);
}

// ITK's MetaImage world is LPS; the orientation code names the side each axis comes from.
TEST(MetaImage, AnatomicalOrientationAloneGivesTheDirection) {
  const auto dir = temp_dir();
  write_file(dir / "o.mha", std::string("ObjectType = Image\nNDims = 3\nBinaryData = True\n"
                                        "AnatomicalOrientation = LPS\nDimSize = 1 1 1\nElementType = MET_UCHAR\n"
                                        "ElementDataFile = LOCAL\n") + std::string("\x05", 1));
  const Geometry g = geometry(read_metaimage(dir / "o.mha"));
  EXPECT_TRUE(g.has_patient_frame());
  EXPECT_EQ(g.direction[0], glm::dvec3(-1, 0, 0));  // from the left: towards the right, -x
  EXPECT_EQ(g.direction[1], glm::dvec3(0, -1, 0));
  EXPECT_EQ(g.direction[2], glm::dvec3(0, 0, -1));
  write_metaimage(dir / "w.mha", std::get<Volume<std::uint8_t>>(read_metaimage(dir / "o.mha")));
  EXPECT_NE(read_file(dir / "w.mha").find("AnatomicalOrientation = LPS\n"), std::string::npos);
  write_file(dir / "b.mha", std::string("ObjectType = Image\nNDims = 3\nBinaryData = True\n"
                                        "AnatomicalOrientation = RRS\nDimSize = 1 1 1\nElementType = MET_UCHAR\n"
                                        "ElementDataFile = LOCAL\n") + std::string("\x05", 1));
  expect_read_error(dir / "b.mha", "names one anatomical axis twice");
  write_file(dir / "n.mha", std::string("ObjectType = Image\nNDims = 3\nBinaryData = True\n"
                                        "DimSize = 1 1 1\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n") +
                                std::string("\x05", 1));
  EXPECT_FALSE(geometry(read_metaimage(dir / "n.mha")).has_patient_frame());
}

TEST(MetaImage, ReadsListPatternHeaderSizeAndBigEndian) {
  const auto dir = temp_dir();
  // two slices of 1 x 2 MET_USHORT, big endian, each file with a 4-byte header
  write_file(dir / "s1.raw", std::string("HEAD\x01\x02\x03\x04", 8));
  write_file(dir / "s2.raw", std::string("HEAD\x05\x06\x07\x08", 8));
  const std::string common =
      "NDims = 3\nDimSize = 1 2 2\nElementType = MET_USHORT\nElementByteOrderMSB = True\nHeaderSize = 4\n";
  write_file(dir / "list.mhd", common + "ElementDataFile = LIST 2D\ns1.raw\ns2.raw\n");
  write_file(dir / "pattern.mhd", common + "ElementDataFile = s%d.raw 1 2 1\n");
  write_file(dir / "end.mhd", "NDims = 3\nDimSize = 1 2 2\nElementType = MET_USHORT\n"
                              "ElementByteOrderMSB = True\nHeaderSize = -1\nElementDataFile = LIST\ns1.raw\ns2.raw\n");
  for (const char* name : {"list.mhd", "pattern.mhd", "end.mhd"}) {
    SCOPED_TRACE(name);
    const auto any = read_metaimage(dir / name);
    const auto& v = std::get<Volume<std::uint16_t>>(any);
    EXPECT_EQ(v.data()[0], 0x0102);
    EXPECT_EQ(v.data()[1], 0x0304);
    EXPECT_EQ(v.data()[2], 0x0506);
    EXPECT_EQ(v.data()[3], 0x0708);
  }
}
