// Slices in patient planes (render/slice.hpp): the same picture whatever order the file stores
// its slices in, the radiological convention, the orientation letters, and bad requests named.
#include <endocast/render/slice.hpp>

#include <gtest/gtest.h>

#include <cmath>

using namespace endocast;

namespace {

// HU as a linear function of the world point: trilinear interpolation reproduces it exactly
double field(const glm::dvec3& p) { return 20 * p.x - 14 * p.y + 6 * p.z; }

// the box [0, 19] x [0, 23] x [0, 30] mm in LPS, 1 mm voxels, stored as `direction` says
Volume<float> box(const glm::dmat3& direction) {
  Geometry g;
  g.space = lps_space;
  g.direction = direction;
  const glm::dvec3 extent(19, 23, 30);
  // the index axis a runs along direction[a]: its size is the extent along that world axis
  glm::dvec3 size_mm;
  for (int a = 0; a < 3; ++a) size_mm[a] = std::abs(glm::dot(direction[a], extent));
  g.size = glm::u64vec3(size_mm + 1.0);
  g.spacing = {1, 1, 1};
  // the origin: the corner where every index axis starts (the far end of an axis running backwards)
  for (int a = 0; a < 3; ++a) g.origin -= direction[a] * (glm::dot(direction[a], extent) < 0 ? size_mm[a] : 0.0);
  Volume<float> v(g, 0.0f);
  for (std::uint64_t z = 0; z < g.size.z; ++z)
    for (std::uint64_t y = 0; y < g.size.y; ++y)
      for (std::uint64_t x = 0; x < g.size.x; ++x) v(x, y, z) = float(field(g.index_to_world(glm::dvec3(x, y, z))));
  return v;
}

}  // namespace

TEST(PlaneImage, TheSamePictureWhateverTheStorageOrder) {
  const Volume<float> axial = box(glm::dmat3(1.0));
  // stored as sagittal slices, rows running inferior, columns anterior: another file, the same patient
  const Volume<float> sagittal = box(glm::dmat3(glm::dvec3(0, -1, 0), glm::dvec3(0, 0, -1), glm::dvec3(1, 0, 0)));
  ASSERT_NE(axial.geometry().size, sagittal.geometry().size);
  const glm::dvec3 at(7.25, 11.5, 13.75);
  for (const Plane plane : {Plane::Axial, Plane::Coronal, Plane::Sagittal}) {
    const PlaneImage a = plane_image(axial, plane, at, 2000, 0, 0.5, false);
    const PlaneImage b = plane_image(sagittal, plane, at, 2000, 0, 0.5, false);
    ASSERT_EQ(a.image.width, b.image.width);
    ASSERT_EQ(a.image.height, b.image.height);
    int differ = 0;
    for (std::size_t i = 0; i < a.image.pixels.size(); ++i) differ += std::abs(int(a.image.pixels[i]) - int(b.image.pixels[i])) > 1;
    EXPECT_EQ(differ, 0) << "plane " << int(plane);
    EXPECT_EQ(a.left, b.left);
  }
}

TEST(PlaneImage, RadiologicalConventionAndItsLetters) {
  const Volume<float> v = box(glm::dmat3(1.0));
  const glm::dvec3 at(9.5, 11.5, 15);
  // the grey rises to the patient's left (+x), falls to posterior (+y), rises to superior (+z)
  auto grey = [](const PlaneImage& p, double fx, double fy) {
    return int(p.image.pixels[std::size_t(fy * (p.image.height - 1)) * p.image.width + std::size_t(fx * (p.image.width - 1))]);
  };
  const PlaneImage ax = plane_image(v, Plane::Axial, at, 4000, 0, 1, false);
  EXPECT_EQ(std::string({ax.left, ax.right, ax.top, ax.bottom}), "RLAP");
  EXPECT_GT(grey(ax, 0.9, 0.5), grey(ax, 0.1, 0.5)) << "the patient's left is on the right";
  EXPECT_GT(grey(ax, 0.5, 0.1), grey(ax, 0.5, 0.9)) << "anterior is up";
  const PlaneImage co = plane_image(v, Plane::Coronal, at, 4000, 0, 1, false);
  EXPECT_EQ(std::string({co.left, co.right, co.top, co.bottom}), "RLSI");
  EXPECT_GT(grey(co, 0.5, 0.1), grey(co, 0.5, 0.9)) << "superior is up";
  const PlaneImage sa = plane_image(v, Plane::Sagittal, at, 4000, 0, 1, false);
  EXPECT_EQ(std::string({sa.left, sa.right, sa.top, sa.bottom}), "APSI");
  EXPECT_GT(grey(sa, 0.1, 0.5), grey(sa, 0.9, 0.5)) << "anterior is on the left";
  // the picture covers the volume's extent: 20 x 24 mm at 1 mm
  EXPECT_EQ(ax.image.width, 20u);
  EXPECT_EQ(ax.image.height, 24u);
  // letters: white strokes with a black outline at the middle of each edge, and only there
  Geometry g = v.geometry();
  g.size = {200, 200, 4};
  const Volume<float> grey_box(g, 0.0f);
  const PlaneImage plain = plane_image(grey_box, Plane::Axial, {100, 100, 1}, 2000, 0, 1, false);
  const PlaneImage lettered = plane_image(grey_box, Plane::Axial, {100, 100, 1}, 2000, 0, 1, true);
  int white = 0, black = 0, changed_in_the_middle = 0;
  for (std::uint32_t y = 0; y < 200; ++y)
    for (std::uint32_t x = 0; x < 200; ++x) {
      const std::size_t i = std::size_t(y) * 200 + x;
      if (lettered.image.pixels[i] == plain.image.pixels[i]) continue;
      white += lettered.image.pixels[i] == 255, black += lettered.image.pixels[i] == 0;
      changed_in_the_middle += x > 30 && x < 170 && y > 30 && y < 170;
    }
  EXPECT_GT(white, 4 * 10);
  EXPECT_GT(black, 4 * 10);
  EXPECT_EQ(changed_in_the_middle, 0);
}

TEST(PlaneImage, BadRequestsAreNamed) {
  const Volume<float> v = box(glm::dmat3(1.0));
  EXPECT_THROW((void)plane_image(v, Plane::Axial, {5, 5, 5}, 0, 0), Error);
  EXPECT_THROW((void)plane_image(v, Plane::Axial, {5, 5, 500}, 100, 0), Error);  // the plane misses the volume
  EXPECT_THROW((void)plane_image(v, Plane::Axial, {NAN, 5, 5}, 100, 0), Error);
  EXPECT_THROW((void)plane_image(v, Plane::Axial, {5, 5, 5}, 100, 0, 1e-4), Error);  // over 8192 pixels a side
  // a NaN voxel shows black where the interpolation uses it
  Volume<float> nan = box(glm::dmat3(1.0));
  nan(10, 12, 15) = NAN;
  const PlaneImage p = plane_image(nan, Plane::Axial, {10, 12, 15}, 100000, 0, 1, false);
  EXPECT_EQ(p.image.pixels[12 * p.image.width + 10], 0);
}
