// Principal curvatures from the gradient g and Hessian H of a scalar field (Kindlmann et al.,
// "Curvature-based transfer functions for direct volume rendering", 2003):
//   n = -s g / |g|,  P = I - n n^T,  G = -s P H P / |g|,
//   k1,2 = (trace(G) +- sqrt(2 |G - trace(G) P / 2|_F^2)) / 2,
// with s = +1 for a surface seen from the low side (air -> tissue) and s = -1 from the high
// side (fluid -> tissue). Curvature is positive where the surface bulges towards the viewer
// (a polyp cap: k1, k2 > 0; the lumen wall seen from inside: k2 < 0). Units: 1 / (the unit of
// the frame of g and H). Degenerate points: |g| <= min_gradient (or any NaN or infinity in g
// or H) returns false and sets every output to zero. The discriminant is computed from the
// traceless part of G, which is >= 0 by construction and accurate near umbilics (the textbook
// 2|G|^2 - trace^2 loses half the digits there); it is still clamped at zero, and at umbilics
// (k1 = k2) e1 is any unit tangent.
// Shared C++/GLSL source: see detail/shared_source.hpp. Included inside SharedKernels only.
ENDOCAST_SHARED_SOURCE(curvature,
ENDOCAST_CONST real endocast_pi = real(3.14159265358979323846);
ENDOCAST_FN bool endocast_curvature(vec3 g, mat3 H, real orientation, real min_gradient, ENDOCAST_OUT(vec3) n,
                                    ENDOCAST_OUT(real) k1, ENDOCAST_OUT(real) k2, ENDOCAST_OUT(vec3) e1,
                                    ENDOCAST_OUT(vec3) e2) {
  n = vec3(real(0));
  e1 = vec3(real(0));
  e2 = vec3(real(0));
  k1 = real(0);
  k2 = real(0);
  real len = length(g);
  real hsum = real(0);
  for (int c = 0; c < 3; ++c) {
    hsum += abs(H[c][0]) + abs(H[c][1]) + abs(H[c][2]);
  }
  if (!(len > min_gradient) || !(len < real(3.0e38)) || !(hsum < real(3.0e38))) {
    return false;
  }
  vec3 nn = g * (-orientation / len);
  mat3 P = mat3(real(1)) - outerProduct(nn, nn);
  mat3 G = (P * H * P) * (-orientation / len);
  real T = G[0][0] + G[1][1] + G[2][2];
  mat3 D = G - P * (real(0.5) * T);
  real D2 = real(0);
  for (int c = 0; c < 3; ++c) {
    D2 += dot(D[c], D[c]);
  }
  real disc = sqrt(max(real(0), real(2) * D2));
  n = nn;
  k1 = real(0.5) * (T + disc);
  k2 = real(0.5) * (T - disc);
  mat3 M = G - P * k2;
  vec3 best = M[0];
  if (dot(M[1], M[1]) > dot(best, best)) {
    best = M[1];
  }
  if (dot(M[2], M[2]) > dot(best, best)) {
    best = M[2];
  }
  best = best - nn * dot(best, nn);
  real blen = length(best);
  if (!(blen > real(1.0e-6) * (abs(k1) + abs(k2)) && blen > real(0))) {
    best = abs(nn.x) < real(0.6) ? cross(nn, vec3(real(1), real(0), real(0))) : cross(nn, vec3(real(0), real(1), real(0)));
    blen = length(best);
  }
  e1 = best / blen;
  e2 = cross(nn, e1);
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
