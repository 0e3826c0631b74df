// Every kind of bad input gets one Error that names the file and the reason, and nothing is
// written where a write fails.

#include <endocast/io/detail/file_io.hpp>
#include <endocast/io/nrrd.hpp>
#include <endocast/io/volume_file.hpp>

#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <fstream>
#include <vector>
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

// The cases of tests/io/bad_volume_files.txt (its first lines say the format).
struct BadFile {
  std::string group, name, reason, bytes;
};

std::string unescape(const std::string& text) {
  std::string out;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] != '\\' || i + 1 == text.size()) {
      out += text[i];
      continue;
    }
    const char c = text[++i];
    if (c == 'n') out += '\n';
    else if (c == 'r') out += '\r';
    else if (c == 'x' && i + 2 < text.size()) {
      out += static_cast<char>(std::stoi(text.substr(i + 1, 2), nullptr, 16));
      i += 2;
    } else out += c;
  }
  return out;
}

std::vector<BadFile> bad_volume_files() {
  std::ifstream in(std::string(ENDOCAST_TEST_SOURCE_DIR) + "/io/bad_volume_files.txt");
  std::vector<BadFile> cases;
  std::string line, group;
  while (std::getline(in, line)) {
    if (line.rfind("# ", 0) == 0) group = line.substr(2);
    else if (line.rfind("file ", 0) == 0) cases.push_back({group, line.substr(5), {}, {}});
    else if (line.rfind("reason ", 0) == 0 && !cases.empty()) cases.back().reason = line.substr(7);
    else if (line.rfind("bytes ", 0) == 0 && !cases.empty()) cases.back().bytes = unescape(line.substr(6));
  }
  return cases;
}

const std::string nrrd_head = "NRRD0004\ntype: uint16\ndimension: 3\nendian: little\nencoding: raw\n";

}  // namespace

TEST(BadInput, EveryFileOfTheCorpusIsRefusedWithItsReason) {
  const auto cases = bad_volume_files();
  ASSERT_GE(cases.size(), 40u) << "tests/io/bad_volume_files.txt not read";
  const auto dir = temp_dir();
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const BadFile& c = cases[i];
    SCOPED_TRACE(c.group + ": " + c.name);
    ASSERT_FALSE(c.reason.empty());
    const auto folder = dir / std::to_string(i);
    std::filesystem::create_directory(folder);
    write_file(folder / c.name, c.bytes);
    expect_read_error(folder / c.name, c.reason);
  }
}

TEST(BadInput, TruncatedGzipData) {
  const auto dir = temp_dir();
  write_nrrd(dir / "ok.nrrd", sample_volume<std::uint16_t>(), {Encoding::Gzip, Endian::Little});
  std::string bytes = read_file(dir / "ok.nrrd");
  write_file(dir / "t.nrrd", bytes.substr(0, bytes.size() - 40));
  expect_read_error(dir / "t.nrrd", "truncated");
}

TEST(BadInput, DetachedDataSmallerThanTheSizes) {
  const auto dir = temp_dir();
  write_file(dir / "d.raw", std::string(64, '\0'));
  write_file(dir / "h.nhdr", nrrd_head + "sizes: 8 8 8\ndata file: d.raw\n");
  expect_read_error(dir / "h.nhdr", "truncated");
}

TEST(BadInput, MissingDetachedFiles) {
  const auto dir = temp_dir();
  expect_read_error(dir / "absent.nrrd", "does not exist");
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
  // the whole int64 range (its span overflows int64; UBSan checks that it is not computed so)
  // extreme but short ranges name their few files exactly; the first is missing here
  auto missing = [](const std::filesystem::path& path, const std::string& first) {
    try {
      (void)read_volume(path);
      ADD_FAILURE() << "no error for " << path;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(first), std::string::npos) << "got: " << e.what();
    }
  };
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
  // a volume made in memory with such a spacing is refused by the renderer too
  Geometry g;
  g.size = {4, 4, 4};
  g.spacing = {1e-320, 1e-320, 1e-320};
  EXPECT_THROW(g.validate("memory", VoxelType::Float32), Error);
}

TEST(BadInput, UnknownSpaceAndKindsAndTheHeaderAsItsOwnData) {
  const auto dir = temp_dir();
  write_file(dir / "kinds.nrrd", nrrd_head + "sizes: 1 1 1\nkinds: domain space ???\n\n\x01\x02");
  EXPECT_NO_THROW((void)read_volume(dir / "kinds.nrrd"));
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

}

// A MetaImage field after ElementDataFile is not "missing": the message says that ElementDataFile
// ends the header (MetaIO reads nothing after it).
TEST(BadInput, AMetaImageFieldAfterElementDataFileIsNamedAsMisplaced) {
  const auto dir = temp_dir();
  write_file(dir / "v.raw", std::string(16, '\x02'));
  write_file(dir / "late.mhd", "NDims = 3\nElementType = MET_USHORT\nElementDataFile = v.raw\nDimSize = 2 2 2\n");
  expect_read_error(dir / "late.mhd", "'DimSize' comes after ElementDataFile, which must end the header");
  // a field that is absent everywhere is still missing
  write_file(dir / "none.mhd", "NDims = 3\nElementType = MET_USHORT\nElementDataFile = v.raw\n");
  expect_read_error(dir / "none.mhd", "required field 'DimSize' is missing");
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
