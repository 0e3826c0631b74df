#include <endocast/mesh/mesh_export.hpp>
#include <endocast/phantom/phantom.hpp>
#include <endocast/mesh/surface_extraction.hpp>

#include <gtest/gtest.h>

#include <cstring>

#include <cmath>
#include <csignal>

#include <sys/resource.h>
#include <sys/stat.h>

#include "../test_util.hpp"
#include "../small_phantom.hpp"

using namespace endocast;
using namespace endocast::test;

namespace {

// tissue (+40 HU) where sdf < 0, air (-1000) outside, with a 0.6-voxel blurred edge
Volume<float> shape_volume(const std::function<double(glm::dvec3)>& sdf) {
  Geometry g;
  g.size = {48, 48, 48};
  Volume<float> v(g);
  for (std::uint64_t z = 0; z < 48; ++z)
    for (std::uint64_t y = 0; y < 48; ++y)
      for (std::uint64_t x = 0; x < 48; ++x) {
        const double d = sdf(glm::dvec3(x, y, z));
        v(x, y, z) = float(-1000 + 1040 * 0.5 * (1 - std::erf(d / (0.6 * std::sqrt(2.0)))));
      }
  return v;
}

// The wall of a ball of 9 voxels radius at (24, 24, 24) seen from outside: the lumen is all
// around it, seeded at a corner.
WallMesh ball_wall() {
  const Volume<float> v = shape_volume([](glm::dvec3 p) { return glm::length(p - glm::dvec3(24)) - 9.0; });
  ExtractionParams q;
  q.seed = {1, 1, 1};
  return extract_wall(v, q);
}

}  // namespace

TEST(MeshExport, SphereAndTorusVerticesLieOnTheSurface) {
  const glm::dvec3 c{23.7, 24.2, 23.9};
  const std::vector<std::pair<const char*, std::function<double(glm::dvec3)>>> shapes = {
      {"sphere", [c](glm::dvec3 p) { return glm::length(p - c) - 11.0; }},
      {"torus", [c](glm::dvec3 p) { return std::hypot(std::hypot(p.x - c.x, p.y - c.y) - 12.0, p.z - c.z) - 5.0; }}};
  for (const auto& [name, sdf] : shapes) {
    const Volume<float> v = shape_volume(sdf);
    ExtractionParams q;
    q.seed = {2, 2, 2};  // air outside the shape
    const WallMesh m = extract_wall(v, q);
    ASSERT_GT(m.triangles.size(), 1000u) << name;
    EXPECT_LT(m.max_iso_error_hu, 1e-3) << name;
    double worst = 0;
    for (const auto& p : m.positions) worst = std::max(worst, std::abs(sdf(glm::dvec3(p))));
    // the iso-surface of the smoothed edge sits within 0.1 voxel of the analytic surface
    EXPECT_LT(worst, 0.1) << name;
    for (std::size_t i = 0; i < m.positions.size(); i += 97) {
      // normals point into the lumen (away from the tissue)
      const glm::dvec3 p(m.positions[i]);
      EXPECT_GT(sdf(p + glm::dvec3(m.normals[i]) * 0.5), 0.0) << name;
    }
    MeshStatistics st;
    (void)to_openmesh(m, &st);
    EXPECT_EQ(st.boundary_edges, 0u) << name;  // closed surfaces
  }
}

// Triangles wind so that their face normals point into the lumen, as the vertex normals do,
// also when the index-to-world map mirrors (det < 0: the phantom's frame, many DICOM series).
TEST(MeshExport, TrianglesWindWithTheNormalsInAMirroredFrameToo) {
  const glm::dvec3 c{23.7, 24.2, 23.9};
  Volume<float> v = shape_volume([c](glm::dvec3 p) { return glm::length(p - c) - 11.0; });
  for (bool mirror : {false, true}) {
    if (mirror) {
      v.geometry().direction[1] = glm::dvec3(0, -1, 0);
      v.geometry().origin = glm::dvec3(0, 47, 0);
    }
    ExtractionParams q;
    q.seed = v.geometry().index_to_world({2, 2, 2});
    const WallMesh m = extract_wall(v, q);
    ASSERT_GT(m.triangles.size(), 1000u);
    std::size_t agree = 0;
    for (const glm::uvec3& t : m.triangles) {
      const glm::dvec3 a(m.positions[t.x]), b(m.positions[t.y]), d(m.positions[t.z]);
      const glm::dvec3 n = glm::cross(b - a, d - a);
      agree += glm::dot(n, glm::dvec3(m.normals[t.x] + m.normals[t.y] + m.normals[t.z])) > 0;
    }
    EXPECT_GT(double(agree), 0.99 * double(m.triangles.size())) << (mirror ? "mirrored" : "identity");
  }
}

TEST(MeshExport, FormatsRoundTripThroughOpenMeshAndPlyKeepsTheProperties) {
  const auto dir = temp_dir();
  const WallMesh m = ball_wall();
  for (const char* name : {"m.ply", "m_bin.ply", "m.obj", "m.off", "m.stl"}) {
    const bool binary = std::string(name).find("bin") != std::string::npos;
    const MeshStatistics st = write_mesh(dir / name, m, {binary});
    OpenMeshWall back;
    OpenMesh::IO::Options opt = OpenMesh::IO::Options::VertexNormal;
    if (std::string(name).find(".ply") != std::string::npos) opt += OpenMesh::IO::Options::Custom;
    OpenMesh::VPropHandleT<float> k1;
    back.add_property(k1, "k1");
    ASSERT_TRUE(OpenMesh::IO::read_mesh(back, (dir / name).string(), opt)) << name;
    EXPECT_EQ(back.n_faces(), st.faces) << name;
    if (std::string(name).find(".ply") != std::string::npos) {
      EXPECT_EQ(back.n_vertices(), st.vertices);
      OpenMesh::VPropHandleT<float> read_k1;
      ASSERT_TRUE(back.get_property_handle(read_k1, "k1")) << name;
      const auto v0 = *back.vertices().begin();
      EXPECT_NEAR(back.property(read_k1, v0), m.k1[0], 1e-6) << name;
    }
  }
  EXPECT_EQ(files_in(dir).size(), 5u);  // no temporaries left
}

namespace {
// the 96 x 96 x 128 phantom at 1.5 mm and extraction parameters seeded in its lumen
struct SmallPhantom {
  Phantom ph{small_phantom_params()};
  Volume<std::uint16_t> v = ph.generate();
  ExtractionParams q = [this] {
    ExtractionParams e;
    e.seed = ph.poses().front().position;
    e.gravity = ph.gravity();
    return e;
  }();
};
}  // namespace

TEST(MeshExport, ThePhantomsAirFluidInterfaceDoesNotBecomeMesh) {
  SmallPhantom small;
  const Phantom& ph = small.ph;
  const Volume<std::uint16_t>& v = small.v;
  ExtractionParams q = small.q;
  q.classifier.mip_step_mm = 1.5;
  const WallMesh m = extract_wall(v, q);
  std::size_t under_fluid = 0, on_interface = 0;
  for (auto w : m.wall) under_fluid += w == std::uint8_t(Wall::Fluid);
  EXPECT_GT(under_fluid, 500u);  // the wall under fluid is there
  for (const auto& t : m.triangles) {
    bool on = true;
    for (int c = 0; c < 3; ++c) {
      const glm::dvec3 x(m.positions[t[c]]);
      on = on && std::abs(ph.height(x) - ph.fluid_level()) < 0.5 && ph.distance_to_mucosa(x) > 1.5;
    }
    on_interface += on;
  }
  EXPECT_LE(on_interface, m.triangles.size() / 1000) << on_interface << " of " << m.triangles.size();
}

TEST(MeshExport, TheMeshDoesNotDependOnTheNumberOfThreads) {
  SmallPhantom small;
  const Volume<std::uint16_t>& v = small.v;
  ExtractionParams q = small.q;
  q.threads = 1;
  const WallMesh one = extract_wall(v, q);
  ASSERT_GT(one.triangles.size(), 1000u);
  for (const unsigned threads : {2u, 5u}) {
    q.threads = threads;
    const WallMesh m = extract_wall(v, q);
    ASSERT_EQ(m.positions.size(), one.positions.size()) << threads;
    ASSERT_EQ(m.triangles.size(), one.triangles.size()) << threads;
    EXPECT_EQ(0, std::memcmp(m.positions.data(), one.positions.data(), m.positions.size() * sizeof(glm::vec3)));
    EXPECT_EQ(0, std::memcmp(m.triangles.data(), one.triangles.data(), m.triangles.size() * sizeof(glm::uvec3)));
    EXPECT_EQ(0, std::memcmp(m.k1.data(), one.k1.data(), m.k1.size() * sizeof(float)));
    EXPECT_EQ(m.reconstructed, one.reconstructed);
  }
}

TEST(MeshExport, BadInputsAreClearErrors) {
  const auto dir = temp_dir();
  Geometry g;
  g.size = {16, 16, 16};
  Volume<float> flat(g, -1000.0f);
  ExtractionParams q;
  q.seed = {8, 8, 8};
  EXPECT_THROW((void)extract_wall(flat, q), Error);  // no wall
  q.seed = {-50, 8, 8};
  EXPECT_THROW((void)extract_wall(flat, q), Error);  // seed outside
  Volume<float> tissue(g, 40.0f);
  q.seed = {8, 8, 8};
  EXPECT_THROW((void)extract_wall(tissue, q), Error);  // seed in tissue
  const WallMesh m = ball_wall();
  EXPECT_THROW((void)write_mesh(dir / "missing" / "m.ply", m), Error);
  EXPECT_THROW((void)write_mesh(dir / "m.vtk", m), Error);
  EXPECT_THROW((void)write_mesh(dir / "empty.ply", WallMesh{}), Error);
  EXPECT_TRUE(files_in(dir).empty());
}

// issue 15: a failed write (here: the file size limit, as a full disk) keeps the old file and
// leaves nothing behind; only regular files are replaced; the replaced file's mode is kept.
TEST(MeshExport, FailedWritesKeepTheOldFile) {
  const auto dir = temp_dir();
  const WallMesh m = ball_wall();
  for (const char* name : {"m.ply", "m.obj", "m.off", "m.stl"}) {
    write_file(dir / name, "the old mesh");
    std::filesystem::permissions(dir / name, std::filesystem::perms::owner_read | std::filesystem::perms::owner_write);
    struct rlimit old {};
    getrlimit(RLIMIT_FSIZE, &old);
    struct rlimit small = old;
    small.rlim_cur = 2000;
    auto previous = std::signal(SIGXFSZ, SIG_IGN);
    setrlimit(RLIMIT_FSIZE, &small);
    bool threw = false;
    try {
      (void)write_mesh(dir / name, m);
    } catch (const Error& e) {
      threw = true;
      EXPECT_NE(std::string(e.what()).find("the old file"), std::string::npos) << e.what();
    }
    setrlimit(RLIMIT_FSIZE, &old);
    std::signal(SIGXFSZ, previous);
    EXPECT_TRUE(threw) << name;
    EXPECT_EQ(read_file(dir / name), "the old mesh") << name;
    EXPECT_EQ(files_in(dir).size(), 1u) << name;  // no temporary left
    // a complete write replaces it and keeps its mode (0600)
    (void)write_mesh(dir / name, m);
    EXPECT_GT(std::filesystem::file_size(dir / name), 2000u);
    EXPECT_EQ(std::filesystem::status(dir / name).permissions() & std::filesystem::perms::all,
              std::filesystem::perms::owner_read | std::filesystem::perms::owner_write) << name;
    std::filesystem::remove(dir / name);
  }
  // a FIFO is not replaced by a regular file
  ASSERT_EQ(mkfifo((dir / "pipe.ply").c_str(), 0600), 0);
  EXPECT_THROW((void)write_mesh(dir / "pipe.ply", m), Error);
  EXPECT_EQ(std::filesystem::status(dir / "pipe.ply").type(), std::filesystem::file_type::fifo);
}
