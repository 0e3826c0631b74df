// First crossing of a threshold along a ray, with a fixed step, and its refinement inside the
// bracket. The field is endocast_field(p); sign = +1 looks for a rising crossing (air ->
// tissue: f goes from below the threshold to at or above it), sign = -1 for a falling one
// (fluid -> tissue, the paper's inverted second surface). Ray parameter t in the units of
// origin and dir.
//  - endocast_find_crossing samples t_start, t_start + step, ... up to t_end (at most
//    endocast_max_march_steps samples) and returns the first bracket [t_lo, t_hi] with
//    g(t_lo) < 0 <= g(t_hi), g = sign * (f - threshold). A start at or above the threshold is
//    no crossing; NaN samples never open or close a bracket.
//  - endocast_refine_bisection halves the bracket `steps` times and returns its midpoint:
//    error <= (t_hi - t_lo) / 2^(steps + 1) for any field, steps and plateaus included.
//  - endocast_refine_illinois runs regula falsi with the Illinois fix (the retained end's value
//    is halved when the same end is kept twice), falling back to bisection for a step that
//    would leave the bracket or meets NaN; returns the secant estimate of the final bracket.
// Neither leaves its bracket; both stop after `steps` field evaluations.
// Shared C++/GLSL source: see kernels/shared_begin.inl. Included inside SharedKernels only.
#ifndef ENDOCAST_INSIDE_SHARED_KERNELS
#error "kernels/hit_search.inl is internal: include the public header that uses it"
#endif
ENDOCAST_SHARED_SOURCE(hit_search,
ENDOCAST_CONST int endocast_max_march_steps = 1048576;
ENDOCAST_FN bool endocast_find_crossing(vec3 origin, vec3 dir, real t_start, real t_end, real step, real threshold,
                                        real sign, ENDOCAST_OUT(real) t_lo, ENDOCAST_OUT(real) t_hi,
                                        ENDOCAST_OUT(real) g_lo, ENDOCAST_OUT(real) g_hi) {
  t_lo = t_start;
  t_hi = t_start;
  g_lo = real(0);
  g_hi = real(0);
  if (!(step > real(0)) || !(t_end >= t_start)) {
    return false;
  }
  real count = ceil((t_end - t_start) / step);
  if (!(count <= real(endocast_max_march_steps))) {
    count = real(endocast_max_march_steps);
  }
  int n = int(count);
  real prev_t = t_start;
  real prev = sign * (endocast_field(origin + dir * t_start) - threshold);
  for (int i = 1; i <= n; ++i) {
    real t = min(t_start + real(i) * step, t_end);
    real g = sign * (endocast_field(origin + dir * t) - threshold);
    if (prev < real(0) && g >= real(0)) {
      t_lo = prev_t;
      t_hi = t;
      g_lo = prev;
      g_hi = g;
      return true;
    }
    prev = g;
    prev_t = t;
  }
  return false;
}
ENDOCAST_FN real endocast_refine_bisection(vec3 origin, vec3 dir, real threshold, real sign, real t_lo, real t_hi,
                                           int steps) {
  for (int i = 0; i < steps; ++i) {
    real t = real(0.5) * (t_lo + t_hi);
    real g = sign * (endocast_field(origin + dir * t) - threshold);
    if (g >= real(0)) {
      t_hi = t;
    } else {
      t_lo = t;
    }
  }
  return real(0.5) * (t_lo + t_hi);
}
ENDOCAST_FN real endocast_refine_illinois(vec3 origin, vec3 dir, real threshold, real sign, real t_lo, real t_hi,
                                          real g_lo, real g_hi, int steps) {
  int kept = 0;
  for (int i = 0; i < steps; ++i) {
    real denom = g_hi - g_lo;
    real t = denom > real(0) ? (t_lo * g_hi - t_hi * g_lo) / denom : real(0.5) * (t_lo + t_hi);
    if (!(t > t_lo && t < t_hi)) {
      t = real(0.5) * (t_lo + t_hi);
    }
    real g = sign * (endocast_field(origin + dir * t) - threshold);
    if (g >= real(0)) {
      t_hi = t;
      g_hi = g;
      if (kept == 1) {
        g_lo *= real(0.5);
      }
      kept = 1;
    } else {
      t_lo = t;
      if (g < real(0)) {
        g_lo = g;
      }
      if (kept == -1) {
        g_hi *= real(0.5);
      }
      kept = -1;
    }
  }
  real denom = g_hi - g_lo;
  real t = denom > real(0) ? (t_lo * g_hi - t_hi * g_lo) / denom : real(0.5) * (t_lo + t_hi);
  return clamp(t, t_lo, t_hi);
}
ENDOCAST_FN real endocast_max_along(vec3 p, vec3 dir, real step, int count) {
  real m = real(-3.0e38);
  for (int i = 1; i <= count; ++i) {
    real f = endocast_field(p + dir * (real(i) * step));
    if (f > m) {
      m = f;
    }
  }
  return m;
}
)
