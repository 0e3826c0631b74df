#pragma once
/// @file cubic_bspline.hpp
/// @brief Tricubic B-spline filtering on the CPU: value, gradient and Hessian, alone or together.
///
/// `CubicBSplineSampler<T, real>` convolves the voxels with the cubic B-spline (the paper's
/// smoothing filter: *approximating*, it does not pass through the samples). For the
/// *interpolating* spline, sample the coefficients from `bspline_prefilter()` instead.
///
/// Frame: index space (voxel centres at integers); world mm through `to_world()` or
/// `WorldSampler`. Border rule: tap k reads voxel clamp(k, 0, n - 1) on every axis, the same
/// rule as the GPU formulation (GL_CLAMP_TO_EDGE) and as the prefilter's boundary (see
/// bspline_prefilter.hpp). Points beyond the border are valid: the field continues as the
/// clamped extension (constant beyond two voxels). A non-finite point gives NaN outputs.
///
/// Error: exact up to rounding for the convolution it defines: it reproduces affine data
/// exactly, maps x^2 to x^2 + 1/3 with gradient 2x and second derivative 2. Rounding: about
/// 1e-7 relative in float, 1e-16 in double, of the largest voxel magnitude in the 4^3 stencil.
/// NaN or infinite voxels in the stencil propagate to the outputs they touch.
///
/// Cost: one separable pass over the 4 x 4 x 4 stencil: 84 multiply-adds for the value alone,
/// 328 for value, gradient and Hessian together; the voxel loads dominate out of cache.

#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>

#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "derivatives.hpp"
#include "volume.hpp"

namespace endocast {

namespace detail {

/// Weights of taps i-1..i+2 at fraction a (same formulas as kernels/bspline_weights.inl, which a
/// test proves equal): value, first and second derivative.
template <class real>
inline void bspline_weights(real a, real w[4], real dw[4], real d2w[4], unsigned needs) noexcept {
  const real b = real(1) - a, a2 = a * a, a3 = a2 * a;
  constexpr real sixth = real(1.0 / 6.0);
  w[0] = b * b * b * sixth;
  w[1] = (real(3) * a3 - real(6) * a2 + real(4)) * sixth;
  w[2] = (real(-3) * a3 + real(3) * a2 + real(3) * a + real(1)) * sixth;
  w[3] = a3 * sixth;
  if (needs & (NeedGradient | NeedHessian)) {
    dw[0] = -b * b * real(0.5);
    dw[1] = (real(3) * a2 - real(4) * a) * real(0.5);
    dw[2] = (real(-3) * a2 + real(2) * a + real(1)) * real(0.5);
    dw[3] = a2 * real(0.5);
  }
  if (needs & NeedHessian) {
    d2w[0] = real(1) - a;
    d2w[1] = real(3) * a - real(2);
    d2w[2] = real(1) - real(3) * a;
    d2w[3] = a;
  }
}

/// Clamps an index position to where the clamp-to-edge extension is still exact and the floor
/// fits an int: beyond two voxels outside, every tap reads the edge voxel anyway.
template <class real>
inline real clamp_position(real p, std::uint64_t n) noexcept {
  return std::min(std::max(p, real(-2)), real(n) + real(1));
}

}  // namespace detail

/// Tricubic B-spline sampler over a volume view (see the file comment for frame, borders,
/// error and cost). `T` is the voxel type, `real` float or double. Cheap to copy; the caller
/// keeps the voxels alive.
template <class T, class real = float>
class CubicBSplineSampler {
  static_assert(std::is_same_v<real, float> || std::is_same_v<real, double>, "real is float or double");

public:
  using vec3 = glm::vec<3, real>;
  using mat3 = glm::mat<3, 3, real>;

  CubicBSplineSampler() = default;
  template <class V>
  explicit CubicBSplineSampler(const V& volume) : view_(const_view(volume)) {}
  /// A temporary volume would be gone while this still reads it: refused at compile time (keep
  /// the volume in a variable, or pass a view of one that lives).
  template <class U>
  explicit CubicBSplineSampler(Volume<U>&&) = delete;
  template <class U>
  explicit CubicBSplineSampler(const Volume<U>&&) = delete;

  [[nodiscard]] const VolumeView<const T>& volume() const noexcept { return view_; }

  /// Value, gradient and/or Hessian at index position p (`needs`: NeedValue | NeedGradient |
  /// NeedHessian, known at compile time for the fastest code).
  template <unsigned needs = NeedAll>
  [[nodiscard]] Derivatives<real> sample(const vec3& p) const noexcept {
    Derivatives<real> out;
    if (!(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))) {
      const real nan = std::numeric_limits<real>::quiet_NaN();
      return {nan, vec3(nan), mat3(nan)};
    }
    const glm::u64vec3& n = view_.size();
    real wx[4], dwx[4], d2wx[4], wy[4], dwy[4], d2wy[4], wz[4], dwz[4], d2wz[4];
    std::int64_t xs[4], ys[4], zs[4];
    const std::int64_t nx = static_cast<std::int64_t>(n.x), ny = static_cast<std::int64_t>(n.y),
                       nz = static_cast<std::int64_t>(n.z);
    auto axis = [&](real q, std::uint64_t size, std::int64_t stride, real* w, real* dw, real* d2w, std::int64_t* idx,
                    unsigned axis_needs) {
      q = detail::clamp_position(q, size);
      // floor without a libm call: q is clamped, so the truncation fits and is exact
      auto i = static_cast<std::int64_t>(q);
      if (real(i) > q) --i;
      detail::bspline_weights(q - real(i), w, dw, d2w, axis_needs);
      const std::int64_t last = static_cast<std::int64_t>(size) - 1;
      for (int k = 0; k < 4; ++k) idx[k] = std::min(std::max(i - 1 + k, std::int64_t{0}), last) * stride;
    };
    axis(p.x, n.x, 1, wx, dwx, d2wx, xs, needs);
    axis(p.y, n.y, nx, wy, dwy, d2wy, ys, needs);
    axis(p.z, n.z, nx * ny, wz, dwz, d2wz, zs, needs);
    (void)nz;
    const T* data = view_.data();
    constexpr bool grad = (needs & NeedGradient) != 0, hess = (needs & NeedHessian) != 0;
    real v = 0, gx = 0, gy = 0, gz = 0, hxx = 0, hxy = 0, hxz = 0, hyy = 0, hyz = 0, hzz = 0;
    for (int k = 0; k < 4; ++k) {
      real t00 = 0, t10 = 0, t01 = 0, t20 = 0, t11 = 0, t02 = 0;
      for (int j = 0; j < 4; ++j) {
        const T* row = data + zs[k] + ys[j];
        const real r0 = static_cast<real>(row[xs[0]]), r1 = static_cast<real>(row[xs[1]]),
                   r2 = static_cast<real>(row[xs[2]]), r3 = static_cast<real>(row[xs[3]]);
        const real s0 = wx[0] * r0 + wx[1] * r1 + wx[2] * r2 + wx[3] * r3;
        t00 += wy[j] * s0;
        if constexpr (grad || hess) {
          const real s1 = dwx[0] * r0 + dwx[1] * r1 + dwx[2] * r2 + dwx[3] * r3;
          t10 += wy[j] * s1;
          t01 += dwy[j] * s0;
          if constexpr (hess) {
            const real s2 = d2wx[0] * r0 + d2wx[1] * r1 + d2wx[2] * r2 + d2wx[3] * r3;
            t20 += wy[j] * s2;
            t11 += dwy[j] * s1;
            t02 += d2wy[j] * s0;
          }
        }
      }
      v += wz[k] * t00;
      if constexpr (grad || hess) {
        gx += wz[k] * t10;
        gy += wz[k] * t01;
        gz += dwz[k] * t00;
      }
      if constexpr (hess) {
        hxx += wz[k] * t20;
        hxy += wz[k] * t11;
        hyy += wz[k] * t02;
        hxz += dwz[k] * t10;
        hyz += dwz[k] * t01;
        hzz += d2wz[k] * t00;
      }
    }
    out.value = v;
    if constexpr (grad) out.gradient = vec3(gx, gy, gz);
    if constexpr (hess) out.hessian = mat3(hxx, hxy, hxz, hxy, hyy, hyz, hxz, hyz, hzz);
    return out;
  }

  [[nodiscard]] real value(const vec3& p) const noexcept { return sample<NeedValue>(p).value; }
  [[nodiscard]] vec3 gradient(const vec3& p) const noexcept { return sample<NeedGradient>(p).gradient; }
  [[nodiscard]] mat3 hessian(const vec3& p) const noexcept { return sample<NeedHessian>(p).hessian; }
  [[nodiscard]] Derivatives<real> derivatives(const vec3& p) const noexcept { return sample<NeedAll>(p); }

private:
  VolumeView<const T> view_;
};

/// Any index-space sampler, queried at world points in mm with world-frame derivatives.
template <class Sampler>
class WorldSampler {
public:
  using real = typename Sampler::vec3::value_type;
  using vec3 = glm::vec<3, real>;

  WorldSampler(Sampler sampler, const Geometry& geometry)
      : sampler_(std::move(sampler)), geometry_(geometry), m_(index_per_world<real>(geometry)) {}

  /// Derivatives at world point p (mm): gradient per mm, Hessian per mm^2.
  template <unsigned needs = NeedAll>
  [[nodiscard]] Derivatives<real> sample(const glm::dvec3& p) const noexcept {
    return to_world(sampler_.template sample<needs>(vec3(geometry_.world_to_index(p))), m_);
  }
  [[nodiscard]] const Sampler& index_sampler() const noexcept { return sampler_; }

private:
  Sampler sampler_;
  Geometry geometry_;
  glm::mat<3, 3, real> m_;
};

}  // namespace endocast
