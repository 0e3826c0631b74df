// The tricubic B-spline over `lanes` points at once: CubicBSplineSampler::sample()'s interior
// path with every scalar a vector of points. Included by cubic_bspline_batch.hpp once per
// instruction set, with ENDOCAST_DETAIL_LANES 16 (AVX-512, namespace simd_avx512) or 8 (AVX2
// with FMA, namespace simd_avx2), which it undefines; everything here is compiled for that
// instruction set only, and no header is included here, so that nothing outside its namespace
// is.
//
// The sums are sample()'s, in the same order: the results differ from the scalar path only where
// the compiler fuses a multiply and an add (FMA) differently (a few float roundings of the
// stencil's variation; cubic_bspline_batch_test asserts the bound).
#ifndef ENDOCAST_DETAIL_LANES
#error "sampling/detail/bspline_lanes.inl is internal: include endocast/sampling/cubic_bspline_batch.hpp"
#endif

#if ENDOCAST_DETAIL_LANES == 16
ENDOCAST_DETAIL_TARGET_AVX512_BEGIN
namespace endocast::detail::simd_avx512 {
#elif ENDOCAST_DETAIL_LANES == 8
ENDOCAST_DETAIL_TARGET_AVX2_BEGIN
namespace endocast::detail::simd_avx2 {
#else
#error "ENDOCAST_DETAIL_LANES is 16 (AVX-512) or 8 (AVX2)"
#endif

constexpr int lanes = ENDOCAST_DETAIL_LANES;
typedef float vf __attribute__((vector_size(4 * lanes)));
typedef std::int32_t vi __attribute__((vector_size(4 * lanes)));
typedef std::uint32_t vu __attribute__((vector_size(4 * lanes)));
typedef double vd __attribute__((vector_size(8 * lanes)));
typedef std::int64_t vl __attribute__((vector_size(8 * lanes)));

// What only the instruction set's intrinsics do: the square root, and gathers of 32 bits at
// float offsets (scale 4) and at 16-bit offsets (scale 2, the voxel and the one after it).
#if ENDOCAST_DETAIL_LANES == 16
inline vf sqrt_lanes(vf x) { return (vf)_mm512_sqrt_ps((__m512)x); }
inline __attribute__((always_inline)) vf gather(const float* d, vi i) { return (vf)_mm512_i32gather_ps((__m512i)i, d, 4); }
inline __attribute__((always_inline)) vi gather_words(const void* d, vi i) { return (vi)_mm512_i32gather_epi32((__m512i)i, d, 2); }
#else
inline vf sqrt_lanes(vf x) { return (vf)_mm256_sqrt_ps((__m256)x); }
inline __attribute__((always_inline)) vf gather(const float* d, vi i) { return (vf)_mm256_i32gather_ps(d, (__m256i)i, 4); }
inline __attribute__((always_inline)) vi gather_words(const void* d, vi i) {
  return (vi)_mm256_i32gather_epi32(static_cast<const int*>(d), (__m256i)i, 2);
}
#endif

// 16-bit voxels: one 32-bit gather reads voxel i in its low half and voxel i + 1 in its high half
inline __attribute__((always_inline)) vf low_half(vi w, const std::uint16_t*) { return __builtin_convertvector(w & 0xffff, vf); }
inline __attribute__((always_inline)) vf low_half(vi w, const std::int16_t*) {
  return __builtin_convertvector((vi)((vu)w << 16) >> 16, vf);
}
inline __attribute__((always_inline)) vf high_half(vi w, const std::uint16_t*) { return __builtin_convertvector((vi)((vu)w >> 16), vf); }
inline __attribute__((always_inline)) vf high_half(vi w, const std::int16_t*) { return __builtin_convertvector(w >> 16, vf); }
inline __attribute__((always_inline)) vf gather(const std::uint16_t* d, vi i) { return low_half(gather_words(d, i), d); }
inline __attribute__((always_inline)) vf gather(const std::int16_t* d, vi i) { return low_half(gather_words(d, i), d); }
template <class T>
inline __attribute__((always_inline)) void gather_16bit_pair(const T* d, vi i, vf& first, vf& second) {
  const vi w = gather_words(d, i);
  first = low_half(w, d), second = high_half(w, d);
}
inline __attribute__((always_inline)) void gather_pair(const std::uint16_t* d, vi i, vf& first, vf& second) { gather_16bit_pair(d, i, first, second); }
inline __attribute__((always_inline)) void gather_pair(const std::int16_t* d, vi i, vf& first, vf& second) { gather_16bit_pair(d, i, first, second); }

// voxel types without a gather instruction of their own: lane by lane
template <class T>
inline __attribute__((always_inline)) vf gather(const T* d, vi i) {
  vf r;
  for (int l = 0; l < lanes; ++l) r[l] = static_cast<float>(d[i[l]]);
  return r;
}
template <class T>
inline __attribute__((always_inline)) void gather_pair(const T* d, vi i, vf& first, vf& second) {
  first = gather(d, i), second = gather(d, i + 1);
}

template <class P>
struct LanesOf;
template <>
struct LanesOf<float> {
  using type = vf;
};
template <>
struct LanesOf<double> {
  using type = vd;
};

struct AxisLanes {
  vf w[4], dw[4], d2w[4];
  vi i;  // the voxel below the point (tap 1 of 0..3)
};

// sample()'s B-spline weights of the taps 0..3 at fraction a.
inline __attribute__((always_inline)) void cubic_weight_lanes(vf a, vf* w) {
  const vf b = 1.0f - a, a2 = a * a, a3 = a2 * a;
  constexpr float sixth = float(1.0 / 6.0);
  w[0] = b * b * b * sixth;
  w[1] = (3.0f * a3 - 6.0f * a2 + 4.0f) * sixth;
  w[2] = (-3.0f * a3 + 3.0f * a2 + 3.0f * a + 1.0f) * sixth;
  w[3] = a3 * sixth;
}

// sample()'s axis_weights(): clamp, floor (no libm), fraction in the point's precision, weights.
template <unsigned needs, class P>
inline __attribute__((always_inline)) void axis_lanes(const typename LanesOf<P>::type& point, std::int32_t size,
                                                      AxisLanes& out) {
  using vp = typename LanesOf<P>::type;  // by reference: GCC notes an ABI change for 128-byte vectors by value
  vp q = point;
  const vp lo = vp{} + P(-2), hi = vp{} + (P(size) + P(1));
  q = q < lo ? lo : q;
  q = q > hi ? hi : q;
  vi i = __builtin_convertvector(q, vi);
  i += __builtin_convertvector(__builtin_convertvector(i, vp) > q, vi);  // true is -1
  out.i = i;
  const vf a = __builtin_convertvector(q - __builtin_convertvector(i, vp), vf);
  const vf b = 1.0f - a, a2 = a * a;
  cubic_weight_lanes(a, out.w);
  if constexpr ((needs & (NeedGradient | NeedHessian)) != 0) {
    out.dw[0] = -b * b * 0.5f;
    out.dw[1] = (3.0f * a2 - 4.0f * a) * 0.5f;
    out.dw[2] = (-3.0f * a2 + 2.0f * a + 1.0f) * 0.5f;
    out.dw[3] = a2 * 0.5f;
  }
  if constexpr ((needs & NeedHessian) != 0) {
    out.d2w[0] = 1.0f - a;
    out.d2w[1] = 3.0f * a - 2.0f;
    out.d2w[2] = 1.0f - 3.0f * a;
    out.d2w[3] = a;
  }
}

inline __attribute__((always_inline)) vf abs_lanes(vf x) { return x < 0.0f ? -x : x; }

// kernels/curvature.inl's endocast_principal_curvatures() over lanes, in the same operations
// and order (cubic_bspline_batch_test compares the two, degenerate points included): k1 >= k2
// of the shape operator in the tangent frame (u, v) of n = -orientation g / |g|; zero and not
// valid where |g| <= min_gradient or g or H is not finite.
inline __attribute__((always_inline)) void principal_curvature_lanes(vf gx, vf gy, vf gz, vf hxx, vf hxy, vf hxz, vf hyy,
                                                                     vf hyz, vf hzz, float orientation, float min_gradient,
                                                                     vf& k1, vf& k2, vi& valid) {
  const vf len = sqrt_lanes(gx * gx + gy * gy + gz * gz);
  const vf hsum = (abs_lanes(hxx) + abs_lanes(hxy) + abs_lanes(hxz)) + (abs_lanes(hxy) + abs_lanes(hyy) + abs_lanes(hyz)) +
                  (abs_lanes(hxz) + abs_lanes(hyz) + abs_lanes(hzz));
  valid = (len > min_gradient) & (len < 3.0e38f) & (hsum < 3.0e38f);
  const vf safe_len = valid != 0 ? len : vf{} + 1.0f;
  const vf inv = -orientation / safe_len;
  const vf nx = gx * inv, ny = gy * inv, nz = gz * inv;
  const vi first = abs_lanes(nx) < 0.6f;
  vf ux = first != 0 ? vf{} : -nz, uy = first != 0 ? nz : vf{}, uz = first != 0 ? -ny : nx;
  const vf ul = sqrt_lanes(ux * ux + uy * uy + uz * uz);
  ux = ux / ul, uy = uy / ul, uz = uz / ul;
  const vf vx = ny * uz - uy * nz, vy = nz * ux - uz * nx, vz = nx * uy - ux * ny;
  // H u and H v with H's columns as glm stores them (symmetric)
  const vf hux = hxx * ux + hxy * uy + hxz * uz, huy = hxy * ux + hyy * uy + hyz * uz, huz = hxz * ux + hyz * uy + hzz * uz;
  const vf hvx = hxx * vx + hxy * vy + hxz * vz, hvy = hxy * vx + hyy * vy + hyz * vz, hvz = hxz * vx + hyz * vy + hzz * vz;
  const vf scale = -orientation / safe_len;
  const vf sa = scale * (ux * hux + uy * huy + uz * huz), sb = scale * (ux * hvx + uy * hvy + uz * hvz),
           sd = scale * (vx * hvx + vy * hvy + vz * hvz);
  const vf half_trace = 0.5f * (sa + sd), half_diff = 0.5f * (sa - sd);
  vf q = half_diff * half_diff + sb * sb;
  q = q > 0.0f ? q : vf{};
  const vf disc = sqrt_lanes(q);
  k1 = valid != 0 ? half_trace + disc : vf{};
  k2 = valid != 0 ? half_trace - disc : vf{};
}

// Coordinates of points first .. first + count - 1 in the batch's order (lanes past count repeat
// the first point).
template <class P>
inline __attribute__((always_inline)) typename LanesOf<P>::type load_lanes(const P* column, std::size_t stride,
                                                                            const std::uint32_t* order, std::size_t first,
                                                                            std::size_t count) {
  typename LanesOf<P>::type v;
  for (int l = 0; l < lanes; ++l) {
    const std::size_t i = first + (std::size_t(l) < count ? std::size_t(l) : 0);
    v[l] = column[(order ? order[i] : i) * stride];
  }
  return v;
}

// Samples points first .. first + count - 1 (count <= lanes, in the batch's order) of `a`;
// returns the lanes whose
// stencil is not inside the volume or whose point is not finite, as bits: the caller samples
// those with the scalar path. Nothing is written for them.
template <unsigned needs, class T, class P>
std::uint32_t bspline_block(const BatchArgs<T, P>& a, std::size_t first, std::size_t count) {
  using vp = typename LanesOf<P>::type;
  constexpr bool grad = (needs & NeedGradient) != 0, hess = (needs & NeedHessian) != 0;
  vp px = load_lanes(a.x, a.stride, a.order, first, count), py = load_lanes(a.y, a.stride, a.order, first, count),
     pz = load_lanes(a.z, a.stride, a.order, first, count);
  // finite lanes only (x - x is 0 exactly when x is finite); the others are sampled at 0 and dropped
  const vi finite = __builtin_convertvector(px - px == 0, vi) & __builtin_convertvector(py - py == 0, vi) &
                    __builtin_convertvector(pz - pz == 0, vi);
  const vp zero = vp{};
  px = __builtin_convertvector(finite, decltype(px - px == 0)) != 0 ? px : zero;
  py = __builtin_convertvector(finite, decltype(py - py == 0)) != 0 ? py : zero;
  pz = __builtin_convertvector(finite, decltype(pz - pz == 0)) != 0 ? pz : zero;
  AxisLanes wx, wy, wz;
  axis_lanes<needs, P>(px, a.nx, wx);
  axis_lanes<needs, P>(py, a.ny, wy);
  axis_lanes<needs, P>(pz, a.nz, wz);
  const std::int32_t nx = a.nx, nxy = a.nx * a.ny;
  vi base = (wx.i - 1) + (wy.i - 1) * nx + (wz.i - 1) * nxy;
  vi ok = finite & (wx.i >= 1) & (wy.i >= 1) & (wz.i >= 1) & (wx.i + 2 < a.nx) & (wy.i + 2 < a.ny) & (wz.i + 2 < a.nz);
  // 16-bit voxels are gathered 4 bytes at a time as the pairs (0, 1) and (2, 3) of a row, and the
  // centre voxel with its right neighbour: no read leaves the stencil, the last voxel included
  base = ok != 0 ? base : vi{};  // a stencil at the origin is inside (the volume is at least 5 x 4 x 4)
  const vf ref = gather(a.data, base + (1 + nx + nxy));
  vf v{}, gx{}, gy{}, gz{}, hxx{}, hxy{}, hxz{}, hyy{}, hyz{}, hzz{};
  for (int k = 0; k < 4; ++k) {
    vf t00{}, t10{}, t01{}, t20{}, t11{}, t02{};
    for (int j = 0; j < 4; ++j) {
      const vi row = base + (j * nx + k * nxy);
      vf r0, r1, r2, r3;
      gather_pair(a.data, row, r0, r1);
      gather_pair(a.data, row + 2, r2, r3);
      r0 -= ref, r1 -= ref, r2 -= ref, r3 -= ref;
      const vf s0 = wx.w[0] * r0 + wx.w[1] * r1 + wx.w[2] * r2 + wx.w[3] * r3;
      t00 += wy.w[j] * s0;
      if constexpr (grad || hess) {
        const vf s1 = wx.dw[0] * r0 + wx.dw[1] * r1 + wx.dw[2] * r2 + wx.dw[3] * r3;
        t10 += wy.w[j] * s1;
        t01 += wy.dw[j] * s0;
        if constexpr (hess) {
          const vf s2 = wx.d2w[0] * r0 + wx.d2w[1] * r1 + wx.d2w[2] * r2 + wx.d2w[3] * r3;
          t20 += wy.w[j] * s2;
          t11 += wy.dw[j] * s1;
          t02 += wy.d2w[j] * s0;
        }
      }
    }
    v += wz.w[k] * t00;
    if constexpr (grad || hess) {
      gx += wz.w[k] * t10;
      gy += wz.w[k] * t01;
      gz += wz.dw[k] * t00;
    }
    if constexpr (hess) {
      hxx += wz.w[k] * t20;
      hxy += wz.w[k] * t11;
      hyy += wz.w[k] * t02;
      hxz += wz.dw[k] * t10;
      hyz += wz.dw[k] * t01;
      hzz += wz.d2w[k] * t00;
    }
  }
  v += ref;
  [[maybe_unused]] vf k1{}, k2{};
  [[maybe_unused]] vi valid{};
  if constexpr ((needs & batch_curvatures) != 0)
    principal_curvature_lanes(gx, gy, gz, hxx, hxy, hxz, hyy, hyz, hzz, a.orientation, a.min_gradient, k1, k2, valid);
  std::uint32_t scalar = 0;
  for (int l = 0; l < lanes; ++l) {
    if (std::size_t(l) >= count) break;
    if (ok[l] == 0) {
      scalar |= 1u << l;
      continue;
    }
    const std::size_t i = a.order ? a.order[first + std::size_t(l)] : first + std::size_t(l);
    if (a.values) a.values[i] = v[l];
    if (a.out) {
      Derivatives<float>& d = a.out[i];
      d.value = v[l];
      if constexpr (grad) d.gradient = glm::vec3(gx[l], gy[l], gz[l]);
      else d.gradient = glm::vec3(0.0f);
      if constexpr (hess) d.hessian = glm::mat3(hxx[l], hxy[l], hxz[l], hxy[l], hyy[l], hyz[l], hxz[l], hyz[l], hzz[l]);
      else d.hessian = glm::mat3(0.0f);
    }
    if constexpr ((needs & batch_curvatures) != 0) a.curvatures[i] = {valid[l] != 0, k1[l], k2[l]};
  }
  return scalar;
}

// bisect_crossings() for rays first .. first + count - 1 of `a`, each bracket inside the cell
// a.cell: that cell's 4^3 stencil is gathered once, then each of the ray's steps samples the
// midpoint float(origin + direction t) with the weights of its fraction in the cell, in
// bspline_block()'s sums and order, and keeps the half that holds the crossing.
template <class T>
void bisect_block(const BisectArgs<T>& a, std::size_t first, std::size_t count) {
  auto lane = [&](int l) { return a.rays[first + (std::size_t(l) < count ? std::size_t(l) : 0)]; };
  vd ox, oy, oz, dx, dy, dz, lo, hi;
  vi cx, cy, cz, steps;
  for (int l = 0; l < lanes; ++l) {
    const std::uint32_t r = lane(l);
    ox[l] = a.origins[r].x, oy[l] = a.origins[r].y, oz[l] = a.origins[r].z;
    dx[l] = a.directions[r].x, dy[l] = a.directions[r].y, dz[l] = a.directions[r].z;
    lo[l] = a.lo[r], hi[l] = a.hi[r];
    cx[l] = a.cells[r].x, cy[l] = a.cells[r].y, cz[l] = a.cells[r].z;
    steps[l] = std::size_t(l) < count ? a.steps[r] : 0;
  }
  const std::int32_t nx = a.nx, nxy = a.nx * a.ny;
  const vi base = (cx - 1) + (cy - 1) * nx + (cz - 1) * nxy;
  const vf ref = gather(a.data, base + (1 + nx + nxy));
  vf r[64];
  for (int k = 0; k < 4; ++k)
    for (int j = 0; j < 4; ++j) {
      const vi row = base + (j * nx + k * nxy);
      vf* t = r + 16 * k + 4 * j;
      gather_pair(a.data, row, t[0], t[1]);
      gather_pair(a.data, row + 2, t[2], t[3]);
      t[0] -= ref, t[1] -= ref, t[2] -= ref, t[3] -= ref;
    }
  const vf fx = __builtin_convertvector(cx, vf), fy = __builtin_convertvector(cy, vf), fz = __builtin_convertvector(cz, vf);
  int most = 0;
  for (int l = 0; l < lanes; ++l) most = steps[l] > most ? steps[l] : most;
  for (int s = 0; s < most; ++s) {
    const vd mid = 0.5 * (lo + hi);
    vf wx[4], wy[4], wz[4];
    cubic_weight_lanes(__builtin_convertvector(ox + dx * mid, vf) - fx, wx);
    cubic_weight_lanes(__builtin_convertvector(oy + dy * mid, vf) - fy, wy);
    cubic_weight_lanes(__builtin_convertvector(oz + dz * mid, vf) - fz, wz);
    vf v{};
    for (int k = 0; k < 4; ++k) {
      vf t00{};
      for (int j = 0; j < 4; ++j) {
        const vf* t = r + 16 * k + 4 * j;
        t00 += wy[j] * (wx[0] * t[0] + wx[1] * t[1] + wx[2] * t[2] + wx[3] * t[3]);
      }
      v += wz[k] * t00;
    }
    v += ref;
    const vf g = a.sign * ((a.scale * v + a.offset) - a.iso);
    const vi active = vi{} + s < steps;
    const vi far = g >= 0.0f;  // NaN: the near side, as the scalar bisection has it
    const auto past = __builtin_convertvector(far & active, vl) != 0;
    const auto before = __builtin_convertvector((far == 0) & active, vl) != 0;
    hi = past ? mid : hi;
    lo = before ? mid : lo;
  }
  for (int l = 0; l < lanes && std::size_t(l) < count; ++l) {
    const std::uint32_t i = lane(l);
    a.lo[i] = lo[l], a.hi[i] = hi[l];
  }
}

}  // namespace endocast::detail::simd_avx512 or simd_avx2
ENDOCAST_DETAIL_TARGET_END
#undef ENDOCAST_DETAIL_LANES
