#include <endocast/volume.hpp>
#include <endocast/analysis/non_finite.hpp>
#include <endocast/analysis/statistics.hpp>
#include <endocast/detail/parallel.hpp>

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <stdexcept>
#include <thread>
#include <limits>

using namespace endocast;

namespace {

Geometry rotated_geometry() {
  Geometry g;
  g.size = {5, 6, 7};
  g.spacing = {0.7, 0.8, 1.25};
  g.origin = {-10.0, 20.5, 3.0};
  const double c = std::cos(0.3), s = std::sin(0.3);
  g.direction = glm::dmat3(glm::dvec3(c, s, 0), glm::dvec3(-s, c, 0), glm::dvec3(0, 0, 1));
  return g;
}

}  // namespace

TEST(Geometry, IndexToWorldFollowsSpacingOriginAndDirection) {
  const Geometry g = rotated_geometry();
  // voxel (0,0,0) sits at the origin; one step along index x moves spacing.x along column 0
  EXPECT_EQ(g.index_to_world({0, 0, 0}), g.origin);
  const glm::dvec3 step = g.index_to_world({1, 0, 0}) - g.origin;
  EXPECT_NEAR(step.x, 0.7 * std::cos(0.3), 1e-15);
  EXPECT_NEAR(step.y, 0.7 * std::sin(0.3), 1e-15);
  const glm::dvec3 up = g.index_to_world({0, 0, 2}) - g.origin;
  EXPECT_NEAR(up.z, 2.5, 1e-15);
}

TEST(Geometry, WorldToIndexInvertsIndexToWorld) {
  const Geometry g = rotated_geometry();
  for (const glm::dvec3 i : {glm::dvec3(0.5, 1.25, 6.0), glm::dvec3(4, 5, 6), glm::dvec3(-1, 2.5, 0.1)}) {
    const glm::dvec3 back = g.world_to_index(g.index_to_world(i));
    EXPECT_NEAR(back.x, i.x, 1e-12);
    EXPECT_NEAR(back.y, i.y, 1e-12);
    EXPECT_NEAR(back.z, i.z, 1e-12);
  }
}

TEST(Geometry, ExtentAndContainment) {
  const Geometry g = rotated_geometry();
  EXPECT_DOUBLE_EQ(g.extent_mm().x, 4 * 0.7);
  EXPECT_DOUBLE_EQ(g.extent_mm().z, 6 * 1.25);
  EXPECT_TRUE(g.contains_index({0, 0, 0}));
  EXPECT_TRUE(g.contains_index({4, 5, 6}));
  EXPECT_FALSE(g.contains_index({4.01, 5, 6}));
  EXPECT_FALSE(g.contains_index({-0.01, 0, 0}));
}

TEST(Geometry, ValidateRejectsBadValuesWithReasons) {
  auto expect_error = [](Geometry g, const std::string& needle) {
    try {
      g.validate("f.nrrd", VoxelType::UInt16);
      ADD_FAILURE() << "no error for " << needle;
    } catch (const Error& e) {
      EXPECT_EQ(e.file(), "f.nrrd");
      EXPECT_NE(e.reason().find(needle), std::string::npos) << e.what();
    }
  };
  Geometry g = rotated_geometry();
  g.size.y = 0;
  expect_error(g, "zero");
  g = rotated_geometry();
  g.size.x = max_axis_voxels + 1;
  expect_error(g, "absurd");
  g = rotated_geometry();
  g.size = {1u << 20, 1u << 20, 1u << 20};
  expect_error(g, "absurd");
  g = rotated_geometry();
  g.spacing.z = std::nan("");
  expect_error(g, "spacing");
  g = rotated_geometry();
  g.spacing.x = -1;
  expect_error(g, "spacing");
  g = rotated_geometry();
  g.direction[1] = g.direction[0];
  expect_error(g, "singular");
  g = rotated_geometry();
  g.direction[2] *= 2.0;
  expect_error(g, "unit");
  g = rotated_geometry();
  g.origin.x = std::numeric_limits<double>::infinity();
  expect_error(g, "origin");
}

TEST(Geometry, VoxelCountOverflowIsAnError) {
  Geometry g;
  g.size = {std::uint64_t{1} << 40, std::uint64_t{1} << 40, 1};
  EXPECT_THROW((void)g.voxel_count(), Error);
}

TEST(Volume, OwnsAndViewsVoxelsInXFastestOrder) {
  Geometry g;
  g.size = {3, 4, 5};
  Volume<std::int16_t> v(g, std::int16_t{7});
  EXPECT_EQ(v.voxel_count(), 60u);
  EXPECT_EQ(v(2, 3, 4), 7);
  v(1, 2, 3) = -5;
  EXPECT_EQ(v.data()[1 + 3 * (2 + 4 * 3)], -5);
  VolumeView<const std::int16_t> view = v;
  EXPECT_EQ(view(1, 2, 3), -5);
  EXPECT_EQ(view.at(1, 2, 3), -5);
  EXPECT_THROW((void)view.at(3, 0, 0), Error);
  const Volume<std::int16_t> copy = v.clone();
  EXPECT_EQ(copy(1, 2, 3), -5);
  EXPECT_NE(copy.data(), v.data());
}

TEST(Volume, RefusesInvalidGeometryBeforeAllocating) {
  Geometry g;
  g.size = {max_axis_voxels, max_axis_voxels, max_axis_voxels};
  EXPECT_THROW(Volume<float> v(g), Error);
}

TEST(Rescale, MapsStoredValuesToHounsfieldUnits) {
  const Rescale r{1.0, -1024.0};
  EXPECT_DOUBLE_EQ(r.to_hu(1024), 0.0);
  EXPECT_DOUBLE_EQ(r.from_hu(-1000), 24.0);
}

TEST(Statistics, ExactPercentilesForIntegersAndNonFiniteCount) {
  Geometry g;
  g.size = {10, 10, 1};
  Volume<std::uint16_t> v(g);
  for (std::uint16_t i = 0; i < 100; ++i) v.data()[i] = i;
  const Statistics s = compute_statistics(v);
  EXPECT_EQ(s.min, 0);
  EXPECT_EQ(s.max, 99);
  EXPECT_EQ(s.p50, 49);  // lower nearest rank: floor(0.5 * 99)
  EXPECT_EQ(s.p99, 98);
  EXPECT_DOUBLE_EQ(s.mean, 49.5);

  Volume<float> f(g, 1.0f);
  f.data()[3] = std::nanf("");
  f.data()[4] = INFINITY;
  const Statistics fs = compute_statistics(f);
  EXPECT_EQ(fs.non_finite, 2u);
  EXPECT_EQ(fs.count, 98u);
  EXPECT_EQ(fs.max, 1.0);
}

TEST(Statistics, OneAbsurdVoxelDoesNotMoveThePercentiles) {
  // issue 28: one 3.4e38 voxel in a volume 87 % at 40 HU made the median and 99th percentile -1000
  Geometry g;
  g.size = {20, 10, 10};
  Volume<float> f(g, 40.0f);
  for (std::uint64_t i = 0; i < 260; ++i) f.data()[i] = -1000.0f;  // 13 % air
  f.data()[1999] = 3.4e38f;
  f.data()[1998] = 71.25f;
  const Statistics s = compute_statistics(f);
  EXPECT_EQ(s.p50, 40.0);
  EXPECT_EQ(s.p99, 40.0);
  EXPECT_EQ(s.p1, -1000.0);
  EXPECT_FLOAT_EQ(float(s.max), 3.4e38f);
  // float percentiles within 1e-3 of the value, not (max - min) / 65536
  Volume<float> ramp(g);
  for (std::uint64_t i = 0; i < 2000; ++i) ramp.data()[i] = float(i) * 0.01f;
  ramp.data()[0] = -1e30f;
  const Statistics r = compute_statistics(ramp);
  EXPECT_NEAR(r.p50, 9.99, 1e-3);
  EXPECT_NEAR(r.p99, 19.79, 1e-3);
}

TEST(NonFinite, InfinitiesBecomeTheExtremesAndNanTheNeighboursMean) {
  Geometry g;
  g.size = {6, 6, 6};
  Volume<float> v(g, 40.0f);
  auto at = [&](int x, int y, int z) -> float& { return v.data()[x + 6 * (y + 6 * z)]; };
  at(0, 0, 0) = -1000.0f, at(5, 5, 5) = 1500.0f;
  at(2, 2, 2) = INFINITY, at(3, 3, 3) = -INFINITY;
  at(1, 3, 3) = std::nanf("");
  at(2, 3, 3) = 100.0f;  // a neighbour of the NaN: its mean is (100 + 5 * 40) / 6 = 50
  at(0, 5, 5) = -3.4e38f;  // finite, but no CT value: clamped to -1e6 HU (not the -inf's replacement)
  for (int z = 0; z < 3; ++z)  // a 3 x 3 x 3 block of NaN: its centre has no finite neighbour
    for (int y = 0; y < 3; ++y)
      for (int x = 3; x < 6; ++x) at(x, y, z) = std::nanf("");
  const NonFiniteRepair r = repair_non_finite(v);
  EXPECT_EQ(r.positive_infinity, 1u);
  EXPECT_EQ(r.negative_infinity, 1u);
  EXPECT_EQ(r.nan, 28u);
  EXPECT_EQ(at(2, 2, 2), 1500.0f);
  EXPECT_EQ(at(3, 3, 3), -1e6f);
  EXPECT_EQ(at(0, 5, 5), -1e6f);
  EXPECT_EQ(r.beyond_range, 1u);
  EXPECT_FLOAT_EQ(at(1, 3, 3), 50.0f);
  EXPECT_EQ(at(4, 1, 1), -1e6f);  // inside the region of NaN: the finite minimum, as padding
  EXPECT_FLOAT_EQ(at(4, 1, 2), 40.0f);  // on its face: the finite neighbour above
  for (std::uint64_t i = 0; i < v.voxel_count(); ++i) EXPECT_TRUE(std::isfinite(v.data()[i])) << i;
  EXPECT_NE(r.describe().find("30 non-finite voxels (28 NaN, 1 +inf, 1 -inf) and 1 voxel beyond +-1e6 HU"), std::string::npos);
  EXPECT_EQ(compute_statistics(v).non_finite, 0u);
  // nothing to do: integers, finite floats
  Volume<std::int16_t> ints(g);
  EXPECT_EQ(repair_non_finite(ints).total(), 0u);
  Volume<float> nan_only(g, std::nanf(""));
  const NonFiniteRepair all = repair_non_finite(nan_only);
  EXPECT_TRUE(all.all_non_finite);
  EXPECT_EQ(nan_only.data()[17], 0.0f);
}

TEST(Volume, VolumeAsConvertsExactlyOrNamesTheVoxel) {
  Geometry g;
  g.size = {3, 1, 1};
  Volume<std::int16_t> v(g, Rescale{1, -1024});
  v.data()[0] = -5, v.data()[1] = 0, v.data()[2] = 3071;
  const Volume<float> f = volume_as<float>(AnyVolume(v.clone()));
  EXPECT_EQ(f.data()[0], -5.0f);
  EXPECT_EQ(f.data()[2], 3071.0f);
  EXPECT_EQ(f.rescale(), (Rescale{1, -1024}));
  const Volume<std::int16_t> same = volume_as<std::int16_t>(AnyVolume(v.clone()));
  EXPECT_EQ(same.data()[2], 3071);
  try {
    (void)volume_as<std::uint16_t>(AnyVolume(v.clone()), "ct.nrrd");
    ADD_FAILURE() << "-5 fits no uint16";
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), "ct.nrrd");
    EXPECT_NE(e.reason().find("voxel 0 holds -5"), std::string::npos) << e.what();
  }
  Volume<float> fraction(g, 0.5f);
  EXPECT_THROW((void)volume_as<std::int16_t>(AnyVolume(std::move(fraction))), Error);
  Volume<float> nan(g, std::numeric_limits<float>::quiet_NaN());
  EXPECT_THROW((void)volume_as<std::uint8_t>(AnyVolume(std::move(nan))), Error);
}

TEST(Volume, HuVolumeIsInt16WhenExactElseFloat) {
  Geometry g;
  g.size = {3, 1, 1};
  Volume<std::uint16_t> v(g, Rescale{1, -1024});
  v.data()[0] = 0, v.data()[1] = 1064, v.data()[2] = 4095;
  const AnyVolume hu = hu_volume(AnyVolume(v.clone()));
  ASSERT_TRUE(std::holds_alternative<Volume<std::int16_t>>(hu));
  const auto& h = std::get<Volume<std::int16_t>>(hu);
  EXPECT_EQ(h.rescale(), Rescale{});
  EXPECT_EQ(h.data()[0], -1024);
  EXPECT_EQ(h.data()[1], 40);
  EXPECT_EQ(h.data()[2], 3071);
  Volume<std::uint16_t> half(g, Rescale{0.5, -1024});
  half.data()[0] = 1, half.data()[1] = 2, half.data()[2] = 3;
  const AnyVolume f = hu_volume(AnyVolume(std::move(half)));
  ASSERT_TRUE(std::holds_alternative<Volume<float>>(f));
  EXPECT_EQ(std::get<Volume<float>>(f).data()[0], -1023.5f);
  Volume<std::uint16_t> wide(g, std::uint16_t{0}, Rescale{10, 0});
  wide.data()[0] = 4000;  // 40000 HU: beyond int16
  EXPECT_TRUE(std::holds_alternative<Volume<float>>(hu_volume(AnyVolume(std::move(wide)))));
  Volume<float> plain(g, 1.5f);
  EXPECT_TRUE(std::holds_alternative<Volume<float>>(hu_volume(AnyVolume(std::move(plain)))));  // identity: kept
}

TEST(ParallelFor, CallsEveryIndexOnceInContiguousChunksAndRethrows) {
  for (const std::uint64_t n : {0ull, 1ull, 7ull, 31ull, 32ull, 33ull, 1000ull, 100003ull})
    for (const unsigned threads : {1u, 2u, 3u, 8u}) {
      std::vector<std::atomic<int>> calls(n);
      std::vector<std::thread::id> by(n);
      detail::parallel_for(n, threads, [&](std::uint64_t i) {
        ++calls[i];
        by[i] = std::this_thread::get_id();
      });
      for (std::uint64_t i = 0; i < n; ++i) ASSERT_EQ(calls[i].load(), 1) << n << " " << threads << " " << i;
      // contiguous: the thread changes at most once per chunk, about 16 chunks per thread
      std::uint64_t changes = 0;
      for (std::uint64_t i = 1; i < n; ++i) changes += by[i] != by[i - 1];
      if (n >= 1000) {
        EXPECT_LE(changes, 16u * threads + 1) << n << " " << threads;
      }
    }
  EXPECT_THROW(detail::parallel_for(1000, 2, [](std::uint64_t i) {
                 if (i == 500) throw std::runtime_error("500");
               }),
               std::runtime_error);
}
