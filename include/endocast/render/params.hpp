#pragma once
/// @file render/params.hpp
/// @brief What a frame asks of the ray program, whichever backend runs it: the plan (what a
/// scene needs; the rest is compiled out), the knobs (`RenderParams`, with the paper's values
/// and the rules that derive the others from a volume's tagging), and the plan a volume's
/// intensities call for.

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "../analysis/tagging.hpp"
#include "../error.hpp"
#include "../ray/hit_search.hpp"
#include "../ray/transition_classifier.hpp"
#include "../volume.hpp"

namespace endocast {

/// What a scene needs; unused parts are compiled out.
struct RenderPlan {
  bool fluid = true;      ///< tagged fluid present: classifier, partial-volume pass, second surface
  bool curvature = true;  ///< k1, k2 at the final surface (needs the Hessian)
};

/// Knobs of the ray program. Lengths in voxels of the mean spacing unless they say mm. A NaN
/// field is derived from the volume (`resolve_render_params`, docs/cleansing.md "Defaults");
/// `paper()` gives the paper's method with its fixed values.
struct RenderParams {
  static constexpr double derive = std::numeric_limits<double>::quiet_NaN();
  double iso_hu = derive;         ///< first surface: air -> soft tissue (derived: half way between the peaks)
  double second_iso_hu = derive;  ///< second surface: fluid -> soft tissue, falling (derived: half way
                                  ///< from the tissue peak to the pools' 10th percentile)
  bool half_maximum_wall = true;  ///< refine the second surface to the half maximum between the local
                                  ///< fluid and tissue (where the true wall lies whatever the fluid's HU)
  double tissue_hu = derive;      ///< soft tissue, for the half maximum (derived: the histogram's peak)
  bool junction_normals = true;   ///< at a fluid line (Levels), the wall's normal with the level edge's
                                  ///< gradient taken off (kernels/ray_program.inl, ray_junction)
  double wall_cap_hu = 440.0;     ///< the half maximum is capped here: under bright fluid the wall's
                                  ///< surface stays below the intensity that marks tagged fluid (+450 HU)
  double edge_width_mm = derive;  ///< 10-90 % rise of an air-fluid edge (derived: measured, tagging.hpp)
  double step_voxels = 0.5;       ///< march step
  bool skip_empty_space = true;   ///< leave out the march samples the bricks prove cannot hold the
                                  ///< crossing (the same brackets either way; off: every grid sample)
  Refinement refinement = Refinement::Bisection;
  int refine_steps = 10;
  double max_distance_mm = 250.0;
  TransitionParams classifier;
  int k = 12;                     ///< partial-volume steps at normal incidence: s = floor(k |N.D|)
  double pv_step_voxels = 0.5;    ///< between tricubic samples of the partial-volume pass
  int subsamples = 4;             ///< linear sub-samples between successive tricubic samples
  double tf_centre_hu = 40.0;     ///< the 2D transfer function renders soft tissue ...
  double tf_half_width_hu = 250.0;
  double tf_gradient_lo = derive; ///< ... fading out between these gradient magnitudes (HU/mm)
  double tf_gradient_hi = derive;
  double tf_opacity_per_mm = 2.0; ///< opacity density at the transfer function's peak
  double full_opacity = 0.95;
  glm::dvec3 gravity{0.0, 1.0, 0.0};  ///< world (LPS) unit; +y posterior: supine (patient_frame.hpp)

  /// The paper's method: fixed thresholds (-500, +300 HU), the paper's classifier, no half maximum.
  static RenderParams paper() {
    RenderParams q;
    q.iso_hu = -500.0, q.second_iso_hu = 300.0;
    q.half_maximum_wall = false;
    q.tissue_hu = 40.0, q.edge_width_mm = 1.6;
    q.tf_gradient_lo = 150.0, q.tf_gradient_hi = 400.0;
    q.classifier = TransitionParams::paper();
    return q;
  }

  /// True when every derivable field is set (nothing left to derive from the volume).
  [[nodiscard]] bool resolved() const noexcept {
    for (double v : {iso_hu, second_iso_hu, tissue_hu, edge_width_mm, tf_gradient_lo, tf_gradient_hi, classifier.mip_lo_hu,
                     classifier.mip_hi_hu, classifier.gradient_lo, classifier.gradient_hi, classifier.mip_step_mm,
                     classifier.film_lo_hu, classifier.film_hi_hu})
      if (std::isnan(v)) return false;
    return true;
  }

  /// Throws `Error` naming the first bad field; NaN (derive) fields pass.
  void validate() const {
    auto bad = [](const std::string& what) { throw Error("render parameters", what); };
    auto finite_or_derive = [](double v) { return std::isnan(v) || std::isfinite(v); };
    for (double v : {iso_hu, second_iso_hu, tissue_hu, tf_gradient_lo, tf_gradient_hi, classifier.mip_lo_hu, classifier.mip_hi_hu,
                     classifier.gradient_lo, classifier.gradient_hi, classifier.film_lo_hu, classifier.film_hi_hu})
      if (!finite_or_derive(v)) bad("thresholds and cue edges must be finite");
    if (!(std::isnan(edge_width_mm) || (edge_width_mm > 0 && edge_width_mm < 100))) bad("edge width must be in (0, 100) mm");
    if (!(std::isnan(classifier.mip_step_mm) || (classifier.mip_step_mm > 0 && classifier.mip_step_mm < 100)))
      bad("MIP step must be in (0, 100) mm");
    if (classifier.mip_samples < 1 || classifier.mip_samples > 64) bad("MIP samples n must be 1..64");
    if (!(classifier.level_tolerance_voxels > 0 && classifier.level_tolerance_voxels <= 16)) bad("level tolerance must be in (0, 16] voxels");
    if (!(classifier.decide_lo >= 0 && classifier.decide_hi <= 1 && classifier.decide_lo <= classifier.decide_hi))
      bad("decision ramp must satisfy 0 <= decide_lo <= decide_hi <= 1");
    for (double w : {classifier.w_gradient, classifier.w_gravity})
      if (!(w >= 0 && w <= 1)) bad("cue weights must be 0..1");
    if (!(step_voxels > 0.01 && step_voxels <= 4)) bad("step must be in (0.01, 4] voxels");
    if (!(pv_step_voxels > 0.01 && pv_step_voxels <= 4)) bad("partial-volume step must be in (0.01, 4] voxels");
    if (refine_steps < 0 || refine_steps > 60) bad("refinement steps must be 0..60");
    if (k < 0 || k > 256) bad("k must be 0..256");
    if (subsamples < 0 || subsamples > 64) bad("sub-samples must be 0..64");
    if (!(max_distance_mm > 0 && max_distance_mm < 1e5)) bad("maximum distance must be in (0, 1e5) mm");
    if (!(glm::length(gravity) > 0.5)) bad("gravity must be a non-zero vector");
  }
};

/// Fills the NaN (derive) fields of `q` from a tagging measurement of the volume (tagging.hpp)
/// and its geometry; what the measurement lacks (no air peak, no pools) falls back to the
/// paper's values. The rules (docs/cleansing.md "Defaults"), with T the tissue peak, F10 and F50
/// the pools' 10th percentile and median, A the air peak, W the air-fluid edge's 10-90 % rise:
/// iso (A + T) / 2; second iso T + 0.35 (F10 - T); MIP edges T + 0.25 / 0.6 (F10 - T), film
/// edges T + 0.3 / 0.6 (MIP low edge - T), MIP step
/// half the mean spacing; cue gradient edges 0.45 / 0.75 and transfer-function gradient edges
/// 0.15 / 0.4 of (F50 - A) / W HU/mm.
inline RenderParams resolve_render_params(RenderParams q, const TaggingMeasurement& m, const Geometry& g) {
  const RenderParams paper = RenderParams::paper();
  const double mean_spacing = (g.spacing.x + g.spacing.y + g.spacing.z) / 3.0;
  const double air = std::isfinite(m.air_hu) ? m.air_hu : -1000.0;
  const double tissue = std::isfinite(m.tissue_hu) ? m.tissue_hu : 40.0;
  const bool pools = m.has_levels() && std::isfinite(m.fluid_hu_p10) && m.fluid_hu_p10 > tissue + 150.0;
  const double f10 = m.fluid_hu_p10, f50 = m.fluid_hu;
  const double width = pools && std::isfinite(m.edge_width_mm) ? m.edge_width_mm : 2.2 * mean_spacing;
  const double slope = ((pools ? f50 : 800.0) - air) / width;  // HU/mm across an air-fluid edge
  auto set = [](double& field, double value) {
    if (std::isnan(field)) field = value;
  };
  set(q.iso_hu, std::round(0.5 * (air + tissue)));
  set(q.tissue_hu, tissue);
  set(q.edge_width_mm, width);
  set(q.second_iso_hu, pools ? std::round(tissue + 0.35 * (f10 - tissue)) : paper.second_iso_hu);
  set(q.classifier.mip_lo_hu, pools ? std::round(tissue + 0.25 * (f10 - tissue)) : paper.classifier.mip_lo_hu);
  set(q.classifier.mip_hi_hu, pools ? std::round(tissue + 0.6 * (f10 - tissue)) : paper.classifier.mip_hi_hu);
  set(q.classifier.gradient_lo, std::round(0.45 * slope));
  set(q.classifier.gradient_hi, std::round(0.75 * slope));
  set(q.classifier.mip_step_mm, 0.5 * mean_spacing);
  const double mip_lo = q.classifier.mip_lo_hu;
  set(q.classifier.film_lo_hu, std::round(tissue + 0.3 * (mip_lo - tissue)));
  set(q.classifier.film_hi_hu, std::round(tissue + 0.6 * (mip_lo - tissue)));
  set(q.tf_gradient_lo, std::round(0.15 * slope));
  set(q.tf_gradient_hi, std::round(0.4 * slope));
  return q;
}

/// Derives the plan from the volume's intensities: fluid when more than `min_fraction` of the
/// voxels reach the classifier's upper MIP edge (tagged material; +300 HU when that edge is
/// still to be derived), curvature as asked.
template <class V>
RenderPlan plan_from_histogram(const V& volume, const TransitionParams& classifier = {}, bool curvature = true,
                               double min_fraction = 1e-4) {
  const auto v = const_view(volume);
  const double stored = v.rescale().from_hu(std::isnan(classifier.mip_hi_hu) ? 300.0 : classifier.mip_hi_hu);
  std::uint64_t count = 0;
  for (std::uint64_t i = 0; i < v.voxel_count(); ++i) count += double(v.data()[i]) >= stored;
  return {double(count) > min_fraction * double(v.voxel_count()), curvature};
}

}  // namespace endocast
