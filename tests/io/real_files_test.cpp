// The real CT files in ../shared/data load with the sizes, spacing and intensities that
// ../shared/data/README.md states (figures computed there independently, in Python).

#include <endocast/io/volume_file.hpp>
#include <endocast/analysis/statistics.hpp>

#include <gtest/gtest.h>

#include <map>
#include <set>

#include "io_test_util.hpp"

using namespace endocast;
using namespace endocast::test;

TEST(RealFiles, VtkHeadSqDetachedMultiFileNrrd) {
  const auto any = read_volume(data_dir() / "vtk-headsq" / "quarter.nhdr");
  ASSERT_TRUE(std::holds_alternative<Volume<std::int16_t>>(any));
  const auto& v = std::get<Volume<std::int16_t>>(any);
  EXPECT_EQ(v.size(), glm::u64vec3(64, 64, 93));
  EXPECT_EQ(v.geometry().spacing, glm::dvec3(3.2, 3.2, 1.5));
  EXPECT_EQ(v.geometry().space, "3D-left-handed");
  const Statistics s = compute_statistics(v);
  EXPECT_EQ(s.min, 0);
  EXPECT_EQ(s.max, 3926);
  EXPECT_EQ(s.p1, 0);
  EXPECT_EQ(s.p50, 135);
  EXPECT_EQ(s.p99, 2269);
  std::set<std::int16_t> distinct(v.data(), v.data() + v.voxel_count());
  EXPECT_EQ(distinct.size(), 2987u);
  std::map<int, std::uint64_t> bins;
  for (std::uint64_t i = 0; i < v.voxel_count(); ++i) ++bins[v.data()[i] / 250];
  EXPECT_EQ(bins[0], 227655u);
  EXPECT_EQ(bins[1], 8305u);
  EXPECT_EQ(bins[2], 5531u);
  EXPECT_EQ(bins[3], 21978u);
  EXPECT_EQ(bins[4], 87938u);
  EXPECT_EQ(bins[5], 8379u);
}

TEST(RealFiles, ThreeJsStentGzipFloatNrrd) {
  const auto any = read_volume(data_dir() / "threejs-stent" / "stent.nrrd");
  ASSERT_TRUE(std::holds_alternative<Volume<float>>(any));
  const auto& v = std::get<Volume<float>>(any);
  EXPECT_EQ(v.size(), glm::u64vec3(128, 128, 256));
  EXPECT_EQ(v.geometry().spacing, glm::dvec3(1, 1, 1));
  EXPECT_EQ(v.geometry().origin, glm::dvec3(0, 0, 0));
  const Statistics s = compute_statistics(v);
  EXPECT_EQ(s.min, 0.0);
  EXPECT_EQ(s.max, 1.0);
  EXPECT_EQ(s.non_finite, 0u);
  std::map<float, std::uint64_t> counts;
  for (std::uint64_t i = 0; i < v.voxel_count(); ++i) ++counts[v.data()[i]];
  EXPECT_EQ(counts.size(), 33u);
  EXPECT_EQ(counts[0.0f], 3087831u);
  EXPECT_EQ(counts.begin()->first, 0.0f);
  EXPECT_EQ(std::next(counts.begin())->second, 686465u);
}

TEST(RealFiles, RealFilesSurviveRewritingInEveryFormat) {
  const auto dir = temp_dir();
  const auto any = read_volume(data_dir() / "vtk-headsq" / "quarter.nhdr");
  const auto& v = std::get<Volume<std::int16_t>>(any);
  // distinct stems: h.nhdr and h.mhd would share h.raw, which the second write must not take
  for (const char* name : {"h.nrrd", "hn.nhdr", "h.mha", "hm.mhd"})
    for (bool compress : {false, true}) {
      write_volume(dir / name, v, {compress, Endian::Big});
      expect_same_volume(v, read_volume(dir / name));
    }
}
