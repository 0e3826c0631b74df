// NIfTI-1 and NIfTI-2 files written byte by byte at the standard offsets, read back: geometry in
// LPS from the sform, the qform or pixdim alone, both byte orders, every datatype, rescale,
// units, gzip, and one Error naming the file for each kind of malformed header.

#include <endocast/io/nifti.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "io_test_util.hpp"

using namespace endocast;
using namespace endocast::test;

namespace {

/// A NIfTI file assembled field by field, in either version and byte order. Defaults: a 2x3x4
/// uint8 volume, pixdim 1, millimetres, no transform, no voxels (add them with `voxels`).
class NiftiFile {
public:
  explicit NiftiFile(int version = 1, Endian endian = Endian::Little)
      : v1_(version == 1), endian_(endian), head_(v1_ ? 352 : 544, '\0') {
    put<std::int32_t>(0, v1_ ? 348 : 540);
    if (v1_) std::memcpy(&head_[344], "n+1\0", 4);
    else std::memcpy(&head_[4], "n+2\0\r\n\032\n", 8);
    dims({3, 2, 3, 4});
    datatype(2, 8);
    for (std::size_t k = 0; k < 8; ++k) pixdim(k, 1.0);
    vox_offset(v1_ ? 352 : 544);
    units(2);
  }

  template <class T>
  NiftiFile& put(std::size_t offset, T v) {
    std::memcpy(&head_[offset], ordered(v).data(), sizeof(T));
    return *this;
  }
  NiftiFile& real(std::size_t off1, std::size_t off2, double v) {
    return v1_ ? put<float>(off1, static_cast<float>(v)) : put<double>(off2, v);
  }
  NiftiFile& code(std::size_t off1, std::size_t off2, int v) {
    return v1_ ? put<std::int16_t>(off1, static_cast<std::int16_t>(v)) : put<std::int32_t>(off2, v);
  }
  NiftiFile& dims(const std::vector<std::int64_t>& d) {
    for (std::size_t k = 0; k < 8; ++k) {
      const std::int64_t v = k < d.size() ? d[k] : 1;
      if (v1_) put<std::int16_t>(40 + 2 * k, static_cast<std::int16_t>(v));
      else put<std::int64_t>(16 + 8 * k, v);
    }
    return *this;
  }
  NiftiFile& datatype(int dt, int bitpix) {  // int16 in both versions
    put<std::int16_t>(v1_ ? 70 : 12, static_cast<std::int16_t>(dt));
    return put<std::int16_t>(v1_ ? 72 : 14, static_cast<std::int16_t>(bitpix));
  }
  NiftiFile& pixdim(std::size_t k, double v) { return real(76 + 4 * k, 104 + 8 * k, v); }
  NiftiFile& vox_offset(double v) {
    return v1_ ? put<float>(108, static_cast<float>(v)) : put<std::int64_t>(168, static_cast<std::int64_t>(v));
  }
  NiftiFile& scale(double slope, double inter) { return real(112, 176, slope).real(116, 184, inter); }
  NiftiFile& units(int u) {
    if (v1_) head_[123] = static_cast<char>(u);
    else put<std::int32_t>(500, u);
    return *this;
  }
  NiftiFile& qform(int c, double b, double cc, double d, glm::dvec3 offset) {
    code(252, 344, c);
    const double q[6] = {b, cc, d, offset.x, offset.y, offset.z};
    for (std::size_t k = 0; k < 6; ++k) real(256 + 4 * k, 352 + 8 * k, q[k]);
    return *this;
  }
  /// Rows of the sform: srow_x, srow_y, srow_z.
  NiftiFile& sform(int c, const double (&rows)[3][4]) {
    code(254, 348, c);
    for (std::size_t r = 0; r < 3; ++r)
      for (std::size_t k = 0; k < 4; ++k) real(280 + 16 * r + 4 * k, 400 + 32 * r + 8 * k, rows[r][k]);
    return *this;
  }
  NiftiFile& description(const std::string& s) {
    std::memcpy(&head_[v1_ ? 148 : 240], s.data(), std::min<std::size_t>(s.size(), 80));
    return *this;
  }
  NiftiFile& intent(int c, const std::string& name) {
    code(68, 504, c);
    std::memcpy(&head_[v1_ ? 328 : 508], name.data(), std::min<std::size_t>(name.size(), 16));
    return *this;
  }
  /// Appends a header extension (esize, ecode, payload padded to 16) and moves vox_offset past it.
  NiftiFile& extension(int ecode, const std::string& payload) {
    head_[v1_ ? 348 : 540] = 1;
    const std::size_t esize = (8 + payload.size() + 15) / 16 * 16;
    std::string ext(esize, '\0');
    std::memcpy(&ext[0], ordered(static_cast<std::int32_t>(esize)).data(), 4);
    std::memcpy(&ext[4], ordered(static_cast<std::int32_t>(ecode)).data(), 4);
    std::memcpy(&ext[8], payload.data(), payload.size());
    head_ += ext;
    return vox_offset(static_cast<double>(head_.size()));
  }
  template <class T>
  NiftiFile& voxels(const std::vector<T>& values) {
    data_.clear();
    for (const T& v : values) data_ += ordered(v);
    return *this;
  }
  [[nodiscard]] std::string bytes() const { return head_ + data_; }
  std::string& head() { return head_; }
  void write(const std::filesystem::path& p) const { write_file(p, bytes()); }

private:
  template <class T>
  std::string ordered(T v) const {
    std::string b(sizeof(T), '\0');
    std::memcpy(&b[0], &v, sizeof(T));
    if (endian_ != native_endian()) std::reverse(b.begin(), b.end());
    return b;
  }

  bool v1_;
  Endian endian_;
  std::string head_;
  std::string data_;
};

/// A 2x3x4 uint8 volume's voxels 0..23.
std::vector<std::uint8_t> ramp() {
  std::vector<std::uint8_t> v(24);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = static_cast<std::uint8_t>(i);
  return v;
}

void expect_vec_near(const glm::dvec3& a, const glm::dvec3& b, double tol, const char* what) {
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(a[i], b[i], tol) << what << "[" << i << "]";
}

glm::dvec3 lps_of(const glm::dvec3& ras) { return {-ras.x, -ras.y, ras.z}; }

/// Reading `path` throws an Error that names it and says `needle`.
void expect_nifti_error(const std::filesystem::path& path, const std::string& needle) {
  try {
    (void)read_nifti(path);
    ADD_FAILURE() << "no error for " << path << " (expected '" << needle << "')";
  } catch (const Error& e) {
    EXPECT_EQ(e.file(), path.string()) << e.what();
    EXPECT_NE(e.reason().find(needle), std::string::npos) << "expected '" << needle << "', got: " << e.what();
  }
}

constexpr double pi = 3.14159265358979323846;

}  // namespace

TEST(Nifti, SformWithRotationAndOffsetIsReadInLps) {
  const auto dir = temp_dir();
  // RAS matrix = Rz(30 deg) * Rx(20 deg) * diag(0.5, 0.75, 2), offset (10.5, -20.25, 30)
  const double cz = std::cos(pi / 6), sz = std::sin(pi / 6), cx = std::cos(pi / 9), sx = std::sin(pi / 9);
  const glm::dmat3 rz(glm::dvec3(cz, sz, 0), glm::dvec3(-sz, cz, 0), glm::dvec3(0, 0, 1));
  const glm::dmat3 rx(glm::dvec3(1, 0, 0), glm::dvec3(0, cx, sx), glm::dvec3(0, -sx, cx));
  const glm::dmat3 r = rz * rx;
  const glm::dvec3 spacing(0.5, 0.75, 2.0), offset(10.5, -20.25, 30.0);
  double rows[3][4];
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) rows[i][k] = r[k][i] * spacing[k];
    rows[i][3] = offset[i];
  }
  for (int version : {1, 2}) {
    SCOPED_TRACE(version);
    const double tol = version == 1 ? 2e-6 : 1e-12;  // NIfTI-1 stores floats
    const auto path = dir / ("s" + std::to_string(version) + ".nii");
    // a qform is present too: the sform wins
    NiftiFile(version).sform(2, rows).qform(1, 0, 0, 1, {1, 2, 3}).voxels(ramp()).write(path);
    const NiftiHeader h = read_nifti_header(path);
    EXPECT_EQ(h.version, version);
    EXPECT_EQ(h.transform, "sform");
    EXPECT_EQ(h.sform_code, 2);
    EXPECT_EQ(h.qform_code, 1);
    const auto any = read_nifti(path);
    const Geometry& g = geometry(any);
    EXPECT_EQ(g.size, glm::u64vec3(2, 3, 4));
    EXPECT_EQ(g.space, "left-posterior-superior");
    expect_vec_near(g.spacing, spacing, tol, "spacing");
    for (int a = 0; a < 3; ++a) expect_vec_near(g.direction[a], lps_of(r[a]), tol, "direction");
    expect_vec_near(g.origin, glm::dvec3(-10.5, 20.25, 30.0), tol, "origin");
    // any voxel: LPS world = flip(sform * index)
    const glm::dvec3 index(1, 2, 3);
    const glm::dvec3 ras(rows[0][0] * 1 + rows[0][1] * 2 + rows[0][2] * 3 + rows[0][3],
                         rows[1][0] * 1 + rows[1][1] * 2 + rows[1][2] * 3 + rows[1][3],
                         rows[2][0] * 1 + rows[2][1] * 2 + rows[2][2] * 3 + rows[2][3]);
    expect_vec_near(g.index_to_world(index), lps_of(ras), 10 * tol, "world");
    const auto& v = std::get<Volume<std::uint8_t>>(any);
    EXPECT_EQ(v(1, 2, 3), 1 + 2 * (2 + 3 * 3));
  }
}

TEST(Nifti, QformNinetyDegreeQuaternionAndNegativeQfac) {
  const auto dir = temp_dir();
  for (int version : {1, 2}) {
    SCOPED_TRACE(version);
    const double tol = version == 1 ? 1e-6 : 1e-12;
    const auto path = dir / ("q" + std::to_string(version) + ".nii");
    // 90 degrees about z: (a, b, c, d) = (cos 45, 0, 0, sin 45); qfac = pixdim[0] = -1; the
    // sform holds garbage but its code is 0
    const double garbage[3][4] = {{7, 7, 7, 7}, {7, 7, 7, 7}, {7, 7, 7, 7}};
    NiftiFile(version)
        .qform(1, 0, 0, std::sqrt(0.5), {5, 6, 7})
        .sform(0, garbage)
        .pixdim(0, -1)
        .pixdim(1, 0.5)
        .pixdim(2, 0.8)
        .pixdim(3, 2.5)
        .voxels(ramp())
        .write(path);
    const NiftiHeader h = read_nifti_header(path);
    EXPECT_EQ(h.transform, "qform");
    const Geometry& g = h.geometry;
    EXPECT_EQ(g.space, "left-posterior-superior");
    expect_vec_near(g.spacing, glm::dvec3(0.5, 0.8, 2.5), tol, "spacing");
    // RAS columns (0,1,0), (-1,0,0), (0,0,-1) (qfac flips k); LPS negates x and y
    expect_vec_near(g.direction[0], glm::dvec3(0, -1, 0), tol, "i");
    expect_vec_near(g.direction[1], glm::dvec3(1, 0, 0), tol, "j");
    expect_vec_near(g.direction[2], glm::dvec3(0, 0, -1), tol, "k");
    expect_vec_near(g.origin, glm::dvec3(-5, -6, 7), tol, "origin");
    // RAS of voxel (1,1,1): (0,0.5,0) + (-0.8,0,0) + (0,0,-2.5) + (5,6,7)
    expect_vec_near(g.index_to_world({1, 1, 1}), lps_of({4.2, 6.5, 4.5}), 10 * tol, "world");
    EXPECT_EQ(geometry(read_nifti(path)).direction, g.direction);
  }
  // (b, c, d) = (1, 0, 0): a = 0, 180 degrees about x: RAS diag(1, -1, -1); qfac 0 counts as 1
  const auto path = dir / "q180.nii";
  NiftiFile(1).qform(1, 1, 0, 0, {0, 0, 0}).pixdim(0, 0).voxels(ramp()).write(path);
  const Geometry g = read_nifti_header(path).geometry;
  expect_vec_near(g.direction[0], glm::dvec3(-1, 0, 0), 1e-12, "i");
  expect_vec_near(g.direction[1], glm::dvec3(0, 1, 0), 1e-12, "j");
  expect_vec_near(g.direction[2], glm::dvec3(0, 0, -1), 1e-12, "k");
}

TEST(Nifti, NoTransformUsesPixdimAndLeavesTheSpaceUnknown) {
  const auto dir = temp_dir();
  NiftiFile().pixdim(1, 0.5).pixdim(2, 0.625).pixdim(3, 0.75).voxels(ramp()).write(dir / "p.nii");
  const NiftiHeader h = read_nifti_header(dir / "p.nii");
  EXPECT_EQ(h.transform, "pixdim");
  EXPECT_EQ(h.geometry.space, "");
  EXPECT_EQ(h.geometry.spacing, glm::dvec3(0.5, 0.625, 0.75));
  EXPECT_EQ(h.geometry.origin, glm::dvec3(0, 0, 0));
  EXPECT_EQ(h.geometry.direction, glm::dmat3(1.0));
}

TEST(Nifti, BothByteOrdersOfBothVersionsReadTheSame) {
  const auto dir = temp_dir();
  std::vector<std::int16_t> values(24);
  for (std::size_t i = 0; i < values.size(); ++i) values[i] = static_cast<std::int16_t>(int(i) * 1234 - 15000);
  values[0] = std::numeric_limits<std::int16_t>::lowest();
  values[1] = std::numeric_limits<std::int16_t>::max();
  const double rows[3][4] = {{-0.5, 0, 0, 12}, {0, 0.75, 0, -3}, {0, 0, 1.25, 40}};
  for (int version : {1, 2})
    for (Endian endian : {Endian::Little, Endian::Big}) {
      const auto path = dir / ("v" + std::to_string(version) + (endian == Endian::Big ? "be" : "le") + ".nii");
      SCOPED_TRACE(path.string());
      NiftiFile(version, endian).datatype(4, 16).sform(1, rows).scale(1, -1024).voxels(values).write(path);
      const NiftiHeader h = read_nifti_header(path);
      EXPECT_EQ(h.endian, endian);
      EXPECT_EQ(h.version, version);
      EXPECT_EQ(h.vox_offset, version == 1 ? 352u : 544u);
      const auto any = read_nifti(path);
      const auto& v = std::get<Volume<std::int16_t>>(any);
      EXPECT_EQ(v.rescale(), (Rescale{1, -1024}));
      EXPECT_EQ(v.geometry().spacing, glm::dvec3(0.5, 0.75, 1.25));
      EXPECT_EQ(v.geometry().origin, glm::dvec3(-12, 3, 40));
      EXPECT_EQ(v.geometry().direction[0], glm::dvec3(1, 0, 0));
      EXPECT_EQ(v.geometry().direction[1], glm::dvec3(0, -1, 0));
      EXPECT_EQ(v.geometry().direction[2], glm::dvec3(0, 0, 1));
      EXPECT_TRUE(std::equal(values.begin(), values.end(), v.data()));
    }
}

namespace {

template <class T>
void expect_stored(const std::filesystem::path& dir, int code, std::vector<T> values) {
  for (Endian endian : {Endian::Little, Endian::Big}) {
    const auto path = dir / ("t" + std::to_string(code) + (endian == Endian::Big ? "be" : "le") + ".nii");
    SCOPED_TRACE(path.string());
    NiftiFile(2, endian)
        .datatype(code, int(8 * sizeof(T)))
        .dims({3, std::int64_t(values.size()), 1, 1})
        .voxels(values)
        .write(path);
    const auto any = read_nifti(path);
    ASSERT_TRUE(std::holds_alternative<Volume<T>>(any));
    const auto& v = std::get<Volume<T>>(any);
    EXPECT_EQ(std::memcmp(v.data(), values.data(), values.size() * sizeof(T)), 0);
  }
}

/// A converted datatype: every value reads back as static_cast<M>(value) (NaN as NaN).
template <class S, class M = float>
void expect_converted(const std::filesystem::path& dir, int code, const std::vector<S>& values) {
  for (int version : {1, 2})
    for (Endian endian : {Endian::Little, Endian::Big}) {
      const auto path = dir / ("c" + std::to_string(code) + "v" + std::to_string(version) +
                               (endian == Endian::Big ? "be" : "le") + ".nii");
      SCOPED_TRACE(path.string());
      NiftiFile(version, endian)
          .datatype(code, int(8 * sizeof(S)))
          .dims({3, 1, std::int64_t(values.size()), 1})
          .voxels(values)
          .write(path);
      EXPECT_EQ(read_nifti_header(path).datatype, code);
      EXPECT_EQ(read_nifti_header(path).type, voxel_type_of<M>());
      const auto any = read_nifti(path);
      ASSERT_TRUE(std::holds_alternative<Volume<M>>(any));
      const auto& v = std::get<Volume<M>>(any);
      for (std::size_t i = 0; i < values.size(); ++i) {
        if constexpr (std::is_floating_point_v<S>) {
          if (std::isnan(values[i])) {
            EXPECT_TRUE(std::isnan(v.data()[i])) << i;
            continue;
          }
        }
        EXPECT_EQ(v.data()[i], static_cast<M>(values[i])) << i;
      }
    }
}

}  // namespace

TEST(Nifti, StoredDatatypesKeepTheirType) {
  const auto dir = temp_dir();
  expect_stored<std::uint8_t>(dir, 2, {0, 1, 127, 128, 255});
  expect_stored<std::int16_t>(dir, 4, {-32768, -1, 0, 1, 32767});
  expect_stored<std::uint16_t>(dir, 512, {0, 1, 1024, 40000, 65535});
  expect_stored<float>(dir, 16, {-FLT_MAX, -1.5f, 0.0f, 1e-40f, 3.25f, FLT_MAX,
                                 std::numeric_limits<float>::infinity()});
}

TEST(Nifti, ConvertedDatatypesBecomeInt16OrFloat) {
  const auto dir = temp_dir();
  std::vector<std::int8_t> int8(256);
  for (int i = 0; i < 256; ++i) int8[static_cast<std::size_t>(i)] = static_cast<std::int8_t>(i - 128);
  expect_converted<std::int8_t, std::int16_t>(dir, 256, int8);
  expect_converted<std::int32_t>(dir, 8, {std::numeric_limits<std::int32_t>::lowest(), -16777217, -1, 0, 7,
                                          16777216, 16777217, 123456789, std::numeric_limits<std::int32_t>::max()});
  expect_converted<std::uint32_t>(dir, 768, {0u, 1u, 16777216u, 4000000000u, 4294967295u});
  const double inf = std::numeric_limits<double>::infinity();
  expect_converted<double>(dir, 64, {1.5, -1e-3, 0.1, 1e-300, -0.0, double(FLT_MAX), -double(FLT_MAX), inf, -inf,
                                     std::numeric_limits<double>::quiet_NaN()});
  // int8 is exact (as int16)
  NiftiFile().datatype(256, 8).dims({3, 2, 1, 1}).voxels(std::vector<std::int8_t>{-128, 127}).write(dir / "e.nii");
  const auto any = read_nifti(dir / "e.nii");
  EXPECT_EQ(std::get<Volume<std::int16_t>>(any).data()[0], -128);
  EXPECT_EQ(std::get<Volume<std::int16_t>>(any).data()[1], 127);
}

TEST(Nifti, Float64BeyondFloatRangeIsAnError) {
  const auto dir = temp_dir();
  NiftiFile().datatype(64, 64).dims({3, 3, 1, 1}).voxels(std::vector<double>{1.0, -2.0, -1e39}).write(dir / "big.nii");
  expect_nifti_error(dir / "big.nii", "voxel 2 holds the value -1e+39, beyond the range of float");
}

TEST(Nifti, UnsupportedDatatypesNameTheirCode) {
  const auto dir = temp_dir();
  const std::pair<int, const char*> refused[] = {{32, "datatype 32 (complex64) is not supported"},
                                                 {128, "datatype 128 (rgb24)"},
                                                 {1024, "datatype 1024 (int64)"},
                                                 {1280, "datatype 1280 (uint64)"},
                                                 {1, "datatype 1 (binary)"},
                                                 {0, "datatype 0 (unknown)"},
                                                 {77, "datatype 77 is not a NIfTI datatype code"}};
  for (const auto& [dt, needle] : refused) {
    const auto path = dir / ("d" + std::to_string(dt) + ".nii");
    NiftiFile().datatype(dt, 64).write(path);
    expect_nifti_error(path, needle);
  }
}

TEST(Nifti, SclSlopeAndInterceptBecomeTheRescale) {
  const auto dir = temp_dir();
  struct Case {
    double slope, inter;
    Rescale expected;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Case cases[] = {{2, -1024, {2, -1024}},  {0, 55, {1, 0}}, {nan, 55, {1, 0}},
                        {0.5, nan, {0.5, 0}},    {1, 0, {1, 0}}, {-1, 3000, {-1, 3000}}};
  int n = 0;
  for (const Case& c : cases) {
    const auto path = dir / ("r" + std::to_string(n++) + ".nii");
    NiftiFile(2).datatype(512, 16).scale(c.slope, c.inter).voxels(std::vector<std::uint16_t>(24, 7)).write(path);
    EXPECT_EQ(rescale(read_nifti(path)), c.expected) << path;
  }
  // NIfTI-1 stores floats: 0.1f is what the file says
  NiftiFile(1).scale(0.1, 0.25).voxels(ramp()).write(dir / "f.nii");
  EXPECT_EQ(read_nifti_header(dir / "f.nii").rescale, (Rescale{double(0.1f), 0.25}));
  NiftiFile(2).scale(std::numeric_limits<double>::infinity(), 0).voxels(ramp()).write(dir / "inf.nii");
  expect_nifti_error(dir / "inf.nii", "rescale");
  NiftiFile(2).datatype(16, 32).scale(1e300, 0).voxels(std::vector<float>(24, 1.0f)).write(dir / "huge.nii");
  expect_nifti_error(dir / "huge.nii", "infinite HU");
}

TEST(Nifti, SpatialUnitsBecomeMillimetres) {
  const auto dir = temp_dir();
  // metres (1), with the time unit bits (seconds, 8) set as well
  const double rows[3][4] = {{0.001, 0, 0, 0.1}, {0, 0.002, 0, 0.2}, {0, 0, 0.003, 0.3}};
  NiftiFile(2).sform(1, rows).units(1 | 8).voxels(ramp()).write(dir / "m.nii");
  const Geometry m = read_nifti_header(dir / "m.nii").geometry;
  expect_vec_near(m.spacing, glm::dvec3(1, 2, 3), 1e-12, "spacing");
  expect_vec_near(m.origin, glm::dvec3(-100, -200, 300), 1e-12, "origin");
  // microns (3), pixdim alone
  NiftiFile(1).pixdim(1, 500).pixdim(2, 250).pixdim(3, 1000).units(3).voxels(ramp()).write(dir / "u.nii");
  expect_vec_near(read_nifti_header(dir / "u.nii").geometry.spacing, glm::dvec3(0.5, 0.25, 1), 1e-12, "microns");
  // microns with a qform: offset too
  NiftiFile(1).qform(1, 0, 0, 0, {1000, 2000, -3000}).pixdim(1, 500).units(3).voxels(ramp()).write(dir / "q.nii");
  expect_vec_near(read_nifti_header(dir / "q.nii").geometry.origin, glm::dvec3(-1, -2, -3), 1e-12, "qoffset");
  // unknown (0): millimetres
  NiftiFile(1).pixdim(1, 2).units(0).voxels(ramp()).write(dir / "x.nii");
  EXPECT_EQ(read_nifti_header(dir / "x.nii").geometry.spacing.x, 2.0);
  NiftiFile(1).units(5).voxels(ramp()).write(dir / "bad.nii");
  expect_nifti_error(dir / "bad.nii", "unknown spatial unit code 5");
}

TEST(Nifti, TrailingDimensionsOfOneAreOneVolume) {
  const auto dir = temp_dir();
  NiftiFile(1).dims({4, 2, 3, 4, 1}).voxels(ramp()).write(dir / "d4.nii");
  EXPECT_EQ(geometry(read_nifti(dir / "d4.nii")).size, glm::u64vec3(2, 3, 4));
  NiftiFile(2).dims({5, 2, 3, 4, 1, 1}).voxels(ramp()).write(dir / "d5.nii");
  EXPECT_EQ(geometry(read_nifti(dir / "d5.nii")).size, glm::u64vec3(2, 3, 4));
  // dimensions past dim[0] are not looked at
  NiftiFile(1).dims({3, 2, 3, 4, 9, 9}).voxels(ramp()).write(dir / "d3.nii");
  EXPECT_EQ(geometry(read_nifti(dir / "d3.nii")).size, glm::u64vec3(2, 3, 4));
  NiftiFile(1).dims({4, 2, 3, 4, 3}).voxels(ramp()).write(dir / "t.nii");
  expect_nifti_error(dir / "t.nii", "dim[4] is 3 (dim[0] is 4): a series of volumes");
  NiftiFile(2).dims({5, 2, 3, 4, 1, 2}).voxels(ramp()).write(dir / "c.nii");
  expect_nifti_error(dir / "c.nii", "dim[5] is 2");
  NiftiFile(1).dims({2, 2, 3}).voxels(ramp()).write(dir / "2d.nii");
  expect_nifti_error(dir / "2d.nii", "dim[0] is 2: a 2D image");
  NiftiFile(1).dims({0, 2, 3, 4}).voxels(ramp()).write(dir / "z.nii");
  expect_nifti_error(dir / "z.nii", "dim[0] is 0, not 1 to 7");
  NiftiFile(1).dims({8, 2, 3, 4}).voxels(ramp()).write(dir / "e.nii");
  expect_nifti_error(dir / "e.nii", "dim[0] is 8, not 1 to 7");
}

TEST(Nifti, HeaderFieldsAndExtensions) {
  const auto dir = temp_dir();
  NiftiFile(1, Endian::Big)
      .description("colon CT, prone")
      .intent(1001, "HU")
      .extension(6, "a comment extension of some length")
      .voxels(ramp())
      .write(dir / "x.nii");
  const NiftiHeader h = read_nifti_header(dir / "x.nii");
  EXPECT_EQ(h.description, "colon CT, prone");
  EXPECT_EQ(h.intent_code, 1001);
  EXPECT_EQ(h.intent_name, "HU");
  EXPECT_EQ(h.vox_offset, 352u + 48u);
  EXPECT_EQ(h.datatype, 2);
  EXPECT_FALSE(h.compressed);
  const auto any = read_nifti(dir / "x.nii");
  const auto r = ramp();
  EXPECT_TRUE(std::equal(r.begin(), r.end(), std::get<Volume<std::uint8_t>>(any).data()));
  // an 80-character description fills the field without a NUL
  NiftiFile(2).description(std::string(80, 'd')).voxels(ramp()).write(dir / "d.nii");
  EXPECT_EQ(read_nifti_header(dir / "d.nii").description, std::string(80, 'd'));
  // the header is 348 bytes: vox_offset 348 (no extension flag) is accepted, and extra bytes after the voxels too
  NiftiFile f(1);
  f.head().resize(348);
  f.vox_offset(348).voxels(ramp());
  write_file(dir / "348.nii", f.bytes() + "tail");
  EXPECT_EQ(std::get<Volume<std::uint8_t>>(read_nifti(dir / "348.nii")).data()[23], 23);
}

TEST(Nifti, GzippedWholeFiles) {
  if (!detail::zlib_available) GTEST_SKIP() << "built without zlib";
  const auto dir = temp_dir();
  const double rows[3][4] = {{0, 0.5, 0, 1}, {0.75, 0, 0, 2}, {0, 0, -2, 3}};
  std::vector<std::uint16_t> u16(24);
  for (std::size_t i = 0; i < u16.size(); ++i) u16[i] = static_cast<std::uint16_t>(i * 2711);
  std::vector<double> f64(24);
  for (std::size_t i = 0; i < f64.size(); ++i) f64[i] = std::sin(double(i)) * 1000;
  for (int version : {1, 2})
    for (Endian endian : {Endian::Little, Endian::Big}) {
      const std::string tag = std::to_string(version) + (endian == Endian::Big ? "be" : "le");
      SCOPED_TRACE(tag);
      for (int dt : {512, 64}) {
        NiftiFile f(version, endian);
        f.sform(1, rows).extension(4, "xyz");
        if (dt == 512) f.datatype(512, 16).voxels(u16);
        else f.datatype(64, 64).voxels(f64);
        const std::string plain = f.bytes();
        const auto packed = detail::deflate_buffer(plain.data(), plain.size(), true, "test");
        const auto nii = dir / ("p" + tag + std::to_string(dt) + ".nii");
        const auto gz = dir / ("p" + tag + std::to_string(dt) + ".nii.gz");
        write_file(nii, plain);
        write_file(gz, std::string(packed.begin(), packed.end()));
        const NiftiHeader h = read_nifti_header(gz);
        EXPECT_TRUE(h.compressed);
        EXPECT_EQ(h.version, version);
        EXPECT_EQ(h.endian, endian);
        const auto a = read_nifti(nii), b = read_nifti(gz);
        EXPECT_EQ(geometry(a).direction, geometry(b).direction);
        EXPECT_EQ(geometry(a).origin, geometry(b).origin);
        EXPECT_EQ(geometry(a).spacing, geometry(b).spacing);
        if (dt == 512) {
          EXPECT_TRUE(std::equal(u16.begin(), u16.end(), std::get<Volume<std::uint16_t>>(b).data()));
        } else {
          for (std::size_t i = 0; i < f64.size(); ++i)
            EXPECT_EQ(std::get<Volume<float>>(b).data()[i], static_cast<float>(f64[i]));
        }
      }
    }
  // found by its content, whatever its name
  const std::string plain = NiftiFile(1).voxels(ramp()).bytes();
  const auto packed = detail::deflate_buffer(plain.data(), plain.size(), true, "test");
  const std::string gz(packed.begin(), packed.end());
  write_file(dir / "named.nii", gz);
  EXPECT_EQ(std::get<Volume<std::uint8_t>>(read_nifti(dir / "named.nii")).data()[5], 5);
  // truncated (the stream, or the data), corrupt, a bomb; bytes after the voxels are allowed
  write_file(dir / "cut.nii.gz", gz.substr(0, gz.size() - 12));
  expect_nifti_error(dir / "cut.nii.gz", "truncated");
  std::string corrupt = gz;
  for (std::size_t i = 12; i < corrupt.size() - 8; ++i) corrupt[i] = static_cast<char>(corrupt[i] ^ 0x5a);
  write_file(dir / "bad.nii.gz", corrupt);
  expect_nifti_error(dir / "bad.nii.gz", "corrupt");
  const std::string longer = NiftiFile(1).voxels(ramp()).bytes() + "extra";
  const auto packed_longer = detail::deflate_buffer(longer.data(), longer.size(), true, "test");
  write_file(dir / "long.nii.gz", std::string(packed_longer.begin(), packed_longer.end()));
  EXPECT_EQ(std::get<Volume<std::uint8_t>>(read_nifti(dir / "long.nii.gz")).data()[23], 23);
  const std::string shorter = NiftiFile(1).voxels(std::vector<std::uint8_t>(20)).bytes();
  const auto packed_shorter = detail::deflate_buffer(shorter.data(), shorter.size(), true, "test");
  write_file(dir / "short.nii.gz", std::string(packed_shorter.begin(), packed_shorter.end()));
  expect_nifti_error(dir / "short.nii.gz", "compressed data is truncated: it inflates to 372 bytes, the header needs 376");
  const std::string bomb = NiftiFile(2).datatype(16, 32).dims({3, 1024, 1024, 256}).bytes();
  const auto packed_bomb = detail::deflate_buffer(bomb.data(), bomb.size(), true, "test");
  write_file(dir / "bomb.nii.gz", std::string(packed_bomb.begin(), packed_bomb.end()));
  expect_nifti_error(dir / "bomb.nii.gz", "cannot hold");
  // a header that inflates short
  const std::string stub = plain.substr(0, 100);
  const auto packed_stub = detail::deflate_buffer(stub.data(), stub.size(), true, "test");
  write_file(dir / "stub.nii.gz", std::string(packed_stub.begin(), packed_stub.end()));
  expect_nifti_error(dir / "stub.nii.gz", "inflates to only 100 bytes");
}

TEST(Nifti, GzipWithoutZlibSaysHowToEnableIt) {
  if (detail::zlib_available) GTEST_SKIP() << "built with zlib";
  const auto dir = temp_dir();
  write_file(dir / "x.nii.gz", std::string("\x1f\x8b\x08\x00", 4) + std::string(40, 'z'));
  expect_nifti_error(dir / "x.nii.gz", "endocast::zlib");
}

TEST(Nifti, MalformedFilesGiveAnErrorNamingTheFile) {
  const auto dir = temp_dir();
  auto bad = [&](const std::string& name, const std::string& bytes, const std::string& needle) {
    write_file(dir / name, bytes);
    SCOPED_TRACE(name);
    expect_nifti_error(dir / name, needle);
  };
  const std::string good1 = NiftiFile(1).voxels(ramp()).bytes();
  const std::string good2 = NiftiFile(2).voxels(ramp()).bytes();
  // a valid file of the NIfTI version with `bytes` written over its header at `offset`
  auto patched = [](int version, std::size_t offset, const std::string& bytes) {
    NiftiFile f(version);
    std::memcpy(&f.head()[offset], bytes.data(), bytes.size());
    return f.voxels(ramp()).bytes();
  };
  bad("empty.nii", "", "not a NIfTI file");
  bad("zeros.nii", std::string(400, '\0'), "sizeof_hdr is 0");
  bad("text.nii", "hello, this is not an image at all, just some text.....", "sizeof_hdr");
  bad("short1.nii", good1.substr(0, 200), "truncated: it holds only 200 bytes, the NIfTI-1 header needs 348");
  bad("short2.nii", good2.substr(0, 400), "the NIfTI-2 header needs 540");
  {
    NiftiFile f(1);
    f.put<std::int32_t>(0, 349);
    bad("sizeof.nii", f.voxels(ramp()).bytes(), "sizeof_hdr is 349");
  }
  bad("analyze.nii", patched(1, 344, std::string("\0\0\0\0", 4)), "bad magic (an Analyze 7.5 header?)");
  bad("pair1.nii", patched(1, 344, std::string("ni1\0", 4)), "NIfTI .hdr/.img pairs are not supported; convert to .nii");
  bad("pair2.nii", patched(2, 4, std::string("ni2\0\r\n\032\n", 8)), ".hdr/.img pairs are not supported");
  bad("crlf.nii", patched(2, 4, std::string("n+2\0\n\032\n\0", 8)), "magic is damaged");
  bad("x.hdr", good1, "NIfTI .hdr/.img pairs are not supported; convert to .nii");
  bad("x.img", good1, ".hdr/.img pairs are not supported");
  bad("x.HDR.gz", good1, ".hdr/.img pairs are not supported");
  bad("negdim.nii", NiftiFile(1).dims({3, 2, -3, 4}).voxels(ramp()).bytes(), "dim[2] is -3: size of axis 1 is not positive");
  bad("zerodim.nii", NiftiFile(2).dims({3, 0, 3, 4}).voxels(ramp()).bytes(), "dim[1] is 0");
  bad("absurd.nii", NiftiFile(2).dims({3, 1, 1, std::int64_t{1} << 40}).bytes(), "absurd");
  bad("huge.nii", NiftiFile(2).dims({3, 1 << 20, 1 << 20, 1 << 20}).bytes(), "absurd");
  bad("beyond.nii", NiftiFile(1).vox_offset(4096).voxels(ramp()).bytes(), "vox_offset 4096 lies beyond the end of the file");
  bad("inside.nii", NiftiFile(1).vox_offset(100).voxels(ramp()).bytes(), "vox_offset 100 lies inside the 348-byte header");
  bad("inside2.nii", NiftiFile(2).vox_offset(0).voxels(ramp()).bytes(), "vox_offset 0 lies inside the 540-byte header");
  bad("frac.nii", NiftiFile(1).vox_offset(352.5).voxels(ramp()).bytes(), "vox_offset 352.5 is not a byte offset");
  bad("negoff.nii", NiftiFile(2).vox_offset(-16).voxels(ramp()).bytes(), "vox_offset -16 is negative");
  bad("truncated.nii", NiftiFile(1).voxels(std::vector<std::uint8_t>(23)).bytes(),
      "file is truncated: it holds 23 data bytes after vox_offset, the header needs 24");
  bad("truncf64.nii", NiftiFile(2).datatype(64, 64).voxels(std::vector<double>(23)).bytes(), "truncated");
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  bad("nanpix.nii", NiftiFile(1).pixdim(2, nan).voxels(ramp()).bytes(), "pixdim[2] is nan, not finite");
  bad("infpix.nii", NiftiFile(2).pixdim(3, -inf).voxels(ramp()).bytes(), "pixdim[3] is -inf, not finite");
  bad("zeropix.nii", NiftiFile(1).pixdim(1, 0).voxels(ramp()).bytes(), "spacing of axis 0");
  bad("negpix.nii", NiftiFile(1).qform(1, 0, 0, 0, {}).pixdim(3, -2).voxels(ramp()).bytes(), "spacing of axis 2");
  {
    const double rows[3][4] = {{1, 0, 0, 0}, {0, nan, 0, 0}, {0, 0, 1, 0}};
    bad("nansform.nii", NiftiFile(1).sform(1, rows).voxels(ramp()).bytes(), "sform srow_y[1] is nan, not finite");
  }
  {
    const double rows[3][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, inf}};
    bad("infsform.nii", NiftiFile(2).sform(1, rows).voxels(ramp()).bytes(), "sform srow_z[3] is inf");
  }
  {
    const double rows[3][4] = {{1, 0, 0, 0}, {0, 0, 0, 0}, {0, 0, 1, 0}};
    bad("zerocol.nii", NiftiFile(1).sform(1, rows).voxels(ramp()).bytes(), "sform column 1 is zero: the matrix is singular");
  }
  {
    const double rows[3][4] = {{1, 1, 0, 0}, {0, 0, 0, 0}, {0, 0, 1, 0}};
    bad("rank2.nii", NiftiFile(2).sform(1, rows).voxels(ramp()).bytes(), "sform matrix is singular");
  }
  bad("nanquat.nii", NiftiFile(1).qform(1, 0, nan, 0, {}).voxels(ramp()).bytes(), "quatern_c is nan, not finite");
  bad("infoff.nii", NiftiFile(2).qform(1, 0, 0, 0, {inf, 0, 0}).voxels(ramp()).bytes(), "qoffset_x is inf");
  bad("nanqfac.nii", NiftiFile(2).qform(1, 0, 0, 0, {}).pixdim(0, nan).voxels(ramp()).bytes(), "qfac");
  expect_nifti_error(dir / "absent.nii", "does not exist");
  std::filesystem::create_directories(dir / "folder.nii");
  expect_nifti_error(dir / "folder.nii", "not a regular file");
  // the header reader finds the same faults
  EXPECT_THROW((void)read_nifti_header(dir / "truncated.nii"), Error);
  EXPECT_THROW((void)read_nifti_header(dir / "nansform.nii"), Error);
}

// ---------------------------------------------------------------------------------------------
// Cross-check against an independent reader: VTK's vtkNIFTIImageReader (python3-vtk9). VTK maps
// its data coordinates (index * spacing, slices reversed when qfac is -1) to RAS by the qform or
// sform matrix it reports; endocast's LPS world of the same voxel, x and y negated, must agree.

namespace {

struct VtkView {
  double qfac = 1;
  glm::dvec3 spacing{1}, origin{0};
  std::vector<double> qform, sform;  // 16 numbers row by row, or empty
};

bool have_vtk() { return std::system("/usr/bin/python3 -c 'import vtk' >/dev/null 2>&1") == 0; }

VtkView vtk_view(const std::filesystem::path& path) {
  const std::string script =
      "import sys, vtk\n"
      "r = vtk.vtkNIFTIImageReader(); r.SetFileName(sys.argv[1]); r.Update()\n"
      "d = r.GetOutput()\n"
      "print(r.GetQFac()); print(*d.GetSpacing()); print(*d.GetOrigin())\n"
      "for m in (r.GetQFormMatrix(), r.GetSFormMatrix()):\n"
      "  print(*([m.GetElement(i, j) for i in range(4) for j in range(4)] if m else ['none']))\n";
  const auto py = path.parent_path() / "vtk_view.py";
  write_file(py, script);
  const std::string cmd = "/usr/bin/python3 '" + py.string() + "' '" + path.string() + "' 2>&1";
  std::FILE* pipe = ::popen(cmd.c_str(), "r");
  std::string out;
  char buf[512];
  while (pipe && std::fgets(buf, sizeof buf, pipe)) out += buf;
  if (pipe) ::pclose(pipe);
  std::istringstream in(out);
  VtkView v;
  in >> v.qfac >> v.spacing.x >> v.spacing.y >> v.spacing.z >> v.origin.x >> v.origin.y >> v.origin.z;
  for (auto* m : {&v.qform, &v.sform}) {
    std::string first;
    in >> first;
    if (first == "none" || first.empty()) continue;
    m->push_back(std::stod(first));
    for (int i = 1; i < 16; ++i) {
      double x = 0;
      in >> x;
      m->push_back(x);
    }
  }
  EXPECT_TRUE(in) << "VTK printed:\n" << out;
  return v;
}

/// endocast's LPS world of NIfTI voxel (i, j, k), and VTK's RAS of the same voxel.
void expect_same_world(const std::filesystem::path& path, bool use_sform) {
  const Geometry g = read_nifti_header(path).geometry;
  const VtkView vtk = vtk_view(path);
  const std::vector<double>& m = use_sform ? vtk.sform : vtk.qform;
  ASSERT_EQ(m.size(), 16u) << (use_sform ? "VTK found no sform" : "VTK found no qform");
  for (std::uint64_t k = 0; k < g.size.z; ++k)
    for (std::uint64_t j = 0; j < g.size.y; j += g.size.y - 1)
      for (std::uint64_t i = 0; i < g.size.x; i += g.size.x - 1) {
        const double kk = vtk.qfac < 0 ? double(g.size.z - 1 - k) : double(k);
        const glm::dvec3 p = vtk.origin + vtk.spacing * glm::dvec3(double(i), double(j), kk);
        glm::dvec3 ras;
        for (int r = 0; r < 3; ++r)
          ras[r] = m[std::size_t(4 * r)] * p.x + m[std::size_t(4 * r + 1)] * p.y + m[std::size_t(4 * r + 2)] * p.z +
                   m[std::size_t(4 * r + 3)];
        expect_vec_near(g.index_to_world(glm::dvec3(double(i), double(j), double(k))), lps_of(ras), 1e-4,
                        "world");
      }
}

}  // namespace

TEST(Nifti, AgreesWithVtkNiftiReader) {
  if (!have_vtk()) GTEST_SKIP() << "needs /usr/bin/python3 with VTK (python3-vtk9)";
  const auto dir = temp_dir();
  const double c = std::cos(0.3), s = std::sin(0.3);
  // qform: 0.3 rad about an oblique axis, qfac -1 and +1
  const glm::dvec3 axis = glm::normalize(glm::dvec3(1, 2, 3));
  const double ha = std::sin(0.15);
  for (double qfac : {-1.0, 1.0}) {
    const auto path = dir / (qfac < 0 ? "qneg.nii" : "qpos.nii");
    NiftiFile(1)
        .qform(1, axis.x * ha, axis.y * ha, axis.z * ha, {-90.5, 12.25, 33})
        .pixdim(0, qfac)
        .pixdim(1, 0.7)
        .pixdim(2, 0.9)
        .pixdim(3, 1.6)
        .voxels(ramp())
        .write(path);
    SCOPED_TRACE(path.string());
    expect_same_world(path, false);
  }
  // sform: rotation about y, anisotropic, with a left-handed flip, pixdim as the column lengths
  const double rows[3][4] = {{0.5 * c, 0, 2 * s, 17}, {0, -0.75, 0, -4}, {-0.5 * s, 0, 2 * c, 60}};
  NiftiFile(2).sform(1, rows).pixdim(0, -1).pixdim(1, 0.5).pixdim(2, 0.75).pixdim(3, 2).voxels(ramp()).write(
      dir / "s.nii");
  expect_same_world(dir / "s.nii", true);
}

TEST(Nifti, EveryDamagedHeaderByteGivesAVolumeOrAnError) {
  const auto dir = temp_dir();
  const double rows[3][4] = {{-0.5, 0, 0, 12}, {0, 0.75, 0, -3}, {0, 0, 1.25, 40}};
  for (int version : {1, 2}) {
    const std::string good = NiftiFile(version).datatype(4, 16).sform(1, rows).qform(1, 0, 0, 0.5, {1, 2, 3})
                                 .voxels(std::vector<std::int16_t>(24, 5)).bytes();
    const std::size_t header = version == 1 ? 352 : 544;
    int errors = 0;
    for (std::size_t i = 0; i < header; ++i)
      for (int x : {0x00, 0x01, 0x7f, 0x80, 0xff}) {
        std::string bytes = good;
        bytes[i] = static_cast<char>(x);
        const auto path = dir / "x.nii";
        write_file(path, bytes);
        try {
          (void)read_nifti(path);
        } catch (const Error& e) {
          EXPECT_EQ(e.file(), path.string());
          ++errors;
        }
      }
    EXPECT_GT(errors, 0);
  }
}

// ---------------------------------------------------------------------------------------------
// The writer (issue 29): what endocast writes, endocast and VTK read back in the same place.

namespace {

template <class T>
class NiftiWrite : public ::testing::Test {};
using WrittenTypes = ::testing::Types<std::uint8_t, std::int16_t, std::uint16_t, float>;
TYPED_TEST_SUITE(NiftiWrite, WrittenTypes, endocast::test::VoxelTypeNames);

/// The geometry read back within float32's rounding of the sform (6e-8 of each coordinate).
void expect_same_geometry(const Geometry& a, const Geometry& b, double tol = 1e-5) {
  EXPECT_EQ(a.size, b.size);
  EXPECT_EQ(b.space, lps_space);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(a.spacing[i], b.spacing[i], tol * a.spacing[i]) << "spacing " << i;
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(a.direction[i][j], b.direction[i][j], tol) << "direction " << i << j;
  }
  expect_vec_near(a.origin, b.origin, tol * 300, "origin");
}

std::string file_bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

}  // namespace

TYPED_TEST(NiftiWrite, ReadsBackTheVoxelsRescaleAndGeometryFromSformAndQform) {
  using T = TypeParam;
  const auto dir = temp_dir();
  const Volume<T> v = sample_volume<T>();
  for (const char* name : {"w.nii", "w.nii.gz"}) {
    if (std::string(name) == "w.nii.gz" && !detail::zlib_available) continue;
    SCOPED_TRACE(name);
    write_volume(dir / name, v);
    const AnyVolume back = read_volume(dir / name);
    ASSERT_TRUE(std::holds_alternative<Volume<T>>(back)) << "voxel type changed";
    const auto& b = std::get<Volume<T>>(back);
    EXPECT_EQ(std::memcmp(v.data(), b.data(), v.voxel_count() * sizeof(T)), 0) << "voxels differ";
    EXPECT_EQ(v.rescale(), b.rescale());
    expect_same_geometry(v.geometry(), b.geometry());
    const NiftiHeader h = read_nifti_header(dir / name);
    EXPECT_EQ(h.transform, "sform");
    EXPECT_EQ(h.compressed, std::string(name) == "w.nii.gz");
  }
  // the qform alone (sform_code set to 0) places every voxel where the sform does
  std::string bytes = file_bytes(dir / "w.nii");
  bytes[254] = bytes[255] = 0;
  write_file(dir / "q.nii", bytes);
  const NiftiHeader q = read_nifti_header(dir / "q.nii");
  EXPECT_EQ(q.transform, "qform");
  expect_same_geometry(v.geometry(), q.geometry);
}

TEST(NiftiWrite, HeaderFieldsAreTheStandardsForAnAxialLpsVolume) {
  // LPS identity, origin (10, 20, 30): RAS srow_x = (-0.7, 0, 0, -10), srow_y = (0, -0.8, 0, -20),
  // srow_z = (0, 0, 1.5, 30); the rotation diag(-1, -1, 1) is the quaternion (b, c, d) = (0, 0, 1)
  Geometry g;
  g.size = {4, 3, 2};
  g.spacing = {0.7, 0.8, 1.5};
  g.origin = {10, 20, 30};
  g.space = lps_space;
  const Volume<std::int16_t> v(g, std::int16_t(-1000));
  const auto path = temp_dir() / "axial.nii";
  write_nifti(path, v);
  const std::string b = file_bytes(path);
  ASSERT_EQ(b.size(), 352u + 24 * 2);
  auto f = [&](std::size_t at) { float x; std::memcpy(&x, b.data() + at, 4); return double(x); };
  auto i16 = [&](std::size_t at) { std::int16_t x; std::memcpy(&x, b.data() + at, 2); return int(x); };
  std::int32_t sizeof_hdr = 0;
  std::memcpy(&sizeof_hdr, b.data(), 4);
  EXPECT_EQ(sizeof_hdr, 348);
  EXPECT_EQ(b.substr(344, 4), std::string("n+1\0", 4));
  EXPECT_EQ(i16(40), 3);
  EXPECT_EQ(i16(42), 4);
  EXPECT_EQ(i16(44), 3);
  EXPECT_EQ(i16(46), 2);
  EXPECT_EQ(i16(70), 4);
  EXPECT_EQ(i16(72), 16);  // int16
  EXPECT_EQ(f(108), 352.0);
  EXPECT_EQ(f(112), 0.0);  // no rescale: "none"
  EXPECT_EQ(int(b[123]), 2);  // millimetres
  EXPECT_EQ(i16(252), 1);
  EXPECT_EQ(i16(254), 1);
  const double srow[12] = {-0.7, 0, 0, -10, 0, -0.8, 0, -20, 0, 0, 1.5, 30};
  for (std::size_t k = 0; k < 12; ++k) EXPECT_NEAR(f(280 + 4 * k), srow[k], 1e-6) << "srow " << k;
  EXPECT_NEAR(f(256), 0, 1e-7);
  EXPECT_NEAR(f(260), 0, 1e-7);
  EXPECT_NEAR(f(264), 1, 1e-7);
  EXPECT_NEAR(f(268), -10, 1e-6);
  EXPECT_NEAR(f(272), -20, 1e-6);
  EXPECT_NEAR(f(276), 30, 1e-6);
  EXPECT_EQ(f(76), 1.0);  // qfac
}

TEST(NiftiWrite, ReflectionsShearsAndTheDefaultFrame) {
  const auto dir = temp_dir();
  // a reflection (a left-handed index frame, as a DICOM series stored feet first): qfac -1
  Geometry g = awkward_geometry();
  g.direction[2] = -g.direction[2];
  write_nifti(dir / "flip.nii", Volume<float>(g, 1.0f));
  std::string bytes = file_bytes(dir / "flip.nii");
  float qfac = 0;
  std::memcpy(&qfac, bytes.data() + 76, 4);
  EXPECT_EQ(qfac, -1.0f);
  bytes[254] = bytes[255] = 0;
  write_file(dir / "flipq.nii", bytes);
  expect_same_geometry(g, read_nifti_header(dir / "flipq.nii").geometry);
  // a shear: no qform (a quaternion cannot hold it), the sform keeps it
  Geometry sheared = awkward_geometry();
  sheared.direction[1] = glm::normalize(glm::dvec3(0.2, 1, 0));
  write_nifti(dir / "shear.nii", Volume<float>(sheared, 1.0f));
  const std::string sb = file_bytes(dir / "shear.nii");
  EXPECT_EQ(sb[252], 0);
  expect_same_geometry(sheared, read_nifti_header(dir / "shear.nii").geometry);
  // the default frame (no orientation, origin 0, identity): both codes 0, the spacing alone
  Geometry plain;
  plain.size = {3, 3, 3};
  plain.spacing = {0.5, 0.6, 0.7};
  write_nifti(dir / "plain.nii", Volume<std::uint8_t>(plain, std::uint8_t(1)));
  const NiftiHeader p = read_nifti_header(dir / "plain.nii");
  EXPECT_EQ(p.transform, "pixdim");
  EXPECT_TRUE(p.geometry.space.empty());
  EXPECT_NEAR(p.geometry.spacing.z, 0.7, 1e-7);
}

TEST(NiftiWrite, WhatItCannotWriteIsAnErrorAndLeavesNoFile) {
  const auto dir = temp_dir();
  Geometry g;
  g.size = {40000, 1, 1};
  try {
    write_nifti(dir / "long.nii", Volume<std::uint8_t>(g, std::uint8_t(0)));
    ADD_FAILURE() << "no error for an axis beyond 32767";
  } catch (const Error& e) {
    EXPECT_NE(e.reason().find("beyond NIfTI-1's 32767"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "long.nii"));
  const Volume<float> v = sample_volume<float>();
  WriteOptions compressed;
  compressed.compress = true;
  EXPECT_THROW(write_volume(dir / "c.nii", v, compressed), Error);
  WriteOptions big;
  big.endian = Endian::Big;
  EXPECT_THROW(write_volume(dir / "b.nii", v, big), Error);
  EXPECT_FALSE(std::filesystem::exists(dir / "c.nii"));
  for (const auto& e : std::filesystem::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find(".endocast-"), std::string::npos) << "a temporary left: " << e.path();
}

TEST(NiftiWrite, AgreesWithVtkNiftiReader) {
  if (!have_vtk()) GTEST_SKIP() << "needs /usr/bin/python3 with VTK (python3-vtk9)";
  const auto dir = temp_dir();
  Geometry g = awkward_geometry();
  for (bool flipped : {false, true}) {
    if (flipped) g.direction[2] = -g.direction[2];
    const auto path = dir / (flipped ? "flipped.nii" : "w.nii");
    write_nifti(path, sample_volume<std::int16_t>(g));
    SCOPED_TRACE(path.string());
    expect_same_world(path, true);
    expect_same_world(path, false);
  }
}
