#pragma once
/// @file hit_search.hpp
/// @brief First-crossing search along a ray with a fixed step, and refinement of the crossing
/// by bisection (the paper's hitpoint refinement, 10 steps) or by regula falsi with the Illinois
/// fix. The shared kernel kernels/hit_search.inl, the same source the GLSL emitter writes.
///
/// The field is any callable `real field(glm::vec<3, real> p)`; points are origin + t * dir in
/// the caller's frame (index or world). `Crossing::Rising` finds f going from below the
/// threshold to at or above it (air -> tissue), `Crossing::Falling` the reverse (fluid ->
/// tissue). Guarantees, for any field (steps, plateaus, NaN): the search takes at most
/// max_march_steps samples and NaN samples never open or close a bracket; refinement never
/// leaves the bracket and stops after `steps` field evaluations. Error of bisection: at most
/// (t_hi - t_lo) / 2^(steps + 1). Illinois converges superlinearly on smooth crossings and is
/// never worse than bisection by more than a factor 2 in steps.

#include <glm/vec3.hpp>

#include "../kernels/shared_kernels.hpp"

namespace endocast {

/// Direction of a threshold crossing along the ray.
enum class Crossing : int { Rising = 1, Falling = -1 };
/// Hitpoint refinement method.
enum class Refinement : int { Bisection, Illinois };

/// The bracket of a crossing: g(t_lo) < 0 <= g(t_hi) with g = sign * (f - threshold).
template <class real>
struct Bracket {
  bool found = false;
  real t_lo = 0, t_hi = 0, g_lo = 0, g_hi = 0;
};

/// Most samples one search takes (guards against a step that is tiny against the range).
inline constexpr int max_march_steps = 1048576;

namespace detail {
template <class real, class Field>
struct FieldSource {
  const Field* f;
  real field(const glm::vec<3, real>& p) const { return (*f)(p); }
};
template <class real, class Field>
auto field_kernels(const FieldSource<real, Field>& source) {
  return shared::SharedKernels<real, FieldSource<real, Field>>{&source};
}
}  // namespace detail

/// Samples t_start, t_start + step, ... t_end and returns the first bracket of a crossing.
template <class real, class Field>
Bracket<real> find_crossing(const Field& field, const glm::vec<3, real>& origin, const glm::vec<3, real>& dir,
                            real t_start, real t_end, real step, real threshold, Crossing crossing) {
  const detail::FieldSource<real, Field> source{&field};
  auto k = detail::field_kernels(source);
  Bracket<real> b;
  b.found = k.endocast_find_crossing(origin, dir, t_start, t_end, step, threshold, real(static_cast<int>(crossing)),
                                     b.t_lo, b.t_hi, b.g_lo, b.g_hi);
  return b;
}

/// Refines a bracket from find_crossing; returns t inside [t_lo, t_hi].
template <class real, class Field>
real refine_crossing(const Field& field, const glm::vec<3, real>& origin, const glm::vec<3, real>& dir, real threshold,
                     Crossing crossing, const Bracket<real>& b, Refinement method = Refinement::Bisection,
                     int steps = 10) {
  const detail::FieldSource<real, Field> source{&field};
  auto k = detail::field_kernels(source);
  const real sign = real(static_cast<int>(crossing));
  if (method == Refinement::Bisection)
    return k.endocast_refine_bisection(origin, dir, threshold, sign, b.t_lo, b.t_hi, steps);
  return k.endocast_refine_illinois(origin, dir, threshold, sign, b.t_lo, b.t_hi, b.g_lo, b.g_hi, steps);
}

/// Maximum of `count` samples of the field at p + dir * step * i, i = 1..count (NaN samples
/// are skipped; -3e38 if all are NaN).
template <class real, class Field>
real max_along(const Field& field, const glm::vec<3, real>& p, const glm::vec<3, real>& dir, real step, int count) {
  const detail::FieldSource<real, Field> source{&field};
  return detail::field_kernels(source).endocast_max_along(p, dir, step, count);
}

}  // namespace endocast
