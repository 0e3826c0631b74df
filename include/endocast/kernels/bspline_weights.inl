// Cubic B-spline weights of the taps i-1, i, i+1, i+2 at fractional position a = p - floor(p)
// in [0, 1): the value weights, their first and their second derivatives (per voxel).
// Shared C++/GLSL source: see kernels/shared_begin.inl. Included inside SharedKernels only.
#ifndef ENDOCAST_INSIDE_SHARED_KERNELS
#error "kernels/bspline_weights.inl is internal: include the public header that uses it"
#endif
ENDOCAST_SHARED_SOURCE(bspline_weights,
ENDOCAST_FN vec4 endocast_bspline_w(real a) {
  real b = real(1) - a;
  real a2 = a * a;
  real a3 = a2 * a;
  return vec4(b * b * b, real(3) * a3 - real(6) * a2 + real(4),
              real(-3) * a3 + real(3) * a2 + real(3) * a + real(1), a3) * real(1.0 / 6.0);
}
ENDOCAST_FN vec4 endocast_bspline_dw(real a) {
  real b = real(1) - a;
  return vec4(-b * b, real(3) * a * a - real(4) * a, real(-3) * a * a + real(2) * a + real(1), a * a) *
         real(0.5);
}
)
ENDOCAST_SHARED_SOURCE(bspline_second_weights,
ENDOCAST_FN vec4 endocast_bspline_d2w(real a) {
  return vec4(real(1) - a, real(3) * a - real(2), real(1) - real(3) * a, a);
}
)
