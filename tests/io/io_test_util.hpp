#pragma once
// Volumes with awkward geometry and varied voxel values for round-trip tests.

#include <endocast/io/volume_file.hpp>
#include <endocast/volume.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <type_traits>

#include "../test_util.hpp"

namespace endocast::test {

/// Reading `path` throws one Error that names a file and whose reason contains `needle`.
inline void expect_read_error(const std::filesystem::path& path, const std::string& needle) {
  try {
    (void)read_volume(path);
    ADD_FAILURE() << "no error for " << path << " (expected '" << needle << "')";
  } catch (const Error& e) {
    EXPECT_FALSE(e.file().empty()) << e.what();
    EXPECT_NE(e.reason().find(needle), std::string::npos) << "got: " << e.what();
  }
}

inline Geometry awkward_geometry() {
  Geometry g;
  g.size = {7, 5, 3};
  g.spacing = {0.703125, 0.8, 1.25};
  g.origin = {-120.25, 33.5, -0.1};
  const double c = std::cos(0.25), s = std::sin(0.25);
  g.direction = glm::dmat3(glm::dvec3(c, 0, -s), glm::dvec3(0, 1, 0), glm::dvec3(s, 0, c));
  g.space = "left-posterior-superior";
  return g;
}

/// Values that exercise every byte, the extremes of the type and (for float) odd values.
template <class T>
Volume<T> sample_volume(Geometry g = awkward_geometry()) {
  Volume<T> v(g, Rescale{1.0, std::is_same_v<T, std::uint16_t> ? -1024.0 : 0.0});
  for (std::uint64_t i = 0; i < v.voxel_count(); ++i) {
    if constexpr (std::is_floating_point_v<T>)
      v.data()[i] = static_cast<T>(std::sin(double(i) * 1.7) * 1e3 + 1.0 / double(i + 3));
    else
      v.data()[i] = static_cast<T>(static_cast<std::uint64_t>(i * 2654435761u) >> 7);
  }
  v.data()[0] = std::numeric_limits<T>::lowest();
  v.data()[1] = std::numeric_limits<T>::max();
  return v;
}

template <class T>
void expect_same_volume(const Volume<T>& a, const AnyVolume& any) {
  ASSERT_TRUE(std::holds_alternative<Volume<T>>(any)) << "voxel type changed";
  const auto& b = std::get<Volume<T>>(any);
  const Geometry &ga = a.geometry(), &gb = b.geometry();
  EXPECT_EQ(ga.size, gb.size);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(ga.spacing[i], gb.spacing[i], 1e-12 * ga.spacing[i]);
    EXPECT_DOUBLE_EQ(ga.origin[i], gb.origin[i]);
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(ga.direction[i][j], gb.direction[i][j], 1e-15);
  }
  EXPECT_EQ(a.rescale(), b.rescale());
  ASSERT_EQ(a.voxel_count(), b.voxel_count());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.voxel_count() * sizeof(T)), 0) << "voxels differ";
}

/// The volume read back from `path` by its format's reader (`by_format`) and by read_volume
/// holds v's voxels, geometry and rescale.
template <class T>
void expect_reads_back(const Volume<T>& v, const std::filesystem::path& path, const AnyVolume& by_format) {
  SCOPED_TRACE(path.string());
  expect_same_volume(v, by_format);
  expect_same_volume(v, read_volume(path));
}

template <class T>
struct TypeName;

}  // namespace endocast::test
