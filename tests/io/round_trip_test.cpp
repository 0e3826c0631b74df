// NRRD and MetaImage written in every layout they offer (attached and detached, compressed or
// not, both byte orders) read back bit for bit, through their own reader and through
// read_volume, for each voxel type a volume file holds.
#include <endocast/io/metaimage.hpp>
#include <endocast/io/nrrd.hpp>
#include <endocast/io/volume_file.hpp>

#include <gtest/gtest.h>

#include <initializer_list>
#include <string>

#include "io_test_util.hpp"

using namespace endocast;
using namespace endocast::test;

namespace {

template <class T>
class RoundTrip : public ::testing::Test {};
using FileVoxelTypes = ::testing::Types<std::uint8_t, std::int16_t, std::uint16_t, float>;
TYPED_TEST_SUITE(RoundTrip, FileVoxelTypes, VoxelTypeNames);

// Writes v once per extension, option and byte order (`write(path, option, endian)`, files
// v0, v1, ... in `dir`) and expects each to read back (`read(path)` and read_volume).
template <class T, class Option, class Write, class Read>
void expect_every_layout_reads_back(const Volume<T>& v, const std::filesystem::path& dir,
                                    std::initializer_list<const char*> extensions, std::initializer_list<Option> options,
                                    Write&& write, Read&& read) {
  int n = 0;
  for (const char* extension : extensions)
    for (const Option option : options)
      for (const Endian endian : {Endian::Little, Endian::Big}) {
        const auto path = dir / ("v" + std::to_string(n++) + extension);
        write(path, option, endian);
        expect_reads_back(v, path, read(path));
      }
}

}  // namespace

TYPED_TEST(RoundTrip, EveryLayoutOfNrrdAndMetaImageReadsBackBitExactly) {
  const auto dir = temp_dir();
  const Volume<TypeParam> v = sample_volume<TypeParam>();
  std::filesystem::create_directories(dir / "nrrd");
  std::filesystem::create_directories(dir / "metaimage");
  expect_every_layout_reads_back(
      v, dir / "nrrd", {".nrrd", ".nhdr"}, {Encoding::Raw, Encoding::Gzip},
      [&](const std::filesystem::path& path, Encoding encoding, Endian endian) { write_nrrd(path, v, {encoding, endian}); },
      [](const std::filesystem::path& path) { return read_nrrd(path); });
  expect_every_layout_reads_back(
      v, dir / "metaimage", {".mha", ".mhd"}, {false, true},
      [&](const std::filesystem::path& path, bool compress, Endian endian) { write_metaimage(path, v, {compress, endian}); },
      [](const std::filesystem::path& path) { return read_metaimage(path); });
  // detached files leave exactly header + data, attached ones one file; no temporaries
  EXPECT_EQ(files_in(dir / "nrrd").size(), 4u + 4u * 2u);
  EXPECT_EQ(files_in(dir / "metaimage").size(), 4u + 4u * 2u);
}
