#include <cstdio>
#include <iostream>
#include <variant>

#include <optional>

#include <filesystem>

#if ENDOCAST_WITH_DICOM
#include <endocast/io/dicom.hpp>
#endif
#include <endocast/analysis/intensity_check.hpp>
#include <endocast/analysis/statistics.hpp>
#include <endocast/analysis/tagging.hpp>
#include <endocast/detail/text.hpp>

#include "commands.hpp"
#include "input.hpp"

namespace endocast::cli {

namespace {
const char* help = R"(Usage: endocast info FILE|--phantom [options]

Prints the geometry, voxel type and intensity statistics of a volume.

Options:
  --tagging        also measure how the volume is tagged (tagging.hpp, docs/phantom.md): the
                   air and tissue peaks, the noise in open air, the air-over-fluid edges along
                   gravity (10-90 % rise), the fluid in the pools, their depths and levels
  --gravity X,Y,Z  gravity for --tagging (default: the phantom's; for a file, the index-axis
                   direction whose edges make the most level area)
)";
}  // namespace

int run_info(const Arguments& args) {
  if (args.has("gravity") && !args.has("tagging")) throw UsageError("--gravity is for --tagging");
#if ENDOCAST_WITH_DICOM
  if (std::error_code ec; args.positional().size() == 1 && std::filesystem::is_directory(args.positional()[0], ec)) {
    const std::vector<DicomSeries> all = list_dicom_series(args.positional()[0]);
    std::printf("series     %zu in %s (the CT series with the most slices is read; --series UID picks another)\n", all.size(),
                args.positional()[0].c_str());
    for (const DicomSeries& s : all)
      std::printf("  %s  %s, %zu slices of %u x %u, number %s, position %s, \"%s\"\n", s.uid.c_str(),
                  s.modality.empty() ? "?" : s.modality.c_str(), s.files.size(), s.columns, s.rows,
                  s.number.empty() ? "-" : s.number.c_str(), s.position.empty() ? "-" : s.position.c_str(), s.description.c_str());
  }
#endif
  const Input in = load_input(args);
  const Geometry& g = geometry(in.volume);
  const Rescale& r = rescale(in.volume);
  const Statistics s = std::visit([](const auto& v) { return compute_statistics(v); }, in.volume);
  std::printf("file       %s\n", in.name.c_str());
  std::printf("type       %s\n", std::string(voxel_type_name(voxel_type(in.volume))).c_str());
  std::printf("size       %llu x %llu x %llu voxels (%llu bytes)\n",
              static_cast<unsigned long long>(g.size.x), static_cast<unsigned long long>(g.size.y),
              static_cast<unsigned long long>(g.size.z),
              static_cast<unsigned long long>(g.voxel_count() * voxel_bytes(voxel_type(in.volume))));
  std::printf("spacing    %g x %g x %g mm\n", g.spacing.x, g.spacing.y, g.spacing.z);
  std::printf("extent     %g x %g x %g mm\n", g.extent_mm().x, g.extent_mm().y, g.extent_mm().z);
  std::printf("origin     (%g, %g, %g) mm\n", g.origin.x, g.origin.y, g.origin.z);
  std::printf("direction  (%g, %g, %g) (%g, %g, %g) (%g, %g, %g)\n", g.direction[0].x, g.direction[0].y,
              g.direction[0].z, g.direction[1].x, g.direction[1].y, g.direction[1].z, g.direction[2].x,
              g.direction[2].y, g.direction[2].z);
  std::printf("space      %s\n", g.has_patient_frame() ? "LPS (patient frame stated by the file)"
                                  : g.space.empty() ? "(not stated: coordinates taken as LPS)"
                                                    : (g.space + " (no patient orientation: coordinates taken as LPS)").c_str());
  std::printf("position   %s\n", g.patient_position ? patient_position_name(*g.patient_position)
                                                      : in.phantom ? (in.phantom->gravity().y > 0 ? "supine (phantom)" : "prone (phantom)")
                                                                   : "(not stated)");
  std::printf("rescale    HU = %g * stored + %g\n", r.slope, r.intercept);
  std::printf("stored     min %g, p1 %g, median %g, p99 %g, max %g, mean %.4g, stddev %.4g\n", s.min, s.p1,
              s.p50, s.p99, s.max, s.mean, s.stddev);
  std::printf("hash       %016llx (FNV-1a of the voxel bytes in memory)\n",
              static_cast<unsigned long long>(std::visit([](const auto& v) { return hash_voxels(v); }, in.volume)));
  if (s.non_finite) std::printf("non-finite %llu voxels (NaN or infinite)\n", static_cast<unsigned long long>(s.non_finite));
  if (args.has("tagging")) {
    std::optional<glm::dvec3> gravity;
    if (args.has("gravity")) gravity = args.vec3("gravity", {0, 1, 0});
    else if (in.phantom) gravity = in.phantom->gravity();
    const TaggingMeasurement m = std::visit([&](const auto& v) { return measure_tagging(v, gravity); }, in.volume);
    std::printf("gravity    (%.3g, %.3g, %.3g)%s, walked along index axis %d\n", m.gravity.x, m.gravity.y, m.gravity.z,
                m.gravity_found ? " (found: the direction with the most level area)" : "", m.axis);
    if (m.gravity_found) {
      const FluidGravity f = fluid_gravity(m);
      std::printf("from fluid %s (%s)\n", f.gravity ? "decisive" : "not decisive", f.reason.c_str());
      if (g.patient_position) {
        const glm::dvec3 s0 = gravity_lps(*g.patient_position);
        std::printf("stated     %s: gravity (%.3g, %.3g, %.3g)%s\n", patient_position_name(*g.patient_position), s0.x, s0.y, s0.z,
                    f.gravity && glm::dot(s0, *f.gravity) < 0.7071 ? ", more than 45 degrees from what the fluid shows: mislabelled?"
                                                                   : "");
      }
    }
    std::printf("peaks      air %.0f HU, soft tissue %.0f HU\n", m.air_hu, m.tissue_hu);
    std::printf("air noise  SD %.1f HU (robust, over %llu voxels in open air)\n", m.air_noise_sd_hu,
                static_cast<unsigned long long>(m.air_voxels));
    std::printf("edges      %zu air-over-fluid edges in levels; 10-90 %% rise median %.2f voxels (p10 %.2f, p90 %.2f), %.2f mm\n",
                m.edges, m.edge_width_voxels, m.edge_width_voxels_p10, m.edge_width_voxels_p90, m.edge_width_mm);
    std::printf("fluid      median %.0f HU, p10 %.0f, p90 %.0f (%llu voxels inside the pools)\n", m.fluid_hu, m.fluid_hu_p10,
                m.fluid_hu_p90, static_cast<unsigned long long>(m.fluid_voxels));
    std::printf("pools      depth median %.1f mm, max %.1f mm; %s:", m.pool_depth_mm, m.pool_depth_mm_max,
                detail::counted(m.levels.size(), "level").c_str());
    for (const FluidLevel& l : m.levels)
      std::printf(" [height %.2f mm, %.0f mm^2, %.0f %% flat%s]", l.height_mm, l.area_mm2, 100 * l.flat_share,
                  l.cut_by_border ? ", cut by the border" : "");
    std::printf("\n");
    if (!m.note.empty()) std::printf("note       %s\n", m.note.c_str());
    if (m.fluid_voxels == 0 && m.levels.empty())
      std::printf("warning    no tagged fluid found: nothing is cleansed, the picture is the plain first surface\n");
  } else {
    const IntensityCheck& check = in.intensity;  // run by load_input, which printed its warnings
    std::printf("HU check   air at %.0f HU, %.1f %% of the voxels below -400 HU, %.1f %% above +200 HU%s\n", check.air_peak_hu,
                100 * check.air_share, 100 * check.bright_share,
                check.looks_like_ct() ? ": looks like CT in HU" : ": does not look like CT in HU (the warning above says why)");
  }
  return 0;
}

Command info_command() {
  return {"info", "describe a volume file (or the phantom): geometry, type, intensities", help, true, {"gravity"}, {"tagging"}, run_info};
}

}  // namespace endocast::cli
