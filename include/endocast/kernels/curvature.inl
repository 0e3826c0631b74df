// Principal curvatures from the gradient g and Hessian H of a scalar field (Kindlmann et al.,
// "Curvature-based transfer functions for direct volume rendering", 2003):
//   n = -s g / |g|, and in a tangent frame (u, v) of n the shape operator
//   S = -s / |g| [u.Hu  u.Hv; v.Hu  v.Hv]  (the 2 x 2 restriction of Kindlmann's -s P H P / |g|),
//   k1,2 = (a + d) / 2 +- sqrt(((a - d) / 2)^2 + b^2)  for S = [a b; b d],
// with s = +1 for a surface seen from the low side (air -> tissue) and s = -1 from the high
// side (fluid -> tissue). Curvature is positive where the surface bulges towards the viewer
// (a polyp cap: k1, k2 > 0; the lumen wall seen from inside: k2 < 0). Units: 1 / (the unit of
// the frame of g and H). Degenerate points: |g| <= min_gradient (or any NaN or infinity in g
// or H) returns false and sets every output to zero. The discriminant is a sum of squares,
// >= 0 by construction and accurate near umbilics (the textbook 2|G|^2 - trace(G)^2 loses half
// the digits there); it is still clamped at zero, and at umbilics (k1 = k2) e1 is any unit
// tangent.
// Shared C++/GLSL source: see kernels/shared_begin.inl. Included inside SharedKernels only.
#ifndef ENDOCAST_INSIDE_SHARED_KERNELS
#error "kernels/curvature.inl is internal: include the public header that uses it"
#endif
ENDOCAST_SHARED_SOURCE(curvature,
ENDOCAST_CONST real endocast_pi = real(3.14159265358979323846);
// The shape operator [a b; b d] (as abd) in the tangent frame (u, v) of the normal n; false,
// with zero outputs, at a degenerate point.
ENDOCAST_FN bool endocast_shape_operator(vec3 g, mat3 H, real orientation, real min_gradient, ENDOCAST_OUT(vec3) n,
                                         ENDOCAST_OUT(vec3) u, ENDOCAST_OUT(vec3) v, ENDOCAST_OUT(vec3) abd) {
  n = vec3(real(0));
  u = vec3(real(0));
  v = vec3(real(0));
  abd = vec3(real(0));
  real len = length(g);
  real hsum = dot(abs(H[0]) + abs(H[1]) + abs(H[2]), vec3(real(1)));
  if (!(len > min_gradient) || !(len < real(3.0e38)) || !(hsum < real(3.0e38))) {
    return false;
  }
  n = g * (-orientation / len);
  u = abs(n.x) < real(0.6) ? vec3(real(0), n.z, -n.y) : vec3(-n.z, real(0), n.x);
  u = u / length(u);
  v = cross(n, u);
  vec3 hu = H * u;
  vec3 hv = H * v;
  real scale = -orientation / len;
  abd = vec3(scale * dot(u, hu), scale * dot(u, hv), scale * dot(v, hv));
  return true;
}
// k1 >= k2 alone, without the normal and the principal directions.
ENDOCAST_FN bool endocast_principal_curvatures(vec3 g, mat3 H, real orientation, real min_gradient,
                                               ENDOCAST_OUT(real) k1, ENDOCAST_OUT(real) k2) {
  vec3 n;
  vec3 u;
  vec3 v;
  vec3 abd;
  bool valid = endocast_shape_operator(g, H, orientation, min_gradient, n, u, v, abd);
  real half_trace = real(0.5) * (abd.x + abd.z);
  real half_diff = real(0.5) * (abd.x - abd.z);
  real disc = sqrt(max(real(0), half_diff * half_diff + abd.y * abd.y));
  k1 = half_trace + disc;
  k2 = half_trace - disc;
  return valid;
}
ENDOCAST_FN bool endocast_curvature(vec3 g, mat3 H, real orientation, real min_gradient, ENDOCAST_OUT(vec3) n,
                                    ENDOCAST_OUT(real) k1, ENDOCAST_OUT(real) k2, ENDOCAST_OUT(vec3) e1,
                                    ENDOCAST_OUT(vec3) e2) {
  vec3 u;
  vec3 v;
  vec3 abd;
  e1 = vec3(real(0));
  e2 = vec3(real(0));
  k1 = real(0);
  k2 = real(0);
  if (!endocast_shape_operator(g, H, orientation, min_gradient, n, u, v, abd)) {
    return false;
  }
  real half_trace = real(0.5) * (abd.x + abd.z);
  real half_diff = real(0.5) * (abd.x - abd.z);
  real b = abd.y;
  real disc = sqrt(max(real(0), half_diff * half_diff + b * b));
  k1 = half_trace + disc;
  k2 = half_trace - disc;
  // eigenvector of [[a, b], [b, d]] for k1, from the better conditioned of its two forms
  vec2 w = half_diff >= real(0) ? vec2(half_diff + disc, b) : vec2(b, disc - half_diff);
  real wl = length(w);
  if (!(wl > real(0))) {
    w = vec2(real(1), real(0));
    wl = real(1);
  }
  e1 = (u * w.x + v * w.y) / wl;
  e2 = cross(n, e1);
  return true;
}
ENDOCAST_FN real endocast_shape_index(real k1, real k2) {
  if (k1 - k2 <= real(0)) {
    return k1 > real(0) ? real(1) : (k1 < real(0) ? real(-1) : real(0));
  }
  return real(2) / endocast_pi * atan((k1 + k2) / (k1 - k2));
}
ENDOCAST_FN real endocast_curvedness(real k1, real k2) {
  return sqrt(real(0.5) * (k1 * k1 + k2 * k2));
}
)
