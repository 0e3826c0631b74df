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
/// 1e-7 relative in float, 1e-16 in double, of the largest difference between voxels of the
/// 4^3 stencil (the sums run relative to one of its voxels), and the value's own last bit; a
/// point given in double has its fraction taken in double (a float sampler then keeps k1, k2
/// of a smooth field within 1e-5 relative of the double sampler; tested). NaN or infinite
/// voxels in the stencil make every output NaN or infinite.
///
/// Cost: one separable pass over the 4 x 4 x 4 stencil: 84 multiply-adds for the value alone,
/// 328 for value, gradient and Hessian together; inside the volume (the stencil clear of the
/// border) 16 contiguous rows of 4 voxels are read with no clamping; the value alone of 16-bit
/// voxels in a float sampler reads each row with one 64-bit load and weighs it four lanes at a
/// time (SSE2; the same sums in another order). The voxel loads dominate out of cache.

#include <cmath>
#include <cstdint>
#include <limits>
#include <type_traits>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

#include "derivatives.hpp"
#include "../volume.hpp"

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
  ENDOCAST_REFUSE_TEMPORARY_VOLUMES(CubicBSplineSampler)

  [[nodiscard]] const VolumeView<const T>& volume() const noexcept { return view_; }

  /// Value, gradient and/or Hessian at index position p (`needs`: NeedValue | NeedGradient |
  /// NeedHessian, known at compile time for the fastest code). The point may be given in float
  /// or double whatever `real` is: the fraction within the voxel is taken in the point's own
  /// precision (a double point keeps a float sampler's k1, k2 within 1e-5 of the double
  /// sampler's), the weights and sums in `real`.
  template <unsigned needs = NeedAll, class P = real>
  [[nodiscard]] Derivatives<real> sample(const glm::vec<3, P>& p) const noexcept {
    static_assert(std::is_floating_point_v<P>, "a point of float or double");
    if (!(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))) {
      const real nan = std::numeric_limits<real>::quiet_NaN();
      return {nan, vec3(nan), mat3(nan)};
    }
    const glm::u64vec3& n = view_.size();
    Weights wx, wy, wz;
    const std::int64_t ix = axis_weights<needs>(p.x, n.x, wx), iy = axis_weights<needs>(p.y, n.y, wy),
                       iz = axis_weights<needs>(p.z, n.z, wz);
    const std::int64_t nx = static_cast<std::int64_t>(n.x), nxy = nx * static_cast<std::int64_t>(n.y);
    const T* data = view_.data();
    // inside, the 4^3 stencil is 16 rows of 4 neighbouring voxels: no clamping, contiguous loads;
    // the same sums in the same order as the clamped path below (but the value alone of 16-bit
    // voxels in float, value_of_rows: the same sums in another order)
    if (ix >= 1 && iy >= 1 && iz >= 1 && ix + 2 < nx && iy + 2 < static_cast<std::int64_t>(n.y) &&
        iz + 2 < static_cast<std::int64_t>(n.z)) {
      const T* base = data + (ix - 1) + (iy - 1) * nx + (iz - 1) * nxy;
#if defined(__SSE2__)
      if constexpr (needs == NeedValue && (std::is_same_v<T, std::uint16_t> || std::is_same_v<T, std::int16_t>) &&
                    std::is_same_v<real, float>)
        return value_of_rows(wx, wy, wz, base, nx, nxy);
#endif
      return combine<needs>(wx, wy, wz, static_cast<real>(base[1 + nx + nxy]), [&](int j, int k, real r[4]) {
        const T* row = base + j * nx + k * nxy;
        r[0] = static_cast<real>(row[0]), r[1] = static_cast<real>(row[1]), r[2] = static_cast<real>(row[2]),
        r[3] = static_cast<real>(row[3]);
      });
    }
    std::int64_t xs[4], ys[4], zs[4];
    for (int k = 0; k < 4; ++k) {
      xs[k] = std::min(std::max(ix - 1 + k, std::int64_t{0}), nx - 1);
      ys[k] = std::min(std::max(iy - 1 + k, std::int64_t{0}), static_cast<std::int64_t>(n.y) - 1) * nx;
      zs[k] = std::min(std::max(iz - 1 + k, std::int64_t{0}), static_cast<std::int64_t>(n.z) - 1) * nxy;
    }
    return combine<needs>(wx, wy, wz, static_cast<real>(data[zs[1] + ys[1] + xs[1]]), [&](int j, int k, real r[4]) {
      const T* row = data + zs[k] + ys[j];
      r[0] = static_cast<real>(row[xs[0]]), r[1] = static_cast<real>(row[xs[1]]), r[2] = static_cast<real>(row[xs[2]]),
      r[3] = static_cast<real>(row[xs[3]]);
    });
  }

  [[nodiscard]] real value(const vec3& p) const noexcept { return sample<NeedValue>(p).value; }
  [[nodiscard]] vec3 gradient(const vec3& p) const noexcept { return sample<NeedGradient>(p).gradient; }
  [[nodiscard]] mat3 hessian(const vec3& p) const noexcept { return sample<NeedHessian>(p).hessian; }
  [[nodiscard]] Derivatives<real> derivatives(const vec3& p) const noexcept { return sample<NeedAll>(p); }

private:
  struct Weights {
    real w[4], dw[4], d2w[4];
  };

  // Clamps, floors and weighs one axis; returns the voxel below q (tap 1 of 0..3).
  template <unsigned needs, class P>
  static std::int64_t axis_weights(P q, std::uint64_t size, Weights& out) noexcept {
    q = detail::clamp_position(q, size);
    // floor without a libm call: q is clamped, so the truncation fits and is exact
    auto i = static_cast<std::int64_t>(q);
    if (P(i) > q) --i;
    detail::bspline_weights(static_cast<real>(q - P(i)), out.w, out.dw, out.d2w, needs);
    return i;
  }

  // The separable sums over the stencil; row(j, k, r) loads the 4 voxels of row j of slab k.
  // The sums run over the voxels less `ref`, one of them: the derivative weights sum to zero,
  // so this changes no result but the rounding, which then scales with the variation within
  // the stencil instead of the voxels' magnitude (a float Hessian of a smooth field keeps its
  // digits; the value gets ref back at the end).
  template <unsigned needs, class Row>
  static Derivatives<real> combine(const Weights& x, const Weights& y, const Weights& z, real ref, Row&& row) noexcept {
    constexpr bool grad = (needs & NeedGradient) != 0, hess = (needs & NeedHessian) != 0;
    real v = 0, gx = 0, gy = 0, gz = 0, hxx = 0, hxy = 0, hxz = 0, hyy = 0, hyz = 0, hzz = 0;
    for (int k = 0; k < 4; ++k) {
      real t00 = 0, t10 = 0, t01 = 0, t20 = 0, t11 = 0, t02 = 0;
      for (int j = 0; j < 4; ++j) {
        real r[4];
        row(j, k, r);
        r[0] -= ref, r[1] -= ref, r[2] -= ref, r[3] -= ref;
        const real s0 = x.w[0] * r[0] + x.w[1] * r[1] + x.w[2] * r[2] + x.w[3] * r[3];
        t00 += y.w[j] * s0;
        if constexpr (grad || hess) {
          const real s1 = x.dw[0] * r[0] + x.dw[1] * r[1] + x.dw[2] * r[2] + x.dw[3] * r[3];
          t10 += y.w[j] * s1;
          t01 += y.dw[j] * s0;
          if constexpr (hess) {
            const real s2 = x.d2w[0] * r[0] + x.d2w[1] * r[1] + x.d2w[2] * r[2] + x.d2w[3] * r[3];
            t20 += y.w[j] * s2;
            t11 += y.dw[j] * s1;
            t02 += y.d2w[j] * s0;
          }
        }
      }
      v += z.w[k] * t00;
      if constexpr (grad || hess) {
        gx += z.w[k] * t10;
        gy += z.w[k] * t01;
        gz += z.dw[k] * t00;
      }
      if constexpr (hess) {
        hxx += z.w[k] * t20;
        hxy += z.w[k] * t11;
        hyy += z.w[k] * t02;
        hxz += z.dw[k] * t10;
        hyz += z.dw[k] * t01;
        hzz += z.d2w[k] * t00;
      }
    }
    Derivatives<real> out;
    out.value = v + ref;
    if constexpr (grad) out.gradient = vec3(gx, gy, gz);
    if constexpr (hess) out.hessian = mat3(hxx, hxy, hxz, hxy, hyy, hyz, hxz, hyz, hzz);
    return out;
  }

#if defined(__SSE2__)
  // The value alone over 16 contiguous rows of 4 16-bit voxels, four lanes at once: the rows
  // weighed by y and z into 4 columns, then x once (the march's and the bisection's sample; the
  // same result as combine's up to the order of the float sums, about 1e-7 of the stencil's
  // variation). Per sample: 16 loads of 64 bits instead of 64 of 16.
  static Derivatives<real> value_of_rows(const Weights& x, const Weights& y, const Weights& z, const T* base, std::int64_t nx,
                                         std::int64_t nxy) noexcept {
    const float ref = static_cast<float>(base[1 + nx + nxy]);
    const __m128 vref = _mm_set1_ps(ref);
    __m128 col = _mm_setzero_ps();
    for (int k = 0; k < 4; ++k)
      for (int j = 0; j < 4; ++j) {
        const __m128i q = _mm_loadl_epi64(reinterpret_cast<const __m128i*>(base + j * nx + k * nxy));
        // widened to 32 bits: zero-extended, or sign-extended by the arithmetic shift
        const __m128i wide = std::is_signed_v<T> ? _mm_srai_epi32(_mm_unpacklo_epi16(q, q), 16) : _mm_unpacklo_epi16(q, _mm_setzero_si128());
        const __m128 v = _mm_sub_ps(_mm_cvtepi32_ps(wide), vref);
        col = _mm_add_ps(col, _mm_mul_ps(_mm_set1_ps(y.w[j] * z.w[k]), v));
      }
    alignas(16) float c[4];
    _mm_store_ps(c, col);
    Derivatives<real> out;
    out.value = x.w[0] * c[0] + x.w[1] * c[1] + x.w[2] * c[2] + x.w[3] * c[3] + ref;
    return out;
  }
#endif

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
