#pragma once
// Definitions of the Phantom members declared in phantom.hpp. Include phantom.hpp instead.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include "../../io/detail/file_io.hpp"
#include "../../detail/json_writer.hpp"
#include "../../detail/parallel.hpp"
#include "../../detail/random.hpp"

namespace endocast {

namespace detail {
inline constexpr double two_pi = 6.283185307179586;

inline glm::dvec3 any_perpendicular(const glm::dvec3& n) noexcept {
  const glm::dvec3 a = std::abs(n.x) < 0.6 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
  return glm::normalize(glm::cross(n, a));
}
}  // namespace detail

inline void PhantomParams::validate() const {
  auto bad = [](const std::string& what) { throw Error("phantom", what); };
  for (int a = 0; a < 3; ++a) {
    if (size[a] < 16 || size[a] > 2048) bad("size must be 16..2048 voxels per axis");
    if (!(spacing[a] > 0.05 && spacing[a] < 20.0)) bad("spacing must be 0.05..20 mm");
  }
  if (!(psf_sigma_voxels >= 0 && psf_sigma_voxels <= 4)) bad("psf sigma must be 0..4 voxels");
  if (!(noise_sigma_hu >= 0 && noise_sigma_hu <= 500)) bad("noise sigma must be 0..500 HU");
  for (double hu : {air_hu, fat_hu, tissue_hu, fluid_hu, stool_hu, bone_hu})
    if (!(hu >= -1024 && hu <= 3071)) bad("intensities must lie in -1024..3071 HU (12 bit)");
  if (!(glm::length(gravity) > 0.5) || !std::isfinite(glm::length(gravity))) bad("gravity must be a non-zero vector");
  if (!(fluid_depth_mm >= 0 && fluid_depth_mm <= 200)) bad("fluid depth must be 0..200 mm");
  if (polyp_count < 0 || polyp_count > 32) bad("polyp count must be 0..32");
  if (stool_count < 0 || stool_count > 32) bad("stool count must be 0..32");
  if (!(min_radius_mm >= 3 && max_radius_mm >= min_radius_mm + 2 && max_radius_mm <= 60))
    bad("radius range must satisfy 3 <= min, min + 2 <= max <= 60 mm");
  if (!(fluid_hu_spread >= 0 && fluid_hu_spread <= 1000)) bad("fluid spread must be 0..1000 HU");
  if (!std::isfinite(glm::length(posterior)) || (glm::length(posterior) > 0 && glm::length(posterior) < 0.5))
    bad("posterior must be zero (along gravity) or a non-zero vector");
  if (pool_dips < 1 || pool_dips > 2) bad("pool dips must be 1 or 2");
  if (!(coating_mm >= 0 && coating_mm <= 3)) bad("coating must be 0..3 mm");
  if (residue_count < 0 || residue_count > 32) bad("residue count must be 0..32");
  for (double hu : {coating_hu, residue_hu})
    if (!(hu >= -1024 && hu <= 3071)) bad("intensities must lie in -1024..3071 HU (12 bit)");
}

inline detail::PhantomModel::PhantomModel(PhantomParams params) : params_(std::move(params)) {
  params_.validate();
  gravity_ = glm::normalize(params_.gravity);
  build_geometry();
}

// ---- centreline --------------------------------------------------------------------------

inline glm::dvec3 detail::PhantomModel::curve(double t) const noexcept {
  if (whole_colon()) return colon_.curve(t);
  glm::dvec3 c = line_start_ + (line_end_ - line_start_) * t;
  for (int a = 0; a < 3; ++a)
    for (const auto& w : waves_[static_cast<std::size_t>(a)])
      c[a] += w.amplitude * std::sin(detail::two_pi * w.frequency * t + w.phase);
  return c;
}
inline glm::dvec3 detail::PhantomModel::curve_d1(double t) const noexcept {
  if (whole_colon()) return colon_.curve_d1(t);
  glm::dvec3 c = line_end_ - line_start_;
  for (int a = 0; a < 3; ++a)
    for (const auto& w : waves_[static_cast<std::size_t>(a)]) {
      const double k = detail::two_pi * w.frequency;
      c[a] += w.amplitude * k * std::cos(k * t + w.phase);
    }
  return c;
}
inline glm::dvec3 detail::PhantomModel::curve_d2(double t) const noexcept {
  if (whole_colon()) return colon_.curve_d2(t);
  glm::dvec3 c(0.0);
  for (int a = 0; a < 3; ++a)
    for (const auto& w : waves_[static_cast<std::size_t>(a)]) {
      const double k = detail::two_pi * w.frequency;
      c[a] -= w.amplitude * k * k * std::sin(k * t + w.phase);
    }
  return c;
}
inline glm::dvec3 detail::PhantomModel::centreline(double t) const noexcept { return curve(t); }

inline double detail::PhantomModel::radius(double t) const noexcept {
  if (whole_colon()) return colon_.radius(t);
  return radius_mean_ + radius_amp_ * std::sin(detail::two_pi * radius_freq_ * t + radius_phase_);
}
inline double detail::PhantomModel::radius_d1(double t) const noexcept {
  if (whole_colon()) return colon_.radius_d1(t);
  const double k = detail::two_pi * radius_freq_;
  return radius_amp_ * k * std::cos(k * t + radius_phase_);
}

inline double detail::PhantomModel::fold_bump(double t) const noexcept {
  double bump = 0.0;
  for (std::size_t i = 0; i < folds_.size(); ++i) {
    const double u = (t - folds_[i].t) / fold_sigma_t_[i];
    if (std::abs(u) < 7.0) bump += folds_[i].height * std::exp(-0.5 * u * u);
  }
  return bump;
}

inline double detail::PhantomModel::arc_at_t(double t) const noexcept {
  const double x = std::clamp(t, 0.0, 1.0) * double(arc_.size() - 1);
  const std::size_t i = std::min(static_cast<std::size_t>(x), arc_.size() - 2);
  return arc_[i] + (arc_[i + 1] - arc_[i]) * (x - double(i));
}
inline double detail::PhantomModel::t_at_arc(double s) const noexcept {
  s = std::clamp(s, 0.0, arc_.back());
  const auto it = std::upper_bound(arc_.begin(), arc_.end(), s);
  const std::size_t i = std::min<std::size_t>(static_cast<std::size_t>(std::max<std::ptrdiff_t>(it - arc_.begin() - 1, 0)), arc_.size() - 2);
  const double f = (s - arc_[i]) / std::max(arc_[i + 1] - arc_[i], 1e-12);
  return (double(i) + f) / double(arc_.size() - 1);
}

inline double detail::PhantomModel::closest_t(const glm::dvec3& p, double t) const noexcept {
  for (int it = 0; it < 8; ++it) {
    const glm::dvec3 c = curve(t), d1 = curve_d1(t), d2 = curve_d2(t);
    const glm::dvec3 r = c - p;
    const double g = glm::dot(r, d1);
    double h = glm::dot(d1, d1) + glm::dot(r, d2);
    if (h <= 1e-12) h = glm::dot(d1, d1);
    const double next = std::clamp(t - g / h, 0.0, 1.0);
    const double step = std::abs(next - t);
    t = next;
    if (step < 1e-13) break;
  }
  return t;
}
inline double detail::PhantomModel::closest_t(const glm::dvec3& p) const noexcept {
  double best = std::numeric_limits<double>::max();
  std::size_t bi = 0;
  for (std::size_t i = 0; i < coarse_.size(); ++i) {
    const glm::dvec3 d = coarse_[i] - p;
    const double dd = glm::dot(d, d);
    if (dd < best) best = dd, bi = i;
  }
  return closest_t(p, double(bi) / double(coarse_.size() - 1));
}

inline std::vector<glm::dvec3> detail::PhantomModel::centreline_polyline() const {
  const int n = std::max(2, static_cast<int>(std::ceil(centreline_length() / 2.0)) + 1);
  std::vector<glm::dvec3> out;
  for (int i = 0; i < n; ++i) out.push_back(curve(t_at_arc(centreline_length() * i / (n - 1))));
  return out;
}

// ---- implicit functions ------------------------------------------------------------------

inline double detail::PhantomModel::collapse_ramp(double t) const noexcept {
  const auto& c = collapse_t_;
  if (t <= c[0] || t >= c[3]) return 0.0;
  auto smooth = [](double x) { return x * x * (3.0 - 2.0 * x); };
  if (t < c[1]) return smooth((t - c[0]) / (c[1] - c[0]));
  if (t > c[2]) return smooth((c[3] - t) / (c[3] - c[2]));
  return 1.0;
}

inline void detail::PhantomModel::piece_functions(const glm::dvec3& p, double t, double& lumen,
                                                  double& outer) const noexcept {
  const glm::dvec3 q = p - curve(t);
  const double r = radius(t);
  const double ramp = collapse_ramp(t);
  if (ramp <= 0.0) {
    const double dist = glm::length(q);
    lumen = dist - (r - fold_bump(t));
    outer = dist - r - wall_;
    return;
  }
  // collapsed: the cross-section flattens front to back into a slit as wide as the tube
  const glm::dvec3 e1 = radial_frame_e1(t, placement_gravity_), e2 = glm::cross(tangent(t), e1);
  const double a = r + (0.5 * slit_ - r) * ramp, b = r * (1.0 + 0.25 * ramp);
  const glm::dvec3 local{glm::dot(q, e1), glm::dot(q, e2), 0.0};
  lumen = detail::ellipsoid_sdf(local, {a, b, 1e3});
  outer = detail::ellipsoid_sdf(local, {a + wall_, b + wall_, 1e3});
}

inline double detail::PhantomModel::tube_function(const glm::dvec3& p, double t) const noexcept {
  double lumen = 0, outer = 0;
  piece_functions(p, t, lumen, outer);
  return lumen;
}

inline double detail::PhantomModel::polyp_function(const Polyp& polyp, const glm::dvec3& p) const noexcept {
  if (polyp.kind != Polyp::Kind::Pedunculated) {
    const glm::dvec3 e1 = detail::any_perpendicular(polyp.normal);
    const glm::dvec3 e2 = glm::cross(polyp.normal, e1);
    const glm::dvec3 d = p - polyp.centre;
    return detail::ellipsoid_sdf({glm::dot(d, e1), glm::dot(d, e2), glm::dot(d, polyp.normal)},
                                 polyp.axes);
  }
  const double head = glm::length(p - polyp.centre) - polyp.axes.x;
  const double stalk = detail::capsule_sdf(p, polyp.base - polyp.normal * 2.0, polyp.centre,
                                           polyp.stalk_radius);
  return -detail::smooth_max(-head, -stalk, 1.0);
}

inline detail::PhantomModel::Pieces detail::PhantomModel::pieces_near(const glm::dvec3& p, double reach) const noexcept {
  Pieces out;
  if (!whole_colon()) {
    out.t[0] = closest_t(p);
    out.n = 1;
    return out;
  }
  // one piece per local minimum of the distance to the curve's samples within reach (a run of
  // samples round a bend can hold two), so that Newton converges to each nearby loop's own point
  const double r2 = reach * reach;
  const auto n = coarse_.size();
  auto dist2 = [&](std::size_t i) {
    const glm::dvec3 d = coarse_[i] - p;
    return glm::dot(d, d);
  };
  double previous = std::numeric_limits<double>::max(), here = dist2(0);
  for (std::size_t i = 0; i < n; ++i) {
    const double next = i + 1 < n ? dist2(i + 1) : std::numeric_limits<double>::max();
    if (here <= r2 && here <= previous && here < next) {
      if (out.n == static_cast<int>(out.t.size())) break;
      out.t[static_cast<std::size_t>(out.n++)] = double(i) / double(n - 1);
    }
    previous = here;
    here = next;
  }
  if (out.n == 0) {
    out.t[0] = closest_t(p);
    out.n = 1;
    out.within_reach = false;
  }
  return out;
}

inline detail::PhantomModel::Eval detail::PhantomModel::evaluate(const glm::dvec3& p, Pieces& pieces,
                                       const std::vector<int>* candidates) const noexcept {
  Eval e{std::numeric_limits<double>::max(), std::numeric_limits<double>::max(), pieces.t[0]};
  for (int k = 0; k < pieces.n; ++k) {
    double& t = pieces.t[static_cast<std::size_t>(k)];
    t = closest_t(p, t);
    double lumen = 0, outer = 0;
    piece_functions(p, t, lumen, outer);
    if (lumen < e.lumen) e.lumen = lumen, e.t = t;
    e.outer = std::min(e.outer, outer);
  }
  auto add = [&](const Polyp& polyp) { e.lumen = detail::smooth_max(e.lumen, -polyp_function(polyp, p), 1.0); };
  if (candidates) {
    for (int i : *candidates) add(polyps_[static_cast<std::size_t>(i)]);
  } else {
    for (const auto& polyp : polyps_) add(polyp);
  }
  for (const auto& lip : anatomy_.valve.lips) add(lip);
  return e;
}

inline double detail::PhantomModel::lumen_function(const glm::dvec3& p) const noexcept {
  Pieces pieces = pieces_near(p);
  return evaluate(p, pieces, nullptr).lumen;
}

inline glm::dvec3 detail::PhantomModel::lumen_gradient(const glm::dvec3& p, Pieces pieces, const std::vector<int>* polyps,
                                                      double h) const noexcept {
  glm::dvec3 g;
  for (int a = 0; a < 3; ++a) {
    glm::dvec3 d(0.0);
    d[a] = h;
    Pieces plus = pieces, minus = pieces;
    g[a] = (evaluate(p + d, plus, polyps).lumen - evaluate(p - d, minus, polyps).lumen) / (2 * h);
  }
  return g;
}

inline glm::dvec3 detail::PhantomModel::closest_mucosa_point(const glm::dvec3& p) const noexcept {
  Pieces pieces = pieces_near(p);
  glm::dvec3 q = p;
  auto follow = [&] {
    for (int k = 0; k < pieces.n; ++k) {
      double& t = pieces.t[static_cast<std::size_t>(k)];
      t = closest_t(q, t);
    }
  };
  auto project = [&] {  // Newton along the gradient onto the zero set
    for (int it = 0; it < 40; ++it) {
      Pieces at = pieces;
      const double f = evaluate(q, at, nullptr).lumen;
      if (std::abs(f) < 1e-10) break;
      const glm::dvec3 g = lumen_gradient(q, pieces);
      const double gg = glm::dot(g, g);
      if (!(gg > 1e-20)) break;
      q -= g * (f / gg);
      follow();
    }
  };
  // Project, then slide along the surface until p - q is normal to it (a local closest point).
  project();
  for (int it = 0; it < 60; ++it) {
    const glm::dvec3 n = glm::normalize(lumen_gradient(q, pieces));
    const glm::dvec3 d = p - q;
    const glm::dvec3 tangential = d - n * glm::dot(d, n);
    if (glm::length(tangential) < 1e-9) break;
    q += tangential;
    follow();
    project();
  }
  return q;
}

inline double detail::PhantomModel::signed_distance_to_mucosa(const glm::dvec3& p) const noexcept {
  const double f = lumen_function(p);
  const double d = glm::length(p - closest_mucosa_point(p));
  return f < 0 ? -d : d;
}

inline Material detail::PhantomModel::material(const glm::dvec3& p) const noexcept {
  if (whole_colon()) {
    const auto& c = anatomy_.catheter;
    const double shaft = detail::capsule_sdf(p, c.shaft_begin, c.shaft_end, c.shaft_radius);
    const double inner = detail::capsule_sdf(p, c.shaft_begin, c.shaft_end, c.lumen_radius);
    const double balloon = glm::length(p - c.balloon_centre) - c.balloon_radius;
    if ((shaft < 0 && inner >= 0) || (balloon < 0 && balloon > -c.balloon_wall)) return Material::Device;
    if (inner < 0 || balloon < 0) return Material::Air;
  }
  Pieces pieces = pieces_near(p);
  const Eval e = evaluate(p, pieces, nullptr);
  if (e.lumen < 0) {
    for (const auto& s : stools_)
      if (glm::length(p - s.centre) < s.radius) return Material::Stool;
    if (height(p) < level_at_t(e.t)) return Material::Fluid;
    return in_coating(p, e.lumen, e.t) ? Material::Stool : Material::Air;
  }
  for (const auto& r : residues_)
    if (glm::length(p - r.centre) < r.radius) return Material::Stool;
  if (vertebra_radius_ > 0 &&
      std::hypot(p.x - vertebra_centre_.x, p.y - vertebra_centre_.y) < vertebra_radius_)
    return Material::Bone;
  if (e.outer < 0) return Material::Tissue;
  for (const auto& polyp : polyps_)
    if (polyp_function(polyp, p) < 0) return Material::Tissue;
  if (e.outer < fat_) return Material::Fat;
  const glm::dvec3 q = (p - body_centre_) / body_axes_;
  if (!(q.x * q.x + q.y * q.y < 1.0)) return Material::Air;
  for (const auto& g : anatomy_.gas_pockets)
    if (detail::ellipsoid_sdf(p - g.centre, g.axes) < 0) return Material::Air;
  for (const auto& g : anatomy_.lungs)
    if (detail::ellipsoid_sdf(p - g.centre, g.axes) < 0) return Material::Air;
  return Material::Tissue;
}

inline double detail::PhantomModel::level_at_t(double t) const noexcept { return pool_level(pools_, level_, t); }

inline double detail::PhantomModel::pool_level(const std::vector<FluidPool>& pools, double level, double t) const noexcept {
  if (!whole_colon()) return level;
  const double s = arc_at_t(t);
  for (const FluidPool& pool : pools)
    if (s >= pool.arc_begin && s <= pool.arc_end) return pool.level;
  return -1e30;
}

inline double detail::PhantomModel::fluid_hu_at(const glm::dvec3& p) const noexcept {
  double s = 0;
  for (const Wave& w : fluid_waves_) s += std::sin(glm::dot(w.k, p) + w.phase);
  // six waves of amplitude 1/sqrt(3) sum to unit variance; 10-90 % of a normal is +-1.2816 sd
  return params_.fluid_hu + params_.fluid_hu_spread / 1.2816 * s / std::sqrt(3.0);
}

inline bool detail::PhantomModel::in_coating(const glm::dvec3& p, double lumen, double t) const noexcept {
  return params_.coating_mm > 0 && lumen < 0 && -lumen < params_.coating_mm && fold_bump(t) > 1.5 &&
         height(p) > level_at_t(t) + 1.0;
}

inline bool detail::PhantomModel::inside_volume(const glm::dvec3& p, double margin_mm) const noexcept {
  for (int a = 0; a < 3; ++a)
    if (!(p[a] >= margin_mm && p[a] <= extent_[a] - margin_mm)) return false;
  return true;
}

inline void detail::PhantomModel::place_residues() {
  // in the base of the tallest folds above the level, where the fold is widest: bright spots
  // that a classifier must not take for fluid (the wall in front of them is tissue)
  residues_.clear();
  std::vector<std::size_t> order(folds_.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return folds_[a].height > folds_[b].height; });
  for (std::size_t i : order) {
    if (int(residues_.size()) >= params_.residue_count) break;
    const Fold& f = folds_[i];
    if (f.t < t_in_lo_ || f.t > t_in_hi_ || f.height < 4.0) continue;
    const double level = level_at_t(f.t);
    const glm::dvec3 T = tangent(f.t), e1 = radial_frame_e1(f.t), e2 = glm::cross(T, e1);
    for (double theta : {3.14159, 2.4, 3.9, 1.9, 4.4}) {  // away from the fluid side first
      const glm::dvec3 u = e1 * std::cos(theta) + e2 * std::sin(theta);
      Stool r;
      r.centre = curve(f.t) + u * (radius(f.t) - 0.35 * f.height);
      r.radius = std::clamp(0.22 * f.thickness, 0.5, 0.9);
      if (height(r.centre) < level + r.radius + 3.0 || !inside_volume(r.centre, 5.0)) continue;
      residues_.push_back(r);
      break;
    }
  }
}

// ---- construction ------------------------------------------------------------------------

inline glm::dvec3 detail::PhantomModel::radial_frame_e1(double t, const glm::dvec3& g) const noexcept {
  // unit direction across the centreline pointing down (along g), or any if vertical
  const glm::dvec3 T = tangent(t);
  const glm::dvec3 down = g - T * glm::dot(g, T);
  return glm::length(down) > 1e-6 ? glm::normalize(down) : detail::any_perpendicular(T);
}

inline void detail::PhantomModel::build_geometry() {
  detail::Random rng(params_.seed);
  const auto& P = params_;
  extent_ = P.spacing * (glm::dvec3(P.size) - glm::dvec3(1.0));
  placement_gravity_ = glm::length(P.posterior) > 0 ? glm::normalize(P.posterior) : gravity_;
  if (whole_colon()) {
    build_colon_geometry(rng);
    return;
  }
  const double span = P.max_radius_mm - P.min_radius_mm;
  radius_amp_ = rng.uniform(0.2, 0.3) * span;
  radius_mean_ = 0.5 * (P.min_radius_mm + P.max_radius_mm) + rng.uniform(-0.1, 0.1) * span;
  radius_freq_ = rng.uniform(1.5, 3.0);
  radius_phase_ = rng.uniform(0.0, detail::two_pi);
  wall_ = rng.uniform(2.5, 3.5);
  fat_ = 6.0;
  const double r_top = radius_mean_ + radius_amp_;
  const double reach = r_top + wall_ + fat_ + 3.0;
  const double need_xy = 2 * reach + 8, need_z = P.open_ends ? 40.0 : 2 * reach + 40;
  if (extent_.x < need_xy || extent_.y < need_xy || extent_.z < need_z)
    throw Error("phantom", "volume of " + std::to_string(int(extent_.x)) + " x " +
                               std::to_string(int(extent_.y)) + " x " + std::to_string(int(extent_.z)) +
                               " mm is too small for a colon of radius up to " +
                               std::to_string(int(r_top)) + " mm (needs " + std::to_string(int(need_xy)) +
                               " x " + std::to_string(int(need_xy)) + " x " + std::to_string(int(need_z)) + " mm)");

  const glm::dvec3 mid = extent_ * 0.5;
  const double z_wave = 2.0;
  // open ends: the tube runs out through both z faces, its end caps well outside
  const double z_out = reach + z_wave + 2;
  const double z0 = P.open_ends ? -z_out : reach + z_wave + 1, z1 = P.open_ends ? extent_.z + z_out : extent_.z - reach - z_wave - 1;
  const double length = z1 - z0;
  const double rho_min = 1.2 * reach;  // radius of curvature that keeps the wall from folding
  const double ax = std::max(0.0, extent_.x * 0.5 - reach - 3), ay = std::max(0.0, extent_.y * 0.5 - reach - 3);
  auto amplitude = [&](double avail, double f) {
    const double curvature_limit =
        length * length / (std::sqrt(2.0) * rho_min * detail::two_pi * detail::two_pi * f * f);
    return std::min(avail, curvature_limit) * rng.uniform(0.8, 1.0);
  };
  // Across gravity the centreline dips once near the middle (t_low), where the fluid pools,
  // and bends sideways independently.
  // the anatomy dips towards the back; supine, that is along gravity
  const glm::dvec3 down = glm::length(P.posterior) > 0 ? glm::normalize(P.posterior) : gravity_;
  const double fx = rng.uniform(0.7, 1.3);
  double fy = rng.uniform(0.8, 1.2);
  double t_low = rng.uniform(0.4, 0.6);
  if (P.open_ends) {  // the low points on the z faces (and, with two dips, one in the middle)
    const double ta = z_out / length, tb = 1.0 - ta;
    fy = double(P.pool_dips) / (tb - ta);
    t_low = ta;
  } else if (P.pool_dips == 2) {
    fy *= 2.0;
  }
  waves_ = {};
  const double a_side = amplitude(ax, fx), a_down = amplitude(ay, fy);
  const double side_phase = rng.uniform(0.0, detail::two_pi);
  // the dip, written as a sine: a*cos(2 pi f (t - t_low)) = a*sin(2 pi f t + pi/2 - 2 pi f t_low)
  const double dip_phase = detail::two_pi * 0.25 - detail::two_pi * fy * t_low;
  const int down_axis = std::abs(down.y) >= std::abs(down.x) ? 1 : 0;
  const int side_axis = 1 - down_axis;
  const double down_sign = down[down_axis] < 0 ? -1.0 : 1.0;
  waves_[static_cast<std::size_t>(side_axis)] = {detail::Sinusoid{a_side, fx, side_phase}};
  waves_[static_cast<std::size_t>(down_axis)] = {detail::Sinusoid{down_sign * a_down, fy, dip_phase}};
  waves_[2] = {detail::Sinusoid{z_wave, rng.uniform(1.0, 2.0), rng.uniform(0.0, detail::two_pi)}};
  line_start_ = {mid.x, mid.y, z0};
  line_end_ = {mid.x, mid.y, z1};
  // where the centreline is inside the volume, 10 mm clear of the z faces
  t_in_lo_ = P.open_ends ? (z_out + 10.0) / length : 0.0;
  t_in_hi_ = P.open_ends ? 1.0 - t_in_lo_ : 1.0;

  build_arc_table();

  // fluid level: the lowest point of the lumen plus the requested depth
  auto level_for = [&](const glm::dvec3& g) {
    double lowest = std::numeric_limits<double>::max();
    for (int i = 0; i <= 2000; ++i) {
      const double t = i / 2000.0;
      lowest = std::min(lowest, -glm::dot(curve(t), g) - radius(t));
    }
    return P.fluid_depth_mm > 0 ? lowest + P.fluid_depth_mm : -1e30;
  };
  level_ = level_for(gravity_);
  placement_level_ = level_for(placement_gravity_);
  if (P.fluid_depth_mm > 0) pools_.push_back({0.0, arc_.back(), level_, P.fluid_depth_mm});

  place_folds(rng);

  body_centre_ = {mid.x, mid.y, 0.0};
  body_axes_ = {extent_.x * 0.5 - 1.0, extent_.y * 0.5 - 1.0, 1.0};
  vertebra_radius_ = 0;
  if (P.vertebra) {
    // Supine patients lie on their back, so the spine sits on the gravity side: take the lowest
    // position, centred across, that keeps clear of the colon and its fat.
    const double rv = 12.0;
    for (double along = rv + 4; along < extent_.y - rv - 4; along += 1.0) {
      const glm::dvec3 v = mid + down * (0.5 * extent_.y - along);
      double clear = std::numeric_limits<double>::max();
      for (const auto& q : coarse_) clear = std::min(clear, std::hypot(q.x - v.x, q.y - v.y));
      if (clear - rv - reach > 4.0) {
        vertebra_centre_ = {v.x, v.y, 0.0};
        vertebra_radius_ = rv;
        break;
      }
    }
  }
  block_reach_ = reach;

  place_fluid_waves();
  place_polyps(rng);
  place_stools(rng);
  place_residues();
  make_poses();
}

inline void detail::PhantomModel::place_fluid_waves() {
  // the fluid's smooth spread: six plane waves of 15-40 mm, unit variance in sum, from their
  // own stream so that the rest of the phantom does not change with it
  fluid_waves_.clear();
  if (params_.fluid_hu_spread > 0) {
    detail::Random waves(detail::splitmix64(params_.seed ^ 0x666c756964ull));
    for (int i = 0; i < 6; ++i) {
      const double zc = waves.uniform(-1.0, 1.0), phi = waves.uniform(0.0, detail::two_pi);
      const glm::dvec3 u{std::sqrt(1 - zc * zc) * std::cos(phi), std::sqrt(1 - zc * zc) * std::sin(phi), zc};
      fluid_waves_.push_back({u * (detail::two_pi / waves.uniform(15.0, 40.0)), waves.uniform(0.0, detail::two_pi)});
    }
  }
}

inline void detail::PhantomModel::build_arc_table() {
  arc_.assign(4097, 0.0);
  for (std::size_t i = 1; i < arc_.size(); ++i) {
    const double ta = double(i - 1) / double(arc_.size() - 1), tb = double(i) / double(arc_.size() - 1);
    arc_[i] = arc_[i - 1] + 0.5 * (glm::length(curve_d1(ta)) + glm::length(curve_d1(tb))) * (tb - ta);
  }
  const int coarse_n = std::max(16, static_cast<int>(arc_.back()));  // ~1 mm apart
  coarse_.clear();
  for (int i = 0; i <= coarse_n; ++i) coarse_.push_back(curve(double(i) / coarse_n));
}

inline void detail::PhantomModel::place_folds(detail::Random& rng) {
  // haustral folds every 20-35 mm of arc length; the whole colon has none in the rectum (its
  // valves aside) nor where it is collapsed
  folds_.clear();
  fold_sigma_t_.clear();
  const double no_fold_before = whole_colon() ? anatomy_.segments.front().arc_end : 0.0;
  for (double s = rng.uniform(12.0, 24.0); s < arc_.back() - 12.0; s += rng.uniform(20.0, 35.0)) {
    Fold f;
    f.t = t_at_arc(s);
    f.height = std::min(rng.uniform(3.0, 8.0), 0.35 * radius(f.t));
    f.thickness = rng.uniform(2.0, 4.0);
    if (s < no_fold_before || (whole_colon() && ((s > anatomy_.collapse.arc_begin - 8.0 && s < anatomy_.collapse.arc_end + 8.0) ||
                                                 std::abs(s - anatomy_.valve.arc) < 16.0)))
      continue;
    const double sigma_mm = f.thickness / 2.354820045;
    folds_.push_back(f);
    fold_sigma_t_.push_back(sigma_mm / glm::length(curve_d1(f.t)));
  }
}

inline double detail::PhantomModel::colon_clearance(const glm::dvec3& p) const noexcept {
  // distance from p to the colon's outer fat surface (negative inside it)
  double clear = std::numeric_limits<double>::max();
  for (std::size_t i = 0; i < coarse_.size(); ++i) {
    const double t = double(i) / double(coarse_.size() - 1);
    clear = std::min(clear, glm::length(p - coarse_[i]) - radius(t) - wall_ - fat_);
  }
  return clear;
}

inline Polyp::Location detail::PhantomModel::classify_polyp(const Polyp& polyp, const glm::dvec3& g,
                                                            const std::vector<FluidPool>& pools, double level) const {
  level = pool_level(pools, level, polyp.t);
  auto height = [&g](const glm::dvec3& p) { return -glm::dot(p, g); };
  const double extent = std::max(polyp.axes.x, polyp.axes.z) + polyp.stalk_length + 1.0;
  double lo = std::numeric_limits<double>::max(), hi = -lo;
  const double step = std::max(0.3, extent / 12.0);
  double t = polyp.t;
  for (double a = -extent; a <= extent; a += step)
    for (double b = -extent; b <= extent; b += step)
      for (double c = -extent; c <= extent; c += step) {
        const glm::dvec3 p = polyp.centre + glm::dvec3(a, b, c);
        if (polyp_function(polyp, p) >= 0) continue;
        t = closest_t(p, t);
        if (tube_function(p, t) >= 0) continue;  // inside the wall, not in the lumen
        lo = std::min(lo, height(p));
        hi = std::max(hi, height(p));
      }
  if (lo > hi) return Polyp::Location::Air;
  if (lo > level) return Polyp::Location::Air;
  if (hi < level) return Polyp::Location::Fluid;
  return Polyp::Location::Level;
}

inline bool detail::PhantomModel::shape_polyp(Polyp& p, const glm::dvec3& u, double stalk, detail::Random& rng) const {
  const double r = radius(p.t);
  p.base = curve(p.t) + u * (r - fold_bump(p.t));
  constexpr double h = 1e-4;
  glm::dvec3 g;
  for (int k = 0; k < 3; ++k) {
    glm::dvec3 d(0.0);
    d[k] = h;
    g[k] = tube_function(p.base + d, closest_t(p.base + d, p.t)) - tube_function(p.base - d, closest_t(p.base - d, p.t));
  }
  p.normal = -glm::normalize(g);
  double protrusion;
  if (p.kind == Polyp::Kind::Sessile) {
    p.axes = {p.diameter * 0.5, p.diameter * 0.5, p.diameter * 0.5 * rng.uniform(0.55, 0.85)};
    p.centre = p.base;
    protrusion = p.axes.z;
  } else if (p.kind == Polyp::Kind::Flat) {
    p.axes = {p.diameter * 0.5, p.diameter * 0.5, std::min(2.5, 0.18 * p.diameter)};
    p.centre = p.base;
    protrusion = p.axes.z;
  } else {
    p.axes = glm::dvec3(p.diameter * 0.5);
    p.stalk_length = stalk;
    p.stalk_radius = std::max(0.8, 0.22 * p.diameter);
    p.centre = p.base + p.normal * (p.stalk_length + p.diameter * 0.5);
    protrusion = p.stalk_length + p.diameter;
  }
  return protrusion <= 0.7 * r;
}

inline void detail::PhantomModel::place_polyps(detail::Random& rng) {
  polyps_.clear();
  const bool has_fluid = params_.fluid_depth_mm > 0;
  for (int i = 0; i < params_.polyp_count; ++i) {
    Polyp::Location want = !has_fluid ? Polyp::Location::Air
                           : i < 2    ? Polyp::Location::Level
                           : i % 3 == 2 ? Polyp::Location::Fluid
                                        : Polyp::Location::Air;
    bool placed = false;
    for (int attempt = 0; attempt < 400 && !placed; ++attempt) {
      if (attempt == 300) want = Polyp::Location::Air;  // fall back where the wish cannot be met
      Polyp p;
      p.kind = (i % 2 == 0) ? Polyp::Kind::Sessile : Polyp::Kind::Pedunculated;
      p.t = rng.uniform(t_in_lo_ + 0.08 * (t_in_hi_ - t_in_lo_), t_in_hi_ - 0.08 * (t_in_hi_ - t_in_lo_));
      const double r = radius(p.t);
      const double stalk = rng.uniform(1.5, 4.0);
      const double d_max = p.kind == Polyp::Kind::Sessile ? 12.0 : std::min(12.0, 0.7 * r - stalk);
      if (d_max < 3.0) continue;
      p.diameter = rng.uniform(3.0, d_max);
      const glm::dvec3 T = tangent(p.t);
      const glm::dvec3& G = placement_gravity_;
      const glm::dvec3 e1 = radial_frame_e1(p.t, G), e2 = glm::cross(T, e1);
      const double a = glm::length(G - T * glm::dot(G, T));
      const double hc = -glm::dot(curve(p.t), G);
      double theta = 0;
      if (want == Polyp::Location::Level) {
        const double cs = (hc - placement_level_) / (r * a);
        if (!(std::abs(cs) < 0.85)) continue;
        theta = std::acos(cs) * (rng.uniform(0, 1) < 0.5 ? 1 : -1);
      } else if (want == Polyp::Location::Fluid) {
        theta = rng.uniform(-0.5, 0.5);
      } else {
        theta = detail::two_pi / 2 + rng.uniform(-1.2, 1.2);
      }
      const glm::dvec3 u = e1 * std::cos(theta) + e2 * std::sin(theta);
      const double s = arc_at_t(p.t);
      bool clear = true;
      for (const auto& f : folds_)
        if (std::abs(arc_at_t(f.t) - s) < f.thickness + p.diameter * 0.5 + 2.0) clear = false;
      if (!clear) continue;
      if (!shape_polyp(p, u, stalk, rng)) continue;
      for (const auto& q : polyps_)
        if (glm::length(q.base - p.base) < 0.5 * (q.diameter + p.diameter) + q.stalk_length + p.stalk_length + 4.0)
          clear = false;
      if (!clear) continue;
      if (classify_polyp(p, placement_gravity_, placement_pools_, placement_level_) != want) continue;
      p.location = classify_polyp(p, gravity_, pools_, level_);
      polyps_.push_back(p);
      placed = true;
    }
  }
}

inline void detail::PhantomModel::place_stools(detail::Random& rng) {
  stools_.clear();
  const bool has_fluid = params_.fluid_depth_mm > 0;
  for (int i = 0; i < params_.stool_count; ++i) {
    for (int attempt = 0; attempt < 300; ++attempt) {
      Stool st;
      st.radius = rng.uniform(2.0, 7.5);
      const bool want_fluid = has_fluid && i % 2 == 1 && attempt < 200;
      const double t = rng.uniform(t_in_lo_ + 0.06 * (t_in_hi_ - t_in_lo_), t_in_hi_ - 0.06 * (t_in_hi_ - t_in_lo_));
      const double r = radius(t);
      if (st.radius > 0.4 * r) continue;
      // tagged stool lies where this patient's gravity takes it (it is not anatomy)
      const glm::dvec3 T = tangent(t);
      const glm::dvec3 e1 = radial_frame_e1(t), e2 = glm::cross(T, e1);
      const double theta = want_fluid ? rng.uniform(-0.4, 0.4) : detail::two_pi / 2 + rng.uniform(-1.4, 1.4);
      const glm::dvec3 u = e1 * std::cos(theta) + e2 * std::sin(theta);
      const glm::dvec3 base = curve(t) + u * (r - fold_bump(t));
      st.centre = base - u * (0.6 * st.radius);
      const double level = level_at_t(t);
      const double top = height(st.centre) + st.radius, bottom = height(st.centre) - st.radius;
      st.in_fluid = top < level;
      if (want_fluid != st.in_fluid) continue;
      if (!st.in_fluid && bottom < level + 0.5) continue;
      if (whole_colon() && (arc_at_t(t) < anatomy_.segments.front().arc_end ||
                            std::abs(arc_at_t(t) - anatomy_.valve.arc) < 30.0 ||
                            collapse_ramp(t) > 0.0))
        continue;
      bool clear = true;
      for (const auto& p : polyps_)
        if (glm::length(p.base - base) < st.radius + p.diameter * 0.5 + p.stalk_length + 4.0) clear = false;
      for (const auto& s : stools_)
        if (glm::length(s.centre - st.centre) < s.radius + st.radius + 3.0) clear = false;
      if (!clear) continue;
      stools_.push_back(st);
      break;
    }
  }
}

inline void detail::PhantomModel::make_poses() {
  poses_.clear();
  const glm::dvec3 up = -gravity_;
  auto add = [&](const std::string& name, const glm::dvec3& pos, glm::dvec3 dir) {
    if (!(lumen_function(pos) < -1.5) || !inside_volume(pos, 3.0)) return;
    dir = glm::normalize(dir);
    glm::dvec3 u = up - dir * glm::dot(up, dir);
    if (glm::length(u) < 1e-3) u = detail::any_perpendicular(dir);
    poses_.push_back({name, pos, dir, glm::normalize(u)});
  };
  // looking along the lumen from centreline points in air
  int n_air = 0;
  for (double u : {0.2, 0.5, 0.8, 0.35, 0.65, 0.12, 0.88}) {
    if (n_air == 3) break;
    const double t = t_in_lo_ + u * (t_in_hi_ - t_in_lo_);
    const glm::dvec3 c = curve(t);
    if (height(c) > level_at_t(t) + 3.0 && lumen_function(c) < -4.0) {
      add("air_" + std::to_string(n_air++), c, tangent(t));
    }
  }
  // the deepest pool: look at it, graze along it, and sit in it
  if (params_.fluid_depth_mm > 0) {
    double best_depth = -1, tb = 0.5;
    for (int i = 0; i <= 400; ++i) {
      const double t = t_in_lo_ + (0.08 + 0.84 * i / 400.0) * (t_in_hi_ - t_in_lo_);
      const double depth = level_at_t(t) - (height(curve(t)) - radius(t));
      if (depth > best_depth) best_depth = depth, tb = t;
    }
    const double pool_top = level_at_t(tb);  // the deepest pool's
    const glm::dvec3 cb = curve(tb);
    const glm::dvec3 T = tangent(tb);
    const glm::dvec3 horizontal = glm::normalize(T - up * glm::dot(T, up));
    const double top = height(cb) + radius(tb);
    const double air_mid = 0.5 * (std::max(pool_top, height(cb) - radius(tb)) + top);
    const double tc = t_at_arc(std::max(0.0, arc_at_t(tb) - 25.0));
    glm::dvec3 cam = curve(tc);
    if (height(cam) < pool_top + 3.0) cam += up * (pool_top + 3.0 - height(cam) + 0.3 * (top - pool_top));
    const glm::dvec3 target = cb + up * (pool_top - height(cb));
    add("fluid_pool", cam, target - cam);
    add("grazing", cb + up * (pool_top + 1.5 - height(cb)), horizontal);
    if (pool_top - 4.0 > height(cb) - radius(tb) + 3.0)
      add("in_fluid", cb + up * (pool_top - 4.0 - height(cb)), horizontal);
    (void)air_mid;
  }
  // polyps: every one at the level, and one in air and one under fluid
  int n_level = 0;
  bool air_done = false, fluid_done = false;
  for (std::size_t i = 0; i < polyps_.size(); ++i) {
    const Polyp& p = polyps_[i];
    std::string name;
    if (p.location == Polyp::Location::Level) name = "polyp_level_" + std::to_string(n_level++);
    else if (p.location == Polyp::Location::Air && !air_done) name = "polyp_air", air_done = true;
    else if (p.location == Polyp::Location::Fluid && !fluid_done) name = "polyp_fluid", fluid_done = true;
    else continue;
    const double pool_top = level_at_t(p.t);  // the polyp's pool
    for (double back : {18.0, 14.0, 22.0, 10.0, 26.0}) {
      const double tc = t_at_arc(std::max(0.0, arc_at_t(p.t) - back));
      glm::dvec3 cam = curve(tc);
      const double want = p.location == Polyp::Location::Fluid ? std::min(height(p.centre), pool_top - 2.0)
                                                               : std::max(height(p.centre), pool_top + 2.5);
      cam += up * (want - height(cam)) * 0.7;
      // in the fluid or in the air by more than a millimetre, never in the layer between
      const bool in_air = height(cam) > pool_top + 1.0, in_fluid = height(cam) < pool_top - 1.0;
      if (p.location == Polyp::Location::Fluid ? !in_fluid : !in_air) continue;
      const std::size_t before = poses_.size();
      add(name, cam, p.centre - cam);
      if (poses_.size() > before) break;
    }
  }
}

// ---- the whole colon ---------------------------------------------------------------------

inline double detail::PhantomModel::beyond_value(const glm::dvec3& p) const noexcept {
  // body tissue, bone, small-bowel gas and lung, or air outside the body
  const auto& P = params_;
  const double w = (P.spacing.x + P.spacing.y + P.spacing.z) / 3.0;
  auto cov = [w](double d) { return std::clamp(0.5 - d / w, 0.0, 1.0); };
  const glm::dvec3 q = (p - body_centre_) / body_axes_;
  const double rq = std::sqrt(q.x * q.x + q.y * q.y);
  const double d_body = (rq - 1.0) * std::min(body_axes_.x, body_axes_.y);
  double inner = P.tissue_hu;
  if (vertebra_radius_ > 0) {
    const double d_bone = std::hypot(p.x - vertebra_centre_.x, p.y - vertebra_centre_.y) - vertebra_radius_;
    inner += (P.bone_hu - P.tissue_hu) * cov(d_bone);
  }
  auto add_air = [&](const std::vector<ColonAnatomy::GasPocket>& pockets, double hu) {
    for (const auto& g : pockets) {
      const glm::dvec3 d = p - g.centre;
      const double reach = std::max(g.axes.x, std::max(g.axes.y, g.axes.z)) + w;
      if (glm::dot(d, d) < reach * reach) inner += (hu - inner) * cov(detail::ellipsoid_sdf(d, g.axes));
    }
  };
  add_air(anatomy_.gas_pockets, P.air_hu);
  add_air(anatomy_.lungs, P.lung_hu);
  return P.air_hu + (inner - P.air_hu) * cov(d_body);
}

inline double detail::PhantomModel::device_value(const glm::dvec3& p, double v) const noexcept {
  const auto& P = params_;
  const auto& c = anatomy_.catheter;
  const double w = (P.spacing.x + P.spacing.y + P.spacing.z) / 3.0;
  auto cov = [w](double d) { return std::clamp(0.5 - d / w, 0.0, 1.0); };
  const double inner = detail::capsule_sdf(p, c.shaft_begin, c.shaft_end, c.lumen_radius);
  const double shaft = detail::capsule_sdf(p, c.shaft_begin, c.shaft_end, c.shaft_radius);
  const double balloon = glm::length(p - c.balloon_centre) - c.balloon_radius;
  // the air inside the tube and the balloon, then the plastic around it
  v += (P.air_hu - v) * cov(std::min(inner, balloon));
  const double plastic = std::min(std::max(shaft, -inner), std::max(balloon, -(balloon + c.balloon_wall)));
  return v + (P.device_hu - v) * cov(plastic);
}

inline void detail::PhantomModel::solve_contacts() {
  // Three pairs of loops are displaced towards each other until their lumens lie `gap` apart:
  // the sigmoid's apex against the sagging transverse colon, the transverse colon against the
  // ascending colon below the hepatic flexure, and the rectum against the first sigmoid loop.
  struct Wish { double arc_a, arc_b, gap, half_width; };
  static constexpr Wish wishes[] = {{282.0, 1050.0, 0.4, 45.0}, {1201.0, 1387.0, 1.0, 45.0}, {98.0, 422.0, 1.6, 45.0}};
  const double L = arc_.back();  // of the undisplaced curve: t is about arc / L
  auto gap_at = [&](double ta, double tb) {
    return glm::length(curve(ta) - curve(tb)) - radius(ta) - radius(tb);
  };
  double window = 0;  // searched around each displacement's centre, well inside its half width
  auto closest = [&](double ca, double cb, double& ta, double& tb) {
    double best = std::numeric_limits<double>::max();
    for (double step : {1.0 / L, 0.2 / L, 0.04 / L, 0.008 / L}) {
      const double span = step == 1.0 / L ? window : 6 * step;
      const double a0 = step == 1.0 / L ? ca : ta, b0 = step == 1.0 / L ? cb : tb;
      for (double a = a0 - span; a <= a0 + span; a += step)
        for (double b = b0 - span; b <= b0 + span; b += step) {
          if (std::abs(a - ca) > window || std::abs(b - cb) > window) continue;
          const double g = gap_at(a, b);
          if (g < best) best = g, ta = a, tb = b;
        }
    }
    return best;
  };
  for (const Wish& wish : wishes) {
    const double half_width = wish.half_width / L;
    window = 12.0 / L;
    double ta = t_at_arc(wish.arc_a), tb = t_at_arc(wish.arc_b);
    closest(ta, tb, ta, tb);
    const double ca = ta, cb = tb;
    window = 0.45 * half_width;
    auto& moves = colon_.displacements();
    moves.push_back({ta, half_width, glm::dvec3(0.0)});
    moves.push_back({tb, half_width, glm::dvec3(0.0)});
    const std::size_t ia = moves.size() - 2, ib = moves.size() - 1;
    for (int it = 0; it < 40; ++it) {
      const double g = closest(ca, cb, ta, tb);
      const double excess = g - wish.gap;
      if (std::abs(excess) < 1e-3) break;
      const glm::dvec3 dir = glm::normalize(curve(tb) - curve(ta));
      auto weight = [&](double t, std::size_t i) {
        const double x = (t - moves[i].t0) / moves[i].half_width;
        const double q = 1.0 - x * x;
        return q * q * q;
      };
      moves[ia].v += dir * (0.4 * excess / weight(ta, ia));
      moves[ib].v -= dir * (0.4 * excess / weight(tb, ib));
    }
    ColonAnatomy::Contact c;
    c.gap = closest(ca, cb, ta, tb);
    const glm::dvec3 dir = glm::normalize(curve(tb) - curve(ta));
    c.point = curve(ta) + dir * (radius(ta) + 0.5 * c.gap);
    c.arc_a = ta;  // parameters for now; arc lengths once the table is built
    c.arc_b = tb;
    anatomy_.contacts.push_back(c);
  }
}

inline void detail::PhantomModel::build_colon_geometry(detail::Random& rng) {
  const auto& P = params_;
  const glm::dvec3 mid = extent_ * 0.5;
  wall_ = rng.uniform(2.5, 3.5);
  fat_ = 6.0;
  body_centre_ = {mid.x, mid.y, 0.0};
  body_axes_ = {165.0, 128.0, 1.0};
  if (extent_.x < 2 * body_axes_.x + 4 || extent_.y < 2 * body_axes_.y + 4 || extent_.z < 470.0)
    throw Error("phantom", "the whole colon needs a volume of at least 334 x 260 x 470 mm (as 512 x 512 x 480 voxels of 0.75 x 0.75 x 1 mm); this one is " +
                               std::to_string(int(extent_.x)) + " x " + std::to_string(int(extent_.y)) + " x " +
                               std::to_string(int(extent_.z)) + " mm");
  colon_ = detail::ColonLayout(mid);
  build_arc_table();
  solve_contacts();
  build_arc_table();
  t_in_lo_ = 0.0;
  t_in_hi_ = 1.0;
  const double L = arc_.back();
  for (auto& c : anatomy_.contacts) c.arc_a = arc_at_t(c.arc_a), c.arc_b = arc_at_t(c.arc_b);
  double begin = 0.0;
  for (const auto& end : detail::ColonLayout::segment_ends()) {
    const double arc_end = arc_at_t(colon_.knot_t(end.knot));
    anatomy_.segments.push_back({end.name, begin, arc_end});
    begin = arc_end;
  }
  // collapsed in the descending colon: a slit of 1 mm over 30 mm, narrowing over 12 mm each side
  auto& col = anatomy_.collapse;
  col = {528.0, 540.0, 570.0, 582.0, 1.0};
  slit_ = col.slit;
  collapse_t_ = {t_at_arc(col.arc_begin), t_at_arc(col.closed_begin), t_at_arc(col.closed_end), t_at_arc(col.arc_end)};
  anatomy_.valve.arc = L - 45.0;
  double r_max = 0;
  for (std::size_t i = 0; i < coarse_.size(); ++i) r_max = std::max(r_max, radius(double(i) / double(coarse_.size() - 1)));
  block_reach_ = r_max + wall_ + fat_ + 3.0;

  place_folds(rng);
  place_colon_extras();
  pools_ = find_pools(gravity_);
  placement_pools_ = find_pools(placement_gravity_);
  auto deepest = [](const std::vector<FluidPool>& pools) {
    double level = -1e30, depth = -1;
    for (const FluidPool& p : pools)
      if (p.depth > depth) depth = p.depth, level = p.level;
    return level;
  };
  level_ = deepest(pools_);
  placement_level_ = deepest(placement_pools_);
  place_fluid_waves();
  place_colon_polyps(rng);
  place_stools(rng);
  residues_.clear();
  make_poses();
  (void)P;
}

inline std::vector<FluidPool> detail::PhantomModel::find_pools(const glm::dvec3& g) const {
  // Each dependent part of the colon holds a pool: a local minimum of the wall's lowest point
  // along the centreline, filled 0.5 to 1.6 times `fluid_depth_mm` (its own random stream),
  // never over the saddle into a deeper pool's basin.
  std::vector<FluidPool> pools;
  const auto& P = params_;
  if (!(P.fluid_depth_mm > 0)) return pools;
  const double L = arc_.back();
  const auto n = static_cast<std::ptrdiff_t>(L / 2.0) + 1;
  const double station = L / double(n - 1);
  std::vector<double> bottom(static_cast<std::size_t>(n));
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    const double t = t_at_arc(station * double(i));
    bottom[static_cast<std::size_t>(i)] =
        collapse_ramp(t) > 0.0 ? std::numeric_limits<double>::max() : -glm::dot(curve(t), g) - radius(t);
  }
  std::vector<std::ptrdiff_t> order(static_cast<std::size_t>(n));
  for (std::ptrdiff_t i = 0; i < n; ++i) order[static_cast<std::size_t>(i)] = i;
  std::stable_sort(order.begin(), order.end(), [&](auto a, auto b) { return bottom[std::size_t(a)] < bottom[std::size_t(b)]; });
  std::vector<char> taken(static_cast<std::size_t>(n), 0);
  detail::Random depths(detail::splitmix64(P.seed ^ 0x706f6f6cull));
  const std::ptrdiff_t half = static_cast<std::ptrdiff_t>(50.0 / station);
  for (const std::ptrdiff_t i : order) {
    const double b = bottom[std::size_t(i)];
    if (taken[std::size_t(i)] || b == std::numeric_limits<double>::max() || station * double(i) < 40.0) continue;
    bool minimum = true;
    for (std::ptrdiff_t j = std::max<std::ptrdiff_t>(0, i - half); j <= std::min(n - 1, i + half); ++j)
      if (bottom[std::size_t(j)] < b) minimum = false;
    if (!minimum) continue;
    double level = b + P.fluid_depth_mm * depths.uniform(0.5, 1.6);
    std::ptrdiff_t lo = i, hi = i;
    for (int pass = 0; pass < 2; ++pass) {  // the second pass after lowering the level to a saddle
      double saddle = std::numeric_limits<double>::max();
      lo = i, hi = i;
      double top = b;
      while (lo > 0 && bottom[std::size_t(lo - 1)] < level) {
        if (taken[std::size_t(lo - 1)]) { saddle = std::min(saddle, top); break; }
        top = std::max(top, bottom[std::size_t(--lo)]);
      }
      top = b;
      while (hi < n - 1 && bottom[std::size_t(hi + 1)] < level) {
        if (taken[std::size_t(hi + 1)]) { saddle = std::min(saddle, top); break; }
        top = std::max(top, bottom[std::size_t(++hi)]);
      }
      if (saddle == std::numeric_limits<double>::max()) break;
      level = std::min(level, saddle - 0.5);
    }
    if (level - b < 1.5) continue;
    for (std::ptrdiff_t j = lo; j <= hi; ++j) taken[std::size_t(j)] = 1;
    pools.push_back({station * double(lo), station * double(hi), level, level - b});
  }
  std::sort(pools.begin(), pools.end(), [](const FluidPool& a, const FluidPool& b) { return a.arc_begin < b.arc_begin; });
  return pools;
}

inline void detail::PhantomModel::place_colon_extras() {
  const glm::dvec3 mid = extent_ * 0.5;
  // the spine behind the rectum, clear of the colon
  vertebra_centre_ = {mid.x, mid.y - 104.0, 0.0};
  vertebra_radius_ = params_.vertebra ? 15.0 : 0.0;
  // the rectal catheter: a tube from outside the body along the anal canal into an air-filled
  // balloon in the rectal ampulla
  auto& cath = anatomy_.catheter;
  const double t_balloon = t_at_arc(34.0);
  cath.balloon_centre = curve(t_balloon);
  cath.balloon_radius = 11.0;
  cath.balloon_wall = 0.8;
  cath.shaft_end = cath.balloon_centre;
  cath.shaft_begin = curve(0.0) - tangent(0.0) * 80.0;
  cath.shaft_radius = 3.5;
  cath.lumen_radius = 2.0;
  // the ileocaecal valve: two lips on the caecum's medial wall (towards the patient's left)
  auto& valve = anatomy_.valve;
  valve.lips.clear();
  for (const double side : {-5.0, 5.0}) {
    Polyp lip;
    lip.kind = Polyp::Kind::Sessile;
    lip.t = t_at_arc(valve.arc + side);
    const glm::dvec3 T = tangent(lip.t);
    const glm::dvec3 medial = glm::normalize(glm::dvec3(1, 0, 0) - T * T.x);
    lip.base = curve(lip.t) + medial * radius(lip.t);
    lip.normal = -medial;
    lip.axes = {8.0, 8.0, 3.5};
    lip.diameter = 16.0;
    lip.centre = lip.base + lip.normal * 0.5;
    valve.lips.push_back(lip);
  }
  valve.centre = 0.5 * (valve.lips[0].centre + valve.lips[1].centre);
  valve.normal = glm::normalize(valve.lips[0].normal + valve.lips[1].normal);
  // the lung bases, above the flexures and clear of them
  anatomy_.lungs.clear();
  for (const double side : {-95.0, 95.0}) {
    ColonAnatomy::GasPocket lung{{mid.x + side, mid.y - 50.0, 570.0}, {75.0, 70.0, 105.0}};
    for (int it = 0; it < 200; ++it) {
      double clear = std::numeric_limits<double>::max();
      for (std::size_t i = 0; i < coarse_.size(); ++i)
        clear = std::min(clear, detail::ellipsoid_sdf(coarse_[i] - lung.centre, lung.axes) -
                                    radius(double(i) / double(coarse_.size() - 1)) - wall_ - fat_);
      if (clear > 5.0) break;
      lung.centre.z += 2.0;
    }
    anatomy_.lungs.push_back(lung);
  }
  // gas in the small bowel, in the mid abdomen, from its own random stream
  anatomy_.gas_pockets.clear();
  detail::Random gas(detail::splitmix64(params_.seed ^ 0x676173ull));
  for (int attempt = 0; attempt < 4000 && anatomy_.gas_pockets.size() < 7; ++attempt) {
    const double r = gas.uniform(5.0, 12.0);
    ColonAnatomy::GasPocket g{{mid.x + gas.uniform(-80.0, 80.0), mid.y - gas.uniform(-70.0, 40.0), gas.uniform(140.0, 340.0)},
                              {r, 0.8 * r, 1.3 * r}};
    const double reach = 1.3 * r;
    if (colon_clearance(g.centre) < reach + 6.0) continue;
    if (std::hypot(g.centre.x - vertebra_centre_.x, g.centre.y - vertebra_centre_.y) < vertebra_radius_ + reach + 8.0) continue;
    bool apart = true;
    for (const auto& o : anatomy_.gas_pockets)
      if (glm::length(o.centre - g.centre) < reach + 1.3 * o.axes.x + 6.0) apart = false;
    if (apart) anatomy_.gas_pockets.push_back(g);
  }
}

inline void detail::PhantomModel::place_colon_polyps(detail::Random& rng) {
  // A fixed plan of kinds, sizes and sites spread from the rectum to the caecum; where along
  // its stretch each lies, and where around the wall, comes from the seed.
  using K = Polyp::Kind;
  using Loc = Polyp::Location;
  using S = Polyp::Site;
  struct Plan { K kind; double diameter; Loc want; S site; double lo, hi; };  // lo, hi: share of the length
  static constexpr Plan plans[] = {
      {K::Sessile, 6, Loc::Air, S::Wall, 0.045, 0.07},     {K::Sessile, 12, Loc::Air, S::Wall, 0.10, 0.20},
      {K::Sessile, 6, Loc::Air, S::BehindFold, 0.18, 0.30}, {K::Flat, 10, Loc::Air, S::Wall, 0.30, 0.45},
      {K::Sessile, 5, Loc::Air, S::Fold, 0.38, 0.48},       {K::Sessile, 8, Loc::Air, S::Fold, 0.50, 0.60},
      {K::Sessile, 3, Loc::Air, S::Wall, 0.58, 0.68},       {K::Pedunculated, 12, Loc::Air, S::Wall, 0.62, 0.74},
      {K::Sessile, 5, Loc::Air, S::BehindFold, 0.80, 0.90}, {K::Flat, 15, Loc::Air, S::Wall, 0.91, 0.965},
      {K::Sessile, 7, Loc::Level, S::Wall, 0, 1},           {K::Pedunculated, 9, Loc::Level, S::Wall, 0, 1},
      {K::Sessile, 10, Loc::Fluid, S::Wall, 0, 1},          {K::Sessile, 4, Loc::Fluid, S::Wall, 0, 1}};
  polyps_.clear();
  const double L = arc_.back();
  const glm::dvec3& G = placement_gravity_;
  const int count = std::min<int>(params_.polyp_count, static_cast<int>(std::size(plans)));
  for (int i = 0; i < count; ++i) {
    const Plan& plan = plans[i];
    std::vector<double> fold_arcs;
    for (const Fold& f : folds_) {
      const double s = arc_at_t(f.t);
      if (s >= plan.lo * L && s <= plan.hi * L && f.height >= 3.5) fold_arcs.push_back(s);
    }
    double pool_length = 0;
    for (const FluidPool& pool : placement_pools_) pool_length += pool.arc_end - pool.arc_begin;
    for (int attempt = 0; attempt < 800; ++attempt) {
      Polyp p;
      p.kind = plan.kind;
      p.site = plan.site;
      p.diameter = plan.diameter;
      const double stalk = p.kind == K::Pedunculated ? rng.uniform(2.0, 3.0) : 0.0;
      double s = 0;
      if (plan.want != Loc::Air) {
        if (pool_length <= 0) break;
        double pick = rng.uniform(0.0, pool_length);
        for (const FluidPool& pool : placement_pools_) {
          const double len = pool.arc_end - pool.arc_begin;
          if (pick <= len) { s = pool.arc_begin + pick; break; }
          pick -= len;
        }
      } else if (plan.site != S::Wall) {
        if (fold_arcs.empty()) break;
        s = fold_arcs[std::min(fold_arcs.size() - 1, static_cast<std::size_t>(rng.uniform(0.0, double(fold_arcs.size()))))];
        if (plan.site == S::BehindFold) {
          double thickness = 3.0;
          for (const Fold& f : folds_)
            if (std::abs(arc_at_t(f.t) - s) < 1e-9) thickness = f.thickness;
          s += 1.2 * thickness + 0.5 * p.diameter + 1.0;
        }
      } else {
        s = rng.uniform(plan.lo, plan.hi) * L;
      }
      p.t = t_at_arc(s);
      // not on the catheter's balloon, the valve, where the colon closes, or in a wall that another loop touches
      bool clear = s > 60.0 && s < L - 15.0 && std::abs(s - anatomy_.valve.arc) > 25.0 &&
                   (s < anatomy_.collapse.arc_begin - 15.0 || s > anatomy_.collapse.arc_end + 15.0);
      for (const auto& c : anatomy_.contacts)
        if (std::abs(s - c.arc_a) < 15.0 || std::abs(s - c.arc_b) < 15.0) clear = false;
      if (plan.site == S::Wall)
        for (const auto& f : folds_)
          if (std::abs(arc_at_t(f.t) - s) < f.thickness + p.diameter * 0.5 + 2.0) clear = false;
      const double r = radius(p.t);
      if (!clear || (p.kind == K::Pedunculated && p.diameter > 0.7 * r - stalk)) continue;
      const glm::dvec3 T = tangent(p.t);
      const glm::dvec3 e1 = radial_frame_e1(p.t, G), e2 = glm::cross(T, e1);
      double theta = 0;
      if (plan.want == Loc::Level) {
        const double a = glm::length(G - T * glm::dot(G, T));
        const double cs = (-glm::dot(curve(p.t), G) - pool_level(placement_pools_, placement_level_, p.t)) / (r * a);
        if (!(std::abs(cs) < 0.85)) continue;
        theta = std::acos(cs) * (rng.uniform(0, 1) < 0.5 ? 1 : -1);
      } else if (plan.want == Loc::Fluid) {
        theta = rng.uniform(-0.5, 0.5);
      } else {
        theta = detail::two_pi / 2 + rng.uniform(-1.3, 1.3);
      }
      if (!shape_polyp(p, e1 * std::cos(theta) + e2 * std::sin(theta), stalk, rng)) continue;
      for (const auto& q : polyps_)
        if (glm::length(q.base - p.base) < 0.5 * (q.diameter + p.diameter) + q.stalk_length + p.stalk_length + 4.0)
          clear = false;
      if (!clear || classify_polyp(p, G, placement_pools_, placement_level_) != plan.want) continue;
      p.location = classify_polyp(p, gravity_, pools_, level_);
      polyps_.push_back(p);
      break;
    }
  }
  std::sort(polyps_.begin(), polyps_.end(), [](const Polyp& a, const Polyp& b) { return a.t < b.t; });
}

// ---- the volume --------------------------------------------------------------------------

inline Volume<float> detail::PhantomModel::ideal_image(unsigned threads, const Progress& progress) const {
  const auto& P = params_;
  Volume<float> out(model_geometry(), Rescale{});
  const glm::u64vec3 n = P.size;
  constexpr std::uint64_t B = 8;
  const glm::u64vec3 nb = (n + glm::u64vec3(B - 1)) / glm::u64vec3(B);
  const double w = (P.spacing.x + P.spacing.y + P.spacing.z) / 3.0;  // coverage ramp width
  auto cov = [w](double d) { return std::clamp(0.5 - d / w, 0.0, 1.0); };
  double max_slope = 0;
  for (const auto& f : folds_) max_slope = std::max(max_slope, 0.6065 * f.height / (f.thickness / 2.354820045));
  const double band = 0.5 * w * (std::sqrt(1.0 + max_slope * max_slope) + 0.5);
  const glm::dvec3 sp = P.spacing;

  auto beyond = [&](const glm::dvec3& p) { return beyond_value(p); };
  const bool colon = whole_colon();
  const auto& cath = anatomy_.catheter;

  std::atomic<std::uint64_t> bricks_done{0};
  std::mutex report;
  const std::uint64_t bricks = nb.x * nb.y * nb.z;
  detail::parallel_for(nb.x * nb.y * nb.z, threads, [&](std::uint64_t b) {
    const glm::u64vec3 bi{b % nb.x, (b / nb.x) % nb.y, b / (nb.x * nb.y)};
    const glm::u64vec3 lo = bi * B, hi = glm::min(lo + glm::u64vec3(B), n);
    const glm::dvec3 centre = (glm::dvec3(lo + hi - glm::u64vec3(1)) * 0.5) * sp;
    const double rb = 0.5 * glm::length(glm::dvec3(hi - lo) * sp);
    // the catheter (whole colon only) is drawn over whatever lies there
    const bool device = colon && detail::capsule_sdf(centre, cath.shaft_begin, cath.shaft_end, cath.balloon_radius + 2 * w) < rb;
    const double tb = colon ? 0.0 : closest_t(centre);
    Pieces pieces;
    bool far_brick = false;
    if (colon) {
      pieces = pieces_near(centre, rb + block_reach_ + w);
      far_brick = !pieces.within_reach;
    } else {
      far_brick = glm::length(centre - curve(tb)) - rb > block_reach_ + w;
      pieces.t[0] = tb;
      pieces.n = 1;
    }
    const Pieces brick_pieces = pieces;
    if (far_brick) {
      for (std::uint64_t z = lo.z; z < hi.z; ++z)
        for (std::uint64_t y = lo.y; y < hi.y; ++y)
          for (std::uint64_t x = lo.x; x < hi.x; ++x) {
            const glm::dvec3 p = glm::dvec3(x, y, z) * sp;
            const double v = beyond(p);
            out(x, y, z) = static_cast<float>(device ? device_value(p, v) : v);
          }
      return;
    }
    std::vector<int> polyps;
    for (std::size_t i = 0; i < polyps_.size(); ++i) {
      const Polyp& p = polyps_[i];
      const double extent = std::max(p.axes.x, p.axes.z) + p.stalk_length + 4.0;
      if (glm::length(p.centre - centre) < rb + extent) polyps.push_back(static_cast<int>(i));
    }
    std::vector<int> stools;
    for (std::size_t i = 0; i < stools_.size(); ++i)
      if (glm::length(stools_[i].centre - centre) < rb + stools_[i].radius + w)
        stools.push_back(static_cast<int>(i));
    for (std::uint64_t z = lo.z; z < hi.z; ++z)
      for (std::uint64_t y = lo.y; y < hi.y; ++y)
        for (std::uint64_t x = lo.x; x < hi.x; ++x) {
          const glm::dvec3 p = glm::dvec3(x, y, z) * sp;
          // the tube follows its one piece from voxel to voxel; the whole colon starts every
          // voxel from the brick's pieces, so that no piece wanders onto a neighbouring loop
          if (colon) pieces = brick_pieces;
          const Eval e = evaluate(p, pieces, &polyps);
          const double t = e.t;
          double d_lumen = e.lumen;
          if (std::abs(d_lumen) < band) {
            const glm::dvec3 g = lumen_gradient(p, pieces, &polyps, 1e-3);
            const double gl = glm::length(g);
            if (gl > 1e-6) d_lumen /= gl;
          }
          const double cl = cov(d_lumen);
          double lumen_value = 0, outside_value = 0;
          if (cl > 0) {
            const double level = level_at_t(t);
            lumen_value = P.air_hu + (fluid_hu_at(p) - P.air_hu) * cov(height(p) - level);
            if (P.coating_mm > 0 && height(p) > level + 1.0) {
              const double fold = std::clamp(fold_bump(t) - 1.0, 0.0, 1.0);  // on the folds only
              if (fold > 0) lumen_value += (P.coating_hu - lumen_value) * fold * cov(-d_lumen - P.coating_mm);
            }
            for (int i : stools) {
              const Stool& s = stools_[static_cast<std::size_t>(i)];
              lumen_value += (P.stool_hu - lumen_value) * cov(glm::length(p - s.centre) - s.radius);
            }
          }
          if (cl < 1) {
            const double t1 = cov(e.outer), t2 = cov(e.outer - fat_);
            const double far = t2 < 1 ? beyond(p) : 0.0;
            outside_value = t1 * P.tissue_hu + (1 - t1) * (t2 * P.fat_hu + (1 - t2) * far);
            for (const Stool& r : residues_)
              outside_value += (P.residue_hu - outside_value) * cov(glm::length(p - r.centre) - r.radius);
          }
          const double v = cl * lumen_value + (1 - cl) * outside_value;
          out(x, y, z) = static_cast<float>(device ? device_value(p, v) : v);
        }
    const std::uint64_t done = ++bricks_done;
    if (progress && (done % 64 == 0 || done == bricks) && report.try_lock()) {  // from any worker, one at a time
      progress(0.7 * double(bricks_done.load()) / double(bricks));  // read under the lock: never decreasing
      report.unlock();
    }
  });
  return out;
}

namespace detail {

/// In-place separable Gaussian blur with clamp-to-edge borders; sigma in voxels.
inline void gaussian_blur(Volume<float>& v, double sigma, unsigned threads) {
  if (sigma <= 0) return;
  const int radius = static_cast<int>(std::ceil(3.0 * sigma));
  std::vector<float> k(static_cast<std::size_t>(2 * radius + 1));
  double sum = 0;
  for (int i = -radius; i <= radius; ++i) sum += std::exp(-0.5 * i * i / (sigma * sigma));
  for (int i = -radius; i <= radius; ++i)
    k[static_cast<std::size_t>(i + radius)] = static_cast<float>(std::exp(-0.5 * i * i / (sigma * sigma)) / sum);
  const auto nx = static_cast<std::int64_t>(v.size().x), ny = static_cast<std::int64_t>(v.size().y),
             nz = static_cast<std::int64_t>(v.size().z);
  float* data = v.data();
  // x: rows
  parallel_for(static_cast<std::uint64_t>(ny * nz), threads, [&](std::uint64_t row) {
    float* r = data + static_cast<std::int64_t>(row) * nx;
    std::vector<float> src(r, r + nx);
    for (std::int64_t x = 0; x < nx; ++x) {
      float acc = 0;
      for (int i = -radius; i <= radius; ++i)
        acc += k[static_cast<std::size_t>(i + radius)] * src[static_cast<std::size_t>(std::clamp<std::int64_t>(x + i, 0, nx - 1))];
      r[x] = acc;
    }
  });
  // y: within each slice, whole rows at a time
  parallel_for(static_cast<std::uint64_t>(nz), threads, [&](std::uint64_t z) {
    float* s = data + static_cast<std::int64_t>(z) * nx * ny;
    std::vector<float> src(s, s + nx * ny);
    for (std::int64_t y = 0; y < ny; ++y) {
      float* dst = s + y * nx;
      std::fill(dst, dst + nx, 0.0f);
      for (int i = -radius; i <= radius; ++i) {
        const float wk = k[static_cast<std::size_t>(i + radius)];
        const float* in = src.data() + std::clamp<std::int64_t>(y + i, 0, ny - 1) * nx;
        for (std::int64_t x = 0; x < nx; ++x) dst[x] += wk * in[x];
      }
    }
  });
  // z: for each y, the (x, z) plane
  parallel_for(static_cast<std::uint64_t>(ny), threads, [&](std::uint64_t yu) {
    const auto y = static_cast<std::int64_t>(yu);
    std::vector<float> src(static_cast<std::size_t>(nx * nz));
    for (std::int64_t z = 0; z < nz; ++z)
      std::copy(data + (z * ny + y) * nx, data + (z * ny + y + 1) * nx, src.begin() + z * nx);
    for (std::int64_t z = 0; z < nz; ++z) {
      float* dst = data + (z * ny + y) * nx;
      std::fill(dst, dst + nx, 0.0f);
      for (int i = -radius; i <= radius; ++i) {
        const float wk = k[static_cast<std::size_t>(i + radius)];
        const float* in = src.data() + std::clamp<std::int64_t>(z + i, 0, nz - 1) * nx;
        for (std::int64_t x = 0; x < nx; ++x) dst[x] += wk * in[x];
      }
    }
  });
}

}  // namespace detail

inline Volume<std::uint16_t> detail::PhantomModel::generate(unsigned threads, const Progress& progress) const {
  Volume<float> ideal = ideal_image(threads, progress);
  detail::gaussian_blur(ideal, params_.psf_sigma_voxels, threads);
  if (progress) progress(0.9);
  Volume<std::uint16_t> out(model_geometry(), rescale());
  const std::uint64_t plane = params_.size.x * params_.size.y;
  const std::uint64_t noise_seed = detail::splitmix64(params_.seed ^ 0x6e6f697365ull);
  const double sigma = params_.noise_sigma_hu;
  const float* src = ideal.data();
  std::uint16_t* dst = out.data();
  detail::parallel_for(params_.size.z, threads, [&](std::uint64_t z) {
    for (std::uint64_t i = z * plane; i < (z + 1) * plane; ++i) {
      double hu = src[i];
      if (sigma > 0) hu += sigma * detail::normal_deviate(noise_seed, i);
      const double stored = std::clamp(std::nearbyint(hu + 1024.0), 0.0, 4095.0);
      dst[i] = static_cast<std::uint16_t>(stored);
    }
  });
  if (progress) progress(1.0);
  return out;
}

// ---- ground truth ------------------------------------------------------------------------

inline Phantom::Phantom(PhantomParams params) : params_(std::move(params)), model_(to_model(params_)) {
  polyps_ = model_.polyps();
  for (Polyp& p : polyps_) p.base = mirror(p.base), p.centre = mirror(p.centre), p.normal = mirror_direction(p.normal);
  stools_ = model_.stools();
  for (Stool& st : stools_) st.centre = mirror(st.centre);
  residues_ = model_.residues();
  for (Stool& r : residues_) r.centre = mirror(r.centre);
  poses_ = model_.poses();
  for (CameraPose& c : poses_)
    c.position = mirror(c.position), c.direction = mirror_direction(c.direction), c.up = mirror_direction(c.up);
  const double level_shift = -model_.extent().y * gravity().y;
  pools_ = model_.pools();
  for (FluidPool& p : pools_) p.level += level_shift;
  anatomy_ = model_.anatomy();
  for (auto& c : anatomy_.contacts) c.point = mirror(c.point);
  auto& cath = anatomy_.catheter;
  cath.shaft_begin = mirror(cath.shaft_begin), cath.shaft_end = mirror(cath.shaft_end);
  cath.balloon_centre = mirror(cath.balloon_centre);
  auto& valve = anatomy_.valve;
  valve.centre = mirror(valve.centre), valve.normal = mirror_direction(valve.normal);
  for (Polyp& lip : valve.lips) lip.base = mirror(lip.base), lip.centre = mirror(lip.centre), lip.normal = mirror_direction(lip.normal);
  for (auto& g : anatomy_.gas_pockets) g.centre = mirror(g.centre);
  for (auto& g : anatomy_.lungs) g.centre = mirror(g.centre);
}

inline std::string Phantom::ground_truth_json() const {
  detail::JsonWriter j;
  const auto& P = params_;
  j.object_begin();
  j.field("format", "endocast-phantom-ground-truth");
  j.field("version", 1);
  j.key("units"); j.string("mm, HU; world LPS = (i sx, (ny - 1 - j) sy, k sz); voxels in HU (Phantom::generate holds uint16 with "
           "rescale intercept -1024; `endocast phantom --out` writes int16 HU)");
  j.key("params"); j.object_begin();
  j.key("size"); j.array_begin(); j.number(double(P.size.x)); j.number(double(P.size.y)); j.number(double(P.size.z)); j.array_end();
  j.field("spacing", P.spacing);
  j.field("seed", double(P.seed));
  j.field("psf_sigma_voxels", P.psf_sigma_voxels);
  j.field("noise_sigma_hu", P.noise_sigma_hu);
  j.field("air_hu", P.air_hu);
  j.field("fat_hu", P.fat_hu);
  j.field("tissue_hu", P.tissue_hu);
  j.field("fluid_hu", P.fluid_hu);
  j.field("stool_hu", P.stool_hu);
  j.field("bone_hu", P.bone_hu);
  j.field("fluid_depth_mm", P.fluid_depth_mm);
  j.field("polyp_count", P.polyp_count);
  j.field("stool_count", P.stool_count);
  j.field("vertebra", P.vertebra);
  j.field("min_radius_mm", P.min_radius_mm); j.field("max_radius_mm", P.max_radius_mm);
  j.field("fluid_hu_spread", P.fluid_hu_spread);
  j.field("posterior", glm::length(P.posterior) > 0 ? glm::normalize(P.posterior) : gravity());
  j.field("pool_dips", P.pool_dips);
  j.field("open_ends", P.open_ends);
  j.field("coating_mm", P.coating_mm); j.field("coating_hu", P.coating_hu);
  j.field("residue_count", P.residue_count); j.field("residue_hu", P.residue_hu);
  j.object_end();
  j.field("gravity", gravity());
  j.key("fluid_level_mm"); if (P.fluid_depth_mm > 0) j.number(fluid_level()); else j.null();
  j.field("wall_thickness_mm", wall_thickness());
  j.field("centreline_length_mm", centreline_length());
  j.key("centreline"); j.array_begin();
  for (const auto& p : centreline_polyline()) j.vector(p);
  j.array_end();
  j.key("folds"); j.array_begin();
  for (const auto& f : folds()) {
    j.object_begin();
    j.field("centre", centreline(f.t));
    j.field("height_mm", f.height);
    j.field("thickness_mm", f.thickness);
    j.object_end();
  }
  j.array_end();
  j.key("polyps"); j.array_begin();
  for (const auto& p : polyps_) {
    j.object_begin();
    j.field("kind", polyp_kind_name(p.kind));
    j.field("location", polyp_location_name(p.location));
    if (whole_colon()) {
      j.field("site", polyp_site_name(p.site));
      j.field("arc_mm", arc_at(p.t));
    }
    j.field("diameter_mm", p.diameter);
    j.field("centre", p.centre);
    j.field("base", p.base); j.field("normal", p.normal);  // the plane it stands on
    j.field("axes_mm", p.axes);
    j.field("stalk_length_mm", p.stalk_length);
    j.object_end();
  }
  j.array_end();
  j.objects("stool", stools_, [&](const auto& s) {
    j.field("centre", s.centre);
    j.field("radius_mm", s.radius);
    j.field("in_fluid", s.in_fluid);
  });
  j.objects("residue", residues_, [&](const auto& r) {
    j.field("centre", r.centre);
    j.field("radius_mm", r.radius);
  });
  j.objects("pools", pools_, [&](const auto& p) {
    j.field("arc_begin_mm", p.arc_begin); j.field("arc_end_mm", p.arc_end);
    j.field("level_mm", p.level);
    j.field("depth_mm", p.depth);
  });
  if (whole_colon()) {
    const ColonAnatomy& a = anatomy_;
    j.key("centreline_arc_mm"); j.array_begin();
    const double length = centreline_length();
    const std::size_t n = centreline_polyline().size();
    for (std::size_t i = 0; i < n; ++i) j.number(length * double(i) / double(n - 1));
    j.array_end();
    j.key("centreline_ends"); j.array_begin(); j.string("rectum"); j.string("caecum"); j.array_end();
    j.objects("segments", a.segments, [&](const auto& s) {
      j.field("name", s.name);
      j.field("arc_begin_mm", s.arc_begin); j.field("arc_end_mm", s.arc_end);
    });
    j.objects("contacts", a.contacts, [&](const auto& c) {
      j.field("point", c.point);
      j.field("arc_a_mm", c.arc_a); j.field("arc_b_mm", c.arc_b);
      j.field("gap_mm", c.gap);
    });
    j.key("collapse"); j.object_begin();
    j.field("arc_begin_mm", a.collapse.arc_begin);
    j.field("closed_begin_mm", a.collapse.closed_begin); j.field("closed_end_mm", a.collapse.closed_end);
    j.field("arc_end_mm", a.collapse.arc_end);
    j.field("slit_mm", a.collapse.slit);
    j.object_end();
    j.key("catheter"); j.object_begin();
    j.field("shaft_begin", a.catheter.shaft_begin); j.field("shaft_end", a.catheter.shaft_end);
    j.field("shaft_radius_mm", a.catheter.shaft_radius);
    j.field("balloon_centre", a.catheter.balloon_centre);
    j.field("balloon_radius_mm", a.catheter.balloon_radius);
    j.object_end();
    j.key("ileocaecal_valve"); j.object_begin();
    j.field("centre", a.valve.centre);
    j.field("normal", a.valve.normal);
    j.field("arc_mm", a.valve.arc);
    j.object_end();
    auto pockets = [&](const char* key, const std::vector<ColonAnatomy::GasPocket>& list) {
      j.key(key); j.array_begin();
      for (const auto& g : list) {
        j.object_begin();
        j.field("centre", g.centre);
        j.field("axes_mm", g.axes);
        j.object_end();
      }
      j.array_end();
    };
    pockets("small_bowel_gas", a.gas_pockets);
    pockets("lung_bases", a.lungs);
  }
  j.key("vertebra");
  if (model_.has_vertebra()) {
    j.object_begin();
    j.field("axis_point", mirror(model_.vertebra_centre()));
    j.field("axis_direction", glm::dvec3(0, 0, 1));
    j.field("radius_mm", model_.vertebra_radius());
    j.object_end();
  } else {
    j.null();
  }
  j.objects("poses", poses_, [&](const auto& p) {
    j.field("name", p.name);
    j.field("position", p.position);
    j.field("direction", p.direction);
    j.field("up", p.up);
  });
  j.object_end();
  return j.str();
}

inline void Phantom::write_ground_truth_json(const std::filesystem::path& path) const {
  detail::write_text_file(path, ground_truth_json() + "\n");
}

}  // namespace endocast
