// Every kind of bad input gets one Error that names the file and the reason, and nothing is
// written where a write fails.

#include <endocast/io/detail/file_io.hpp>
#include <endocast/io/nrrd.hpp>
#include <endocast/io/volume_file.hpp>

#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <sys/stat.h>

#include "io_test_util.hpp"

using namespace endocast;
using namespace endocast::test;

namespace {


template <class F>
void expect_write_error(F&& write, const std::string& needle) {
  try {
    write();
    ADD_FAILURE() << "no error (expected '" << needle << "')";
  } catch (const Error& e) {
    EXPECT_NE(e.reason().find(needle), std::string::npos) << "got: " << e.what();
  }
}

const std::string nrrd_head = "NRRD0004\ntype: uint16\ndimension: 3\nendian: little\nencoding: raw\n";

}  // namespace

TEST(BadInput, TruncatedRawData) {
  const auto dir = temp_dir();
  write_file(dir / "t.nrrd", nrrd_head + "sizes: 4 4 4\n\n" + std::string(100, 'x'));
  expect_read_error(dir / "t.nrrd", "truncated");
}

TEST(BadInput, TruncatedGzipData) {
  const auto dir = temp_dir();
  write_nrrd(dir / "ok.nrrd", sample_volume<std::uint16_t>(), {Encoding::Gzip, Endian::Little});
  std::string bytes = read_file(dir / "ok.nrrd");
  write_file(dir / "t.nrrd", bytes.substr(0, bytes.size() - 40));
  expect_read_error(dir / "t.nrrd", "truncated");
}

TEST(BadInput, CorruptGzipData) {
  const auto dir = temp_dir();
  write_file(dir / "t.nrrd", "NRRD0004\ntype: uint8\ndimension: 3\nencoding: gzip\nsizes: 4 4 4\n\n" +
                                 std::string("\x1f\x8b\x08\x00garbagegarbage", 18));
  expect_read_error(dir / "t.nrrd", "corrupt");
}

TEST(BadInput, DetachedDataSmallerThanTheSizes) {
  const auto dir = temp_dir();
  write_file(dir / "d.raw", std::string(64, '\0'));
  write_file(dir / "h.nhdr", nrrd_head + "sizes: 8 8 8\ndata file: d.raw\n");
  expect_read_error(dir / "h.nhdr", "truncated");
}

TEST(BadInput, ZeroNegativeAndAbsurdSizes) {
  const auto dir = temp_dir();
  write_file(dir / "zero.nrrd", nrrd_head + "sizes: 4 0 4\n\n");
  expect_read_error(dir / "zero.nrrd", "not positive");
  write_file(dir / "neg.nrrd", nrrd_head + "sizes: 4 -3 4\n\n");
  expect_read_error(dir / "neg.nrrd", "not positive");
  write_file(dir / "absurd.nrrd", nrrd_head + "sizes: 1000000 1000000 1000000\n\n");
  expect_read_error(dir / "absurd.nrrd", "absurd");
  write_file(dir / "huge.nrrd", nrrd_head + "sizes: 99999999999999999999 1 1\n\n");
  expect_read_error(dir / "huge.nrrd", "out of range");
  write_file(dir / "words.nrrd", nrrd_head + "sizes: 4 four 4\n\n");
  expect_read_error(dir / "words.nrrd", "not an integer");
  write_file(dir / "mha.mha", "NDims = 3\nDimSize = 2 0 2\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n");
  expect_read_error(dir / "mha.mha", "not positive");
}

TEST(BadInput, CompressedDataCannotJustifyAHugeAllocation) {
  const auto dir = temp_dir();
  // 1 GiB of floats promised by 20 bytes of gzip: refused before allocating
  write_file(dir / "bomb.nrrd", "NRRD0004\ntype: float\ndimension: 3\nendian: little\nencoding: gzip\n"
                                "sizes: 1024 1024 256\n\n" + std::string(20, 'z'));
  expect_read_error(dir / "bomb.nrrd", "cannot hold");
  write_file(dir / "ascii.nrrd", "NRRD0004\ntype: float\ndimension: 3\nencoding: ascii\n"
                                 "sizes: 1024 1024 256\n\n1 2 3");
  expect_read_error(dir / "ascii.nrrd", "cannot hold");
}

TEST(BadInput, UnknownAndUnsupportedTypesAndEncodings) {
  const auto dir = temp_dir();
  const std::string base = "NRRD0004\ndimension: 3\nsizes: 1 1 1\nendian: little\n";
  write_file(dir / "t1.nrrd", base + "type: quaternion\nencoding: raw\n\n");
  expect_read_error(dir / "t1.nrrd", "unknown voxel type");
  write_file(dir / "t2.nrrd", base + "type: int64\nencoding: raw\n\n");
  expect_read_error(dir / "t2.nrrd", "not supported");
  write_file(dir / "e1.nrrd", base + "type: uint8\nencoding: lz4\n\n");
  expect_read_error(dir / "e1.nrrd", "unknown encoding");
  write_file(dir / "e2.nrrd", base + "type: uint8\nencoding: hex\n\n");
  expect_read_error(dir / "e2.nrrd", "not supported");
  write_file(dir / "e3.nrrd", base + "type: uint8\nencoding: bzip2\n\nBZh9");
  expect_read_error(dir / "e3.nrrd", "bzip2 data");
  write_file(dir / "m1.mha", "NDims = 3\nDimSize = 1 1 1\nElementType = MET_LONG_LONG\nElementDataFile = LOCAL\n");
  expect_read_error(dir / "m1.mha", "not supported");
  write_file(dir / "m2.mha", "NDims = 3\nDimSize = 1 1 1\nElementType = MET_BANANA\nElementDataFile = LOCAL\n");
  expect_read_error(dir / "m2.mha", "unknown ElementType");
}

TEST(BadInput, MissingDetachedFiles) {
  const auto dir = temp_dir();
  write_file(dir / "h.nhdr", nrrd_head + "sizes: 2 2 2\ndata file: nowhere.raw\n");
  expect_read_error(dir / "h.nhdr", "does not exist");
  write_file(dir / "p.nhdr", nrrd_head + "sizes: 2 2 2\ndata file: s.%d 1 2 1\n");
  expect_read_error(dir / "p.nhdr", "does not exist");
  write_file(dir / "m.mhd", "NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\nElementDataFile = gone.raw\n");
  expect_read_error(dir / "m.mhd", "does not exist");
  expect_read_error(dir / "absent.nrrd", "does not exist");
}

TEST(BadInput, NanOrZeroSpacingAndBrokenDirections) {
  const auto dir = temp_dir();
  write_file(dir / "nan.nrrd", nrrd_head + "sizes: 1 1 1\nspacings: 1 nan 1\n\n\x01\x02");
  expect_read_error(dir / "nan.nrrd", "NaN");
  write_file(dir / "zero.nrrd", nrrd_head + "sizes: 1 1 1\nspacings: 1 0 1\n\n\x01\x02");
  expect_read_error(dir / "zero.nrrd", "spacing");
  write_file(dir / "dir.nrrd", nrrd_head + "sizes: 1 1 1\nspace dimension: 3\n"
                               "space directions: (1,0,0) (0,0,0) (0,0,1)\n\n\x01\x02");
  expect_read_error(dir / "dir.nrrd", "zero");
  write_file(dir / "none.nrrd", nrrd_head + "sizes: 1 1 1\nspace directions: none (1,0,0) (0,1,0)\n\n\x01\x02");
  expect_read_error(dir / "none.nrrd", "non-spatial");
  write_file(dir / "m.mha", "NDims = 3\nDimSize = 1 1 1\nElementSpacing = 1 NaN 1\nElementType = MET_UCHAR\n"
                            "ElementDataFile = LOCAL\n\x01");
  expect_read_error(dir / "m.mha", "NaN");
}

TEST(BadInput, NotTheFormatItClaims) {
  const auto dir = temp_dir();
  write_file(dir / "empty.nrrd", "");
  expect_read_error(dir / "empty.nrrd", "not a NRRD");
  write_file(dir / "png.nrrd", "\x89PNG\r\n\x1a\n....");
  expect_read_error(dir / "png.nrrd", "not a NRRD");
  write_file(dir / "nodim.nrrd", "NRRD0004\ntype: uint8\nsizes: 1 1 1\nencoding: raw\n\n\x01");
  expect_read_error(dir / "nodim.nrrd", "'dimension' is missing");
  write_file(dir / "2d.nrrd", "NRRD0004\ntype: uint8\ndimension: 2\nsizes: 1 1\nencoding: raw\n\n\x01");
  expect_read_error(dir / "2d.nrrd", "3D");
  write_file(dir / "noblank.nrrd", "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 1 1 1\nencoding: raw\n");
  expect_read_error(dir / "noblank.nrrd", "no blank line");
  write_file(dir / "twice.nrrd", "NRRD0004\ntype: uint8\ntype: uint8\n\n");
  expect_read_error(dir / "twice.nrrd", "twice");
  write_file(dir / "garbage.mha", std::string("\x00\x01\x02garbage\nmore", 16));
  expect_read_error(dir / "garbage.mha", "malformed");
  write_file(dir / "nodata.mhd", "NDims = 3\nDimSize = 1 1 1\nElementType = MET_UCHAR\n");
  expect_read_error(dir / "nodata.mhd", "ElementDataFile");
  write_file(dir / "v.vtk", "# vtk DataFile");
  expect_read_error(dir / "v.vtk", "unknown volume format");
  write_file(dir / "pattern.nhdr", nrrd_head + "sizes: 2 2 2\ndata file: s.%s 1 2 1\n");
  expect_read_error(dir / "pattern.nhdr", "only %d");
  write_file(dir / "endless.nhdr", nrrd_head + "sizes: 2 2 2\ndata file: s.%d 1 2 0\n");
  expect_read_error(dir / "endless.nhdr", "endless");
}

TEST(BadInput, FoldersAndFifosAreRefusedWithoutBlocking) {
  const auto dir = temp_dir();
  std::filesystem::create_directory(dir / "folder.nrrd");
  expect_read_error(dir / "folder.nrrd", "not a regular file");
  ASSERT_EQ(mkfifo((dir / "fifo.nrrd").c_str(), 0600), 0);
  expect_read_error(dir / "fifo.nrrd", "not a regular file");
}

TEST(BadInput, FailedWritesLeaveNothingBehind) {
  const auto dir = temp_dir();
  const auto v = sample_volume<std::uint16_t>();
  // the data file's name is taken by a folder: the header must not appear either
  std::filesystem::create_directory(dir / "x.raw");
  EXPECT_THROW(write_nrrd(dir / "x.nhdr", v), Error);
  EXPECT_EQ(files_in(dir), std::vector<std::string>{"x.raw"});
  // no such folder
  EXPECT_THROW(write_volume(dir / "missing" / "v.nrrd", v), Error);
  // invalid geometry is refused before anything is created
  Volume<std::uint16_t> broken = v.clone();
  broken.geometry().spacing.y = std::nan("");
  EXPECT_THROW(write_volume(dir / "b.mha", broken), Error);
  EXPECT_THROW(write_volume(dir / "b.nrrd", broken), Error);
  EXPECT_EQ(files_in(dir), std::vector<std::string>{"x.raw"});
}

TEST(BadInput, ExistingFileIsReplacedOnlyWhenTheNewOneIsComplete) {
  const auto dir = temp_dir();
  const auto v = sample_volume<std::uint8_t>();
  write_nrrd(dir / "v.nrrd", v);
  const std::string before = read_file(dir / "v.nrrd");
  Volume<std::uint8_t> broken = v.clone();
  broken.geometry().size.x = 0;
  EXPECT_THROW(write_nrrd(dir / "v.nrrd", broken), Error);
  EXPECT_EQ(read_file(dir / "v.nrrd"), before);
  EXPECT_EQ(files_in(dir), std::vector<std::string>{"v.nrrd"});
}

// issue 15: limits checked before any work, and no arithmetic that can overflow
TEST(BadInput, DataFilePatternsAndListsCannotNameMoreFilesThanRows) {
  const auto dir = temp_dir();
  // a billion names for a volume of a million rows: refused before a single name is built
  write_file(dir / "many.nhdr", nrrd_head + "sizes: 1024 1024 1000\ndata file: s%d.raw 1 1000000000 1\n");
  const auto t0 = std::chrono::steady_clock::now();
  expect_read_error(dir / "many.nhdr", "more than the 1024000 rows");
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0);
  write_file(dir / "many.mhd", "NDims = 3\nDimSize = 1024 1024 1000\nElementType = MET_USHORT\n"
                               "ElementDataFile = s%d.raw 1 1000000000 1\n");
  expect_read_error(dir / "many.mhd", "more than the 1024000 rows");
  // the whole int64 range (its span overflows int64; UBSan checks that it is not computed so)
  write_file(dir / "range.nhdr", nrrd_head + "sizes: 4 4 4\ndata file: s%d.raw -9223372036854775808 9223372036854775807 1\n");
  expect_read_error(dir / "range.nhdr", "2^64 files");
  // extreme but short ranges name their few files exactly; the first is missing here
  auto missing = [](const std::filesystem::path& path, const std::string& first) {
    try {
      (void)read_volume(path);
      ADD_FAILURE() << "no error for " << path;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(first), std::string::npos) << "got: " << e.what();
    }
  };
  write_file(dir / "range.mhd", "NDims = 3\nDimSize = 4 4 4\nElementType = MET_USHORT\n"
                                "ElementDataFile = s%d.raw -9223372036854775808 9223372036854775807 9223372036854775807\n");
  expect_read_error(dir / "range.mhd", "do not divide evenly into 3 data files");
  write_file(dir / "down.nhdr", nrrd_head + "sizes: 4 4 4\ndata file: s%d.raw 9223372036854775807 -9223372036854775808 -9223372036854775808\n");
  missing(dir / "down.nhdr", "s9223372036854775807.raw");
  // a LIST longer than the rows
  std::string list = nrrd_head + "sizes: 2 2 2\ndata file: LIST\n";
  for (int i = 0; i < 5; ++i) list += "f" + std::to_string(i) + ".raw\n";
  write_file(dir / "list.nhdr", list);
  expect_read_error(dir / "list.nhdr", "names 5 files, more than the 4 rows");
}

TEST(BadInput, SpacingAndRescaleOutsidePhysicalRanges) {
  const auto dir = temp_dir();
  // a spacing this small would stall a ray march (the step is a fraction of it)
  write_file(dir / "tiny.nrrd", nrrd_head + "sizes: 1 1 1\nspacings: 1e-320 1e-320 1e-320\n\n\x01\x02");
  expect_read_error(dir / "tiny.nrrd", "outside the physical range 1e-6 to 1e6 mm");
  write_file(dir / "huge.nrrd", nrrd_head + "sizes: 1 1 1\nspacings: 1e308 1 1\n\n\x01\x02");
  expect_read_error(dir / "huge.nrrd", "outside the physical range");
  write_file(dir / "tiny.mha", "NDims = 3\nDimSize = 1 1 1\nElementSpacing = 1e-9 1 1\nElementType = MET_UCHAR\n"
                               "ElementDataFile = LOCAL\n\x01");
  expect_read_error(dir / "tiny.mha", "outside the physical range");
  // a rescale that makes the type's HU infinite
  write_file(dir / "scale.nrrd", nrrd_head + "sizes: 1 1 1\nendocast_rescale_slope:=1e308\n\n\x01\x02");
  expect_read_error(dir / "scale.nrrd", "infinite HU");
  write_file(dir / "scale.mha", "NDims = 3\nDimSize = 1 1 1\nElementType = MET_FLOAT\nEndocastRescaleSlope = 1e300\n"
                                "ElementDataFile = LOCAL\n" + std::string(4, '\0'));
  expect_read_error(dir / "scale.mha", "infinite HU");
  // an origin no scanner frame holds (1e308 overflows the first world coordinate computed from it),
  // printed short (issue 28: it was accepted)
  write_file(dir / "far.nrrd", nrrd_head + "sizes: 1 1 1\nspace: LPS\nspace directions: (1,0,0) (0,1,0) (0,0,1)\n"
                               "space origin: (1e308,0,0)\n\n\x01\x02");
  expect_read_error(dir / "far.nrrd", "origin 1e+308 mm along axis 0 is outside the physical range -1e+06 to 1e+06 mm");
  write_file(dir / "far.mha", "NDims = 3\nDimSize = 1 1 1\nOffset = 0 -2e6 0\nElementType = MET_UCHAR\n"
                              "ElementDataFile = LOCAL\n\x01");
  expect_read_error(dir / "far.mha", "origin -2e+06 mm along axis 1 is outside the physical range");
  // a rescale's numbers printed short too
  write_file(dir / "scale16.nrrd", "NRRD0004\ntype: uint16\ndimension: 3\nencoding: raw\nendian: little\nsizes: 1 1 1\n"
                                   "endocast_rescale_slope:=1e305\n\n\x01\x02");
  expect_read_error(dir / "scale16.nrrd", "rescale slope 1e+305 and intercept 0 map the voxel type's range to infinite HU");
  // a volume made in memory with such a spacing is refused by the renderer too
  Geometry g;
  g.size = {4, 4, 4};
  g.spacing = {1e-320, 1e-320, 1e-320};
  EXPECT_THROW(g.validate("memory", VoxelType::Float32), Error);
}

TEST(BadInput, UnknownSpaceAndKindsAndTheHeaderAsItsOwnData) {
  const auto dir = temp_dir();
  write_file(dir / "space.nrrd", nrrd_head + "sizes: 1 1 1\nspace: banana\n\n\x01\x02");
  expect_read_error(dir / "space.nrrd", "unknown space 'banana'");
  write_file(dir / "rgb.nrrd", nrrd_head + "sizes: 3 4 4\nkinds: RGB-color domain domain\n\n" + std::string(96, '\x01'));
  expect_read_error(dir / "rgb.nrrd", "axis 0 is 'RGB-color', not a spatial axis");
  write_file(dir / "kinds.nrrd", nrrd_head + "sizes: 1 1 1\nkinds: domain space ???\n\n\x01\x02");
  EXPECT_NO_THROW((void)read_volume(dir / "kinds.nrrd"));
  write_file(dir / "self.nhdr", nrrd_head + "sizes: 2 2 2\ndata file: self.nhdr\n");
  expect_read_error(dir / "self.nhdr", "is this header itself");
  write_file(dir / "self.mhd", "NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\nElementDataFile = self.mhd\n");
  expect_read_error(dir / "self.mhd", "is this header itself");
}

TEST(BadInput, ControlBytesInMessagesAreEscaped) {
  const auto dir = temp_dir();
  // a NUL and a terminal escape in a header line: the message names them and goes on past them
  write_file(dir / "nul.nrrd", nrrd_head + "sizes: 1 1 1\nspace: bad" + std::string(1, '\0') + "name\x1b[31m\n\n\x01\x02");
  try {
    (void)read_volume(dir / "nul.nrrd");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("bad\\x00name\\x1b[31m"), std::string::npos) << what;
    EXPECT_EQ(what.find('\x1b'), std::string::npos);
    EXPECT_EQ(std::strlen(e.what()), what.size());  // nothing cut at a NUL
  }
  const Error multi("f", "line one\nline two\tand a tab");
  EXPECT_STREQ(multi.what(), "f: line one\nline two\tand a tab");
}

TEST(Printable, ControlsAndBrokenUtf8AreEscapedValidUtf8Kept) {
  using detail::printable;
  EXPECT_EQ(printable("plain, caf\xc3\xa9, \xe2\x80\x93, \xf0\x9f\x98\x80"), "plain, caf\xc3\xa9, \xe2\x80\x93, \xf0\x9f\x98\x80");
  EXPECT_EQ(printable(std::string("a\0b\x1b[2J\x7f", 8)), "a\\x00b\\x1b[2J\\x7f");
  EXPECT_EQ(printable("tab\tline\n"), "tab\tline\n");
  EXPECT_EQ(printable("line\n", std::string::npos, false), "line\\x0a");
  EXPECT_EQ(printable("\x9b" "31m"), "\\x9b31m");              // a raw C1 byte: not UTF-8
  EXPECT_EQ(printable("\xc2\x9b" "31m"), "\\xc2\\x9b31m");  // U+009B, CSI, as UTF-8
  EXPECT_EQ(printable("\xc0\xaf"), "\\xc0\\xaf");           // an overlong '/'
  EXPECT_EQ(printable("\xed\xa0\x80"), "\\xed\\xa0\\x80");  // a UTF-16 surrogate
  EXPECT_EQ(printable("\xe2\x80"), "\\xe2\\x80");           // cut short
  // long text is cut at a character boundary and says how much is left
  EXPECT_EQ(printable(std::string(100000, 'x'), 10), "xxxxxxxxxx... (99990 more bytes)");
  EXPECT_EQ(printable("\xc3\xa9\xc3\xa9\xc3\xa9", 3), "\xc3\xa9\xc3\xa9... (2 more bytes)");  // never half a character
  // printable text stays as it is: escaping twice changes nothing
  const std::string once = printable(std::string("\x1b\0\xff", 3));
  EXPECT_EQ(printable(once), once);
}

TEST(BadInput, DataFilesOutsideTheHeadersFolderNeedPermission) {
  const auto dir = temp_dir();
  std::filesystem::create_directories(dir / "in");
  write_file(dir / "outside.raw", std::string(16, '\x01'));
  const std::string head = nrrd_head + "sizes: 2 2 2\n";
  write_file(dir / "in" / "abs.nhdr", head + "data file: " + (dir / "outside.raw").string() + "\n");
  write_file(dir / "in" / "up.nhdr", head + "data file: ../outside.raw\n");
  write_file(dir / "in" / "list.nhdr", head + "data file: LIST\n../outside.raw\n");
  write_file(dir / "in" / "pattern.nhdr", head + "data file: ../outside%d.raw 1 2 1\n");
  std::filesystem::create_symlink(dir / "outside.raw", dir / "in" / "link.raw");
  write_file(dir / "in" / "link.nhdr", head + "data file: link.raw\n");
  write_file(dir / "in" / "etc.mhd", "NDims = 3\nDimSize = 2 2 2\nElementType = MET_USHORT\nElementDataFile = /etc/passwd\n");
  for (const char* h : {"abs.nhdr", "up.nhdr", "list.nhdr", "pattern.nhdr", "link.nhdr", "etc.mhd"}) {
    try {
      (void)read_volume(dir / "in" / h);
      ADD_FAILURE() << h << " was read";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.reason()).find("outside the header's folder"), std::string::npos) << h << ": " << e.what();
      EXPECT_NE(e.file().find(h), std::string::npos) << "the message names the header: " << e.what();
    }
  }
  // with permission, the same headers read (the pattern's files are missing, so it still fails)
  ReadOptions allow;
  allow.allow_external_data = true;
  for (const char* h : {"abs.nhdr", "up.nhdr", "list.nhdr", "link.nhdr"}) EXPECT_NO_THROW((void)read_volume(dir / "in" / h, allow)) << h;
  // a data file in a sub-folder of the header's is inside
  std::filesystem::create_directories(dir / "in" / "data");
  write_file(dir / "in" / "data" / "v.raw", std::string(16, '\x02'));
  write_file(dir / "in" / "sub.nhdr", head + "data file: data/./v.raw\n");
  EXPECT_NO_THROW((void)read_volume(dir / "in" / "sub.nhdr"));
}

// A data file simply missing from the header's own folder is reported as missing, whether the
// header names one file, a list or a pattern; the checks that need the file system run file by
// file as they are read, so a pattern of 60,000 names fails at its first missing file. A pattern
// of a million names is refused before any name is built.
TEST(BadInput, AMissingDataFileInTheHeadersFolderIsReportedAsMissing) {
  const auto dir = temp_dir();
  const std::string head = nrrd_head + "sizes: 2 2 2\n";
  write_file(dir / "one.nhdr", head + "data file: absent.raw\n");
  write_file(dir / "list.nhdr", head + "data file: LIST\nabsent0.raw\nabsent1.raw\n");
  write_file(dir / "pattern.nhdr", head + "data file: absent%d.raw 1 2 1\n");
  write_file(dir / "many.nhdr", nrrd_head + "sizes: 100 600 1000\ndata file: s%d.raw 1 60000 1\n");
  for (const char* h : {"one.nhdr", "list.nhdr", "pattern.nhdr", "many.nhdr"})
    for (const bool allow : {false, true}) {
      ReadOptions options;
      options.allow_external_data = allow;
      try {
        (void)read_volume(dir / h, options);
        ADD_FAILURE() << h << " was read";
      } catch (const Error& e) {
        const std::string what = e.what();
        EXPECT_EQ(what.find("outside the header's folder"), std::string::npos) << h << ": " << what;
        EXPECT_NE(what.find(h[0] == 'm' ? "s1.raw" : "absent"), std::string::npos) << h << ": " << what;
      }
    }
  write_file(dir / "million.nhdr", nrrd_head + "sizes: 1024 1024 1000\ndata file: s%d.raw 1 1000000 1\n");
  expect_read_error(dir / "million.nhdr", "pattern names 1000000 files; endocast reads at most 65536 data files");
}

// A MetaImage field after ElementDataFile is not "missing": the message says that ElementDataFile
// ends the header (MetaIO reads nothing after it).
TEST(BadInput, AMetaImageFieldAfterElementDataFileIsNamedAsMisplaced) {
  const auto dir = temp_dir();
  write_file(dir / "v.raw", std::string(16, '\x02'));
  write_file(dir / "late.mhd", "NDims = 3\nElementType = MET_USHORT\nElementDataFile = v.raw\nDimSize = 2 2 2\n");
  try {
    (void)read_volume(dir / "late.mhd");
    ADD_FAILURE() << "late.mhd was read";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("'DimSize' comes after ElementDataFile, which must end the header"), std::string::npos) << what;
  }
  // a field that is absent everywhere is still missing
  write_file(dir / "none.mhd", "NDims = 3\nElementType = MET_USHORT\nElementDataFile = v.raw\n");
  try {
    (void)read_volume(dir / "none.mhd");
    ADD_FAILURE() << "none.mhd was read";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("required field 'DimSize' is missing"), std::string::npos) << e.what();
  }
}

TEST(BadInput, CompressedDataMustEndWithTheVoxels) {
  const auto dir = temp_dir();
  // a detached gzip data file that inflates to more than the sizes: the voxels would be read
  // from the stream's start, which is not where they are
  const Volume<std::uint16_t> v = sample_volume<std::uint16_t>();
  write_nrrd(dir / "big.nhdr", v, {Encoding::Gzip, Endian::Little});
  std::string header = read_file(dir / "big.nhdr");
  const auto at = header.find("sizes: ");
  ASSERT_NE(at, std::string::npos);
  const auto end = header.find('\n', at);
  const Geometry& g = v.geometry();
  // the same data under smaller sizes: one slice fewer
  header.replace(at, end - at, "sizes: " + std::to_string(g.size.x) + " " + std::to_string(g.size.y) + " " +
                                   std::to_string(g.size.z - 1));
  write_file(dir / "small.nhdr", header);
  expect_read_error(dir / "small.nhdr", "inflates to more than");
  // trailing garbage after a complete stream; another gzip member after the voxels
  write_nrrd(dir / "ok.nrrd", v, {Encoding::Gzip, Endian::Little});
  const std::string ok = read_file(dir / "ok.nrrd");
  write_file(dir / "trail.nrrd", ok + "garbage");
  expect_read_error(dir / "trail.nrrd", "7 bytes of trailing garbage");
  const std::string body = ok.substr(ok.find("\n\n") + 2);
  write_file(dir / "member.nrrd", ok + body);
  expect_read_error(dir / "member.nrrd", "another gzip member");
  EXPECT_NO_THROW((void)read_volume(dir / "ok.nrrd"));
}

TEST(BadInput, WritesReplaceOnlyRegularFilesKeepTheirModeAndCleanUp) {
  const auto dir = temp_dir();
  const Volume<std::uint16_t> v = sample_volume<std::uint16_t>();
  // a FIFO or a device is an error, never replaced by a regular file
  ASSERT_EQ(mkfifo((dir / "pipe.nrrd").c_str(), 0600), 0);
  expect_write_error([&] { write_volume(dir / "pipe.nrrd", v); }, "not a regular file");
  EXPECT_EQ(std::filesystem::status(dir / "pipe.nrrd").type(), std::filesystem::file_type::fifo);
  // a 0600 file stays 0600 when replaced
  write_file(dir / "private.nrrd", "old");
  std::filesystem::permissions(dir / "private.nrrd", std::filesystem::perms::owner_read | std::filesystem::perms::owner_write);
  write_volume(dir / "private.nrrd", v);
  EXPECT_EQ(std::filesystem::status(dir / "private.nrrd").permissions() & std::filesystem::perms::all,
            std::filesystem::perms::owner_read | std::filesystem::perms::owner_write);
  // a legal 240-character name: the temporary beside it must not be longer than the limit
  const std::string long_name = std::string(235, 'n') + ".nrrd";
  write_volume(dir / long_name, v);
  EXPECT_TRUE(std::filesystem::exists(dir / long_name));
  // what a signal handler removes: every unfinished temporary
  {
    detail::AtomicOutputFile out(dir / "interrupted.nrrd");
    out.write("partial");
    std::size_t temporaries = 0;
    for (const auto& name : files_in(dir)) temporaries += name.find(".endocast-") == 0;
    EXPECT_EQ(temporaries, 1u);
    detail::remove_registered_temps();
    for (const auto& name : files_in(dir)) EXPECT_NE(name.find(".endocast-"), 0u) << name;
  }
  for (const auto& name : files_in(dir)) EXPECT_NE(name.find(".endocast-"), 0u) << name;
}

TEST(BadInput, DetachedWritesReplaceOnlyTheirOwnDataFile) {
  const auto dir = temp_dir();
  const Volume<std::uint16_t> v = sample_volume<std::uint16_t>();
  // scan.raw belongs to someone else (no header names it): writing scan.nhdr beside it stops
  write_file(dir / "scan.raw", "someone else's voxels");
  expect_write_error([&] { write_volume(dir / "scan.nhdr", v); }, "which no header being replaced names");
  EXPECT_EQ(read_file(dir / "scan.raw"), "someone else's voxels");
  EXPECT_FALSE(std::filesystem::exists(dir / "scan.nhdr"));
  // forced, it is replaced
  WriteOptions force;
  force.force = true;
  write_volume(dir / "scan.nhdr", v, force);
  EXPECT_NO_THROW((void)read_volume(dir / "scan.nhdr"));
  // a header that names its data file may be rewritten, data and all
  write_volume(dir / "scan.nhdr", v);
  write_volume(dir / "own.mhd", v);
  write_volume(dir / "own.mhd", v);
  // MetaImage too: another's .raw beside a new .mhd
  write_file(dir / "other.raw", "not ours");
  expect_write_error([&] { write_volume(dir / "other.mhd", v); }, "which no header being replaced names");
  EXPECT_EQ(read_file(dir / "other.raw"), "not ours");
}

TEST(BadInput, DataFileFaultsNameTheHeaderToo) {
  const auto dir = temp_dir();
  write_file(dir / "d.raw", std::string(10, '\x01'));
  write_file(dir / "h.nhdr", nrrd_head + "sizes: 4 4 4\ndata file: d.raw\n");
  try {
    (void)read_volume(dir / "h.nhdr");
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(e.file().find("h.nhdr"), std::string::npos) << e.what();
    EXPECT_NE(e.reason().find("d.raw"), std::string::npos) << e.what();
    EXPECT_NE(e.reason().find("truncated"), std::string::npos) << e.what();
  }
}
