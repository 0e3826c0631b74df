#pragma once
/// @file gpu_bspline.hpp
/// @brief The GPU formulation of the tricubic B-spline, run on the CPU: the same shared source
/// (kernels/gpu_bspline.inl) that the GLSL emitter writes, fed by an emulated texture unit, so
/// that its error against the 64-tap form is measured here.
///
/// Value: 8 trilinear fetches; gradient: 8 per component (24); Hessian: 12 per diagonal entry
/// and 8 per mixed entry (60), finite at every fractional position including 0.5 (see the
/// kernel file). Frame: index space. Border rule: clamp to edge, as CubicBSplineSampler.
/// Error against the 64-tap sampler: rounding only when the texture unit interpolates exactly
/// (`weight_bits` = 0, as Mesa's llvmpipe); with 8-bit weights (`weight_bits` = 8, as NVIDIA
/// hardware) the fetch positions are quantised to 1/256 voxel and the error grows to a few 1e-3
/// of the local intensity range for values (docs/kernels.md gives the measured figures).

#include <cmath>
#include <cstdint>
#include <limits>

#include <glm/vec3.hpp>

#include "derivatives.hpp"
#include "../kernels/shared_kernels.hpp"
#include "trilinear.hpp"

namespace endocast {

/// Tricubic B-spline by the GPU formulation over an emulated trilinear texture unit.
template <class T, class real = float>
class GpuBSplineSampler {
public:
  using vec3 = glm::vec<3, real>;
  using mat3 = glm::mat<3, 3, real>;

  GpuBSplineSampler() = default;
  template <class V>
  explicit GpuBSplineSampler(const V& volume, int weight_bits = 0) : linear_(volume, weight_bits) {}
  ENDOCAST_REFUSE_TEMPORARY_VOLUMES(GpuBSplineSampler)

  template <unsigned needs = NeedAll>
  [[nodiscard]] Derivatives<real> sample(const vec3& p) const noexcept {
    detail::shared::SharedKernels<real, GpuBSplineSampler> k{this};
    Derivatives<real> d;
    if constexpr ((needs & NeedValue) != 0) d.value = k.endocast_gpu_value(p);
    if constexpr ((needs & NeedGradient) != 0) d.gradient = k.endocast_gpu_gradient(p);
    if constexpr ((needs & NeedHessian) != 0) d.hessian = k.endocast_gpu_hessian(p);
    return d;
  }
  [[nodiscard]] real value(const vec3& p) const noexcept { return sample<NeedValue>(p).value; }

  /// The emulated texture unit (used by the shared kernels).
  [[nodiscard]] real fetch_linear(const vec3& p) const noexcept { return linear_.value(p); }

private:
  TrilinearSampler<T, real> linear_;
};

/// The 64-tap form of the shared source (kernels/bspline_taps.inl), run on the CPU: the
/// reference that the GLSL taps kernel is compared with on real GL.
template <class T, class real = float>
class SharedTapsSampler {
public:
  using vec3 = glm::vec<3, real>;

  SharedTapsSampler() = default;
  template <class V>
  explicit SharedTapsSampler(const V& volume) : view_(const_view(volume)) {}
  ENDOCAST_REFUSE_TEMPORARY_VOLUMES(SharedTapsSampler)

  [[nodiscard]] Derivatives<real> derivatives(const vec3& p) const noexcept {
    if (!(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))) {
      const real nan = std::numeric_limits<real>::quiet_NaN();
      return {nan, vec3(nan), glm::mat<3, 3, real>(nan)};
    }
    detail::shared::SharedKernels<real, SharedTapsSampler> k{this};
    Derivatives<real> d;
    vec3 q;
    for (int a = 0; a < 3; ++a) q[a] = std::min(std::max(p[a], real(-2)), real(view_.size()[a]) + 1);
    k.endocast_bspline_taps(q, d.value, d.gradient, d.hessian);
    return d;
  }
  [[nodiscard]] real fetch_texel(const glm::ivec3& i) const noexcept {
    const glm::u64vec3& n = view_.size();
    auto c = [](int v, std::uint64_t size) { return static_cast<std::uint64_t>(std::min<std::int64_t>(std::max(v, 0), static_cast<std::int64_t>(size) - 1)); };
    return static_cast<real>(view_(c(i.x, n.x), c(i.y, n.y), c(i.z, n.z)));
  }

private:
  VolumeView<const T> view_;
};

}  // namespace endocast
