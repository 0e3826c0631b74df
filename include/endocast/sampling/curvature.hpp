#pragma once
/// @file curvature.hpp
/// @brief Surface normal, principal curvatures and directions, mean and Gaussian curvature,
/// shape index and curvedness of an iso-surface from the field's gradient and Hessian
/// (Kindlmann et al. 2003). Computed by the shared kernel kernels/curvature.inl, the same
/// source the GLSL emitter writes.
///
/// Frame: the frame of the inputs (pass world-frame derivatives for curvatures in 1/mm).
/// Sign: positive where the surface bulges towards the viewer: polyp caps have k1, k2 > 0,
/// the lumen wall seen from inside k2 < 0. `Orientation::FromLow` is a surface seen from its
/// low-intensity side (air -> tissue), `FromHigh` from the high side (fluid -> tissue).
/// Degenerate points: |gradient| <= min_gradient, or any NaN or infinity in the inputs, gives
/// `valid == false` and every output zero. The discriminant k1 - k2 comes from the traceless
/// part of the shape operator (never negative, accurate to rounding near umbilics), clamped at
/// zero; at umbilics the principal directions are an arbitrary tangent frame.
/// Error: exact up to rounding for exact derivatives; with B-spline derivatives the error is
/// that of the Hessian divided by |gradient| (docs/kernels.md measures it on spheres, a cylinder
/// and a torus).

#include <glm/mat3x3.hpp>
#include <glm/vec3.hpp>

#include "../kernels/shared_kernels.hpp"

namespace endocast {

/// From which side the surface is seen.
enum class Orientation : int { FromLow = 1, FromHigh = -1 };

/// Curvature of an iso-surface at a point.
template <class real>
struct Curvature {
  bool valid = false;                 ///< false at degenerate points (then all below are zero)
  glm::vec<3, real> normal{real(0)};  ///< unit, pointing towards the viewer's side
  real k1 = 0, k2 = 0;                ///< principal curvatures, k1 >= k2 (1 / frame unit)
  glm::vec<3, real> e1{real(0)}, e2{real(0)};  ///< unit principal directions (tangent)
  [[nodiscard]] real mean() const noexcept { return real(0.5) * (k1 + k2); }
  [[nodiscard]] real gaussian() const noexcept { return k1 * k2; }
  /// Koenderink's shape index in [-1, 1]: +1 cap, 0.5 ridge, 0 saddle, -0.5 rut, -1 cup;
  /// +1 or -1 at umbilics by the sign of k1, 0 where flat.
  [[nodiscard]] real shape_index() const noexcept {
    return detail::shared::SharedKernels<real, void>{}.endocast_shape_index(k1, k2);
  }
  /// sqrt((k1^2 + k2^2) / 2).
  [[nodiscard]] real curvedness() const noexcept {
    return detail::shared::SharedKernels<real, void>{}.endocast_curvedness(k1, k2);
  }
};

/// Curvature from gradient g and Hessian H (same frame); see the file comment.
template <class real>
Curvature<real> curvature(const glm::vec<3, real>& g, const glm::mat<3, 3, real>& H,
                          Orientation orientation = Orientation::FromLow, real min_gradient = real(1e-6)) {
  detail::shared::SharedKernels<real, void> k{};
  glm::vec<3, real> n, e1, e2;
  real k1, k2;
  const bool valid = k.endocast_curvature(g, H, real(static_cast<int>(orientation)), min_gradient, n, k1, k2, e1, e2);
  return Curvature<real>{valid, n, k1, k2, e1, e2};
}

/// Principal curvatures alone.
template <class real>
struct PrincipalCurvatures {
  bool valid = false;  ///< false at degenerate points (then k1 = k2 = 0)
  real k1 = 0, k2 = 0; ///< k1 >= k2 (1 / frame unit)
};

/// k1, k2 from gradient g and Hessian H without the normal and the principal directions: the
/// same values as `curvature()` (bit for bit), for less work. Degenerate points as there.
template <class real>
PrincipalCurvatures<real> principal_curvatures(const glm::vec<3, real>& g, const glm::mat<3, 3, real>& H,
                                               Orientation orientation = Orientation::FromLow,
                                               real min_gradient = real(1e-6)) {
  detail::shared::SharedKernels<real, void> k{};
  real k1, k2;
  const bool valid = k.endocast_principal_curvatures(g, H, real(static_cast<int>(orientation)), min_gradient, k1, k2);
  return {valid, k1, k2};
}

}  // namespace endocast
