// The air/fluid transition probability at a first hit (section 3.2 of the paper), a pure
// function of three cues:
//   mip_hu       maximum intensity of n samples along the normal into the wall (HU);
//   gradient     the gradient magnitude at the hit (HU / mm);
//   up_alignment dot(normal towards the viewer, -gravity), in [-1, 1].
// Each cue is a linear ramp between its two edges, clamped to [0, 1]; then
//   p = c_mip * (1 - w_gradient * (1 - c_gradient)) * (1 - w_gravity * (1 - c_gravity)).
// The MIP cue gates everything (no high intensity behind the surface, no fluid); the other two
// only lower p. NaN cues count as no evidence: a NaN MIP gives p = 0, a NaN gradient or
// alignment gives its cue 0. Edges with hi <= lo make a step at lo.
// Shared C++/GLSL source: see kernels/shared_begin.inl. Included inside SharedKernels only.
#ifndef ENDOCAST_INSIDE_SHARED_KERNELS
#error "kernels/transition_classifier.inl is internal: include the public header that uses it"
#endif
ENDOCAST_SHARED_SOURCE(transition_classifier,
ENDOCAST_FN real endocast_ramp(real lo, real hi, real x) {
  real r = hi > lo ? (x - lo) / (hi - lo) : (x >= lo ? real(1) : real(0));
  return r >= real(0) ? min(r, real(1)) : real(0);
}
ENDOCAST_FN real endocast_transition_probability(real mip_hu, real gradient, real up_alignment, real mip_lo,
                                                 real mip_hi, real gradient_lo, real gradient_hi, real align_lo,
                                                 real align_hi, real w_gradient, real w_gravity) {
  real c_mip = endocast_ramp(mip_lo, mip_hi, mip_hu);
  real c_gradient = endocast_ramp(gradient_lo, gradient_hi, gradient);
  real c_gravity = endocast_ramp(align_lo, align_hi, up_alignment);
  real p = c_mip * (real(1) - w_gradient * (real(1) - c_gradient)) * (real(1) - w_gravity * (real(1) - c_gravity));
  return p >= real(0) ? min(p, real(1)) : real(0);
}
// The level-aware decision (ClassifierMode::Levels): a hit within `tolerance` mm of a measured
// pool's level plane, with anything brighter than tissue behind it (the MIP above the film
// edges, low enough for a film of fluid thinner than the blur), is the air-fluid layer for sure
// (c_level 1, falling to 0 at twice the tolerance); otherwise the three cues decide. The larger
// of the two is then decided by the ramp [decide_lo, decide_hi] (clear evidence becomes 0 or 1,
// only what lies between is blended). level_distance < 0 or NaN: no level there. A hit whose
// level evidence is at least one half is a level hit: the ray program passes its layer without the
// transfer function (it is air over fluid, not thin tissue).
ENDOCAST_FN real endocast_level_cue(real level_distance, real tolerance) {
  return level_distance >= real(0) ? real(1) - endocast_ramp(tolerance, real(2) * tolerance, level_distance) : real(0);
}
ENDOCAST_FN real endocast_level_evidence(real mip_hu, real film_lo, real film_hi, real level_distance, real tolerance,
                                         real up_alignment, real align_lo, real align_hi) {
  return endocast_level_cue(level_distance, tolerance) * endocast_ramp(film_lo, film_hi, mip_hu) *
         endocast_ramp(align_lo, align_hi, up_alignment);
}
ENDOCAST_FN real endocast_level_probability(real p_cues, real level_evidence, real decide_lo, real decide_hi) {
  real p = max(level_evidence, p_cues);
  return endocast_ramp(decide_lo, decide_hi, p);
}
)
