// The cleansing ray program's decisions after the first hit (sections 3.2-3.4 of Russ et al.
// 2010), written once for the CPU renderer and the emitted GLSL: where a ray starts, the
// classifier at the first hit, the partial-volume pass, the walk through the air-fluid layer,
// the second (inverted) surface, the half maximum, a ray that leaves the volume, and the
// composition (rules 1-3) into one EndocastPixel. What each backend does for itself:
//   endocast_inf()                                  +infinity
//   endocast_field_w(w)                             the field (HU) at world point w
//   endocast_gradient_w(w)                          its world gradient (HU / mm)
//   endocast_sample_w(w, out v, out g)              both, in one sample
//   endocast_march(eye, dir, t0, t1, iso, sign, out t)   the first crossing of iso, refined
//   endocast_refine_w(eye, dir, level, sign, t_lo, t_hi, g_lo, g_hi)   a bracket refined
//   endocast_level_height(w)                        (levels) the level plane's height (mm along
//                                                   up) in w's brick; below -1e29 where none
//   endocast_sample_behind(eye, dir, t, step, n)    (half maximum) get ready for
//   endocast_behind(eye, dir, t, step, j)           the field at t - step j, j = 0..n
// and the first hit itself (the march and its packets), and the buffer writes.
// Features: ENDOCAST_WHEN(cleansing | levels | half_maximum) { ... } is compiled (C++) or
// emitted (GLSL) only for a plan that has it. ENDOCAST_SUBSAMPLES is the count of linear
// sub-samples between tricubic samples of the partial-volume pass.
// Degenerate cases: a zero gradient gives the normal -dir; NaN samples add no opacity and open
// no bracket; a ray that runs out of the data in fluid or in the air-fluid layer ends at the exit
// as LeftVolume.
// Shared C++/GLSL source: see kernels/shared_begin.inl. Included by render/ray_program.hpp only.
#ifndef ENDOCAST_INSIDE_SHARED_KERNELS
#error "kernels/ray_program.inl is internal: include endocast/render/ray_program.hpp"
#endif
ENDOCAST_SHARED_SOURCE(ray_common,
ENDOCAST_FN EndocastHit endocast_hit(bool found, real t, bool from_air) {
  EndocastHit h;
  h.found = found;
  h.t = t;
  h.from_air = from_air;
  return h;
}
ENDOCAST_FN vec3 endocast_unit_normal(vec3 g, real side, vec3 dir) {
  real l = length(g);
  vec3 n = l > real(0) ? g * (side / l) : -dir;
  return dot(n, dir) > real(0) ? -n : n;
}
ENDOCAST_FN int endocast_start_of(real eye_hu, real t0) {
  bool in_fluid = false;
  ENDOCAST_WHEN(cleansing) {
    in_fluid = eye_hu >= endocast_q.second_iso;
  }
  if (eye_hu >= endocast_q.iso && t0 == real(0) && !in_fluid) {
    return endocast_start_tissue;
  }
  if (in_fluid && t0 == real(0)) {
    return endocast_start_fluid;
  }
  return endocast_start_air;
}
)
ENDOCAST_SHARED_SOURCE(ray_shore,
// levels only: the fluid beside a wall point, 3 level_sigma from it into the lumen, for the
// half maximum. A ray's own peak in front of the wall is a poor measure of the fluid there in
// two cases. A ray that comes down through the level meets the peak nearer the level, where
// the air's blur lowers it, and on a short path beside the wall the wall's blur lowers it too
// (a plane wall meeting a level, seen from above: 0.2-1.2 mm behind it between 0.5 and 3 mm
// below the level). A ray that grazes a wall under fluid stays within a millimetre of it, so
// its peak is the wall's blurred edge rather than the fluid, and the half maximum between that
// and tissue lies behind the wall (`thin-pools`' median error under fluid was 0.51 mm, both
// lenses). So within 3 level_sigma below the level plane this is the field along the level
// part of the point's gradient (at the point's own depth: along the full gradient, which the
// level edge tilts, a steep wall's sample reaches into the air or deeper fluid); elsewhere
// (deeper, no level, or above the plane: a wall under fluid there is rare, and the bound
// below holds its sample) it is the field along the gradient (the field rises from tissue to
// fluid, so the gradient points into the lumen), at most what puts the half maximum three
// quarters of the way from tissue to the ray's peak (so that the ray still crosses it; a
// grazing ray in a crevice beside a polyp otherwise draws its wall in the fluid: `endocast
// report cleansing --quick`, wall inside fluid on `clinical` 0.70 % without the bound, 0.16 %
// with it). The caller keeps the larger of this and the ray's peak. Degenerate: level_sigma
// 0, a zero gradient, a NaN sample, or, within the band, no level part of the gradient: -inf.
ENDOCAST_FN real endocast_fluid_beside_wall(vec3 w, real ray_peak) {
  real s = endocast_q.level_sigma;
  vec3 g = endocast_gradient_w(w);
  real g_len = length(g);
  if (!(s > real(0)) || !(g_len > real(0))) {
    return -endocast_inf();
  }
  real level = endocast_level_height(w);
  vec3 up = endocast_q.gravity_up;
  real depth = (level - dot(w, up)) / s;
  if (level > real(-1.0e29) && depth > real(0) && depth < real(3)) {
    vec3 flat_part = g - dot(g, up) * up;
    real flat_length = length(flat_part);
    if (!(flat_length > real(0))) {
      return -endocast_inf();
    }
    return endocast_field_w(w + flat_part * (real(3) * s / flat_length));
  }
  real beside = endocast_field_w(w + g * (real(3) * s / g_len));
  real bound = endocast_q.tissue + real(1.5) * (ray_peak - endocast_q.tissue);
  // comparisons rather than min(): GLSL leaves min() of a NaN undefined
  return beside < bound ? beside : (beside >= bound ? bound : -endocast_inf());
}
// levels only, for a ray whose eye is in the fluid (at any layer of its walk): a level seen
// from below beside a shore (for rays from air, which walk through the layer from above, this
// rule took thin walls at the level for wedges and drew the wall behind them). The air wedge between the level and a
// shore rising out of the fluid is too thin along the ray for the field to fall below the iso
// there, so the falling crossing at the level looks like a fluid-tissue wall (drawn on the
// level, facing down). It is the level when it lies on a measured level plane (within the
// level tolerance), the field's gradient points down along gravity (within 30 degrees: a wall
// under fluid facing down at exactly the level's height is rare) and the field beyond it dips
// at least a quarter of the way from tissue to the iso (air in the wedge, not a fold's
// underside). The wall is then where the field rises again through the half maximum between the wedge's
// lowest value and tissue, met from air. Returns its distance, or -1 where the crossing is
// taken as a wall.
ENDOCAST_FN real endocast_shore_above_level(vec3 eye, vec3 dir, real t_wall, vec3 g_wall, real reach, real t1) {
  vec3 x = eye + dir * t_wall;
  vec3 up = endocast_q.gravity_up;
  real level = endocast_level_height(x);
  real g_len = length(g_wall);
  if (level < real(-1.0e29) || !(abs(dot(x, up) - level) <= endocast_q.level_tolerance) ||
      !(dot(g_wall, up) < real(-0.866) * g_len)) {
    return real(-1);
  }
  real step = real(0.5) * endocast_q.mean_spacing;
  real t_low = t_wall;
  real low = endocast_field_w(x);
  for (int guard = 0; guard < endocast_max_walk_steps; ++guard) {
    real t = t_low + step;
    if (!(t <= reach)) {
      break;
    }
    real f = endocast_field_w(eye + dir * t);
    if (!(f < low)) {
      break;
    }
    low = f;
    t_low = t;
  }
  if (!(low < endocast_q.tissue - real(0.25) * (endocast_q.tissue - endocast_q.iso))) {
    return real(-1);
  }
  real rise_to = real(0.5) * (low + endocast_q.tissue);
  real t_shore = real(0);
  if (!endocast_march(eye, dir, t_low, min(t_low + real(4) * endocast_q.edge_width, t1), rise_to, real(1), t_shore)) {
    return real(-1);
  }
  return t_shore;
}
)
// cleansing only: the transfer function, the second surface and the layer walk, the exit
ENDOCAST_SHARED_SOURCE(ray_cleansing,
ENDOCAST_FN real endocast_tf_density(real hu, real gradient) {
  real tent = max(real(0), real(1) - abs(hu - endocast_q.tf_centre) / endocast_q.tf_half_width);
  real g = clamp((gradient - endocast_q.tf_gradient_lo) / max(endocast_q.tf_gradient_hi - endocast_q.tf_gradient_lo, real(1e-9)),
                 real(0), real(1));
  return endocast_q.tf_opacity * tent * (real(1) - g);
}
ENDOCAST_FN EndocastHit endocast_second_hit(vec3 eye, vec3 dir, real t0, real t1, bool eye_in_fluid) {
  real t_found = real(0);
  ENDOCAST_WHEN(levels) {
    if (endocast_field_w(eye + dir * t0) < endocast_q.second_iso) {
      real step = endocast_q.step;
      real dwell = real(2) * endocast_q.edge_width;
      real near_tissue = endocast_q.tissue - real(0.25) * (endocast_q.tissue - endocast_q.iso);
      real enter = endocast_q.film_hi;
      real t = t0;
      real t_tissue = real(-1);
      real prev_t = t0;
      real peak = -endocast_inf();
      real prev = endocast_field_w(eye + dir * t0);
      for (int guard = 0; guard < endocast_max_walk_steps && t < t1; ++guard) {
        t = min(t + step, t1);
        real f = endocast_field_w(eye + dir * t);
        if (f >= endocast_q.second_iso) {
          break;
        }
        if (f < endocast_q.iso) {
          bool found = endocast_march(eye, dir, t, t1, endocast_q.iso, real(1), t_found);
          return endocast_hit(found, t_found, true);
        }
        peak = max(peak, f);
        if (peak >= enter) {
          real level = min(real(0.5) * (peak + endocast_q.tissue), endocast_q.wall_cap);
          if (f < level && prev >= level) {
            return endocast_hit(true, endocast_refine_w(eye, dir, level, real(-1), prev_t, t, level - prev, level - f), false);
          }
        } else {
          bool plateau = f >= near_tissue && length(endocast_gradient_w(eye + dir * t)) < endocast_q.tf_gradient_hi;
          if (!plateau) {
            t_tissue = real(-1);
          }
          if (plateau && t_tissue < real(0)) {
            t_tissue = t;
            if (prev < near_tissue) {
              t_tissue = endocast_refine_w(eye, dir, near_tissue, real(1), prev_t, t, prev - near_tissue, f - near_tissue);
            }
          }
          if (t_tissue >= real(0) && t - t_tissue > dwell) {
            return endocast_hit(true, t_tissue, true);
          }
        }
        prev = f;
        prev_t = t;
      }
      t0 = t;
      if (!(t0 < t1)) {
        return endocast_hit(false, real(0), false);
      }
    }
  }
  real settle = real(2) * endocast_q.mean_spacing;
  ENDOCAST_WHEN(levels) {
    settle = max(real(2) * endocast_q.mean_spacing, real(1.5) * endocast_q.edge_width);
  }
  for (int layer = 0; layer < 4; ++layer) {
    real t_wall = real(0);
    if (!endocast_march(eye, dir, t0, t1, endocast_q.second_iso, real(-1), t_wall)) {
      return endocast_hit(false, real(0), false);
    }
    // fluid to air (a level seen from below) rather than to tissue: the field falls below the iso
    // within the settle distance across the boundary, which a grazing ray stretches by
    // 1 / |cos| of its angle to the boundary's normal
    vec3 g_wall = endocast_gradient_w(eye + dir * t_wall);
    real g_len = length(g_wall);
    real across = g_len > real(0) && g_len < endocast_inf() ? abs(dot(dir, g_wall)) / g_len : real(1);
    // with levels, stretched only where the crossing is at least as steep as the classifier's low
    // gradient edge (`gradient_lo`): derived from the volume, that edge is under half the level
    // edge's steepest gradient, and the second iso lies where the edge is still near its
    // steepest. A polyp's head touching the level from below is crossed in its flat blurred
    // field, and a grazing ray through it would reach the air over the thin fluid above it
    // within the stretch. Fixed thresholds (the paper's classifier) keep the plain stretch: the
    // second iso may lie in the edge's tail there.
    ENDOCAST_WHEN(levels) {
      if (!(g_len >= endocast_q.gradient_lo)) {
        across = real(1);
      }
    }
    real reach = min(t_wall + settle / max(across, real(0.2)), t1);
    real t_gap = real(0);
    if (!(reach > t_wall) || !endocast_march(eye, dir, t_wall, reach, endocast_q.iso, real(-1), t_gap)) {
      ENDOCAST_WHEN(levels) {
        if (eye_in_fluid) {
          real t_shore = endocast_shore_above_level(eye, dir, t_wall, g_wall, reach, t1);
          if (t_shore > real(0)) {
            return endocast_hit(true, t_shore, true);
          }
        }
      }
      return endocast_hit(true, t_wall, false);
    }
    real t_air = real(0);
    if (!endocast_march(eye, dir, t_gap, t1, endocast_q.iso, real(1), t_air)) {
      return endocast_hit(false, real(0), false);
    }
    if (!(endocast_field_w(eye + dir * (t_air + settle)) >= endocast_q.second_iso)) {
      return endocast_hit(true, t_air, true);
    }
    t0 = t_air;
  }
  return endocast_hit(false, real(0), false);
}
)
// half maximum only: the second surface moved to the half maximum between fluid and tissue
ENDOCAST_SHARED_SOURCE(ray_half_maximum,
ENDOCAST_CONST int endocast_half_maximum_samples = 12;
ENDOCAST_FN real endocast_half_maximum(vec3 eye, vec3 dir, real t, real t_min) {
  real step = real(0.25) * endocast_q.edge_width;
  int sampled = 0;
  for (int j = 1; j <= endocast_half_maximum_samples; ++j) {
    if (t - step * real(j) < t_min) {
      break;
    }
    sampled = j;
  }
  endocast_sample_behind(eye, dir, t, step, sampled);
  real fluid = -endocast_inf();
  real t_fluid = t;
  for (int j = 1; j <= sampled; ++j) {
    real v = endocast_behind(eye, dir, t, step, j);
    if (v > fluid) {
      fluid = v;
      t_fluid = t - step * real(j);
    }
  }
  real ray_peak = fluid;
  ENDOCAST_WHEN(levels) {
    fluid = max(fluid, endocast_fluid_beside_wall(eye + dir * t, ray_peak));
  }
  real level = min(real(0.5) * (fluid + endocast_q.tissue), endocast_q.wall_cap);
  if (!(level > endocast_q.second_iso)) {
    return t;
  }
  ENDOCAST_WHEN(levels) {
    // a ray whose peak stays below the half maximum at the point's depth meets the wall
    // shallower, just past its peak
    if (!(ray_peak >= level)) {
      level = endocast_q.tissue + real(0.9) * (ray_peak - endocast_q.tissue);
    }
  }
  real t_hi = t;
  for (int j = 1; j <= sampled; ++j) {
    real tj = t - step * real(j);
    if (tj < t_fluid - real(1e-9)) {
      break;
    }
    real v = endocast_behind(eye, dir, t, step, j);
    if (v >= level) {
      real g_lo = level - v;
      real g_hi = level - endocast_behind(eye, dir, t, step, j - 1);
      if (!(g_hi > real(0))) {
        return t;
      }
      return endocast_refine_w(eye, dir, level, real(-1), tj, t_hi, g_lo, g_hi);
    }
    t_hi = tj;
  }
  return t;
}
)
// cleansing only: a ray that runs out of the data in fluid or in the air-fluid layer
ENDOCAST_SHARED_SOURCE(ray_left_volume,
ENDOCAST_FN bool endocast_left_volume(vec3 eye, vec3 dir, real t1, bool exits_box, real t_initial_hit, real p_hit,
                                      ENDOCAST_INOUT(EndocastPixel) px) {
  vec3 exit_w = eye + dir * t1;
  real exit_hu = endocast_field_w(exit_w);
  bool in_layer = false;
  ENDOCAST_WHEN(levels) {
    if (exit_hu >= endocast_q.iso) {
      real level = endocast_level_height(exit_w);
      in_layer = level > real(-1.0e29) && abs(dot(exit_w, endocast_q.gravity_up) - level) < real(2) * endocast_q.level_tolerance;
    }
  }
  if (!exits_box || !(exit_hu >= endocast_q.second_iso || in_layer)) {
    return false;
  }
  px.depth = t1;
  px.initial_depth = t_initial_hit;
  px.fluid_depth = t1 - t_initial_hit;
  px.position = exit_w;
  px.normal = -dir;
  px.p = p_hit;
  px.reconstructed = real(1);
  px.transition = ENDOCAST_TRANSITION_LEFT_VOLUME;
  return true;
}
)
// levels only: the wall's normal where it crosses a fluid level (the three-material junction).
// Within 2.5 sigma of a level plane (2 above it) the field's gradient is the wall's plus the level
// edge's, which points along gravity and, right at the plane, is nearly all there is (the wall's
// contrast flips from air-tissue to fluid-tissue there). Model: the CT is a Gaussian blur (the
// field's sigma across a level, `level_sigma`, mm) of tissue behind a plane wall and, in front of
// it, air above and fluid below the level plane. The level edge's gradient at normalised height z
// beside a wall whose normal (into the lumen) has the up-component c is then K phi(z) Phi(-c z /
// sqrt(1 - c^2)) / sigma along up (the fluid wedge's share: the bivariate normal's derivative, the
// point taken on the wall), and along the wall's uphill tangent t the wall's own edge stays put
// while the level's changes, so the field's difference across +-2 sigma of height along t gives K.
// The corrected gradient at the point and at 2 sigma of height above and below it along t (the
// wall's edge is strong at one of them whatever the point's height) are summed into the next
// normal, up to four times (until it moves by less than a degree), from two first guesses: the
// gradient's horizontal part (right for steep walls, where the level dominates) and, where the
// given normal is within 45 degrees of vertical, the given normal (right for shallow shores, where
// it is already close); the shore's wins where it has tissue behind it (the field one sigma behind
// the point along it at most half as far from the tissue's HU as along the steep one's: a steep
// wall taken for a shore has fluid under it, not tissue). Along a wall within 30 degrees of
// horizontal the samples reach at most 4 sigma along t, less than 2 sigma of height. On a level
// surface the classifier left in place the passes return to the vertical (tested with noise). The
// result is faded into the given normal over the band's last half sigma. The level is the one of
// the point's brick, or of the brick 2 sigma back along the ray (a wall brick beside the level's
// columns has none). Degenerate: no level in either brick, farther than 2.5 sigma below its plane
// or 2 sigma above it (beyond it the level's share is small and the correction's noise is not),
// level_sigma 0, junction_normals 0, or a horizontal gradient part of zero: the given normal; a
// wall within 6 degrees of horizontal stops the passes; NaN samples leave the guess as it was.
ENDOCAST_SHARED_SOURCE(ray_junction,
ENDOCAST_FN real endocast_normal_cdf(real x) {
  real y = abs(x) * real(0.7071067811865476);
  real t = real(1) / (real(1) + real(0.3275911) * y);
  real poly = t * (real(0.254829592) + t * (real(-0.284496736) + t * (real(1.421413741) + t * (real(-1.453152027) + t * real(1.061405429)))));
  real erf_y = real(1) - poly * exp(-y * y);
  return x < real(0) ? real(0.5) * (real(1) - erf_y) : real(0.5) * (real(1) + erf_y);
}
ENDOCAST_FN real endocast_wedge_share(real z, real c, real c_sine) {
  return real(0.3989422804014327) * exp(real(-0.5) * z * z) * endocast_normal_cdf(-c * z / c_sine);
}
ENDOCAST_FN vec3 endocast_facing(vec3 m, vec3 dir) {
  return dot(m, dir) > real(0) ? -m : m;
}
// g: the field's gradient at w; reach: the samples' distance along t (2 sigma of height, at
// most 4 sigma along t)
ENDOCAST_FN vec3 endocast_level_free_gradient(vec3 w, vec3 g, vec3 t, real tz, real reach, real c, real level) {
  real s = endocast_q.level_sigma;
  vec3 up = endocast_q.gravity_up;
  real z = (dot(w, up) - level) / s;
  real dz = reach * tz / s;
  real c_sine = sqrt(max(real(1) - c * c, real(1e-4)));
  real h = dz / real(2);  // Simpson's rule over [z - dz, z + dz], four intervals
  real integral = (endocast_wedge_share(z - dz, c, c_sine) + real(4) * endocast_wedge_share(z - h, c, c_sine) +
                   real(2) * endocast_wedge_share(z, c, c_sine) + real(4) * endocast_wedge_share(z + h, c, c_sine) +
                   endocast_wedge_share(z + dz, c, c_sine)) * (h / real(3));
  if (!(integral > real(1e-6))) {
    return g;
  }
  real rise = endocast_field_w(w + t * reach) - endocast_field_w(w - t * reach);
  return g - (rise * endocast_wedge_share(z, c, c_sine) / (s * integral)) * up;
}
ENDOCAST_FN vec3 endocast_junction_fit(vec3 x, vec3 g, vec3 dir, vec3 m, real level) {
  real s = endocast_q.level_sigma;
  vec3 up = endocast_q.gravity_up;
  for (int pass = 0; pass < 4; ++pass) {
    vec3 t = up - dot(up, m) * m;
    real tl = length(t);
    if (tl < real(0.1)) {
      break;
    }
    t = t / tl;
    real tz = dot(t, up);
    real c = dot(m, up);
    real a = min(real(2) * s / tz, real(4) * s);
    vec3 above = x + t * a;
    vec3 below = x - t * a;
    vec3 g0 = endocast_facing(endocast_level_free_gradient(x, g, t, tz, a, c, level), dir);
    vec3 g1 = endocast_facing(endocast_level_free_gradient(above, endocast_gradient_w(above), t, tz, a, c, level), dir);
    vec3 g2 = endocast_facing(endocast_level_free_gradient(below, endocast_gradient_w(below), t, tz, a, c, level), dir);
    vec3 sum = g0 + g1 + g2;
    if (!(length(sum) > real(0))) {
      break;
    }
    vec3 next = normalize(sum);
    bool settled = dot(next, m) > real(0.99985);  // within a degree
    m = next;
    if (settled) {
      break;
    }
  }
  return m;
}
ENDOCAST_FN vec3 endocast_junction_normal(vec3 x, vec3 dir, vec3 n) {
  real s = endocast_q.level_sigma;
  if (!(s > real(0)) || !(endocast_q.junction_normals > real(0))) {
    return n;
  }
  real level = endocast_level_height(x);
  if (level < real(-1.0e29)) {
    level = endocast_level_height(x - dir * (real(2) * s));  // a wall brick beside the level's columns
  }
  vec3 up = endocast_q.gravity_up;
  // above the level the band ends at 2 sigma: beyond it the level's share is small and the
  // plane-wall model's error on curved walls is not (`endocast report cleansing`: the junction's
  // median 0.1-0.8 degrees lower on every preset than with 2.5 sigma on both sides)
  real band = dot(x, up) > level ? real(2) * s : real(2.5) * s;
  if (level < real(-1.0e29) || !(abs(dot(x, up) - level) < band)) {
    return n;
  }
  vec3 g = endocast_gradient_w(x);
  vec3 flat_part = g - dot(g, up) * up;
  if (!(length(flat_part) > real(0))) {
    return n;
  }
  vec3 m = endocast_junction_fit(x, g, dir, endocast_facing(normalize(flat_part), dir), level);
  if (abs(dot(n, up)) > real(0.7071)) {  // else the plain normal is no shore's: both guesses lie on one side
    vec3 shallow = endocast_junction_fit(x, g, dir, n, level);
    real behind_steep = abs(endocast_field_w(x - m * s) - endocast_q.tissue);
    real behind_shallow = abs(endocast_field_w(x - shallow * s) - endocast_q.tissue);
    if (behind_shallow < real(0.5) * behind_steep) {
      m = shallow;
    }
  }
  // faded out over the band's last half sigma, so that no seam marks where the correction begins
  real inside = clamp((band - abs(dot(x, up) - level)) / (real(0.5) * s), real(0), real(1));
  vec3 blended = mix(n, m, inside * inside * (real(3) - real(2) * inside));
  return length(blended) > real(0) ? normalize(blended) : m;
}
)
// the pixel: start, first hit, (cleansing) classifier, partial-volume pass, second surface,
// composition
ENDOCAST_SHARED_SOURCE(ray_trace,
ENDOCAST_FN void endocast_trace(vec3 eye, vec3 dir, real t0, real t1, bool exits_box, real eye_hu, bool first_found,
                                real t_first, real v_first, vec3 g_first, real mip_first, ENDOCAST_OUT(EndocastPixel) px) {
  px.transition = ENDOCAST_TRANSITION_NONE;
  px.depth = endocast_inf();
  px.initial_depth = endocast_inf();
  px.fluid_depth = real(0);
  px.p = real(0);
  px.high_intensity = real(0);
  px.reconstructed = real(0);
  px.normal = vec3(real(0));
  px.position = vec3(real(0));
  px.curvature = false;
  px.curvature_t = real(0);
  px.curvature_from_high = false;
  if (!(t1 > t0)) {
    return;
  }
  int start = endocast_start_of(eye_hu, t0);
  if (start == endocast_start_tissue) {
    px.depth = real(0);
    px.initial_depth = real(0);
    px.position = eye;
    px.normal = -dir;
    px.transition = ENDOCAST_TRANSITION_EYE_IN_TISSUE;
    return;
  }
  int kind = ENDOCAST_TRANSITION_AIR_TISSUE;
  real t_initial = real(0);
  real t_final = real(0);
  real p = real(0);
  vec3 n_first = vec3(real(0));
  vec3 n_second = vec3(real(0));
  real t_second_surface = real(-1);
  bool second_from_air = false;
  bool eye_in_fluid = false;
  ENDOCAST_WHEN(cleansing) {
    if (start == endocast_start_fluid) {
      EndocastHit h = endocast_second_hit(eye, dir, real(0), t1, true);
      if (!h.found) {
        endocast_left_volume(eye, dir, t1, exits_box, real(0), real(1), px);
        return;
      }
      ENDOCAST_WHEN(half_maximum) {
        if (!h.from_air) {
          h.t = endocast_half_maximum(eye, dir, h.t, real(0));
        }
      }
      t_initial = h.t;
      t_final = h.t;
      vec3 g = endocast_gradient_w(eye + dir * h.t);
      if (h.from_air) {
        n_first = endocast_unit_normal(g, real(-1), dir);
        kind = ENDOCAST_TRANSITION_AIR_TISSUE;
      } else {
        t_second_surface = h.t;
        n_second = endocast_unit_normal(g, real(1), dir);
        kind = ENDOCAST_TRANSITION_FLUID_TISSUE;
        p = real(1);
      }
      eye_in_fluid = true;
    }
  }
  if (!eye_in_fluid) {
    if (!first_found) {
      return;
    }
    t_initial = t_first;
    t_final = t_first;
    n_first = endocast_unit_normal(g_first, real(-1), dir);
    ENDOCAST_WHEN(cleansing) {
      vec3 x1 = eye + dir * t_first;
      vec3 up = endocast_q.gravity_up;
      real glen = length(g_first);
      bool level_hit = false;
      p = endocast_transition_probability(mip_first, glen, dot(n_first, up), endocast_q.mip_lo, endocast_q.mip_hi,
                                          endocast_q.gradient_lo, endocast_q.gradient_hi, endocast_q.align_lo,
                                          endocast_q.align_hi, endocast_q.w_gradient, endocast_q.w_gravity);
      ENDOCAST_WHEN(levels) {
        real level = endocast_level_height(x1);
        real distance = level < real(-1.0e29) ? real(-1) : abs(dot(x1, up) - level);
        real evidence = endocast_level_evidence(mip_first, endocast_q.film_lo, endocast_q.film_hi, distance,
                                                endocast_q.level_tolerance, dot(n_first, up), endocast_q.align_lo,
                                                endocast_q.align_hi);
        p = endocast_level_probability(p, evidence, endocast_q.decide_lo, endocast_q.decide_hi);
        level_hit = evidence >= real(0.5);
      }
      px.high_intensity = p;
      if (p > real(0)) {
        int s = level_hit ? 0 : int(floor(real(endocast_q.k) * abs(dot(n_first, dir))));
        real step = endocast_q.pv_step;
        real alpha = real(0);
        real t_acc = real(0);
        real t_last = t_first;
        vec3 n_acc = vec3(real(0));
        real prev_v = v_first;
        vec3 prev_g = g_first;
        for (int j = 1; j <= s && alpha < endocast_q.full_opacity; ++j) {
          real tj = t_first + step * real(j);
          if (tj > t1) {
            break;
          }
          real cur_v = real(0);
          vec3 cur_g = vec3(real(0));
          endocast_sample_w(eye + dir * tj, cur_v, cur_g);
          real g0 = length(prev_g);
          real gj = length(cur_g);
          int subs = ENDOCAST_SUBSAMPLES + 1;
          for (int k = 1; k <= subs && alpha < endocast_q.full_opacity; ++k) {
            real u = real(k) / real(subs);
            real v = (real(1) - u) * prev_v + u * cur_v;
            real gm = (real(1) - u) * g0 + u * gj;
            real a = real(1) - exp(-endocast_tf_density(v, gm) * step / real(subs));
            if (!(a >= real(0))) {
              a = real(0);
            }
            real w = (real(1) - alpha) * a;
            t_acc += w * (tj - step * (real(1) - u));
            n_acc += w * mix(prev_g, cur_g, u);
            alpha += w;
          }
          prev_v = cur_v;
          prev_g = cur_g;
          t_last = tj;
        }
        real t_dvr = alpha > real(0) ? t_acc / alpha : t_last;
        real t_c = t_dvr;
        real opacity = min(alpha / endocast_q.full_opacity, real(1));
        vec3 n_c = endocast_unit_normal(-n_acc, real(1), dir);
        bool second = false;
        if (alpha < endocast_q.full_opacity) {
          EndocastHit h2 = endocast_second_hit(eye, dir, t_last, t1, false);
          if (!h2.found && p >= real(0.5) && endocast_left_volume(eye, dir, t1, exits_box, t_first, p, px)) {
            return;
          }
          ENDOCAST_WHEN(half_maximum) {
            if (h2.found && !h2.from_air) {
              h2.t = endocast_half_maximum(eye, dir, h2.t, t_last);
            }
          }
          if (h2.found) {
            second = true;
            t_second_surface = h2.t;
            second_from_air = h2.from_air;
            n_second = endocast_unit_normal(endocast_gradient_w(eye + dir * h2.t), h2.from_air ? real(-1) : real(1), dir);
            t_c = opacity * t_dvr + (real(1) - opacity) * h2.t;
            n_c = normalize(opacity * n_c + (real(1) - opacity) * n_second);
          }
        }
        t_final = p * t_c + (real(1) - p) * t_first;
        n_second = n_c;
        kind = second && opacity < real(0.5) ? ENDOCAST_TRANSITION_AIR_FLUID_TISSUE
                                             : (alpha > real(0.05) ? ENDOCAST_TRANSITION_RECONSTRUCTED : ENDOCAST_TRANSITION_AIR_TISSUE);
        if (abs(t_final - t_first) > real(0.25) * endocast_q.mean_spacing) {
          px.reconstructed = real(1);
        }
      }
    }
  }
  vec3 n = p > real(0) && length(n_second) > real(0) ? p * n_second + (real(1) - p) * n_first : n_first;
  n = length(n) > real(0) ? normalize(n) : -dir;
  ENDOCAST_WHEN(levels) {
    n = endocast_junction_normal(eye + dir * t_final, dir, n);
  }
  px.depth = t_final;
  px.initial_depth = t_initial;
  px.fluid_depth = t_final - t_initial;
  px.position = eye + dir * t_final;
  px.normal = n;
  px.p = p;
  px.transition = kind;
  px.curvature = true;
  bool use_second = p >= real(0.5) && t_second_surface >= real(0);
  px.curvature_t = use_second ? t_second_surface : t_initial;
  px.curvature_from_high = use_second && !second_from_air;
}
)
