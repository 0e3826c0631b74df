// ReadProgress: the readers report the fraction of the voxel data moved, never decreasing, from 0
// to 1, at least every 8 MiB; only on the thread and in the scope that asked.
#include <endocast/io/metaimage.hpp>
#include <endocast/io/nrrd.hpp>
#include <endocast/io/read_progress.hpp>
#include <endocast/io/volume_file.hpp>

#include <gtest/gtest.h>

#include <thread>

#include "io_test_util.hpp"

using namespace endocast;
using namespace endocast::test;

namespace {
Volume<std::uint16_t> big_volume() {  // 24 MiB: three 8 MiB reports at least
  Geometry g;
  g.size = {256, 256, 192};
  Volume<std::uint16_t> v(g);
  for (std::uint64_t i = 0; i < v.voxel_count(); ++i) v.data()[i] = std::uint16_t((i * 2654435761u) >> 20);
  return v;
}

void expect_good_reports(const std::vector<double>& f, std::size_t at_least) {
  ASSERT_GE(f.size(), at_least);
  EXPECT_EQ(f.front(), 0.0);
  EXPECT_EQ(f.back(), 1.0);
  for (std::size_t i = 1; i < f.size(); ++i) EXPECT_GE(f[i], f[i - 1]);
}
}  // namespace

TEST(ReadProgress, RawAndGzipReportFromZeroToOne) {
  const auto dir = temp_dir();
  const Volume<std::uint16_t> v = big_volume();
  write_nrrd(dir / "raw.nrrd", v, {Encoding::Raw, Endian::Little});
  write_nrrd(dir / "gz.nrrd", v, {Encoding::Gzip, Endian::Big});
  write_metaimage(dir / "v.mha", v);
  for (const char* name : {"raw.nrrd", "gz.nrrd", "v.mha"}) {
    SCOPED_TRACE(name);
    std::vector<double> fractions;
    {
      const ReadProgress progress([&](double f) { fractions.push_back(f); });
      expect_same_volume(v, read_volume(dir / name));
    }
    expect_good_reports(fractions, 4);
    const std::size_t seen = fractions.size();
    (void)read_volume(dir / name);  // the scope has ended: no more reports
    EXPECT_EQ(fractions.size(), seen);
  }
}

TEST(ReadProgress, OnlyTheThreadThatAskedHears) {
  const auto dir = temp_dir();
  write_nrrd(dir / "v.nrrd", big_volume());
  std::vector<double> here, nested;
  const ReadProgress progress([&](double f) { here.push_back(f); });
  std::thread other([&] { (void)read_volume(dir / "v.nrrd"); });
  other.join();
  EXPECT_TRUE(here.empty());
  {
    const ReadProgress inner([&](double f) { nested.push_back(f); });
    (void)read_volume(dir / "v.nrrd");
  }
  EXPECT_TRUE(here.empty());  // the inner one took the reports ...
  expect_good_reports(nested, 2);
  (void)read_volume(dir / "v.nrrd");
  expect_good_reports(here, 2);  // ... and handed back to the outer one when it ended
}
