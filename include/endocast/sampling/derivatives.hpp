#pragma once
/// @file derivatives.hpp
/// @brief Value, gradient and Hessian of a filtered field at a point, and their change of
/// frame from index space to world millimetres.

#include <glm/mat3x3.hpp>
#include <glm/matrix.hpp>
#include <glm/vec3.hpp>

#include "../volume.hpp"

namespace endocast {

/// What a sampler computes. Combine with |.
enum Needs : unsigned { NeedValue = 1u, NeedGradient = 2u, NeedHessian = 4u, NeedAll = 7u };

/// Value, gradient and Hessian at one point, in one frame. Units: stored units; per index step
/// (index frame) or per mm (world frame), and per step^2 or mm^2 for the Hessian. Entries not
/// asked for are zero.
template <class real>
struct Derivatives {
  real value = real(0);
  glm::vec<3, real> gradient{real(0)};
  glm::mat<3, 3, real> hessian{real(0)};
};

/// The matrix M = d(index)/d(world) = diag(1/spacing) * direction^-1 of a geometry.
template <class real>
glm::mat<3, 3, real> index_per_world(const Geometry& g) {
  const glm::dmat3 inv = glm::inverse(g.direction);
  glm::dmat3 m;
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 3; ++r) m[c][r] = inv[c][r] / g.spacing[r];
  return glm::mat<3, 3, real>(m);
}

/// Index-frame derivatives to world millimetres: g_w = M^T g, H_w = M^T H M with
/// M = index_per_world(geometry). The value is unchanged.
template <class real>
Derivatives<real> to_world(const Derivatives<real>& d, const glm::mat<3, 3, real>& m) {
  const glm::mat<3, 3, real> mt = glm::transpose(m);
  return {d.value, mt * d.gradient, mt * d.hessian * m};
}

}  // namespace endocast
