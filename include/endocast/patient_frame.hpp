#pragma once
/// @file patient_frame.hpp
/// @brief The world frame (LPS millimetres) and gravity from the patient's position.
///
/// endocast has one world frame: LPS, as DICOM, ITK and 3D Slicer use it: +x towards the
/// patient's left, +y posterior (towards the back), +z superior (towards the head). The readers
/// convert what a file states (NRRD `space`, MetaImage's ITK convention, DICOM, NIfTI's
/// qform/sform) into it, and `Geometry::space` then reads "left-posterior-superior"; an empty
/// `space` means the file stated no patient orientation, and its coordinates are taken as LPS
/// as they stand.
///
/// On the CT table gravity points to the side the patient lies on: supine (on the back) +y,
/// prone (on the belly) -y, left lateral decubitus (on the left side) +x, right decubitus -x.
/// The position does not depend on head-first or feet-first (HFS and FFS are both supine).

#include <cmath>
#include <optional>
#include <string>
#include <string_view>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "error.hpp"

namespace endocast {

/// The name `Geometry::space` carries once a reader has put a volume into the world frame.
inline constexpr const char* lps_space = "left-posterior-superior";

/// How the patient lies on the table.
enum class PatientPosition : unsigned char { Supine, Prone, LeftDecubitus, RightDecubitus };

/// A RAS vector or point in LPS: x and y negated (no negative zeros, which would print as -0).
constexpr glm::dvec3 ras_to_lps(const glm::dvec3& v) noexcept { return {0.0 - v.x, 0.0 - v.y, v.z}; }

/// "supine", "prone", "left-decubitus", "right-decubitus".
constexpr const char* patient_position_name(PatientPosition p) noexcept {
  switch (p) {
    case PatientPosition::Supine: return "supine";
    case PatientPosition::Prone: return "prone";
    case PatientPosition::LeftDecubitus: return "left-decubitus";
    case PatientPosition::RightDecubitus: return "right-decubitus";
  }
  return "?";
}

/// Parses a position: the names above, or DICOM's Patient Position (0018,5100) codes HFS, FFS
/// (supine), HFP, FFP (prone), HFDL, FFDL (left decubitus), HFDR, FFDR (right decubitus);
/// case-insensitive, surrounding blanks ignored. Returns nothing for anything else.
inline std::optional<PatientPosition> parse_patient_position(std::string_view text) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t' || text.back() == '\0')) text.remove_suffix(1);
  std::string t(text);
  for (char& c : t) c = static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
  if (t == "supine" || t == "hfs" || t == "ffs") return PatientPosition::Supine;
  if (t == "prone" || t == "hfp" || t == "ffp") return PatientPosition::Prone;
  if (t == "left-decubitus" || t == "hfdl" || t == "ffdl") return PatientPosition::LeftDecubitus;
  if (t == "right-decubitus" || t == "hfdr" || t == "ffdr") return PatientPosition::RightDecubitus;
  return std::nullopt;
}

/// Like `parse_patient_position`, but throws `Error` naming `source` and the accepted values.
inline PatientPosition patient_position_or_throw(std::string_view text, const std::string& source) {
  if (const auto p = parse_patient_position(text)) return *p;
  throw Error(source, "unknown patient position '" + std::string(text) +
                          "' (supine, prone, left-decubitus, right-decubitus, or DICOM's HFS, FFS, HFP, FFP, HFDL, "
                          "HFDR, FFDL, FFDR)");
}

/// Unit gravity in the world frame (LPS) for a patient position: supine (0, 1, 0), prone
/// (0, -1, 0), left decubitus (1, 0, 0), right decubitus (-1, 0, 0).
constexpr glm::dvec3 gravity_lps(PatientPosition p) noexcept {
  switch (p) {
    case PatientPosition::Supine: return {0.0, 1.0, 0.0};
    case PatientPosition::Prone: return {0.0, -1.0, 0.0};
    case PatientPosition::LeftDecubitus: return {1.0, 0.0, 0.0};
    case PatientPosition::RightDecubitus: return {-1.0, 0.0, 0.0};
  }
  return {0.0, 1.0, 0.0};
}

/// Gravity for a volume: an explicit vector (normalised; must be finite and non-zero) wins,
/// then the position, else supine. World frame (LPS). Throws `Error` for a zero or non-finite
/// explicit vector.
inline glm::dvec3 gravity_for(const std::optional<glm::dvec3>& explicit_gravity,
                              const std::optional<PatientPosition>& position) {
  if (explicit_gravity) {
    const double l = glm::length(*explicit_gravity);
    if (!std::isfinite(l) || l < 1e-9) throw Error("gravity", "the gravity vector must be finite and non-zero");
    return *explicit_gravity / l;
  }
  return gravity_lps(position.value_or(PatientPosition::Supine));
}

}  // namespace endocast
