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

#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

#include "detail/shared_kernels.hpp"
#include "hit_search.hpp"

namespace endocast {

/// Parameters of the classifier; the defaults suit 12-bit CT with tagged fluid at +500..+1200
/// HU, soft tissue near +40 HU and voxels near 0.7 mm.
struct TransitionParams {
  double mip_lo_hu = 250.0;        ///< below: no tagged material behind the surface
  double mip_hi_hu = 450.0;        ///< above: tagged material for sure
  double gradient_lo = 500.0;      ///< HU/mm; an air-tissue edge at the iso-surface is about 700
  double gradient_hi = 900.0;      ///< HU/mm; an air-fluid edge is steeper (about 950 on the phantom)
  double align_lo = 0.3;           ///< dot(normal, up) below which the gravity cue is 0
  double align_hi = 0.9;           ///< ... and above which it is 1
  double w_gradient = 0.5;         ///< how much a soft edge lowers p (0: ignored)
  double w_gravity = 0.5;          ///< how much a tilted normal lowers p (0: ignored)
  int mip_samples = 5;             ///< n samples behind the surface (the paper: 4-6 voxel layers)
  double mip_step_mm = 0.8;        ///< spacing of the MIP samples (about one voxel)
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

}  // namespace endocast
