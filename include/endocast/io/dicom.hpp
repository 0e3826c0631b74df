#pragma once
/// @file io/dicom.hpp
/// @brief DICOM CT series from a folder, through GDCM (the optional endocast::dicom target;
/// Debian's libgdcm-dev). The core headers never include this one.
///
/// `list_dicom_series(folder)` scans a folder (recursively) and lists its image series;
/// `read_dicom_series(folder, options)` reads one: the given Series Instance UID, else the CT
/// series with the most slices. Slices are sorted along the slice normal by Image Position
/// (Patient) (file names and Instance Numbers are ignored); their spacing must be uniform (a
/// missing or duplicated slice is an error naming the positions around the gap); Rescale Slope
/// and Intercept become the `Rescale` (when they differ between slices the volume is converted to
/// float HU); Image Orientation (Patient) gives the direction, and Patient Position (0018,5100)
/// `Geometry::patient_position`. Gantry tilt (a tag that is not zero, or slice positions sheared
/// against the normal) and mixed orientations or sizes are refused with a clear message.
/// Compressed transfer syntaxes are decoded where GDCM can. Frame: DICOM's patient frame is
/// LPS, endocast's world frame, so coordinates are taken as they stand. Progress goes to a
/// `ReadProgress` on the calling thread.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <gdcmDirectory.h>
#include <gdcmImage.h>
#include <gdcmImageReader.h>
#include <gdcmScanner.h>
#include <gdcmTag.h>

#include "../detail/text.hpp"
#include "../error.hpp"
#include "../patient_frame.hpp"
#include "../volume.hpp"
#include "read_progress.hpp"

namespace endocast {

/// One image series found in a folder.
struct DicomSeries {
  std::string uid;          ///< Series Instance UID (0020,000E)
  std::string modality;     ///< (0008,0060), e.g. "CT"
  std::string description;  ///< Series Description (0008,103E)
  std::string number;       ///< Series Number (0020,0011)
  std::string position;     ///< Patient Position (0018,5100), e.g. "HFS"; may be empty
  std::uint32_t rows = 0, columns = 0;
  std::vector<std::filesystem::path> files;  ///< in scan order
};

/// Options of `read_dicom_series`.
struct DicomReadOptions {
  std::string series_uid;  ///< empty: the CT series with the most slices (any modality if none is CT)
};

namespace detail {

inline std::vector<double> dicom_numbers(const char* value, std::size_t n, const std::string& file, const char* what) {
  std::vector<double> out;
  if (!value) throw Error(file, std::string(what) + " is missing");
  std::string s(value);
  std::size_t pos = 0;
  while (out.size() < n) {
    const std::size_t end = std::min(s.find('\\', pos), s.size());
    std::string token(trim(std::string_view(s).substr(pos, end - pos)));
    while (!token.empty() && token.back() == '\0') token.pop_back();
    out.push_back(parse_double(token, file, what));
    if (end >= s.size()) break;
    pos = end + 1;
  }
  if (out.size() != n) throw Error(file, std::string(what) + " needs " + std::to_string(n) + " numbers");
  for (double v : out)
    if (!std::isfinite(v)) throw Error(file, std::string(what) + " is not finite");
  return out;
}

inline std::string dicom_text(const char* value) {
  if (!value) return {};
  std::string s(value);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\0')) s.pop_back();
  while (!s.empty() && s.front() == ' ') s.erase(s.begin());
  return s;
}

struct DicomTags {
  gdcm::Tag series{0x0020, 0x000e}, modality{0x0008, 0x0060}, description{0x0008, 0x103e},
      number{0x0020, 0x0011}, position{0x0018, 0x5100}, rows{0x0028, 0x0010}, columns{0x0028, 0x0011},
      ipp{0x0020, 0x0032}, iop{0x0020, 0x0037}, spacing{0x0028, 0x0030}, slope{0x0028, 0x1053},
      intercept{0x0028, 0x1052}, tilt{0x0018, 0x1120}, frames{0x0028, 0x0008};
};

}  // namespace detail

/// The image series in `folder` (searched recursively), largest first. Files that are not
/// DICOM are skipped. Throws `Error` when the folder does not exist or holds no DICOM image.
inline std::vector<DicomSeries> list_dicom_series(const std::filesystem::path& folder) {
  const std::string name = folder.string();
  std::error_code ec;
  if (!std::filesystem::is_directory(folder, ec)) throw Error(name, "is not a folder");
  gdcm::Directory dir;
  dir.Load(name, true);
  const detail::DicomTags t;
  gdcm::Scanner scanner;
  for (const gdcm::Tag& tag : {t.series, t.modality, t.description, t.number, t.position, t.rows, t.columns})
    scanner.AddTag(tag);
  if (!scanner.Scan(dir.GetFilenames())) throw Error(name, "the DICOM scan of the folder failed");
  std::map<std::string, DicomSeries> by_uid;
  for (const std::string& file : dir.GetFilenames()) {
    if (!scanner.IsKey(file.c_str())) continue;
    const std::string uid = detail::dicom_text(scanner.GetValue(file.c_str(), t.series));
    const char* rows = scanner.GetValue(file.c_str(), t.rows);
    if (uid.empty() || !rows) continue;  // not an image
    DicomSeries& s = by_uid[uid];
    if (s.files.empty()) {
      s.uid = uid;
      s.modality = detail::dicom_text(scanner.GetValue(file.c_str(), t.modality));
      s.description = detail::dicom_text(scanner.GetValue(file.c_str(), t.description));
      s.number = detail::dicom_text(scanner.GetValue(file.c_str(), t.number));
      s.position = detail::dicom_text(scanner.GetValue(file.c_str(), t.position));
      s.rows = static_cast<std::uint32_t>(std::atoi(detail::dicom_text(rows).c_str()));
      s.columns = static_cast<std::uint32_t>(std::atoi(detail::dicom_text(scanner.GetValue(file.c_str(), t.columns)).c_str()));
    }
    s.files.emplace_back(file);
  }
  if (by_uid.empty()) throw Error(name, "holds no DICOM image");
  std::vector<DicomSeries> out;
  for (auto& [uid, s] : by_uid) out.push_back(std::move(s));
  std::stable_sort(out.begin(), out.end(), [](const DicomSeries& a, const DicomSeries& b) {
    return a.files.size() > b.files.size();
  });
  return out;
}

/// Reads one CT series of `folder` into a volume (see the file comment). Throws `Error` naming
/// the folder or the slice file for every fault: no series, an unknown UID, a slice that cannot
/// be decoded, mixed sizes or orientations, gantry tilt, a missing or duplicated slice,
/// multi-frame or colour images.
inline AnyVolume read_dicom_series(const std::filesystem::path& folder, const DicomReadOptions& options = {}) {
  const std::string name = folder.string();
  const std::vector<DicomSeries> all = list_dicom_series(folder);
  const DicomSeries* chosen = nullptr;
  if (!options.series_uid.empty()) {
    for (const auto& s : all)
      if (s.uid == options.series_uid) chosen = &s;
    if (!chosen) throw Error(name, "holds no series " + options.series_uid + " (`endocast info " + name + "` lists them)");
  } else {
    for (const auto& s : all)
      if (!chosen && s.modality == "CT") chosen = &s;
    if (!chosen) chosen = &all.front();
  }
  const DicomSeries& series = *chosen;

  const detail::DicomTags t;
  gdcm::Scanner scanner;
  for (const gdcm::Tag& tag : {t.ipp, t.iop, t.spacing, t.slope, t.intercept, t.tilt, t.rows, t.columns, t.frames})
    scanner.AddTag(tag);
  std::vector<std::string> files;
  for (const auto& f : series.files) files.push_back(f.string());
  if (!scanner.Scan(files)) throw Error(name, "the DICOM scan of series " + series.uid + " failed");

  struct Slice {
    std::string file;
    glm::dvec3 position;
    double along = 0, slope = 1, intercept = 0;
  };
  std::vector<Slice> slices;
  std::vector<double> iop0, spacing0;
  for (const std::string& f : files) {
    const char* frames = scanner.GetValue(f.c_str(), t.frames);
    if (frames && std::atoi(detail::dicom_text(frames).c_str()) > 1)
      throw Error(f, "is a multi-frame image; endocast reads series of single-frame slices");
    if (const char* tilt = scanner.GetValue(f.c_str(), t.tilt); tilt && std::abs(std::atof(tilt)) > 1e-6)
      throw Error(f, "has a gantry tilt of " + detail::dicom_text(tilt) +
                         " degrees; resample the series to an orthogonal grid first (endocast does not shear volumes)");
    const auto iop = detail::dicom_numbers(scanner.GetValue(f.c_str(), t.iop), 6, f, "Image Orientation (Patient)");
    const auto sp = detail::dicom_numbers(scanner.GetValue(f.c_str(), t.spacing), 2, f, "Pixel Spacing");
    if (iop0.empty()) iop0 = iop, spacing0 = sp;
    for (std::size_t i = 0; i < 6; ++i)
      if (std::abs(iop[i] - iop0[i]) > 1e-4)
        throw Error(name, "series " + series.uid + " mixes slice orientations (" + f + " differs from the first slice)");
    for (std::size_t i = 0; i < 2; ++i)
      if (std::abs(sp[i] - spacing0[i]) > 1e-4 * spacing0[i])
        throw Error(name, "series " + series.uid + " mixes pixel spacings (" + f + " differs from the first slice)");
    if (std::atoi(detail::dicom_text(scanner.GetValue(f.c_str(), t.rows)).c_str()) != int(series.rows) ||
        std::atoi(detail::dicom_text(scanner.GetValue(f.c_str(), t.columns)).c_str()) != int(series.columns))
      throw Error(name, "series " + series.uid + " mixes slice sizes (" + f + " differs from the first slice)");
    const auto ipp = detail::dicom_numbers(scanner.GetValue(f.c_str(), t.ipp), 3, f, "Image Position (Patient)");
    Slice s{f, {ipp[0], ipp[1], ipp[2]}};
    if (const char* v = scanner.GetValue(f.c_str(), t.slope)) s.slope = detail::dicom_numbers(v, 1, f, "Rescale Slope")[0];
    if (const char* v = scanner.GetValue(f.c_str(), t.intercept))
      s.intercept = detail::dicom_numbers(v, 1, f, "Rescale Intercept")[0];
    slices.push_back(s);
  }
  const glm::dvec3 row(iop0[0], iop0[1], iop0[2]), col(iop0[3], iop0[4], iop0[5]);
  if (std::abs(glm::length(row) - 1) > 1e-3 || std::abs(glm::length(col) - 1) > 1e-3 || std::abs(glm::dot(row, col)) > 1e-3)
    throw Error(name, "Image Orientation (Patient) of series " + series.uid + " is not two orthogonal unit vectors");
  const glm::dvec3 normal = glm::normalize(glm::cross(row, col));
  for (Slice& s : slices) s.along = glm::dot(s.position, normal);
  std::sort(slices.begin(), slices.end(), [](const Slice& a, const Slice& b) { return a.along < b.along; });

  auto where = [](const Slice& s) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "(%.2f, %.2f, %.2f) mm", s.position.x, s.position.y, s.position.z);
    return std::string(buf);
  };
  double dz = 1.0;
  if (slices.size() > 1) {
    std::vector<double> gaps;
    for (std::size_t i = 1; i < slices.size(); ++i) gaps.push_back(slices[i].along - slices[i - 1].along);
    std::vector<double> sorted = gaps;
    std::nth_element(sorted.begin(), sorted.begin() + std::ptrdiff_t(sorted.size() / 2), sorted.end());
    dz = sorted[sorted.size() / 2];
    for (std::size_t i = 0; i < gaps.size(); ++i) {
      if (gaps[i] < 1e-3 * std::max(dz, 1e-3))
        throw Error(name, "series " + series.uid + " has two slices at " + where(slices[i + 1]) + " (" + slices[i].file +
                              " and " + slices[i + 1].file + "): a duplicated slice");
      if (std::abs(gaps[i] - dz) > 0.01 * dz + 1e-3)
        throw Error(name, "series " + series.uid + " is not uniformly spaced: " + std::to_string(gaps[i]) +
                              " mm between the slices at " + where(slices[i]) + " and " + where(slices[i + 1]) +
                              " where the others are " + std::to_string(dz) + " mm apart" +
                              (gaps[i] > 1.5 * dz ? " (a missing slice)" : ""));
    }
    for (const Slice& s : slices) {  // positions off the normal through the first: a tilted gantry
      const glm::dvec3 d = s.position - slices.front().position;
      if (glm::length(d - normal * glm::dot(d, normal)) > 0.01 * dz + 1e-3)
        throw Error(name, "series " + series.uid + " has slice positions sheared against the slice normal (gantry tilt "
                              "at " + where(s) + "); resample it to an orthogonal grid first");
    }
  }
  if (dz <= 0) throw Error(name, "series " + series.uid + " has no spacing between its slices");

  Geometry g;
  g.size = {series.columns, series.rows, slices.size()};
  g.spacing = {spacing0[1], spacing0[0], dz};  // Pixel Spacing is (between rows, between columns)
  g.direction = glm::dmat3(row, col, normal);
  g.origin = slices.front().position;
  g.space = lps_space;
  if (!series.position.empty()) g.patient_position = patient_position_or_throw(series.position, slices.front().file);
  bool same_rescale = true;
  for (const Slice& s : slices)
    same_rescale = same_rescale && s.slope == slices.front().slope && s.intercept == slices.front().intercept;

  const std::uint64_t per_slice = std::uint64_t{series.columns} * series.rows;
  detail::begin_read_progress(per_slice * 2 * slices.size());
  std::vector<char> buffer;
  AnyVolume result;
  bool is_signed = false;
  for (std::size_t k = 0; k < slices.size(); ++k) {
    gdcm::ImageReader reader;
    reader.SetFileName(slices[k].file.c_str());
    if (!reader.Read()) throw Error(slices[k].file, "cannot be read as a DICOM image (corrupt, or a transfer syntax GDCM cannot decode)");
    const gdcm::Image& image = reader.GetImage();
    const gdcm::PixelFormat& pf = image.GetPixelFormat();
    if (pf.GetSamplesPerPixel() != 1) throw Error(slices[k].file, "is not a greyscale image");
    if (pf.GetBitsAllocated() != 16 && pf.GetBitsAllocated() != 8)
      throw Error(slices[k].file, "has " + std::to_string(pf.GetBitsAllocated()) + " bits per pixel; endocast reads 8 and 16");
    if (image.GetDimension(0) != series.columns || image.GetDimension(1) != series.rows)
      throw Error(slices[k].file, "pixel data size differs from Rows and Columns");
    buffer.resize(image.GetBufferLength());
    if (buffer.size() != per_slice * (pf.GetBitsAllocated() / 8) || !image.GetBuffer(buffer.data()))
      throw Error(slices[k].file, "pixel data cannot be decoded");
    if (k == 0) {
      is_signed = pf.GetPixelRepresentation() == 1;
      const Rescale r{slices[0].slope, slices[0].intercept};
      if (!same_rescale) result = Volume<float>(g);
      else if (pf.GetBitsAllocated() == 8) result = Volume<std::uint8_t>(g, r);
      else if (is_signed) result = Volume<std::int16_t>(g, r);
      else result = Volume<std::uint16_t>(g, r);
      std::visit([&](const auto& v) { validate_rescale(v.rescale(), v.type(), name); }, result);
    } else if ((pf.GetPixelRepresentation() == 1) != is_signed) {
      throw Error(name, "series " + series.uid + " mixes signed and unsigned slices (" + slices[k].file + ")");
    }
    std::visit(
        [&](auto& v) {
          using T = typename std::decay_t<decltype(v)>::value_type;
          T* dst = v.data() + k * per_slice;
          if constexpr (std::is_same_v<T, float>) {
            for (std::uint64_t i = 0; i < per_slice; ++i) {
              double stored = 0;
              if (pf.GetBitsAllocated() == 8) stored = static_cast<unsigned char>(buffer[i]);
              else if (is_signed) { std::int16_t x; std::memcpy(&x, buffer.data() + 2 * i, 2); stored = x; }
              else { std::uint16_t x; std::memcpy(&x, buffer.data() + 2 * i, 2); stored = x; }
              dst[i] = static_cast<float>(slices[k].slope * stored + slices[k].intercept);
            }
          } else {
            std::memcpy(dst, buffer.data(), per_slice * sizeof(T));
          }
        },
        result);
    detail::advance_read_progress(per_slice * 2);
  }
  detail::end_read_progress();
  return result;
}

}  // namespace endocast
