#pragma once
/// @file render/ray_program.hpp
/// @brief The cleansing ray program's decisions after the first hit, written once
/// (kernels/ray_program.inl) and compiled here as C++ for the CPU renderer, or emitted as GLSL
/// for the GPU program: `RayProgram<real, Backend, Features>` holds them as member functions,
/// with `Backend` supplying the field, the march and the refinement (see the .inl's comment),
/// and `Features` the plan's parts (a part a plan lacks is neither instantiated nor emitted).
///
/// Frame: world mm along rays eye + t dir (dir a unit vector), intensities in HU.

#include <cmath>
#include <limits>

#include <glm/geometric.hpp>

#include "../kernels/shared_kernels.hpp"
#include "gbuffers.hpp"
#include "params.hpp"

namespace endocast {

/// The parts of the ray program a plan has (compile-time, so that the others are left out).
template <bool Cleansing, bool Levels, bool HalfMaximum>
struct RayFeatures {
  static constexpr bool cleansing = Cleansing;             ///< classifier, partial-volume pass, second surface
  static constexpr bool levels = Cleansing && Levels;      ///< ClassifierMode::Levels: level map, film cue, layer walk
  static constexpr bool half_maximum = Cleansing && HalfMaximum;  ///< the second surface at the half maximum
};

namespace detail::shared {

// GLSL's built-ins by their GLSL names (as in SharedKernels); ::exp, ::floor for scalars.
using namespace glm;  // NOLINT(google-build-using-namespace): confined to this namespace

template <class real_t, class Backend, class Features>
struct RayProgram {
  using real = real_t;
  using vec3 = glm::vec<3, real>;
  using vec4 = glm::vec<4, real>;
  using mat3 = glm::mat<3, 3, real>;

#include "../kernels/shared_begin.inl"
#define ENDOCAST_WHEN(feature) if constexpr (Features::feature)
#define ENDOCAST_SUBSAMPLES (subsamples)
#define ENDOCAST_TRANSITION_NONE int(::endocast::Transition::None)
#define ENDOCAST_TRANSITION_AIR_TISSUE int(::endocast::Transition::AirTissue)
#define ENDOCAST_TRANSITION_AIR_FLUID_TISSUE int(::endocast::Transition::AirFluidTissue)
#define ENDOCAST_TRANSITION_RECONSTRUCTED int(::endocast::Transition::Reconstructed)
#define ENDOCAST_TRANSITION_FLUID_TISSUE int(::endocast::Transition::FluidTissue)
#define ENDOCAST_TRANSITION_EYE_IN_TISSUE int(::endocast::Transition::EyeInTissue)
#define ENDOCAST_TRANSITION_LEFT_VOLUME int(::endocast::Transition::LeftVolume)
#include "../kernels/ray_types.inl"

  EndocastRayParams endocast_q{};  // in GLSL: uniform EndocastRayParams endocast_q
  int subsamples = 4;              // in GLSL: #define ENDOCAST_SUBSAMPLES (a loop bound)
  Backend* backend = nullptr;

  real endocast_inf() { return std::numeric_limits<real>::infinity(); }
  real endocast_field_w(vec3 w) { return backend->field_w(w); }
  vec3 endocast_gradient_w(vec3 w) { return backend->gradient_w(w); }
  void endocast_sample_w(vec3 w, real& v, vec3& g) { backend->sample_w(w, v, g); }
  bool endocast_march(vec3 eye, vec3 dir, real t0, real t1, real iso, real sign, real& t) {
    return backend->march(eye, dir, t0, t1, iso, sign, t);
  }
  real endocast_refine_w(vec3 eye, vec3 dir, real level, real sign, real t_lo, real t_hi, real g_lo, real g_hi) {
    return backend->refine(eye, dir, level, sign, t_lo, t_hi, g_lo, g_hi);
  }
  real endocast_level_height(vec3 w) { return backend->level_height(w); }
  void endocast_sample_behind(vec3 eye, vec3 dir, real t, real step, int count) { backend->sample_behind(eye, dir, t, step, count); }
  real endocast_behind(vec3 eye, vec3 dir, real t, real step, int j) { return backend->behind(eye, dir, t, step, j); }

#include "../kernels/transition_classifier.inl"
#include "../kernels/ray_program.inl"
#undef ENDOCAST_WHEN
#undef ENDOCAST_SUBSAMPLES
#undef ENDOCAST_TRANSITION_NONE
#undef ENDOCAST_TRANSITION_AIR_TISSUE
#undef ENDOCAST_TRANSITION_AIR_FLUID_TISSUE
#undef ENDOCAST_TRANSITION_RECONSTRUCTED
#undef ENDOCAST_TRANSITION_FLUID_TISSUE
#undef ENDOCAST_TRANSITION_EYE_IN_TISSUE
#undef ENDOCAST_TRANSITION_LEFT_VOLUME
#include "../kernels/shared_end.inl"
};

/// The GLSL text of the ray program's units (independent of backend and features).
using RaySources = RayProgram<float, void, RayFeatures<true, true, true>>;

}  // namespace detail::shared

/// The knobs of the decisions, in the shared struct's scalar type, from resolved parameters:
/// lengths in mm (steps from voxels of the mean spacing; the level tolerance from voxels along
/// the axis the levels were measured on, `level_spacing_mm`), intensities in HU, gravity_up =
/// -gravity.
template <class Params>
Params ray_params(const RenderParams& q, double mean_spacing, double level_spacing_mm) {
  using real = decltype(Params{}.iso);
  Params p{};
  const TransitionParams& c = q.classifier;
  p.iso = real(q.iso_hu), p.second_iso = real(q.second_iso_hu);
  p.step = real(q.step_voxels * mean_spacing), p.mean_spacing = real(mean_spacing);
  p.tissue = real(q.tissue_hu), p.edge_width = real(q.edge_width_mm), p.wall_cap = real(q.wall_cap_hu);
  p.film_lo = real(c.film_lo_hu), p.film_hi = real(c.film_hi_hu);
  p.level_tolerance = real(c.level_tolerance_voxels * level_spacing_mm);
  p.mip_lo = real(c.mip_lo_hu), p.mip_hi = real(c.mip_hi_hu), p.gradient_lo = real(c.gradient_lo), p.gradient_hi = real(c.gradient_hi);
  p.align_lo = real(c.align_lo), p.align_hi = real(c.align_hi), p.w_gradient = real(c.w_gradient), p.w_gravity = real(c.w_gravity);
  p.decide_lo = real(c.decide_lo), p.decide_hi = real(c.decide_hi);
  p.k = q.k;
  p.pv_step = real(q.pv_step_voxels * mean_spacing);
  p.tf_centre = real(q.tf_centre_hu), p.tf_half_width = real(q.tf_half_width_hu);
  p.tf_gradient_lo = real(q.tf_gradient_lo), p.tf_gradient_hi = real(q.tf_gradient_hi);
  p.tf_opacity = real(q.tf_opacity_per_mm), p.full_opacity = real(q.full_opacity);
  p.gravity_up = decltype(p.gravity_up)(-glm::normalize(q.gravity));
  // the field's blur across a level: the edge's measured 10-90 % rise (2.563 sigma for a
  // Gaussian), widened by the tricubic B-spline's own variance (a third of a voxel squared)
  const double edge_sigma = q.edge_width_mm / 2.5631;
  p.level_sigma = edge_sigma > 0 ? real(std::sqrt(edge_sigma * edge_sigma + level_spacing_mm * level_spacing_mm / 3.0)) : real(0);
  p.junction_normals = q.junction_normals ? real(1) : real(0);
  return p;
}

}  // namespace endocast
