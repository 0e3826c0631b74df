#pragma once
// Definitions of the Phantom members declared in phantom.hpp. Include phantom.hpp instead.

#include <algorithm>
#include <cmath>
#include <cstdint>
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
  glm::dvec3 c = line_start_ + (line_end_ - line_start_) * t;
  for (int a = 0; a < 3; ++a)
    for (const auto& w : waves_[static_cast<std::size_t>(a)])
      c[a] += w.amplitude * std::sin(detail::two_pi * w.frequency * t + w.phase);
  return c;
}
inline glm::dvec3 detail::PhantomModel::curve_d1(double t) const noexcept {
  glm::dvec3 c = line_end_ - line_start_;
  for (int a = 0; a < 3; ++a)
    for (const auto& w : waves_[static_cast<std::size_t>(a)]) {
      const double k = detail::two_pi * w.frequency;
      c[a] += w.amplitude * k * std::cos(k * t + w.phase);
    }
  return c;
}
inline glm::dvec3 detail::PhantomModel::curve_d2(double t) const noexcept {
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
  return radius_mean_ + radius_amp_ * std::sin(detail::two_pi * radius_freq_ * t + radius_phase_);
}
inline double detail::PhantomModel::radius_d1(double t) const noexcept {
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

inline double detail::PhantomModel::tube_function(const glm::dvec3& p, double t) const noexcept {
  return glm::length(p - curve(t)) - (radius(t) - fold_bump(t));
}

inline double detail::PhantomModel::polyp_function(const Polyp& polyp, const glm::dvec3& p) const noexcept {
  if (polyp.kind == Polyp::Kind::Sessile) {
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

inline detail::PhantomModel::Eval detail::PhantomModel::evaluate(const glm::dvec3& p, double t0,
                                       const std::vector<int>* candidates) const noexcept {
  const double t = closest_t(p, t0);
  const glm::dvec3 c = curve(t);
  const double dist = glm::length(p - c);
  const double r = radius(t);
  Eval e{dist - (r - fold_bump(t)), dist - r - wall_, t};
  auto add = [&](const Polyp& polyp) { e.lumen = detail::smooth_max(e.lumen, -polyp_function(polyp, p), 1.0); };
  if (candidates) {
    for (int i : *candidates) add(polyps_[static_cast<std::size_t>(i)]);
  } else {
    for (const auto& polyp : polyps_) add(polyp);
  }
  return e;
}

inline double detail::PhantomModel::lumen_function(const glm::dvec3& p) const noexcept {
  return evaluate(p, closest_t(p), nullptr).lumen;
}

inline glm::dvec3 detail::PhantomModel::lumen_gradient(const glm::dvec3& p, double t) const noexcept {
  constexpr double h = 1e-4;
  glm::dvec3 g;
  for (int a = 0; a < 3; ++a) {
    glm::dvec3 d(0.0);
    d[a] = h;
    g[a] = (evaluate(p + d, t, nullptr).lumen - evaluate(p - d, t, nullptr).lumen) / (2 * h);
  }
  return g;
}

inline glm::dvec3 detail::PhantomModel::closest_mucosa_point(const glm::dvec3& p) const noexcept {
  double t = closest_t(p);
  glm::dvec3 q = p;
  auto project = [&] {  // Newton along the gradient onto the zero set
    for (int it = 0; it < 40; ++it) {
      const double f = evaluate(q, t, nullptr).lumen;
      if (std::abs(f) < 1e-10) break;
      const glm::dvec3 g = lumen_gradient(q, t);
      const double gg = glm::dot(g, g);
      if (!(gg > 1e-20)) break;
      q -= g * (f / gg);
      t = closest_t(q, t);
    }
  };
  // Project, then slide along the surface until p - q is normal to it (a local closest point).
  project();
  for (int it = 0; it < 60; ++it) {
    const glm::dvec3 n = glm::normalize(lumen_gradient(q, t));
    const glm::dvec3 d = p - q;
    const glm::dvec3 tangential = d - n * glm::dot(d, n);
    if (glm::length(tangential) < 1e-9) break;
    q += tangential;
    t = closest_t(q, t);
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
  const Eval e = evaluate(p, closest_t(p), nullptr);
  if (e.lumen < 0) {
    for (const auto& s : stools_)
      if (glm::length(p - s.centre) < s.radius) return Material::Stool;
    if (height(p) < level_) return Material::Fluid;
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
  return q.x * q.x + q.y * q.y < 1.0 ? Material::Tissue : Material::Air;
}

inline double detail::PhantomModel::fluid_hu_at(const glm::dvec3& p) const noexcept {
  double s = 0;
  for (const Wave& w : fluid_waves_) s += std::sin(glm::dot(w.k, p) + w.phase);
  // six waves of amplitude 1/sqrt(3) sum to unit variance; 10-90 % of a normal is +-1.2816 sd
  return params_.fluid_hu + params_.fluid_hu_spread / 1.2816 * s / std::sqrt(3.0);
}

inline bool detail::PhantomModel::in_coating(const glm::dvec3& p, double lumen, double t) const noexcept {
  return params_.coating_mm > 0 && lumen < 0 && -lumen < params_.coating_mm && fold_bump(t) > 1.5 &&
         height(p) > level_ + 1.0;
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
    const glm::dvec3 T = tangent(f.t), e1 = radial_frame_e1(f.t), e2 = glm::cross(T, e1);
    for (double theta : {3.14159, 2.4, 3.9, 1.9, 4.4}) {  // away from the fluid side first
      const glm::dvec3 u = e1 * std::cos(theta) + e2 * std::sin(theta);
      Stool r;
      r.centre = curve(f.t) + u * (radius(f.t) - 0.35 * f.height);
      r.radius = std::clamp(0.22 * f.thickness, 0.5, 0.9);
      if (height(r.centre) < level_ + r.radius + 3.0 || !inside_volume(r.centre, 5.0)) continue;
      residues_.push_back(r);
      break;
    }
  }
}

// ---- construction ------------------------------------------------------------------------

inline glm::dvec3 detail::PhantomModel::radial_frame_e1(double t) const noexcept {
  // unit direction across the centreline pointing down (along gravity), or any if vertical
  const glm::dvec3 T = tangent(t);
  const glm::dvec3 down = gravity_ - T * glm::dot(gravity_, T);
  return glm::length(down) > 1e-6 ? glm::normalize(down) : detail::any_perpendicular(T);
}

inline void detail::PhantomModel::build_geometry() {
  detail::Random rng(params_.seed);
  const auto& P = params_;
  extent_ = P.spacing * (glm::dvec3(P.size) - glm::dvec3(1.0));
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

  arc_.assign(4097, 0.0);
  for (std::size_t i = 1; i < arc_.size(); ++i) {
    const double ta = double(i - 1) / double(arc_.size() - 1), tb = double(i) / double(arc_.size() - 1);
    arc_[i] = arc_[i - 1] + 0.5 * (glm::length(curve_d1(ta)) + glm::length(curve_d1(tb))) * (tb - ta);
  }
  const int coarse_n = std::max(16, static_cast<int>(arc_.back()));  // ~1 mm apart
  coarse_.clear();
  for (int i = 0; i <= coarse_n; ++i) coarse_.push_back(curve(double(i) / coarse_n));

  // fluid level: the lowest point of the lumen plus the requested depth
  double lowest = std::numeric_limits<double>::max();
  for (int i = 0; i <= 2000; ++i) {
    const double t = i / 2000.0;
    lowest = std::min(lowest, height(curve(t)) - radius(t));
  }
  level_ = P.fluid_depth_mm > 0 ? lowest + P.fluid_depth_mm : -1e30;

  // haustral folds every 20-35 mm of arc length
  folds_.clear();
  fold_sigma_t_.clear();
  for (double s = rng.uniform(12.0, 24.0); s < arc_.back() - 12.0; s += rng.uniform(20.0, 35.0)) {
    Fold f;
    f.t = t_at_arc(s);
    f.height = std::min(rng.uniform(3.0, 8.0), 0.35 * radius(f.t));
    f.thickness = rng.uniform(2.0, 4.0);
    const double sigma_mm = f.thickness / 2.354820045;
    folds_.push_back(f);
    fold_sigma_t_.push_back(sigma_mm / glm::length(curve_d1(f.t)));
  }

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

  // the fluid's smooth spread: six plane waves of 15-40 mm, unit variance in sum, from their
  // own stream so that the rest of the phantom does not change with it
  fluid_waves_.clear();
  if (P.fluid_hu_spread > 0) {
    detail::Random waves(detail::splitmix64(P.seed ^ 0x666c756964ull));
    for (int i = 0; i < 6; ++i) {
      const double zc = waves.uniform(-1.0, 1.0), phi = waves.uniform(0.0, detail::two_pi);
      const glm::dvec3 u{std::sqrt(1 - zc * zc) * std::cos(phi), std::sqrt(1 - zc * zc) * std::sin(phi), zc};
      fluid_waves_.push_back({u * (detail::two_pi / waves.uniform(15.0, 40.0)), waves.uniform(0.0, detail::two_pi)});
    }
  }

  place_polyps(rng);
  place_stools(rng);
  place_residues();
  make_poses();
}

inline Polyp::Location detail::PhantomModel::classify_polyp(const Polyp& polyp) const {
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
  if (lo > level_) return Polyp::Location::Air;
  if (hi < level_) return Polyp::Location::Fluid;
  return Polyp::Location::Level;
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
      const glm::dvec3 e1 = radial_frame_e1(p.t), e2 = glm::cross(T, e1);
      const double a = glm::length(gravity_ - T * glm::dot(gravity_, T));
      const double hc = height(curve(p.t));
      double theta = 0;
      if (want == Polyp::Location::Level) {
        const double cs = (hc - level_) / (r * a);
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
      p.base = curve(p.t) + u * (r - fold_bump(p.t));
      constexpr double h = 1e-4;
      glm::dvec3 g;
      for (int k = 0; k < 3; ++k) {
        glm::dvec3 d(0.0);
        d[k] = h;
        g[k] = tube_function(p.base + d, closest_t(p.base + d, p.t)) -
               tube_function(p.base - d, closest_t(p.base - d, p.t));
      }
      p.normal = -glm::normalize(g);
      double protrusion;
      if (p.kind == Polyp::Kind::Sessile) {
        p.axes = {p.diameter * 0.5, p.diameter * 0.5, p.diameter * 0.5 * rng.uniform(0.55, 0.85)};
        p.centre = p.base;
        protrusion = p.axes.z;
      } else {
        p.axes = glm::dvec3(p.diameter * 0.5);
        p.stalk_length = stalk;
        p.stalk_radius = std::max(0.8, 0.22 * p.diameter);
        p.centre = p.base + p.normal * (p.stalk_length + p.diameter * 0.5);
        protrusion = p.stalk_length + p.diameter;
      }
      if (protrusion > 0.7 * r) continue;
      for (const auto& q : polyps_)
        if (glm::length(q.base - p.base) < 0.5 * (q.diameter + p.diameter) + q.stalk_length + p.stalk_length + 4.0)
          clear = false;
      if (!clear) continue;
      p.location = classify_polyp(p);
      if (p.location != want) continue;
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
      const glm::dvec3 T = tangent(t);
      const glm::dvec3 e1 = radial_frame_e1(t), e2 = glm::cross(T, e1);
      const double theta = want_fluid ? rng.uniform(-0.4, 0.4) : detail::two_pi / 2 + rng.uniform(-1.4, 1.4);
      const glm::dvec3 u = e1 * std::cos(theta) + e2 * std::sin(theta);
      const glm::dvec3 base = curve(t) + u * (r - fold_bump(t));
      st.centre = base - u * (0.6 * st.radius);
      const double top = height(st.centre) + st.radius, bottom = height(st.centre) - st.radius;
      st.in_fluid = top < level_;
      if (want_fluid != st.in_fluid) continue;
      if (!st.in_fluid && bottom < level_ + 0.5) continue;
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
    if (height(c) > level_ + 3.0 && lumen_function(c) < -4.0) {
      add("air_" + std::to_string(n_air++), c, tangent(t));
    }
  }
  // the deepest pool: look at it, graze along it, and sit in it
  if (params_.fluid_depth_mm > 0) {
    double best_depth = -1, tb = 0.5;
    for (int i = 0; i <= 400; ++i) {
      const double t = t_in_lo_ + (0.08 + 0.84 * i / 400.0) * (t_in_hi_ - t_in_lo_);
      const double depth = level_ - (height(curve(t)) - radius(t));
      if (depth > best_depth) best_depth = depth, tb = t;
    }
    const glm::dvec3 cb = curve(tb);
    const glm::dvec3 T = tangent(tb);
    const glm::dvec3 horizontal = glm::normalize(T - up * glm::dot(T, up));
    const double top = height(cb) + radius(tb);
    const double air_mid = 0.5 * (std::max(level_, height(cb) - radius(tb)) + top);
    const double tc = t_at_arc(std::max(0.0, arc_at_t(tb) - 25.0));
    glm::dvec3 cam = curve(tc);
    if (height(cam) < level_ + 3.0) cam += up * (level_ + 3.0 - height(cam) + 0.3 * (top - level_));
    const glm::dvec3 target = cb + up * (level_ - height(cb));
    add("fluid_pool", cam, target - cam);
    add("grazing", cb + up * (level_ + 1.5 - height(cb)), horizontal);
    if (level_ - 4.0 > height(cb) - radius(tb) + 3.0)
      add("in_fluid", cb + up * (level_ - 4.0 - height(cb)), horizontal);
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
    for (double back : {18.0, 14.0, 22.0, 10.0, 26.0}) {
      const double tc = t_at_arc(std::max(0.0, arc_at_t(p.t) - back));
      glm::dvec3 cam = curve(tc);
      const double want = p.location == Polyp::Location::Fluid ? std::min(height(p.centre), level_ - 2.0)
                                                               : std::max(height(p.centre), level_ + 2.5);
      cam += up * (want - height(cam)) * 0.7;
      // in the fluid or in the air by more than a millimetre, never in the layer between
      const bool in_air = height(cam) > level_ + 1.0, in_fluid = height(cam) < level_ - 1.0;
      if (p.location == Polyp::Location::Fluid ? !in_fluid : !in_air) continue;
      const std::size_t before = poses_.size();
      add(name, cam, p.centre - cam);
      if (poses_.size() > before) break;
    }
  }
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

  auto beyond = [&](const glm::dvec3& p) {  // body tissue, bone, or air outside the body
    const glm::dvec3 q = (p - body_centre_) / body_axes_;
    const double rq = std::sqrt(q.x * q.x + q.y * q.y);
    const double d_body = (rq - 1.0) * std::min(body_axes_.x, body_axes_.y);
    double inner = P.tissue_hu;
    if (vertebra_radius_ > 0) {
      const double d_bone = std::hypot(p.x - vertebra_centre_.x, p.y - vertebra_centre_.y) - vertebra_radius_;
      inner += (P.bone_hu - P.tissue_hu) * cov(d_bone);
    }
    return P.air_hu + (inner - P.air_hu) * cov(d_body);
  };

  std::atomic<std::uint64_t> bricks_done{0};
  std::mutex report;
  const std::uint64_t bricks = nb.x * nb.y * nb.z;
  detail::parallel_for(nb.x * nb.y * nb.z, threads, [&](std::uint64_t b) {
    const glm::u64vec3 bi{b % nb.x, (b / nb.x) % nb.y, b / (nb.x * nb.y)};
    const glm::u64vec3 lo = bi * B, hi = glm::min(lo + glm::u64vec3(B), n);
    const glm::dvec3 centre = (glm::dvec3(lo + hi - glm::u64vec3(1)) * 0.5) * sp;
    const double rb = 0.5 * glm::length(glm::dvec3(hi - lo) * sp);
    const double tb = closest_t(centre);
    const double dc = glm::length(centre - curve(tb));
    if (dc - rb > block_reach_ + w) {
      for (std::uint64_t z = lo.z; z < hi.z; ++z)
        for (std::uint64_t y = lo.y; y < hi.y; ++y)
          for (std::uint64_t x = lo.x; x < hi.x; ++x)
            out(x, y, z) = static_cast<float>(beyond(glm::dvec3(x, y, z) * sp));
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
    double t = tb;
    for (std::uint64_t z = lo.z; z < hi.z; ++z)
      for (std::uint64_t y = lo.y; y < hi.y; ++y)
        for (std::uint64_t x = lo.x; x < hi.x; ++x) {
          const glm::dvec3 p = glm::dvec3(x, y, z) * sp;
          const Eval e = evaluate(p, t, &polyps);
          t = e.t;
          double d_lumen = e.lumen;
          if (std::abs(d_lumen) < band) {
            constexpr double h = 1e-3;
            glm::dvec3 g;
            for (int a = 0; a < 3; ++a) {
              glm::dvec3 d(0.0);
              d[a] = h;
              g[a] = (evaluate(p + d, t, &polyps).lumen - evaluate(p - d, t, &polyps).lumen) / (2 * h);
            }
            const double gl = glm::length(g);
            if (gl > 1e-6) d_lumen /= gl;
          }
          const double cl = cov(d_lumen);
          double lumen_value = 0, outside_value = 0;
          if (cl > 0) {
            lumen_value = P.air_hu + (fluid_hu_at(p) - P.air_hu) * cov(height(p) - level_);
            if (P.coating_mm > 0 && height(p) > level_ + 1.0) {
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
          out(x, y, z) = static_cast<float>(cl * lumen_value + (1 - cl) * outside_value);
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
}

inline std::string Phantom::ground_truth_json() const {
  detail::JsonWriter j;
  const auto& P = params_;
  auto vec = [&](const glm::dvec3& v) { j.array_begin(); j.number(v.x); j.number(v.y); j.number(v.z); j.array_end(); };
  j.object_begin();
  j.key("format"); j.string("endocast-phantom-ground-truth");
  j.key("version"); j.number(1);
  j.key("units"); j.string("mm, HU; world LPS = (i sx, (ny - 1 - j) sy, k sz); stored uint16 = HU + 1024");
  j.key("params"); j.object_begin();
  j.key("size"); j.array_begin(); j.number(double(P.size.x)); j.number(double(P.size.y)); j.number(double(P.size.z)); j.array_end();
  j.key("spacing"); vec(P.spacing);
  j.key("seed"); j.number(double(P.seed));
  j.key("psf_sigma_voxels"); j.number(P.psf_sigma_voxels);
  j.key("noise_sigma_hu"); j.number(P.noise_sigma_hu);
  j.key("air_hu"); j.number(P.air_hu);
  j.key("fat_hu"); j.number(P.fat_hu);
  j.key("tissue_hu"); j.number(P.tissue_hu);
  j.key("fluid_hu"); j.number(P.fluid_hu);
  j.key("stool_hu"); j.number(P.stool_hu);
  j.key("bone_hu"); j.number(P.bone_hu);
  j.key("fluid_depth_mm"); j.number(P.fluid_depth_mm);
  j.key("polyp_count"); j.number(P.polyp_count);
  j.key("stool_count"); j.number(P.stool_count);
  j.key("vertebra"); j.boolean(P.vertebra);
  j.key("min_radius_mm"); j.number(P.min_radius_mm);
  j.key("max_radius_mm"); j.number(P.max_radius_mm);
  j.key("fluid_hu_spread"); j.number(P.fluid_hu_spread);
  j.key("posterior"); vec(glm::length(P.posterior) > 0 ? glm::normalize(P.posterior) : gravity());
  j.key("pool_dips"); j.number(P.pool_dips);
  j.key("open_ends"); j.boolean(P.open_ends);
  j.key("coating_mm"); j.number(P.coating_mm);
  j.key("coating_hu"); j.number(P.coating_hu);
  j.key("residue_count"); j.number(P.residue_count);
  j.key("residue_hu"); j.number(P.residue_hu);
  j.object_end();
  j.key("gravity"); vec(gravity());
  j.key("fluid_level_mm"); if (P.fluid_depth_mm > 0) j.number(fluid_level()); else j.null();
  j.key("wall_thickness_mm"); j.number(wall_thickness());
  j.key("centreline_length_mm"); j.number(centreline_length());
  j.key("centreline"); j.array_begin();
  for (const auto& p : centreline_polyline()) vec(p);
  j.array_end();
  j.key("folds"); j.array_begin();
  for (const auto& f : folds()) {
    j.object_begin();
    j.key("centre"); vec(centreline(f.t));
    j.key("height_mm"); j.number(f.height);
    j.key("thickness_mm"); j.number(f.thickness);
    j.object_end();
  }
  j.array_end();
  j.key("polyps"); j.array_begin();
  for (const auto& p : polyps_) {
    j.object_begin();
    j.key("kind"); j.string(p.kind == Polyp::Kind::Sessile ? "sessile" : "pedunculated");
    j.key("location"); j.string(p.location == Polyp::Location::Air ? "air" : p.location == Polyp::Location::Fluid ? "fluid" : "level");
    j.key("diameter_mm"); j.number(p.diameter);
    j.key("centre"); vec(p.centre);
    j.key("base"); vec(p.base);
    j.key("normal"); vec(p.normal);
    j.key("axes_mm"); vec(p.axes);
    j.key("stalk_length_mm"); j.number(p.stalk_length);
    j.object_end();
  }
  j.array_end();
  j.key("stool"); j.array_begin();
  for (const auto& s : stools_) {
    j.object_begin();
    j.key("centre"); vec(s.centre);
    j.key("radius_mm"); j.number(s.radius);
    j.key("in_fluid"); j.boolean(s.in_fluid);
    j.object_end();
  }
  j.array_end();
  j.key("residue"); j.array_begin();
  for (const auto& r : residues_) {
    j.object_begin();
    j.key("centre"); vec(r.centre);
    j.key("radius_mm"); j.number(r.radius);
    j.object_end();
  }
  j.array_end();
  j.key("vertebra");
  if (model_.has_vertebra()) {
    j.object_begin();
    j.key("axis_point"); vec(mirror(model_.vertebra_centre()));
    j.key("axis_direction"); vec({0, 0, 1});
    j.key("radius_mm"); j.number(model_.vertebra_radius());
    j.object_end();
  } else {
    j.null();
  }
  j.key("poses"); j.array_begin();
  for (const auto& p : poses_) {
    j.object_begin();
    j.key("name"); j.string(p.name);
    j.key("position"); vec(p.position);
    j.key("direction"); vec(p.direction);
    j.key("up"); vec(p.up);
    j.object_end();
  }
  j.array_end();
  j.object_end();
  return j.str();
}

inline void Phantom::write_ground_truth_json(const std::filesystem::path& path) const {
  detail::AtomicOutputFile out(path);
  out.write(ground_truth_json());
  out.write("\n");
  out.commit();
}

}  // namespace endocast
