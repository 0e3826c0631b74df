// DICOM series written by an independent writer (pydicom, tools/write-dicom-series) from the
// phantom read back through GDCM to the same patient positions and HU as the NRRD they came from.

#include <endocast/io/dicom.hpp>
#include <endocast/io/nrrd.hpp>
#include <endocast/phantom/phantom.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <string>
#include <sys/wait.h>

#include "io_test_util.hpp"

using namespace endocast;
using namespace endocast::test;

namespace {

const char* python() { return ENDOCAST_TEST_PYTHON; }

// tools/write-dicom-series NRRD DIR ARGS; returns its exit status
int write_series(const std::filesystem::path& nrrd, const std::filesystem::path& dir, const std::string& args) {
  const std::string cmd = std::string(python()) + " " + ENDOCAST_SOURCE_DIR "/tools/write-dicom-series " + args + " " +
                          nrrd.string() + " " + dir.string() + " > " + (dir.string() + ".log") + " 2>&1";
  const int rc = std::system(cmd.c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

struct Source {
  std::filesystem::path nrrd;
  Volume<std::uint16_t> volume;
};

// a small phantom (64 slices) as the NRRD the series are written from
Source phantom_source(const std::filesystem::path& dir, const char* preset) {
  PhantomParams p = phantom_preset(preset);
  p.size = {72, 72, 64}, p.spacing = {1.5, 1.5, 2.0}, p.noise_sigma_hu = 20;
  const Phantom ph(p);
  Source s{dir / (std::string(preset) + ".nrrd"), ph.generate()};
  s.volume.geometry().patient_position =
      ph.gravity().y > 0 ? PatientPosition::Supine : PatientPosition::Prone;  // what the scanner would record
  write_nrrd(s.nrrd, s.volume);
  return s;
}

// every voxel of the series lies on a voxel of the source, with the same HU
template <class T>
void expect_same_patient_voxels(const Volume<T>& dicom, const Volume<std::uint16_t>& source) {
  const Geometry& g = dicom.geometry();
  const Geometry& s = source.geometry();
  EXPECT_EQ(g.voxel_count(), s.voxel_count());
  EXPECT_TRUE(g.has_patient_frame());
  std::uint64_t checked = 0, mismatched = 0;
  for (std::uint64_t k = 0; k < g.size.z; ++k)
    for (std::uint64_t j = 0; j < g.size.y; j += 3)
      for (std::uint64_t i = 0; i < g.size.x; i += 5) {
        const glm::dvec3 w = g.index_to_world(glm::dvec3(i, j, k));
        const glm::dvec3 si = s.world_to_index(w);
        const glm::dvec3 r = glm::round(si);
        ASSERT_LT(glm::length(si - r), 1e-3) << "voxel " << i << "," << j << "," << k << " lies off the source grid";
        ASSERT_TRUE(s.contains_index(r));
        const double hu = dicom.rescale().to_hu(double(dicom(i, j, k)));
        const double want = source.rescale().to_hu(double(source(std::uint64_t(r.x), std::uint64_t(r.y), std::uint64_t(r.z))));
        ++checked;
        mismatched += std::abs(hu - want) > 1e-6;
      }
  EXPECT_GT(checked, 1000u);
  EXPECT_EQ(mismatched, 0u);
}

void expect_series_error_with(const std::filesystem::path& dir, const DicomReadOptions& o, const std::string& needle) {
  try {
    (void)read_dicom_series(dir, o);
    ADD_FAILURE() << "no error reading " << dir << " (expected '" << needle << "')";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}
void expect_series_error(const std::filesystem::path& dir, const std::string& needle) {
  try {
    (void)read_dicom_series(dir);
    ADD_FAILURE() << "no error reading " << dir << " (expected '" << needle << "')";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

}  // namespace

TEST(Dicom, SupineAndProneSeriesReadBackToTheSameVoxelsAndGravity) {
  const auto dir = temp_dir();
  for (const char* preset : {"clinical", "prone"}) {
    const Source src = phantom_source(dir, preset);
    const auto series = dir / (std::string(preset) + "_dicom");
    const std::string position = std::string(preset) == "prone" ? "HFP" : "FFS";
    ASSERT_EQ(write_series(src.nrrd, series, "--position " + position), 0);
    const AnyVolume any = read_dicom_series(series);
    const auto& v = std::get<Volume<std::uint16_t>>(any);
    expect_same_patient_voxels(v, src.volume);
    ASSERT_TRUE(v.geometry().patient_position.has_value());
    const glm::dvec3 g = gravity_lps(*v.geometry().patient_position);
    EXPECT_EQ(g, std::string(preset) == "prone" ? glm::dvec3(0, -1, 0) : glm::dvec3(0, 1, 0)) << preset;
    EXPECT_EQ(g, Phantom([&] {
                PhantomParams p = phantom_preset(preset);
                p.size = {72, 72, 64}, p.spacing = {1.5, 1.5, 2.0};
                return p;
              }()).gravity())
        << preset << ": the position the series states is the phantom's gravity";
  }
}

TEST(Dicom, ShuffledFilesOtherRescaleAndCompressionReadTheSame) {
  const auto dir = temp_dir();
  const Source src = phantom_source(dir, "clinical");
  ASSERT_EQ(write_series(src.nrrd, dir / "shuffled", "--shuffle 7"), 0);
  expect_same_patient_voxels(std::get<Volume<std::uint16_t>>(read_dicom_series(dir / "shuffled")), src.volume);
  ASSERT_EQ(write_series(src.nrrd, dir / "rescaled", "--rescale 0.5,-1024"), 0);
  const AnyVolume r = read_dicom_series(dir / "rescaled");
  EXPECT_EQ(rescale(r).slope, 0.5);
  EXPECT_EQ(rescale(r).intercept, -1024);
  expect_same_patient_voxels(std::get<Volume<std::uint16_t>>(r), src.volume);
  ASSERT_EQ(write_series(src.nrrd, dir / "signed", "--rescale 1,-1000"), 0);
  expect_same_patient_voxels(std::get<Volume<std::int16_t>>(read_dicom_series(dir / "signed")), src.volume);
  ASSERT_EQ(write_series(src.nrrd, dir / "rle", "--transfer-syntax rle"), 0);
  expect_same_patient_voxels(std::get<Volume<std::uint16_t>>(read_dicom_series(dir / "rle")), src.volume);
}

TEST(Dicom, CoronalAndSagittalSlicesKeepEveryVoxelsPosition) {
  const auto dir = temp_dir();
  const Source src = phantom_source(dir, "clinical");
  for (const char* orientation : {"coronal", "sagittal"}) {
    const auto series = dir / orientation;
    ASSERT_EQ(write_series(src.nrrd, series, std::string("--reorient ") + orientation), 0);
    const auto v = std::get<Volume<std::uint16_t>>(read_dicom_series(series));
    EXPECT_NE(v.geometry().size, src.volume.geometry().size) << orientation << ": other axes";
    expect_same_patient_voxels(v, src.volume);
  }
}

TEST(Dicom, TwoSeriesInOneFolderAreListedAndChosen) {
  const auto dir = temp_dir();
  const Source src = phantom_source(dir, "clinical");
  // a short second series: the first 20 slices
  Geometry g = src.volume.geometry();
  g.size.z = 20;
  Volume<std::uint16_t> part(g, src.volume.rescale());
  std::copy(src.volume.data(), src.volume.data() + part.voxel_count(), part.data());
  write_nrrd(dir / "part.nrrd", part);
  ASSERT_EQ(write_series(src.nrrd, dir / "two", "--series-number 1 --series-description full"), 0);
  ASSERT_EQ(write_series(dir / "part.nrrd", dir / "two", "--series-number 2 --series-uid-suffix 2 --series-description part"), 0);
  const std::vector<DicomSeries> list = list_dicom_series(dir / "two");
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(list[0].files.size(), 64u);
  EXPECT_EQ(list[1].files.size(), 20u);
  EXPECT_EQ(list[0].description, "full");
  EXPECT_EQ(geometry(read_dicom_series(dir / "two")).size.z, 64u);  // the largest by default
  DicomReadOptions o;
  o.series_uid = list[1].uid;
  expect_same_patient_voxels(std::get<Volume<std::uint16_t>>(read_dicom_series(dir / "two", o)), part);
  o.series_uid = "1.2.3.4";
  expect_series_error_with(dir / "two", o, "holds no series 1.2.3.4");
}

TEST(Dicom, GapsDuplicatesAndTiltAreRefusedWithTheirPositions) {
  const auto dir = temp_dir();
  const Source src = phantom_source(dir, "clinical");
  ASSERT_EQ(write_series(src.nrrd, dir / "gap", "--drop-slice 10"), 0);
  expect_series_error(dir / "gap", "(a missing slice)");
  ASSERT_EQ(write_series(src.nrrd, dir / "dup", "--duplicate-slice 5"), 0);
  expect_series_error(dir / "dup", "a duplicated slice");
  ASSERT_EQ(write_series(src.nrrd, dir / "tilt", "--tilt 12"), 0);
  expect_series_error(dir / "tilt", "gantry tilt");
  std::filesystem::create_directories(dir / "empty");
  write_file(dir / "empty" / "notes.txt", "not DICOM");
  expect_series_error(dir / "empty", "holds no DICOM image");
  expect_series_error(dir / "absent", "is not a folder");
}
