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
#include "../volume.hpp"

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
  ENDOCAST_REFUSE_TEMPORARY_VOLUMES(TrilinearSampler)

  /// Interpolated value at index position p.
  [[nodiscard]] real value(const vec3& p) const noexcept {
    if (!(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))) return std::numeric_limits<real>::quiet_NaN();
    const glm::u64vec3& n = view_.size();
    const std::int64_t nx = static_cast<std::int64_t>(n.x), nxy = nx * static_cast<std::int64_t>(n.y);
    const std::int64_t stride[3] = {1, nx, nxy};
    std::int64_t offset = 0, step[3];
    real a[3];
    for (int k = 0; k < 3; ++k) {
      const real q = std::min(std::max(p[k], real(0)), real(n[k] - 1));
      const auto i = static_cast<std::int64_t>(q);  // the floor: q >= 0, and no libm call
      offset += i * stride[k];
      step[k] = i + 1 < static_cast<std::int64_t>(n[k]) ? stride[k] : 0;  // the far corner clamped at the edge
      a[k] = q - static_cast<real>(i);
      if (bits_ > 0) {
        const real scale = real(std::int64_t{1} << bits_);
        a[k] = std::round(a[k] * scale) / scale;
      }
    }
    const T* d = view_.data() + offset;
    const std::int64_t sx = step[0], sy = step[1], sz = step[2];
    auto at = [&](std::int64_t o) { return static_cast<real>(d[o]); };
    const real c00 = at(0) + a[0] * (at(sx) - at(0));
    const real c10 = at(sy) + a[0] * (at(sx + sy) - at(sy));
    const real c01 = at(sz) + a[0] * (at(sx + sz) - at(sz));
    const real c11 = at(sy + sz) + a[0] * (at(sx + sy + sz) - at(sy + sz));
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
