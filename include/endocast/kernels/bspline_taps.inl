// The 64-tap cubic B-spline: value, gradient and Hessian in index space from texel fetches,
// borders clamped to the edge voxel. The reference for every faster formulation.
// Shared C++/GLSL source: see kernels/shared_begin.inl. Included inside SharedKernels only.
#ifndef ENDOCAST_INSIDE_SHARED_KERNELS
#error "kernels/bspline_taps.inl is internal: include the public header that uses it"
#endif
ENDOCAST_SHARED_SOURCE(bspline_taps,
ENDOCAST_FN void endocast_bspline_taps(vec3 p, ENDOCAST_OUT(real) value, ENDOCAST_OUT(vec3) gradient,
                                       ENDOCAST_OUT(mat3) hessian) {
  vec3 fl = floor(p);
  vec3 a = p - fl;
  ivec3 base = ivec3(fl) - ivec3(1);
  vec4 wx = endocast_bspline_w(a.x);
  vec4 wy = endocast_bspline_w(a.y);
  vec4 wz = endocast_bspline_w(a.z);
  vec4 dx = endocast_bspline_dw(a.x);
  vec4 dy = endocast_bspline_dw(a.y);
  vec4 dz = endocast_bspline_dw(a.z);
  vec4 sx = endocast_bspline_d2w(a.x);
  vec4 sy = endocast_bspline_d2w(a.y);
  vec4 sz = endocast_bspline_d2w(a.z);
  value = real(0);
  gradient = vec3(real(0));
  vec3 second = vec3(real(0));
  vec3 mixed = vec3(real(0));
  for (int k = 0; k < 4; ++k) {
    for (int j = 0; j < 4; ++j) {
      for (int i = 0; i < 4; ++i) {
        real f = endocast_fetch_texel(base + ivec3(i, j, k));
        value += wx[i] * wy[j] * wz[k] * f;
        gradient += vec3(dx[i] * wy[j] * wz[k], wx[i] * dy[j] * wz[k], wx[i] * wy[j] * dz[k]) * f;
        second += vec3(sx[i] * wy[j] * wz[k], wx[i] * sy[j] * wz[k], wx[i] * wy[j] * sz[k]) * f;
        mixed += vec3(dx[i] * dy[j] * wz[k], dx[i] * wy[j] * dz[k], wx[i] * dy[j] * dz[k]) * f;
      }
    }
  }
  hessian = mat3(second.x, mixed.x, mixed.y, mixed.x, second.y, mixed.z, mixed.y, mixed.z, second.z);
}
)
