#pragma once
/// @file transition_classifier.hpp
/// @brief The probability that a first hit is the partial-volume layer between air and tagged
/// fluid rather than the air-tissue wall (section 3.2 of the paper), from the maximum
/// intensity behind the surface, the gradient magnitude and the alignment of the normal with
/// gravity. The shared kernel kernels/transition_classifier.inl, as the GLSL emitter writes it.
///
/// p = c_mip * (1 - w_gradient (1 - c_gradient)) * (1 - w_gravity (1 - c_gravity)), each cue a
/// clamped linear ramp between two edges. The MIP cue gates: no high intensity within
/// `mip_samples` * `mip_step_mm` behind the surface, no fluid (p = 0). The gradient and gravity
/// cues lower p where the boundary is soft or tilted. Units: HU, HU/mm, mm. NaN cues count as
/// no evidence (a NaN MIP gives p = 0).

#include <cstdint>
#include <limits>

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "../kernels/shared_kernels.hpp"
#include "hit_search.hpp"

namespace endocast {

/// How p is found. `Paper`: the three cues with fixed edges, blended as the paper does.
/// `Levels` (the default): the volume's measured fluid levels (tagging.hpp) decide where the
/// evidence is clear, the cues (with edges derived from the volume) elsewhere, and p is decided
/// through [decide_lo, decide_hi] rather than blended.
enum class ClassifierMode : std::uint8_t { Paper = 0, Levels = 1 };

/// Parameters of the classifier. A NaN field is derived from the volume when a renderer
/// resolves its parameters (`CleansingRenderer::resolve`, docs/cleansing.md "Defaults"):
/// the MIP and film edges from the tissue peak and the pools' 10th percentile, the gradient edges from
/// the measured air-fluid edge (HU per mm of its 10-90 % rise), the MIP step from the spacing.
/// `paper()` gives the fixed values of the paper's method (12-bit CT, fluid +500..+1200 HU,
/// voxels near 0.7 mm).
struct TransitionParams {
  ClassifierMode mode = ClassifierMode::Levels;
  double mip_lo_hu = std::numeric_limits<double>::quiet_NaN();   ///< below: no tagged material behind
  double mip_hi_hu = std::numeric_limits<double>::quiet_NaN();   ///< above: tagged material for sure
  double gradient_lo = std::numeric_limits<double>::quiet_NaN(); ///< HU/mm: p lowered below
  double gradient_hi = std::numeric_limits<double>::quiet_NaN(); ///< HU/mm: an air-fluid edge
  double align_lo = 0.3;           ///< dot(normal, up) below which the gravity cue is 0
  double align_hi = 0.9;           ///< ... and above which it is 1
  double w_gradient = 0.5;         ///< how much a soft edge lowers p (0: ignored)
  double w_gravity = 0.5;          ///< how much a tilted normal lowers p (0: ignored)
  int mip_samples = 5;             ///< n samples behind the surface (the paper: 4-6 voxel layers)
  double mip_step_mm = std::numeric_limits<double>::quiet_NaN();  ///< spacing of the MIP samples
  double level_tolerance_voxels = 1.5;  ///< Levels: a hit this close to a level plane (voxels along gravity) lies on it
  double film_lo_hu = std::numeric_limits<double>::quiet_NaN();  ///< Levels: on a level, a MIP above this ...
  double film_hi_hu = std::numeric_limits<double>::quiet_NaN();  ///< ... ramping to this is fluid, however thin
  double decide_lo = 0.35;         ///< Levels: p below this becomes 0 ...
  double decide_hi = 0.65;         ///< ... above this 1, linear between

  /// The paper's classifier with its fixed cue edges.
  static TransitionParams paper() {
    TransitionParams q;
    q.mode = ClassifierMode::Paper;
    q.mip_lo_hu = 250.0, q.mip_hi_hu = 450.0;
    q.gradient_lo = 500.0, q.gradient_hi = 900.0;  // air-tissue about 700 HU/mm, air-fluid 950 on the paper phantom
    q.mip_step_mm = 0.8;
    q.film_lo_hu = 100.0, q.film_hi_hu = 150.0;  // not used by the paper's mode; set so nothing is left to derive
    return q;
  }
};

/// p from the three cues.
template <class real>
real transition_probability(real mip_hu, real gradient_hu_per_mm, real up_alignment, const TransitionParams& q) {
  detail::shared::SharedKernels<real, void> k{};
  return k.endocast_transition_probability(mip_hu, gradient_hu_per_mm, up_alignment, real(q.mip_lo_hu), real(q.mip_hi_hu),
                                           real(q.gradient_lo), real(q.gradient_hi), real(q.align_lo),
                                           real(q.align_hi), real(q.w_gradient), real(q.w_gravity));
}

/// The cues and p at a hit point of a field in HU over world mm: MIP along -normal (into the
/// wall), |gradient|, and dot(normal, up). `normal` is the unit normal towards the viewer.
template <class real, class Field>
real classify_transition(const Field& field_hu, const glm::vec<3, real>& point, const glm::vec<3, real>& normal,
                         real gradient_hu_per_mm, const glm::vec<3, real>& up, const TransitionParams& q) {
  const real mip = max_along(field_hu, point, -normal, real(q.mip_step_mm), q.mip_samples);
  return transition_probability(mip, gradient_hu_per_mm, glm::dot(normal, up), q);
}

/// The level evidence (ClassifierMode::Levels): level cue x film cue (the MIP over the film
/// edges) x gravity cue, from the distance in mm from the hit to its brick's level plane
/// (negative or NaN: no level there) and dot(normal, up).
template <class real>
real level_evidence(real mip_hu, real level_distance_mm, real tolerance_mm, real up_alignment, const TransitionParams& q) {
  detail::shared::SharedKernels<real, void> k{};
  return k.endocast_level_evidence(mip_hu, real(q.film_lo_hu), real(q.film_hi_hu), level_distance_mm, tolerance_mm, up_alignment,
                                   real(q.align_lo), real(q.align_hi));
}

/// The level-aware p: the larger of the level evidence and the cues' p, decided through
/// [decide_lo, decide_hi].
template <class real>
real level_probability(real p_cues, real evidence, const TransitionParams& q) {
  detail::shared::SharedKernels<real, void> k{};
  return k.endocast_level_probability(p_cues, evidence, real(q.decide_lo), real(q.decide_hi));
}

}  // namespace endocast
