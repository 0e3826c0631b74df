#pragma once
/// @file trilinear.hpp
/// @brief Trilinear interpolation, the baseline filter, with central-difference gradients.
///
/// Frame: index space (voxel centres at integers). Border rule: clamp to edge, as the cubic
/// samplers and GL_CLAMP_TO_EDGE. Value: exact trilinear interpolation (reproduces affine data;
/// C0 only). Gradient: central differences of the interpolated field one voxel apart,
/// (f(p + e) - f(p - e)) / 2 per axis, the "central difference of surrounding samples" of the
/// paper; exact for affine data, O(h^2) for smooth data. No Hessian: curvature needs the cubic
/// B-spline. A non-finite point gives NaN.
/// `weight_bits` > 0 rounds the interpolation weights to that many fractional bits, as GPU
/// texture units do (8 on current NVIDIA hardware); 0 keeps them exact.

#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>

#include <glm/vec3.hpp>

#include "derivatives.hpp"
#include "volume.hpp"

namespace endocast {

/// Trilinear sampler over a volume view; cheap to copy, the caller keeps the voxels alive.
template <class T, class real = float>
class TrilinearSampler {
  static_assert(std::is_same_v<real, float> || std::is_same_v<real, double>, "real is float or double");

public:
  using vec3 = glm::vec<3, real>;

  TrilinearSampler() = default;
  template <class V>
  explicit TrilinearSampler(const V& volume, int weight_bits = 0) : view_(const_view(volume)), bits_(weight_bits) {}
  /// A temporary volume would be gone while this still reads it: refused at compile time (keep
  /// the volume in a variable, or pass a view of one that lives).
  template <class U>
  explicit TrilinearSampler(Volume<U>&&, int = 0) = delete;
  template <class U>
  explicit TrilinearSampler(const Volume<U>&&, int = 0) = delete;

  /// Interpolated value at index position p.
  [[nodiscard]] real value(const vec3& p) const noexcept {
    if (!(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))) return std::numeric_limits<real>::quiet_NaN();
    const glm::u64vec3& n = view_.size();
    std::int64_t i0[3], i1[3];
    real a[3];
    for (int k = 0; k < 3; ++k) {
      const real last = real(n[k] - 1);
      const real q = std::min(std::max(p[k], real(0)), last);
      const real f = std::floor(q);
      i0[k] = static_cast<std::int64_t>(f);
      i1[k] = std::min<std::int64_t>(i0[k] + 1, static_cast<std::int64_t>(n[k]) - 1);
      a[k] = q - f;
      if (bits_ > 0) {
        const real scale = real(std::int64_t{1} << bits_);
        a[k] = std::round(a[k] * scale) / scale;
      }
    }
    const std::int64_t nx = static_cast<std::int64_t>(n.x), nxy = nx * static_cast<std::int64_t>(n.y);
    const T* d = view_.data();
    auto at = [&](std::int64_t x, std::int64_t y, std::int64_t z) { return static_cast<real>(d[x + y * nx + z * nxy]); };
    const real c00 = at(i0[0], i0[1], i0[2]) + a[0] * (at(i1[0], i0[1], i0[2]) - at(i0[0], i0[1], i0[2]));
    const real c10 = at(i0[0], i1[1], i0[2]) + a[0] * (at(i1[0], i1[1], i0[2]) - at(i0[0], i1[1], i0[2]));
    const real c01 = at(i0[0], i0[1], i1[2]) + a[0] * (at(i1[0], i0[1], i1[2]) - at(i0[0], i0[1], i1[2]));
    const real c11 = at(i0[0], i1[1], i1[2]) + a[0] * (at(i1[0], i1[1], i1[2]) - at(i0[0], i1[1], i1[2]));
    const real c0 = c00 + a[1] * (c10 - c00), c1 = c01 + a[1] * (c11 - c01);
    return c0 + a[2] * (c1 - c0);
  }

  /// Central-difference gradient (per index step).
  [[nodiscard]] vec3 gradient(const vec3& p) const noexcept {
    vec3 g;
    for (int k = 0; k < 3; ++k) {
      vec3 e(real(0));
      e[k] = real(1);
      g[k] = real(0.5) * (value(p + e) - value(p - e));
    }
    return g;
  }

  template <unsigned needs = NeedValue | NeedGradient>
  [[nodiscard]] Derivatives<real> sample(const vec3& p) const noexcept {
    static_assert((needs & NeedHessian) == 0, "the trilinear filter has no Hessian; use the cubic B-spline");
    Derivatives<real> d;
    if constexpr ((needs & NeedValue) != 0) d.value = value(p);
    if constexpr ((needs & NeedGradient) != 0) d.gradient = gradient(p);
    return d;
  }

  [[nodiscard]] const VolumeView<const T>& volume() const noexcept { return view_; }
  [[nodiscard]] int weight_bits() const noexcept { return bits_; }

private:
  VolumeView<const T> view_;
  int bits_ = 0;
};

}  // namespace endocast
